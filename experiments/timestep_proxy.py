"""Is a 1 ms step a fair proxy for the shipped 0.5 ms? The shipped sets walked at both.

Question: can a user screen parameter sets at 1 ms (half the steps) and trust the result?
Answer (measured, 60 s walks; experiments/timestep_proxy.md): no. A 1 ms step costs about as
much as a 0.5 ms one, so a walk takes half the time, but the gait of a set tuned at 0.5 ms
changes: young-1.3-thesis and Table I walk 0.10 m/s slower with 3.5-5.6 fewer steps/min and a higher
GRF peak, and aged-1.0-metabolic falls after 28 s. Screen at 1 ms only what is re-checked at
0.5 ms.

    python experiments/timestep_proxy.py [--duration 60] [--json out.json] [SET ...]

Walks every set of controllers/params (or the given ones; aged sets with the ``aged``
condition) at 0.5 ms and 1 ms and prints speed, cadence, stride, peak GRF and falls.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from geyer_env import paths
from geyer_env.simulation import Simulation
from geyer_env.summary import summarize

TIMESTEPS = (0.0005, 0.001)
KEEP = ("fell", "fall_reason", "time_alive_s", "mean_speed_m_s", "cadence_steps_per_min",
        "stride_length_m", "peak_grf_vertical_BW")


def walk(params: str, timestep: float, duration: float) -> dict:
    """Summary of one walk of ``params`` at ``timestep`` [s] (aged sets with condition aged)."""
    cond = ["aged"] if Path(params).stem.startswith("aged") else None
    sim = Simulation(params, timestep=timestep, conditions=cond)
    res = sim.run(duration, record=True, record_every=int(round(0.005 / timestep)))
    s = summarize(res, sim.biped.body_weight)
    return {"params": params, "timestep_s": timestep, "conditions": cond or [],
            **{k: s.get(k) for k in KEEP}}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("sets", nargs="*", help="parameter sets (default: every shipped set)")
    ap.add_argument("--duration", type=float, default=60.0, help="seconds walked (default 60)")
    ap.add_argument("--json", default=None, help="also write the rows to this file")
    args = ap.parse_args()
    sets = args.sets or sorted(p.stem for p in (paths.data_dir("controllers") / "params")
                               .glob("*.toml"))
    rows = [walk(s, dt, args.duration) for s in sets for dt in TIMESTEPS]
    print(f"{'set':24s} {'dt':>6s} {'walks':>9s} {'speed':>7s} {'cadence':>8s} {'stride':>7s} "
          f"{'GRF':>5s}")
    for r in rows:
        status = f"fell {r['time_alive_s']:.1f}s" if r["fell"] else f"{r['time_alive_s']:.0f} s"
        cells = [f"{r[k]:{w}.{p}f}" if r[k] is not None else f"{'-':>{w}s}"
                 for k, w, p in (("mean_speed_m_s", 7, 3), ("cadence_steps_per_min", 8, 1),
                                 ("stride_length_m", 7, 3), ("peak_grf_vertical_BW", 5, 2))]
        print(f"{r['params']:24s} {r['timestep_s'] * 1e3:5.1f}ms {status:>9s} " + " ".join(cells))
    if args.json:
        Path(args.json).write_text(json.dumps(rows, indent=1) + "\n")


if __name__ == "__main__":
    main()
