"""Validation of the reflex adaptation (thesis 3.2.7, Table 3.1): recover a known gait.

The known gait is Table I (``gh2010``) on this model. The optimiser starts elsewhere (the
re-tuned ``young-1.3-thesis`` set, a different gait) and searches the wide Table I tolerance ranges
(``table1`` space) for a set that walks at the known gait's speed; the fitness's effort term
keeps the effort low. Like the thesis, the result is judged by the speed and the expended
energy it attains against the objective, not by the parameter values (many sets give the same
gait).

    python experiments/validation.py [--trials 300] [--duration 20] [--workers 2] [--seed 2]
        [--out runs/validation]

Prints the Table 3.1 comparison and writes ``validation.json`` into --out.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from geyer_env.controllers import params as pr
from geyer_env.fitness import Task
from geyer_env.optimize.study import Config, optimize
from geyer_env.simulation import Simulation
from geyer_env.summary import summarize


def gait(params: pr.ReflexParams | str, duration: float) -> dict:
    """Steady-state speed, effort (mean F/F_max) and metabolic cost of a set."""
    sim = Simulation(params)
    res = sim.run(duration, record=True, record_every=10)
    s = summarize(res, sim.biped.body_weight)
    t0, t1 = s["steady_window_s"]
    t = res.column("time")
    rows = (t >= t0) & (t <= t1)
    return {"fell": s["fell"], "speed_m_s": s["mean_speed_m_s"],
            "effort_mean_F_over_Fmax": float(res.column("effort")[rows].mean()),
            "cot_umberger_J_per_kg_m": s["cost_of_transport_umberger_J_per_kg_m"],
            "cadence_steps_per_min": s["cadence_steps_per_min"]}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--trials", type=int, default=300)
    ap.add_argument("--duration", type=float, default=20.0, help="seconds per trial")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--seed", type=int, default=2)
    ap.add_argument("--sampler", default="gbrt-ei")
    ap.add_argument("--check-duration", type=float, default=30.0,
                    help="seconds walked to measure the known and the found gait")
    ap.add_argument("--out", default="runs/validation")
    args = ap.parse_args()
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)

    known = gait("gh2010", args.check_duration)
    target = round(known["speed_m_s"], 3)
    study = f"validation-{args.sampler}-s{args.seed}-{args.trials}"
    best_file = out / "best.toml"
    optimize(Config(study=study, storage=f"sqlite:///{(out / 'validation.db').resolve()}",
                    sampler=args.sampler, trials=args.trials, workers=args.workers,
                    target_speed=target, duration=args.duration, params="young-1.3-thesis",
                    space="table1", seed=args.seed, export=str(best_file), quiet=True))
    start = gait("young-1.3-thesis", args.check_duration)
    found = gait(pr.load(best_file), args.check_duration)
    result = {
        "target_speed_m_s": target, "trials": args.trials, "trial_duration_s": args.duration,
        "sampler": args.sampler, "seed": args.seed, "workers": args.workers,
        "known_gait": known, "start_gait": start, "found_gait": found,
        "task": Task(target_speed=target, duration=args.duration).__dict__,
    }
    (out / "validation.json").write_text(json.dumps(result, indent=2) + "\n")
    e_ratio = found["effort_mean_F_over_Fmax"] / known["effort_mean_F_over_Fmax"]
    c_ratio = found["cot_umberger_J_per_kg_m"] / known["cot_umberger_J_per_kg_m"]
    print("Table 3.1 (this model)        objective   start (young-1.3-thesis)   attained")
    print(f"speed [m/s]                   {known['speed_m_s']:9.3f}   {start['speed_m_s']:17.3f}"
          f"   {found['speed_m_s']:8.3f}")
    print(f"effort (mean F/F_max)         {'100 %':>9}   "
          f"{100 * start['effort_mean_F_over_Fmax'] / known['effort_mean_F_over_Fmax']:16.0f}%"
          f"   {100 * e_ratio:7.0f}%")
    print(f"metabolic CoT (Umberger)      {'100 %':>9}   "
          f"{100 * start['cot_umberger_J_per_kg_m'] / known['cot_umberger_J_per_kg_m']:16.0f}%"
          f"   {100 * c_ratio:7.0f}%")
    print(f"found gait fell: {found['fell']}; results in {out}")


if __name__ == "__main__":
    main()
