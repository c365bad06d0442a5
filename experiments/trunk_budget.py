"""What pitches the trunk forward after touchdown? The HAT's angular-momentum budget.

    python experiments/trunk_budget.py RUN_DIR [RUN_DIR ...] [--json FILE]

Each RUN_DIR is a ``geyer-gait simulate`` folder (its ``timeseries.csv`` and ``summary.json``).
The head-arms-trunk (HAT) segment is one rigid body on the two hip hinges, so about its centre
of mass (COM)

    I theta'' = tau_hip,lead + tau_hip,trail + tau_reaction,

with theta the trunk pitch (forward positive, rad), I the HAT's pitch inertia about its COM, the
hip torques on the HAT (muscles, joint limits and any hip device: minus the torque on the thigh)
and the moment of the force F that the hips exert on the HAT at the hip joint, h below the COM
along the trunk axis:

    F = m (a_COM - g),  tau_reaction = h sin(theta) F_z - h cos(theta) F_x,

so a braking force (F_x < 0) and a vertical load on a forward-leaning trunk (F_z > 0, theta > 0)
both pitch it forward. The vertical part is split into its static share m g h sin(theta) (the
HAT balanced as an inverted pendulum on the hip) and the rest (the collision). m, I and h come
from the model (``assets/biped.xml``); a_COM from the recorded hip acceleration and trunk motion
(the rigid-body law of ``geyer_env.fitness.head_acceleration``). Every term is computed from the
recording; the budget's residual (I theta'' minus the sum) is reported as the check that it
closes.

For each gait cycle after the first strides (``geyer_env.analysis`` events; "lead" is the leg
that just touched down, "trail" the other) the script integrates each torque twice from
touchdown to the trunk's largest forward pitch within 0-30 % of the cycle: the pitch each term
alone would have produced, in degrees; with the pitch rate at touchdown times the interval, the
terms sum to the pitch rise. Printed: the mean over cycles of both legs, per run, and the mean
torque of each term over 4 % bins of the cycle; for more than six runs, the range and median of
each term over the runs and each forward source's share. Runs that fell are left out.
"""

from __future__ import annotations

import argparse
import json
import math
import statistics
import sys
from pathlib import Path

import numpy as np

#: (key, label) of the pitch contributions [deg], in table order.
TERMS = [("rate_at_touchdown", "pitch rate at touchdown x interval"),
         ("hip_lead", "hip torque, leading (loading) leg"),
         ("hip_trail", "hip torque, trailing leg"),
         ("reaction_horizontal", "hip force, horizontal (braking) part"),
         ("reaction_vertical_static", "hip force, vertical: static m g h sin(theta)"),
         ("reaction_vertical_dynamic", "hip force, vertical: the rest (collision)"),
         ("residual", "budget residual")]
#: the torque terms (all of TERMS but the initial rate), in table order
TORQUES = tuple(k for k, _ in TERMS if k != "rate_at_touchdown")
PROFILE_BINS = range(-8, 40, 4)  # % of the cycle, start of each 4 % bin


def hat_body() -> tuple[float, float, float]:
    """(mass [kg], pitch inertia about the COM [kg m^2], COM height above the hip [m])."""
    import mujoco

    from geyer_env.model import load_biped

    m = load_biped().model
    b = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "hat")
    return float(m.body_mass[b]), float(m.body_inertia[b][1]), float(m.body_ipos[b][2])


def torques(run, mass: float, inertia: float, h: float) -> dict[str, np.ndarray]:
    """Per sample: I theta'' and each torque on the HAT about its COM [N m], forward positive.
    ``hip_r``/``hip_l`` per leg; the reaction split as in the module docstring."""
    from geyer_env.fitness import head_acceleration_series

    c = run.column
    th, dth, ddth = c("obs_theta"), c("obs_dtheta"), c("trunk_ddtheta_rad_s2")
    ax, az = head_acceleration_series(c("hip_ax_m_s2"), c("hip_az_m_s2"), th, dth, ddth, h)
    g = 9.81
    fx, fz = mass * ax, mass * (az + g)
    out = {"I_ddtheta": inertia * ddth,
           "reaction_horizontal": -h * np.cos(th) * fx,
           "reaction_vertical_static": h * np.sin(th) * mass * g,
           "reaction_vertical_dynamic": h * np.sin(th) * (fz - mass * g)}
    for s in ("r", "l"):
        # the hinge's torque acts +tau on the thigh and -tau on the HAT (MuJoCo's sign, the
        # trunk pitch's axis)
        tau = c(f"tau_muscle_hip_{s}_Nm") + c(f"tau_limit_hip_{s}_Nm")
        if run.has(f"tau_exo_hip_{s}_Nm"):
            tau = tau + c(f"tau_exo_hip_{s}_Nm")
        out[f"hip_{s}"] = -tau
    out["residual"] = out["I_ddtheta"] - sum(
        out[k] for k in ("hip_r", "hip_l", "reaction_horizontal", "reaction_vertical_static",
                         "reaction_vertical_dynamic"))
    return out


def _double_integral(x: np.ndarray, dt: float) -> float:
    """int_0^T int_0^t x dt' dt for samples x spaced dt (trapezoid rule, both integrals)."""
    rate = np.concatenate([[0.0], np.cumsum(0.5 * (x[1:] + x[:-1]) * dt)])
    return float(np.sum(0.5 * (rate[1:] + rate[:-1])) * dt)


def budget(run_dir: Path) -> dict:
    """The budget of one run: per-term pitch contributions [deg] (mean over cycles), the pitch
    rise, the interval, the torque profile and the residual's size."""
    from geyer_env.analysis.cycles import gait_cycles, load_run, require_cycles, run_events
    from geyer_env.analysis.metrics import HEAD_COLUMNS
    from geyer_env.analysis.report import SKIP_STRIDES
    from geyer_env.errors import ConfigError

    need = ("time", *HEAD_COLUMNS,
            *(f"tau_{k}_hip_{s}_Nm" for k in ("muscle", "limit") for s in ("r", "l")))
    try:
        run = load_run(run_dir, required=need)
        events = run_events(run)
        cycles = gait_cycles(events, SKIP_STRIDES)
        require_cycles(cycles, events, SKIP_STRIDES, str(run_dir))
    except ConfigError as e:
        raise SystemExit(f"trunk_budget: {e}") from None
    mass, inertia, h = hat_body()
    tq = torques(run, mass, inertia, h)
    th, dth, dt = run.column("obs_theta"), run.column("obs_dtheta"), run.dt
    per_cycle: list[dict[str, float]] = []
    profile: list[list[list[float]]] = []
    order = TORQUES
    for leg in range(2):
        lead, trail = ("hip_r", "hip_l") if leg == 0 else ("hip_l", "hip_r")
        series = {"hip_lead": tq[lead], "hip_trail": tq[trail], **{k: tq[k] for k in order[2:]}}
        for cy in cycles[leg]:
            n = cy.end - cy.start
            w = slice(cy.start, cy.start + int(0.30 * n) + 1)
            peak = cy.start + int(np.argmax(th[w]))
            seg = slice(cy.start, peak + 1)
            row = {k: math.degrees(_double_integral(series[k][seg], dt) / inertia)
                   for k in order}
            row["rate_at_touchdown"] = math.degrees(dth[cy.start] * (peak - cy.start) * dt)
            row["pitch_rise"] = math.degrees(th[peak] - th[cy.start])
            row["peak_pct"] = 100.0 * (peak - cy.start) / n
            per_cycle.append(row)
            edges = [(cy.start + int(n * q / 100), cy.start + int(n * (q + 4) / 100))
                     for q in PROFILE_BINS]
            if edges[0][0] >= 0:  # a cycle too early for the pre-touchdown bins is left out
                profile.append([[float(np.mean(series[k][i0:i1])) for k in order]
                                for i0, i1 in edges])
    mean = {k: statistics.fmean(r[k] for r in per_cycle) for k in per_cycle[0]}
    rms = float(np.sqrt(np.mean(tq["I_ddtheta"] ** 2)))
    return {"run": str(run_dir), "cycles": len(per_cycle), "mean": mean,
            "hat": {"mass_kg": mass, "inertia_kg_m2": inertia, "com_above_hip_m": h},
            "residual_rms_Nm": float(np.sqrt(np.mean(tq["residual"] ** 2))),
            "I_ddtheta_rms_Nm": rms,
            "profile_bins_pct": list(PROFILE_BINS), "profile_terms": list(order),
            "profile_Nm": np.mean(profile, axis=0).tolist() if profile else []}


def markdown(results: list[dict]) -> str:
    """Pitch contributions [deg] per run, one column each."""
    names = [Path(r["run"]).name for r in results]
    lines = ["| from touchdown to the trunk's peak pitch [deg] | " + " | ".join(names) + " |",
             "|---|" + "---|" * len(results)]
    for k, label in TERMS:
        lines.append(f"| {label} | " + " | ".join(f"{r['mean'][k]:+.1f}" for r in results)
                     + " |")
    lines.append("| **pitch rise** | " + " | ".join(f"**{r['mean']['pitch_rise']:.1f}**"
                                                   for r in results) + " |")
    lines.append("| peak at [% cycle] | " + " | ".join(f"{r['mean']['peak_pct']:.0f}"
                                                     for r in results) + " |")
    lines.append("| residual rms / I theta'' rms [N m] | " + " | ".join(
        f"{r['residual_rms_Nm']:.1f} / {r['I_ddtheta_rms_Nm']:.1f}" for r in results) + " |")
    return "\n".join(lines)


#: the forward-pitching sources whose shares pooled() reports
FORWARD = ("hip_trail", "reaction_horizontal", "reaction_vertical_static",
           "reaction_vertical_dynamic")
#: more runs than this are printed pooled (range and median) instead of one column each
MAX_COLUMNS = 6


def pooled(results: list[dict]) -> str:
    """Range (median) of each contribution over many runs, and each forward source's median
    share of their sum."""
    def cell(values: list[float], fmt: str = "+.1f") -> str:
        return (f"{min(values):{fmt}} … {max(values):{fmt}} "
                f"({statistics.median(values):{fmt}})")

    lines = [f"| from touchdown to the trunk's peak pitch [deg], {len(results)} runs "
             "| range (median) | median share of the forward push |", "|---|---|---|"]
    for k, label in TERMS:
        vals = [r["mean"][k] for r in results]
        share = ""
        if k in FORWARD:
            frac = [r["mean"][k] / sum(r["mean"][f] for f in FORWARD) for r in results]
            share = f"{100 * statistics.median(frac):.0f} %"
        lines.append(f"| {label} | {cell(vals)} | {share} |")
    for k, label, fmt in (("pitch_rise", "**pitch rise**", ".1f"),
                          ("peak_pct", "peak at [% cycle]", ".0f")):
        lines.append(f"| {label} | {cell([r['mean'][k] for r in results], fmt)} | |")
    return "\n".join(lines)


def profile_markdown(res: dict) -> str:
    """Mean torque of each term over 4 % bins of the cycle [N m, forward positive]."""
    lines = ["| % cycle | " + " | ".join(res["profile_terms"]) + " |",
             "|---|" + "---|" * len(res["profile_terms"])]
    for q, row in zip(res["profile_bins_pct"], res["profile_Nm"], strict=True):
        lines.append(f"| {q}–{q + 4} | " + " | ".join(f"{v:+.0f}" for v in row) + " |")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("runs", nargs="+", type=Path, help="geyer-gait simulate output folders")
    ap.add_argument("--json", type=Path, help="also write the results here")
    a = ap.parse_args(argv)
    results = []
    for p in a.runs:
        summary = p / "summary.json"
        if summary.is_file() and json.loads(summary.read_text()).get("fell"):
            print(f"{p}: fell, left out", file=sys.stderr)
            continue
        results.append(budget(p))
    if not results:
        raise SystemExit("trunk_budget: no run that did not fall")
    if len(results) > MAX_COLUMNS:
        print(pooled(results))
        return _write(a.json, results)
    print(markdown(results))
    for r in results:
        if r["profile_Nm"]:
            print(f"\n{Path(r['run']).name}: torques on the HAT [N m, forward positive]\n")
            print(profile_markdown(r))
    return _write(a.json, results)


def _write(path: Path | None, results: list[dict]) -> int:
    if path:
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(json.dumps(results, indent=1))
    return 0


if __name__ == "__main__":
    sys.path.insert(0, str(Path(__file__).resolve().parent.parent))
    raise SystemExit(main())
