"""Argument parsers shared by the command-line modules (one-line, field-naming errors)."""

from __future__ import annotations

import argparse
import math

from geyer_env.fitness import EFFORTS, HEAD_HEIGHT


def positive(name: str):
    """An argparse ``type`` accepting a finite number > 0; errors name the flag ``name``."""

    def parse(text: str) -> float:
        try:
            x = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{name} must be a number, got {text!r}") from None
        if not math.isfinite(x) or x <= 0:
            raise argparse.ArgumentTypeError(f"{name} must be > 0, got {text}")
        return x

    return parse


def add_gait_measure_args(p: argparse.ArgumentParser, objective: bool = True) -> None:
    """--objective and the flags that override its weights: --effort, --limit-penalty,
    --ankle-limit-penalty, --grf-penalty, --grf-max, --head-penalty, --head-height,
    --activation-penalty (geyer_env.fitness). A flag left out takes the objective's value.
    ``objective=False`` leaves out --objective and --effort (a script that sets them itself)."""
    if objective:
        _add_objective_args(p)
    _add_measure_args(p)


def _add_objective_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("--objective", default="thesis", metavar="NAME|FILE",
                   help="the fitness' weights: 'thesis' (default: time alive, target speed, "
                        "the thesis' muscle-force effort), 'gait' (the predictive gait "
                        "objective: Wang 2012 cost of transport, knee and ankle limit moments, "
                        "GRF above 1.5 BW, head acceleration, cubed activation; sources in "
                        "controllers/objectives/gait.toml), 'gait-step-speed' (that with the "
                        "target speed charged per step, SCONE's gait measure, not per time "
                        "step), 'gait-self-selected' (the same with "
                        "no target speed: cost per distance, a minimum speed v_min only; no "
                        "--target-speed), 'gait-self-selected-per-distance' (that with the "
                        "cubed activation charged per distance too) or an objective TOML file")
    p.add_argument("--effort", choices=EFFORTS, default=None,
                   help="effort term of the fitness (default: the objective's; thesis: force): "
                        "the thesis' muscle-force sum, a metabolic model, Umberger 2003 / Wang "
                        "2012, as cost of transport, or the mean squared / cubed activation")


def _add_measure_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("--limit-penalty", type=float, default=None, metavar="W",
                   help="weight of the knee-limit measure: mean soft-limit moment of the knees "
                        "in body-weight-metres (SCONE's DofLimits on the knee; default: the "
                        "objective's, thesis 0: off)")
    p.add_argument("--ankle-limit-penalty", type=float, default=None, metavar="W",
                   help="weight of the ankle-limit measure, as --limit-penalty at the ankles "
                        "(default: the objective's, thesis 0: off)")
    p.add_argument("--grf-penalty", type=float, default=None, metavar="W",
                   help="weight of the vertical ground reaction force above --grf-max (SCONE's "
                        "ReactionForceMeasure; default: the objective's, thesis 0: off)")
    p.add_argument("--grf-max", type=float, default=None, metavar="BW",
                   help="GRF threshold of --grf-penalty in body weights (default: the "
                        "objective's, 1.5)")
    p.add_argument("--head-penalty", type=float, default=None, metavar="W",
                   help="weight of the head's acceleration in g (the head-stability criterion "
                        "of Veerkamp et al. 2021; default: the objective's, thesis 0: off)")
    p.add_argument("--head-height", type=float, default=None, metavar="M",
                   help="height of the head point above the hip along the trunk [m], in [0, 0.8]"
                        f" (default: the objective's, {HEAD_HEIGHT:g})")
    p.add_argument("--activation-penalty", type=float, default=None, metavar="W",
                   help="weight of the mean cubed muscle activation (Veerkamp et al. 2021's "
                        "muscle activity; default: the objective's, thesis 0: off)")


def gait_measure_kwargs(args: argparse.Namespace) -> dict:
    """The Task fields of --objective and the gait-measure flags (None: the objective's)."""
    return {"objective": args.objective, "effort": args.effort, "w_limit": args.limit_penalty,
            "w_ankle_limit": args.ankle_limit_penalty, "w_grf": args.grf_penalty,
            "grf_max": args.grf_max, "w_head": args.head_penalty,
            "head_height": args.head_height, "w_activation": args.activation_penalty}
