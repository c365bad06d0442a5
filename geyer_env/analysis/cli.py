"""Command line of the gait analysis: ``analyze``, ``compare`` and ``render``.

``geyer_env.cli`` wires these in with ``add_subcommands(sub)`` (``sub`` from
``add_subparsers``) and dispatches ``analyze``/``compare``/``render`` to ``run(args)``. Until then
(or standalone) ``python -m geyer_env.analysis.cli analyze RUN_DIR`` runs them the same way:
bad input ends with one line naming what is missing and exit status 2.
"""

from __future__ import annotations

import argparse
import json
import os
import sys

from geyer_env.cliargs import positive

COMMANDS = ("analyze", "compare", "compare-pairs", "render")


def _skip(text: str) -> int:
    try:
        n = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"--skip-strides must be an integer, got {text!r}") \
            from None
    if n < 0:
        raise argparse.ArgumentTypeError(f"--skip-strides must be >= 0, got {n}")
    return n


def _add_trend_args(p: argparse.ArgumentParser, json_help: str) -> None:
    """--json, --reference and --skip-strides of the trend commands (compare, compare-pairs)."""
    p.add_argument("--json", action="store_true", help=json_help)
    p.add_argument("--reference", default=None, metavar="DIR",
                   help="reference folder holding aging/boyer2017_trends.csv "
                   "(default: the packaged reference data)")
    p.add_argument("--skip-strides", type=_skip, default=3,
                   help="strides of each leg dropped at the start (default 3)")


def add_subcommands(sub) -> None:
    """Add ``analyze``, ``compare`` and ``render`` to an ``add_subparsers`` object."""
    a = sub.add_parser("analyze", help="gait cycles, metrics, human reference comparison, "
                       "figures and report.html of a run directory")
    a.add_argument("run_dir", metavar="RUN_DIR", help="folder written by geyer-gait simulate")
    a.add_argument("--reference", default=None, metavar="DIR_OR_FILE",
                   help="tidy reference CSV, or a folder (default: the packaged reference "
                   "data, the schreiber2019 condition nearest in speed)")
    a.add_argument("--skip-strides", type=_skip, default=3,
                   help="strides of each leg dropped at the start (default 3)")
    a.add_argument("--no-figures", action="store_true", help="skip the PNG figures and report")

    c = sub.add_parser("compare", help="two runs side by side: overlay figures and the 23 "
                       "ageing trends (B against A)")
    c.add_argument("run_a", metavar="RUN_A", help="reference run (e.g. young)")
    c.add_argument("run_b", metavar="RUN_B", help="changed run (e.g. aged)")
    _add_trend_args(c, json_help="print the trend table as JSON")
    c.add_argument("--out", default=None, help="folder of the overlay figures and trends.json "
                   "(default RUN_B/compare_<RUN_A name>)")
    c.add_argument("--no-figures", action="store_true", help="skip the overlay figures")

    q = sub.add_parser("compare-pairs", help="the 23 ageing trends over several young/aged "
                       "pairs (seeds): per trend how many pairs confirm it and its mean effect "
                       "in units of the young runs' spread")
    q.add_argument("--pair", nargs=2, action="append", required=True,
                   metavar=("YOUNG", "AGED"), help="a young run and its aged run (repeat)")
    _add_trend_args(q, json_help="print the result as JSON")

    r = sub.add_parser("render", help="video of a recorded walk (MuJoCo, or --stick)")
    r.add_argument("run_dir", metavar="RUN_DIR", help="folder written by geyer-gait simulate")
    r.add_argument("--format", choices=["mp4", "gif"], default="mp4",
                   help="video format (default mp4)")
    r.add_argument("--fps", type=positive("--fps"), default=30.0,
                   help="frames per second (default 30)")
    r.add_argument("--stick", action="store_true",
                   help="matplotlib stick figure instead of the MuJoCo rendering")
    r.add_argument("--out", default=None,
                   help="output file (default RUN_DIR/walk.FORMAT or RUN_DIR/stick.FORMAT)")


def cmd_analyze(args: argparse.Namespace) -> int:
    from geyer_env.analysis.report import analyze

    m = analyze(args.run_dir, reference=args.reference, skip_strides=args.skip_strides,
                figures_on=not args.no_figures)
    ref = m.get("reference")
    line = (f"{m['n_cycles']} cycles: {m['speed_m_s']:.3f} m/s, cadence "
            f"{m['cadence_steps_per_min']:.1f} steps/min, stride {m['stride_length_m']:.3f} m, "
            f"stance {m['stance_pct']:.1f} %, double support {m['double_support_pct']:.1f} %")
    if ref:
        sc = ref["curves"]
        knee = sc.get("knee_flexion_deg")
        line += f"; vs {ref['name']}"
        if knee and knee["r"] is not None:
            line += f" knee flexion RMS {knee['rms']:.1f} deg r {knee['r']:.2f}"
    print(line + f"; results in {args.run_dir}")
    return 0


def cmd_compare(args: argparse.Namespace) -> int:
    from geyer_env.analysis.compare import compare, format_table

    res = compare(args.run_a, args.run_b, reference=args.reference,
                  skip_strides=args.skip_strides, out=args.out,
                  figures_on=not args.no_figures)
    if args.json:
        print(json.dumps({"trends": res["trends"], "confirmed": res["confirmed"],
                          "total": res["total"], "a": res["a"], "b": res["b"],
                          "trend_source": res["trend_source"]}))
    else:
        print(format_table(res))
    return 0


def cmd_compare_pairs(args: argparse.Namespace) -> int:
    from geyer_env.analysis.robust_trends import format_table, robust_trends

    res = robust_trends([tuple(p) for p in args.pair], reference=args.reference,
                        skip_strides=args.skip_strides)
    print(json.dumps(res) if args.json else format_table(res))
    return 0


def cmd_render(args: argparse.Namespace) -> int:
    from geyer_env.analysis.video import render

    path, n = render(args.run_dir, fmt=args.format, fps=args.fps, stick=args.stick,
                     out=args.out)
    print(f"{n} frames at {args.fps:g} fps in {path}")
    return 0


def run(args: argparse.Namespace) -> int:
    """Run the parsed ``analyze``, ``compare``, ``compare-pairs`` or ``render`` command; returns
    the exit status."""
    return {"analyze": cmd_analyze, "compare": cmd_compare, "compare-pairs": cmd_compare_pairs,
            "render": cmd_render}[args.command](args)


class _Parser(argparse.ArgumentParser):
    def error(self, message: str):  # type: ignore[override]
        self.exit(2, f"{self.prog}: error: {message}\n")


def main(argv: list[str] | None = None) -> int:
    """Standalone entry point (the same commands as ``geyer-gait``)."""
    os.environ.setdefault("MUJOCO_GL", "egl")
    p = _Parser(prog="geyer-gait", description="gait analysis of geyer_env runs")
    sub = p.add_subparsers(dest="command", required=True, parser_class=_Parser)
    add_subcommands(sub)
    args = p.parse_args(argv)
    from geyer_env.errors import ConfigError

    try:
        return run(args)
    except (ConfigError, OSError) as e:
        print(f"geyer-gait {args.command}: error: {e}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
