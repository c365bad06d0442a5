"""Effect of each UNCONFIRMED-point option and of the contact softness on the Table I gait.

Runs ``gh2010`` once with the default options and once per alternative, and prints one line
per run: whether it fell (and when), steady-state speed, cadence, peak vertical GRF and mean
trunk pitch. This produced the option table of docs/model.md.

    python experiments/option_sensitivity.py [--duration 30] [--json out.json]
"""

from __future__ import annotations

import argparse
import json

from geyer_env.controllers import params as pr
from geyer_env.simulation import Simulation
from geyer_env.summary import summarize

ALTERNATIVES: list[tuple[str, object]] = [
    ("hfl_length_rectified", True),
    ("trailing_leg_rule", "touchdown_order"),
    ("k_lean_sign", -1),
    ("balance_gating", "k_bw_load"),
    ("s0_bal_in_gate", True),
    ("glu_kp_factor", 1.0),
    ("stance_flag_delay_ms", 10.0),
    ("load_filter_ms", 20.0),
    ("ta_length_rectified", False),
    ("delay_init", "first_sample"),
    ("joint_limit_damping_cap", False),
    ("initial_trunk_pitch_deg", 6.0),
]
#: Contact time constants [s] of the foot-floor pairs' solref (damping ratio 1); 0.03 ships.
#: (Before 2026-12 this set the spheres' geom solref, which MuJoCo mixed with the floor's 0.02:
#: the rows labelled 0.02/0.03/0.04/0.05 then simulated 0.02/0.025/0.03/0.035.)
CONTACT_TIME_CONSTANTS = [0.02, 0.025, 0.03, 0.035, 0.04]


def run(params: pr.ReflexParams, duration: float, solref: tuple[float, float] | None = None,
        label: str = "") -> dict:
    sim = Simulation(params)
    if solref is not None:
        sim.model.pair_solref[:] = solref  # the four foot-floor pairs
    res = sim.run(duration, record=True, record_every=20)
    s = summarize(res, sim.biped.body_weight)
    keep = ("fell", "fall_reason", "time_alive_s", "mean_speed_m_s", "cadence_steps_per_min",
            "peak_grf_vertical_BW", "mean_trunk_pitch_deg")
    return {"run": label, **{k: s[k] for k in keep}}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--duration", type=float, default=30.0)
    ap.add_argument("--json", default=None, help="also write the rows to this file")
    args = ap.parse_args()
    base = pr.load("gh2010")
    rows = [run(base, args.duration, label="gh2010 defaults")]
    for name, value in ALTERNATIVES:
        rows.append(run(base.with_values(**{name: value}), args.duration,
                        label=f"{name}={value}"))
    for tc in CONTACT_TIME_CONSTANTS:
        rows.append(run(base, args.duration, solref=(tc, 1.0), label=f"solref={tc} 1"))
    for r in rows:
        v = r["mean_speed_m_s"]
        cad = r["cadence_steps_per_min"]
        grf = r["peak_grf_vertical_BW"]
        status = f"FELL at {r['time_alive_s']:.2f} s" if r["fell"] else "walks"
        print(f"{r['run']:40s} {status:18s} v={v:.3f} m/s"
              + (f" cadence={cad:.1f}/min" if cad else "")
              + (f" peakGRF={grf:.2f} BW" if grf else "")
              + f" trunk={r['mean_trunk_pitch_deg']:.1f} deg")
    if args.json:
        with open(args.json, "w") as f:
            json.dump(rows, f, indent=2)


if __name__ == "__main__":
    main()
