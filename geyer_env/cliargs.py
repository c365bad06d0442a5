"""Argument parsers shared by the command-line modules (one-line, field-naming errors)."""

from __future__ import annotations

import argparse
import math

from geyer_env.fitness import HEAD_HEIGHT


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


def add_gait_measure_args(p: argparse.ArgumentParser) -> None:
    """--limit-penalty, --grf-penalty, --grf-max, --head-penalty, --head-height: the optional
    gait measures of the fitness
    (geyer_env.fitness), off by default."""
    p.add_argument("--limit-penalty", type=float, default=0.0, metavar="W",
                   help="weight of the knee-limit measure: mean soft-limit moment of the knees "
                        "in body-weight-metres (SCONE's DofLimits on the knee; default 0: off)")
    p.add_argument("--grf-penalty", type=float, default=0.0, metavar="W",
                   help="weight of the vertical ground reaction force above --grf-max (SCONE's "
                        "ReactionForceMeasure; default 0: off)")
    p.add_argument("--grf-max", type=float, default=1.5, metavar="BW",
                   help="GRF threshold of --grf-penalty in body weights (default 1.5)")
    p.add_argument("--head-penalty", type=float, default=0.0, metavar="W",
                   help="weight of the head's acceleration in g (the head-stability criterion "
                        "of Veerkamp et al. 2021; default 0: off)")
    p.add_argument("--head-height", type=float, default=HEAD_HEIGHT, metavar="M",
                   help="height of the head point above the hip along the trunk [m], in [0, 0.8]"
                        f" (default {HEAD_HEIGHT:g})")


def gait_measure_kwargs(args: argparse.Namespace) -> dict:
    """The Task fields of the gait-measure flags."""
    return {"w_limit": args.limit_penalty, "w_grf": args.grf_penalty, "grf_max": args.grf_max,
            "w_head": args.head_penalty, "head_height": args.head_height}
