"""What sets the swing and the landing? The swing leg's timing and the heel strike, measured.

Question: why does RF's swing-knee brake (``G_RF_knee_v``), which shortens the swing knee to a
person's, cost the gait objective points; what drives the swing hip; and what loads the foot
when the vertical GRF peaks? Answer (experiments/human_gait.md, "What the swing and the landing
do"), measured on the braked seed-3 optimum: the swing hip flexes to about 52 deg and retracts
by 26 deg before contact, driven by GH10's unrectified HAM->HFL term (a short HAM, i.e. a
flexed knee, excites HFL: +0.80 of stimulation over the first 50 ms of swing, HFL's own length
reflex +0.06). RF's brake at 0.3 s/rad saturates RF early in swing, straightens the knee about
110 ms sooner while the hip is still flexed, and the straight leg is then retracted slowly: the
swing lasts 0.56 s instead of 0.42 s, the body falls faster onto the heel (centre of mass at
-0.35 against -0.11 m/s at contact) and the landing peaks at 3.2 BW 36 ms after contact. In
both, the heel carries 0.2-0.3 BW until the forefoot touches, and the stance's GRF peak comes
when it does (36-61 ms after contact): a forefoot slap. On the rectified-HFL seed 3
(young-hamrect-seed3), whose swing hip no longer depends on the knee, the brake's price stays:
0.05 s/rad gives a person's 68-deg swing knee, and a 0.56-s swing and a 2.6-BW landing.

Each case walks ``--walk`` seconds (default 20) recorded every step; strides after ``--skip``
seconds (default 5) are measured per leg at each contact (foot contact on) and take-off
(contact off), and the medians over strides and both legs are written:

    python experiments/swing_landing.py [--case NAME_OR_FILE[:KEY=VALUE,...] ...]
        [--walk 20] [--skip 5] [--out experiments] [--name swing_landing]

A case is a parameter set (a shipped name, or a file relative to the working directory or to the
repository) with optional overrides (``young-1.3:G_RF_knee_v=0.3``). Writes
``NAME.json`` (per case: the measures below and the mean swing-phase time courses; the settings
and package versions) and ``NAME.png`` (hip and knee angle and HFL/RF activation after take-off,
and the vertical GRF after contact). Sign conventions: hip and knee flexion positive [deg]
(MuJoCo's hip and knee joints are negated), centre-of-mass vertical velocity up positive.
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

from runner import load_case, set_label, split_case  # noqa: E402  (experiments/: shared helpers)

from geyer_env.controllers import params as pr  # noqa: E402
from geyer_env.errors import ConfigError  # noqa: E402
from geyer_env.fitness import Task  # noqa: E402
from geyer_env.simulation import Simulation  # noqa: E402
from geyer_env.summary import package_versions  # noqa: E402

SPEED = 1.3  # m/s, the gait objective's target speed
#: the default case: the braked seed-3 optimum (issue 17), a file relative to the repository
BRAKED_SEED3 = "experiments/human_gait/young-kvkv-seed3.toml"
#: sample times of the mean swing time course after take-off [ms]
SWING_MS = tuple(range(0, 601, 25))
#: window after contact in which the landing is read [ms]
LANDING_MS = 120
#: forefoot (ball) vertical force that counts as its touch-down [BW]
FOREFOOT_BW = 0.05
#: the early swing over which the swing HFL drive's terms are averaged [ms]
HFL_EARLY_MS = 50


def _hfl_drive(p: pr.ReflexParams, col, side: str, dt: float) -> dict[str, np.ndarray]:
    """The three terms of GH10's swing HFL stimulation above S0 at every step (controllers/
    reflex.py): the HFL length reflex G_HFL (l_HFL - l_off_HFL), the HAM->HFL term
    -G_HAMHFL (l_HAM - l_off_HAM) (rectified with ``ham_hfl_rectified``; both with
    ``hfl_length_rectified``) and the lean term k_lean (theta_TO - theta_ref), from the recorded
    normalised lengths 5 ms earlier (the hip loop's delay) and the latched take-off pitch."""
    lag = int(round(0.005 / dt))
    l_hfl = np.roll(col(f"obs_L_HFL_{side}"), lag)
    l_ham = np.roll(col(f"obs_L_HAM_{side}"), lag)
    hfl = l_hfl - p.value("l_off_HFL")
    ham = l_ham - p.value("l_off_HAM")
    if p.options["hfl_length_rectified"]:
        hfl = np.maximum(hfl, 0.0)
    if p.options["hfl_length_rectified"] or p.options["ham_hfl_rectified"]:
        ham = np.maximum(ham, 0.0)
    lean = (p.options["k_lean_sign"] * p.value("k_lean")
            * (col(f"theta_TO_{side}_rad") - p.value("theta_ref")))
    return {"length": p.value("G_HFL") * hfl, "ham": -p.value("G_HAMHFL") * ham, "lean": lean}


def _events(on: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Indices where a boolean contact series switches on (contacts) and off (take-offs)."""
    d = np.diff(on.astype(np.int8))
    return np.where(d == 1)[0] + 1, np.where(d == -1)[0] + 1


def measure(case: str, walk: float, skip: float) -> dict:
    """Walk one case and read its strides (see the module's docstring)."""
    name, changes = split_case(case, "--case")
    p, _ = load_case(case, "--case")
    sim = Simulation(p, task=Task(target_speed=SPEED, duration=walk, objective="gait"))
    res = sim.run(walk, record=True, record_every=1)
    if res.fell:
        raise ConfigError(f"--case {case}: fell at {res.time_alive:.2f} s ({res.fall_reason});"
                          " only walking cases can be measured")
    col, dt, bw = res.column, res.dt, sim.biped.body_weight
    t = col("time")
    n_swing, n_land = int(SWING_MS[-1] * 1e-3 / dt), int(LANDING_MS * 1e-3 / dt)
    per: dict[str, list[float]] = {k: [] for k in (
        "stance_s", "swing_s", "swing_knee_peak_deg", "swing_knee_peak_ms",
        "knee_below_10deg_ms", "swing_hip_peak_deg", "hip_at_contact_deg", "retraction_deg",
        "knee_at_contact_deg", "com_vz_at_contact_m_s", "stance_peak_grf_BW",
        "stance_peak_after_contact_ms", "heel_share_at_peak", "heel_first",
        "landing_peak_grf_BW", "forefoot_contact_ms", "heel_load_before_forefoot_BW",
        "ankle_rate_before_forefoot_deg_s", "swing_RF_peak", "swing_HFL_peak",
        "hfl_drive_length", "hfl_drive_ham", "hfl_drive_lean")}
    courses: dict[str, list[np.ndarray]] = {k: [] for k in ("hip", "knee", "A_HFL", "A_RF",
                                                            "grf")}
    for side in "rl":
        hip, knee = -np.degrees(col(f"qpos_hip_{side}")), np.degrees(col(f"qpos_knee_{side}"))
        heel, ball = col(f"grf_heel_{side}_z_N") / bw, col(f"grf_ball_{side}_z_N") / bw
        a_hfl = col(f"A_HFL_{side}")
        a_rf = col(f"A_RF_{side}") if f"A_RF_{side}" in res.columns else np.zeros_like(t)
        drive = _hfl_drive(p, col, side, dt)
        ons, offs = _events(col(f"contact_{side}") > 0.5)
        ons, offs = ons[t[ons] > skip], offs[t[offs] > skip]
        for j in offs:  # a swing: take-off j to the next contact
            nxt = ons[ons > j]
            prv = ons[ons < j]
            if not len(nxt) or j + n_swing >= len(t) or nxt[0] + n_land >= len(t):
                continue
            c = nxt[0]
            sw = slice(j, c)
            if len(prv):
                per["stance_s"].append(float(t[j] - t[prv[-1]]))
            per["swing_s"].append(float(t[c] - t[j]))
            k = int(np.argmax(knee[sw]))
            per["swing_knee_peak_deg"].append(float(knee[sw][k]))
            per["swing_knee_peak_ms"].append(k * dt * 1e3)
            below = np.where(knee[j + k:c] < 10.0)[0]
            per["knee_below_10deg_ms"].append(float((k + below[0]) * dt * 1e3) if len(below)
                                              else float("nan"))
            per["swing_hip_peak_deg"].append(float(hip[sw].max()))
            per["hip_at_contact_deg"].append(float(hip[c]))
            per["retraction_deg"].append(float(hip[sw].max() - hip[c]))
            per["knee_at_contact_deg"].append(float(knee[c]))
            per["com_vz_at_contact_m_s"].append(float(col("com_vz_m_s")[c]))
            first = slice(c, c + max(1, int(5e-3 / dt)))
            per["heel_first"].append(float(heel[first].max() >= ball[first].max()))
            per["landing_peak_grf_BW"].append(float((heel + ball)[c:c + n_land].max()))
            fore = np.where(ball[c:c + n_land] > FOREFOOT_BW)[0]
            if len(fore) and fore[0] > 0:  # heel first: how the foot comes down onto its ball
                f = c + int(fore[0])
                per["forefoot_contact_ms"].append(fore[0] * dt * 1e3)
                per["heel_load_before_forefoot_BW"].append(float(heel[c:f].max()))
                per["ankle_rate_before_forefoot_deg_s"].append(
                    float(np.degrees(col(f"qvel_ankle_{side}")[c:f]).max()))
            per["swing_RF_peak"].append(float(a_rf[sw].max()))
            per["swing_HFL_peak"].append(float(a_hfl[sw].max()))
            early = slice(j, j + int(HFL_EARLY_MS * 1e-3 / dt))
            for k_, v_ in drive.items():
                per[f"hfl_drive_{k_}"].append(float(v_[early].mean()))
            nc = ons[ons > c]
            if len(nc):  # the whole stance that this contact starts
                st = slice(c, nc[0])
                tot = heel[st] + ball[st]
                i = int(np.argmax(tot))
                per["stance_peak_grf_BW"].append(float(tot[i]))
                per["stance_peak_after_contact_ms"].append(i * dt * 1e3)
                per["heel_share_at_peak"].append(float(heel[c + i] / tot[i]))
            idx = j + (np.array(SWING_MS) * 1e-3 / dt).astype(int)
            courses["hip"].append(hip[idx])
            courses["knee"].append(knee[idx])
            courses["A_HFL"].append(a_hfl[idx])
            courses["A_RF"].append(a_rf[idx])
            courses["grf"].append((heel + ball)[c:c + n_land])
    if not per["swing_s"]:
        raise ConfigError(f"--case {case}: no whole stride after {skip} s of a {walk}-s walk")
    out = {"case": case, "params": name, "overrides": changes, "name": p.name,
           "gait_fitness": float(res.episode_return), "n_swings": len(per["swing_s"])}
    for k, v in per.items():
        arr = np.asarray(v, dtype=float)
        out[k] = float(np.nanmedian(arr)) if np.isfinite(arr).any() else float("nan")
    out["heel_first"] = float(np.mean(per["heel_first"]))  # a share, not a median
    out["cadence_steps_per_min"] = 120.0 / (out["stance_s"] + out["swing_s"])
    out["swing_ms"] = list(SWING_MS)
    out["swing_course"] = {k: np.mean(courses[k], axis=0).round(4).tolist()
                           for k in ("hip", "knee", "A_HFL", "A_RF")}
    out["landing_grf_BW"] = np.mean(courses["grf"], axis=0).round(4).tolist()
    out["landing_dt_ms"] = dt * 1e3
    return out


def case_label(case: str) -> str:
    """A case's legend label: a file's stem or a shipped name as written ("young-1.3" has no
    suffix ".3"), then its overrides: ``young-1.3 (G_RF_knee_v=0.05)``."""
    name, _, sets = case.partition(":")
    return set_label(name) + (f" ({sets})" if sets else "")


def figure(path: Path, rows: list[dict]) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(1, 4, figsize=(15, 3.6))
    for r in rows:
        ms = r["swing_ms"]
        label = case_label(r["case"])
        ax[0].plot(ms, r["swing_course"]["hip"], label=label)
        ax[1].plot(ms, r["swing_course"]["knee"])
        ax[2].plot(ms, r["swing_course"]["A_HFL"], label="HFL" if r is rows[0] else None)
        ax[2].plot(ms, r["swing_course"]["A_RF"], ls="--", color=ax[2].lines[-1].get_color(),
                   label="RF" if r is rows[0] else None)
        g = r["landing_grf_BW"]
        ax[3].plot(np.arange(len(g)) * r["landing_dt_ms"], g)
    for a, title in zip(ax, ("hip flexion after take-off [deg]",
                             "knee flexion after take-off [deg]",
                             "activation after take-off (RF dashed)",
                             "vertical GRF after contact [BW]"), strict=True):
        a.set_title(title, fontsize=9)
        a.set_xlabel("ms")
    fig.legend(*ax[0].get_legend_handles_labels(), loc="lower center", ncol=len(rows),
               fontsize=8, frameon=False)
    fig.tight_layout(rect=(0, 0.08, 1, 1))
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--case", action="append", default=None,
                   help="NAME_OR_FILE[:KEY=VALUE,...] (repeatable; default the braked seed 3, "
                        f"{BRAKED_SEED3}, as is and with G_RF_knee_v=0.3)")
    p.add_argument("--walk", type=float, default=20.0)
    p.add_argument("--skip", type=float, default=5.0)
    p.add_argument("--out", default=str(REPO / "experiments"))
    p.add_argument("--name", default="swing_landing")
    a = p.parse_args(argv)
    if not 0.0 <= a.skip < a.walk - 2.0:
        raise SystemExit(f"--skip {a.skip}: must lie in [0, walk - 2) = [0, {a.walk - 2.0})")
    cases = a.case or [BRAKED_SEED3, f"{BRAKED_SEED3}:G_RF_knee_v=0.3"]
    try:
        rows = [measure(c, a.walk, a.skip) for c in cases]
    except ConfigError as e:
        raise SystemExit(str(e)) from None
    for r in rows:
        print(f"{r['case']:40s} fitness {r['gait_fitness']:.3f}; stance {r['stance_s']:.3f} s, "
              f"swing {r['swing_s']:.3f} s ({r['cadence_steps_per_min']:.1f} steps/min); swing "
              f"knee {r['swing_knee_peak_deg']:.1f} deg at {r['swing_knee_peak_ms']:.0f} ms, "
              f"< 10 deg at {r['knee_below_10deg_ms']:.0f} ms; hip peak "
              f"{r['swing_hip_peak_deg']:.1f}, at contact {r['hip_at_contact_deg']:.1f} deg; "
              f"RF/HFL peak {r['swing_RF_peak']:.2f}/{r['swing_HFL_peak']:.2f}; CoM "
              f"{r['com_vz_at_contact_m_s']:.3f} m/s at contact; landing peak "
              f"{r['landing_peak_grf_BW']:.2f} BW; stance peak {r['stance_peak_grf_BW']:.2f} BW"
              f" at {r['stance_peak_after_contact_ms']:.0f} ms, heel share "
              f"{r['heel_share_at_peak']:.2f}; early-swing HFL drive: length "
              f"{r['hfl_drive_length']:+.2f}, HAM {r['hfl_drive_ham']:+.2f}, lean "
              f"{r['hfl_drive_lean']:+.2f}")
    out = Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    (out / f"{a.name}.json").write_text(json.dumps({
        "walk_s": a.walk, "skip_s": a.skip, "target_speed_m_s": SPEED, "objective": "gait",
        "cases": rows, "versions": package_versions()}, indent=1) + "\n")
    figure(out / f"{a.name}.png", rows)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
