"""Are two optima one basin? The gait objective along the straight line between two sets.

Question: the three optimiser seeds of the wider rectified-HFL space (issue 17,
experiments/human_gait.md, "Wider bounds for the rectified law") ended in gaits that differ by
6.9 steps/min, and seed 2 kept HFL's length gain at 1.27 where seeds 1 and 3 went back to about
0.3. Is seed 2's optimum on the same hill as seed 3's, reached by a search that stopped early,
or a hill of its own? Answer (measured, 20-s walks, the gait objective at 1.3 m/s): a hill of its
own, while seeds 1 and 3 share one. Every set on the lines between the three optima walks. From
seed 2 the score falls 0.44 points (towards seed 3) and 0.38 (towards seed 1) into a plateau
before it climbs to the other end; between seeds 1 and 3 it stays within 0.015 of seed 1's
score and climbs on a little past seed 3 (99.014 at t = 1.05, seed 3 99.009). Seed 2 stands at
a cliff's edge: 5 % of the way back from it along either line, the walker falls within 13 s.

The line: every reflex parameter ``(1 - t) * A + t * B`` for t from ``-extend`` to
``1 + extend`` in ``--steps`` equal steps, and both ends (t = 0 is A, t = 1 is B, each
exactly); the two sets must have the same model options. Each point walks ``--duration``
seconds (default 20, the studies' trial length) under the gait objective at ``--target-speed``
(default 1.3 m/s) with no early cut-offs: a set that walks scores what it would as a trial.

A and B: shipped names or TOML files (relative to the working directory or the repository);
default the three pairs of experiments/human_gait/young-hamrect-wide-seed{1,2,3}.toml. Writes
``NAME.json`` (per pair and point: t, score, whether and why it fell, time alive, the objective's
terms) and ``NAME.png`` (score against t, falls marked). Run:

    python experiments/optimum_line.py [--pair A,B ...] [--steps 28] [--extend 0.2]
        [--duration 20] [--target-speed 1.3] [--out experiments] [--name optimum_line]
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parent.parent
if str(REPO) not in sys.path:
    sys.path.insert(0, str(REPO))

from runner import load_case, set_label  # noqa: E402  (experiments/: shared helpers)

from geyer_env.controllers import params as pr  # noqa: E402
from geyer_env.errors import ConfigError  # noqa: E402
from geyer_env.fitness import Task  # noqa: E402
from geyer_env.simulation import Simulation  # noqa: E402
from geyer_env.summary import package_versions  # noqa: E402

WIDE = "experiments/human_gait/young-hamrect-wide-seed{}.toml"
#: the default pairs: the wider space's three seeds, each pair once
DEFAULT_PAIRS = tuple(f"{WIDE.format(a)},{WIDE.format(b)}" for a, b in ((2, 3), (1, 3), (1, 2)))


def line_point(a: pr.ReflexParams, b: pr.ReflexParams, t: float) -> pr.ReflexParams:
    """The set at ``t`` on the line from ``a`` (t = 0) to ``b`` (t = 1): every reflex
    parameter ``(1 - t) * a + t * b``; raises ConfigError where a value leaves its allowed
    range (possible for t outside [0, 1])."""
    ra, rb = a.to_dict()["reflex"], b.to_dict()["reflex"]
    return a.with_values(**{k: (1.0 - t) * ra[k] + t * rb[k] for k in ra if ra[k] != rb[k]})


def walk_line(pair: str, steps: int, extend: float, duration: float,
              speed: float) -> dict:
    """Score the points of one pair's line (see the module's docstring)."""
    names = pair.split(",")
    if len(names) != 2:
        raise ConfigError(f"--pair {pair!r}: expected two sets separated by a comma, A,B")
    a, b = (load_case(n, "--pair")[0] for n in names)
    if a.options != b.options:
        raise ConfigError(f"--pair {pair}: the two sets have different model options "
                          f"({a.options} against {b.options}); a line between them means "
                          "nothing")
    points = []
    ts = sorted({round(float(t), 6) + 0.0 for t in np.linspace(-extend, 1.0 + extend, steps + 1)}
                | {0.0, 1.0})  # both ends, whatever the steps
    for t in ts:
        row: dict = {"t": t}
        try:
            p = a if t == 0.0 else b if t == 1.0 else line_point(a, b, t)
        except ConfigError as e:
            row.update(valid=False, error=str(e))
            points.append(row)
            continue
        res = Simulation(p, task=Task(target_speed=speed, duration=duration,
                                      objective="gait")).run(duration)
        row.update(valid=True, score=res.episode_return, fell=res.fell,
                   fall_reason=res.fall_reason, time_alive_s=res.time_alive,
                   terms=res.terms)
        points.append(row)
    walking = [r for r in points if r.get("valid") and not r["fell"]]
    inner = [r for r in walking if 0.0 < r["t"] < 1.0]
    ends = {r["t"]: r["score"] for r in points if r["t"] in (0.0, 1.0)}
    return {"pair": names, "points": points, "score_a": ends[0.0], "score_b": ends[1.0],
            "interior_all_walk": len(inner) == sum(1 for r in points if 0.0 < r["t"] < 1.0),
            "interior_min_score": min((r["score"] for r in inner), default=None),
            "interior_max_score": max((r["score"] for r in inner), default=None)}


def figure(path: Path, lines: list[dict]) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7.5, 4.2))
    top = max(max(r["score"] for r in ln["points"] if r.get("valid")) for ln in lines)
    low = top - 1.2
    for i, ln in enumerate(lines):
        walked = [r for r in ln["points"] if r.get("valid") and not r["fell"]]
        line, = ax.plot([r["t"] for r in walked], [r["score"] for r in walked], marker="o",
                        ms=3, label=f"{set_label(ln['pair'][0])} (t=0) to "
                                    f"{set_label(ln['pair'][1])} (t=1)")
        fell = [r["t"] for r in ln["points"] if r.get("valid") and r["fell"]]
        ax.plot(fell, [low + 0.05 + 0.08 * i] * len(fell), ls="", marker="x", ms=7,
                color=line.get_color())
    ax.set_ylim(low, top + 0.1)
    ax.set_xlabel("t along the line (x at the bottom: the walker fell)")
    ax.set_ylabel("gait objective over the walk (points)")
    ax.set_title("the gait objective between two optima", fontsize=10)
    ax.legend(fontsize=7, loc="lower center")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--pair", action="append", default=None, metavar="A,B",
                   help="two sets, comma-separated (repeatable; default the wider space's "
                        "three seeds, pairwise)")
    p.add_argument("--steps", type=int, default=28, help="steps along the line (default 28)")
    p.add_argument("--extend", type=float, default=0.2,
                   help="how far past either end, a fraction of the line (default 0.2)")
    p.add_argument("--duration", type=float, default=20.0)
    p.add_argument("--target-speed", type=float, default=1.3)
    p.add_argument("--out", default=str(REPO / "experiments"))
    p.add_argument("--name", default="optimum_line")
    a = p.parse_args(argv)
    if not 2 <= a.steps <= 1000:
        raise SystemExit(f"--steps {a.steps}: must be in 2..1000")
    if not 0.0 <= a.extend <= 1.0:
        raise SystemExit(f"--extend {a.extend}: must be in [0, 1]")
    if not 0.0 < a.duration <= 600.0:
        raise SystemExit(f"--duration {a.duration}: must be in (0, 600] s")
    try:
        lines = [walk_line(pr_, a.steps, a.extend, a.duration, a.target_speed)
                 for pr_ in (a.pair or DEFAULT_PAIRS)]
    except ConfigError as e:
        raise SystemExit(str(e)) from None
    for ln in lines:
        print(f"{set_label(ln['pair'][0])} {ln['score_a']:.3f} -> {set_label(ln['pair'][1])} "
              f"{ln['score_b']:.3f}: interior {'all walk' if ln['interior_all_walk'] else 'falls'}"
              f", scores {ln['interior_min_score']:.3f} to {ln['interior_max_score']:.3f}")
        for r in ln["points"]:
            what = ("outside its range" if not r["valid"] else
                    f"{r['score']:8.3f}" + (f"  fell at {r['time_alive_s']:.1f} s "
                                            f"({r['fall_reason']})" if r["fell"] else ""))
            print(f"  t {r['t']:+.3f}  {what}")
    out = Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    (out / f"{a.name}.json").write_text(json.dumps({
        "duration_s": a.duration, "target_speed_m_s": a.target_speed, "objective": "gait",
        "steps": a.steps, "extend": a.extend, "lines": lines,
        "versions": package_versions()}, indent=1) + "\n")
    figure(out / f"{a.name}.png", lines)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
