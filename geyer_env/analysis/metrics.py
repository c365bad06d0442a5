"""Cycle curves, spatio-temporal gait metrics and the 23 peak metrics of the thesis' tables.

Spatio-temporal metrics (``spatiotemporal``), over the analysed cycles (after the skipped
strides):

* ``speed_m_s``: COM travel / time from the first analysed to the last right heel strike (the
  window of ``summary.json``); ``cadence_steps_per_min``: 60 x heel strikes of both feet in that
  window / its duration.
* ``stride_time_s``: heel strike to heel strike of one foot; ``stride_length_m``: travel of that
  foot's heel between the two heel strikes (footprint to footprint); ``step_length_m``: the
  heel's position at heel strike ahead of the other heel's position at its last heel strike;
  ``step_time_s`` likewise. Forward kinematics from ``qpos_*`` (``conventions.segment_points``).
* ``stance_pct``: heel strike to toe-off, % of the cycle; ``swing_pct`` = 100 - stance;
  ``double_support_pct``: both feet in stance, % of the cycle, both phases together (initial:
  before the other foot's heel strike in the cycle, terminal: after it; both also given).
* ``per_leg`` values and ``asymmetry_pct``: symmetry index 100 x (r - l) / ((r + l) / 2).

Peak metrics (``peak_metrics``) are read from the mean cycle of both legs pooled, in the
clinical conventions of ``conventions``: angles in deg, moments in N m and N m/kg, powers in W
and W/kg. Peaks of a flexion moment, of power absorption or of an extension / plantarflexion
angle are given as positive magnitudes; see ``PEAK_DEFS`` for every definition.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from geyer_env.analysis import conventions as cv
from geyer_env.analysis.cycles import PCT, Cycle, Events, Run, normalise_cycles

SIDES = ("r", "l")


@dataclass
class Curves:
    """Time-normalised cycles: ``data[side][variable]`` is (n_cycles, 101); side r, l, both."""

    data: dict[str, dict[str, np.ndarray]]
    toe_off_pct: dict[str, float]

    def mean(self, var: str, side: str = "both") -> np.ndarray:
        return self.data[side][var].mean(axis=0)

    def sd(self, var: str, side: str = "both") -> np.ndarray:
        x = self.data[side][var]
        return x.std(axis=0, ddof=1) if len(x) > 1 else np.zeros(x.shape[1])

    def variables(self) -> list[str]:
        return list(self.data["both"])

    def n_cycles(self, side: str = "both") -> int:
        return len(next(iter(self.data[side].values())))


def cycle_curves(run: Run, cycles: list[list[Cycle]]) -> Curves:
    """Every clinical variable of ``conventions.leg_signals`` over every cycle of each leg."""
    fmax = cv.f_max(run.summary)
    t = run.time
    data: dict[str, dict[str, np.ndarray]] = {}
    for leg, side in enumerate(SIDES):
        sig = cv.leg_signals(run.column, side, run.body_mass, run.body_weight, fmax,
                             cv.run_muscles(run.has))
        data[side] = {k: normalise_cycles(t, v, cycles[leg]) for k, v in sig.items()}
    data["both"] = {k: np.concatenate([data["r"][k], data["l"][k]]) for k in data["r"]}
    to = {side: float(np.mean([c.stance_pct for c in cycles[leg]]))
          for leg, side in enumerate(SIDES)}
    to["both"] = float(np.mean([c.stance_pct for c in cycles[0] + cycles[1]]))
    return Curves(data=data, toe_off_pct=to)


def posture(curves: Curves) -> dict[str, float]:
    """Trunk posture over the pooled mean cycle of both legs [deg]: ``trunk_lean_mean_deg``
    (mean forward lean of the HAT against the vertical, forward positive) and
    ``trunk_lean_rom_deg`` (its range over the cycle)."""
    lean = curves.mean("trunk_forward_lean_deg")
    return {"trunk_lean_mean_deg": float(lean.mean()),
            "trunk_lean_rom_deg": float(lean.max() - lean.min())}


HEAD_COLUMNS = ("hip_ax_m_s2", "hip_az_m_s2", "trunk_ddtheta_rad_s2", "obs_theta", "obs_dtheta")


def head_stability(run: Run, cycles: list[list[Cycle]]) -> dict[str, float | None]:
    """Root-mean-square head acceleration over the analysed cycles [m/s^2], the trunk
    accelerometry measure of gait labs (e.g. Menz et al. 2003): ``head_acc_rms_ap_m_s2``
    (forward-backward) and ``head_acc_rms_vertical_m_s2``, of the HAT point
    ``head_acc_height_m`` above the hip (the run's head height, fitness.HEAD_HEIGHT unless its
    fitness set one), from the recorded hip and trunk accelerations
    (fitness.head_acceleration_series); None for a run recorded without them."""
    from geyer_env.fitness import HEAD_HEIGHT, head_acceleration_series

    h = float((run.summary.get("gait_measures") or {}).get("head_height_m", HEAD_HEIGHT))
    out: dict[str, float | None] = {"head_acc_height_m": h, "head_acc_rms_ap_m_s2": None,
                                    "head_acc_rms_vertical_m_s2": None}
    if not all(run.has(c) for c in HEAD_COLUMNS):
        return out
    i0, i1 = cycles[0][0].start, cycles[0][-1].end
    cols = [run.column(c)[i0:i1] for c in HEAD_COLUMNS]
    ax, az = head_acceleration_series(cols[0], cols[1], cols[3], cols[4], cols[2], h)
    out["head_acc_rms_ap_m_s2"] = float(np.sqrt(np.mean(ax * ax)))
    out["head_acc_rms_vertical_m_s2"] = float(np.sqrt(np.mean(az * az)))
    return out


def symmetry_index(r: float, l: float) -> float | None:
    """100 x (r - l) / mean(r, l), in %; None where the mean is 0."""
    m = 0.5 * (r + l)
    return None if m == 0 else float(100.0 * (r - l) / m)


def spatiotemporal(run: Run, events: Events, cycles: list[list[Cycle]]) -> dict:
    """Speed, cadence, stride/step length and time, stance, swing and double support."""
    t = run.time
    heel_x = [cv.run_points(run.column, s)["heel"][:, 0] for s in SIDES]
    per_leg: dict[str, dict[str, float]] = {}
    stance = events.stance
    for leg, side in enumerate(SIDES):
        other = 1 - leg
        cyc = cycles[leg]
        strides_t = [c.duration for c in cyc]
        strides_l = [heel_x[leg][c.end] - heel_x[leg][c.start] for c in cyc]
        steps_l, steps_t, ds, ds_i, ds_t = [], [], [], [], []
        for c in cyc:
            prev = events.strikes[other][events.strikes[other] < c.start]
            if len(prev):
                steps_l.append(heel_x[leg][c.start] - heel_x[other][prev[-1]])
                steps_t.append(t[c.start] - t[prev[-1]])
            both = stance[c.start:c.end, 0] & stance[c.start:c.end, 1]
            n = c.end - c.start
            inside = events.strikes[other][(events.strikes[other] > c.start)
                                           & (events.strikes[other] < c.end)]
            split = int(inside[0]) - c.start if len(inside) else n // 2
            ds.append(100.0 * both.sum() / n)
            ds_i.append(100.0 * both[:split].sum() / n)
            ds_t.append(100.0 * both[split:].sum() / n)
        stance_pct = float(np.mean([c.stance_pct for c in cyc]))
        per_leg[side] = {
            "n_cycles": len(cyc),
            "stride_time_s": float(np.mean(strides_t)),
            "stride_time_sd_s": float(np.std(strides_t, ddof=1)) if len(cyc) > 1 else 0.0,
            "stride_length_m": float(np.mean(strides_l)),
            "step_length_m": float(np.mean(steps_l)) if steps_l else None,
            "step_time_s": float(np.mean(steps_t)) if steps_t else None,
            "stance_pct": stance_pct,
            "swing_pct": 100.0 - stance_pct,
            "double_support_pct": float(np.mean(ds)),
            "initial_double_support_pct": float(np.mean(ds_i)),
            "terminal_double_support_pct": float(np.mean(ds_t)),
            "cadence_steps_per_min": 120.0 / float(np.mean(strides_t)),
        }
    right = cycles[0]
    t0, t1 = right[0].t_start, right[-1].t_end
    com = run.column("com_x_m")
    all_hs = np.concatenate(events.strikes)
    steps_in = int(np.sum((all_hs >= right[0].start) & (all_hs < right[-1].end)))
    duration = t1 - t0
    n_all = per_leg["r"]["n_cycles"] + per_leg["l"]["n_cycles"]

    def pooled(key: str) -> float | None:
        vals = [(per_leg[s][key], per_leg[s]["n_cycles"]) for s in SIDES
                if per_leg[s][key] is not None]
        if not vals:
            return None
        return float(sum(v * n for v, n in vals) / sum(n for _, n in vals))

    out = {
        "analysis_window_s": [t0, t1],
        "steps_in_window": steps_in,
        "n_cycles": n_all,
        "speed_m_s": float((np.interp(t1, t, com) - np.interp(t0, t, com)) / duration),
        "cadence_steps_per_min": 60.0 * steps_in / duration,
    }
    for key in ("stride_time_s", "stride_length_m", "step_length_m", "step_time_s",
                "stance_pct", "swing_pct", "double_support_pct", "initial_double_support_pct",
                "terminal_double_support_pct"):
        out[key] = pooled(key)
    out["single_support_pct"] = out["stance_pct"] - out["double_support_pct"]
    out["per_leg"] = per_leg
    out["asymmetry_pct"] = {
        k: symmetry_index(per_leg["r"][k], per_leg["l"][k])
        for k in ("stride_time_s", "stride_length_m", "step_length_m", "step_time_s",
                  "stance_pct", "swing_pct", "double_support_pct")
        if per_leg["r"][k] is not None and per_leg["l"][k] is not None}
    out["asymmetry_definition"] = "100 * (right - left) / ((right + left) / 2)"
    out["heel_strikes_s"] = {s: [float(x) for x in t[events.strikes[i]]]
                             for i, s in enumerate(SIDES)}
    out["analysed_cycles_s"] = {s: [[c.t_start, c.t_toe_off, c.t_end] for c in cycles[i]]
                                for i, s in enumerate(SIDES)}
    return out


# ---- the 23 peak metrics -----------------------------------------------------------------------

@dataclass(frozen=True)
class PeakDef:
    """One metric of the thesis tables 4.2-4.4, on the pooled mean cycle."""

    joint: str
    metric: str          # the name in aging/boyer2017_trends.csv
    kind: str            # angle, moment, power
    how: str             # at_hs, max, neg_min, rom, max_swing, at_toe_off
    measures: str        # what a larger value means: flexion, extension, dorsiflexion, ...
    definition: str

    @property
    def key(self) -> str:
        return f"{self.joint}_{self.metric}"


def _defs() -> tuple[PeakDef, ...]:
    A, M, P = "angle", "moment", "power"
    hip, knee, ank = "hip flexion", "knee flexion", "ankle dorsiflexion"
    return (
        PeakDef("hip", "heel_strike_angle", A, "at_hs", "flexion", f"{hip} at 0 %"),
        PeakDef("hip", "peak_flexion", A, "max", "flexion", f"max {hip}"),
        PeakDef("hip", "peak_extension", A, "neg_min", "extension", f"-min {hip}"),
        PeakDef("hip", "range_of_motion", A, "rom", "rom", f"max - min {hip}"),
        PeakDef("hip", "flexion_moment_peak", M, "neg_min", "magnitude",
                "-min hip extension moment (peak flexor moment)"),
        PeakDef("hip", "extension_moment_peak", M, "max", "magnitude", "max hip extension moment"),
        PeakDef("hip", "power_generation_peak", P, "max", "magnitude", "max hip power"),
        PeakDef("hip", "power_absorption_peak", P, "neg_min", "magnitude", "-min hip power"),
        PeakDef("knee", "heel_strike_angle", A, "at_hs", "flexion", f"{knee} at 0 %"),
        PeakDef("knee", "peak_flexion_swing", A, "max_swing", "flexion",
                f"max {knee} after toe-off"),
        PeakDef("knee", "range_of_motion", A, "rom", "rom", f"max - min {knee}"),
        PeakDef("knee", "flexion_moment_peak", M, "neg_min", "magnitude",
                "-min knee extension moment (peak flexor moment)"),
        PeakDef("knee", "extension_moment_peak", M, "max", "magnitude",
                "max knee extension moment"),
        PeakDef("knee", "power_generation_peak", P, "max", "magnitude", "max knee power"),
        PeakDef("knee", "power_absorption_peak", P, "neg_min", "magnitude", "-min knee power"),
        PeakDef("ankle", "heel_strike_angle", A, "at_hs", "dorsiflexion", f"{ank} at 0 %"),
        PeakDef("ankle", "toe_off_angle", A, "at_toe_off", "dorsiflexion",
                f"{ank} at the mean toe-off"),
        PeakDef("ankle", "peak_plantarflexion_angle", A, "neg_min", "plantarflexion",
                f"-min {ank}"),
        PeakDef("ankle", "range_of_motion", A, "rom", "rom", f"max - min {ank}"),
        PeakDef("ankle", "dorsiflexion_moment_peak", M, "neg_min", "magnitude",
                "-min ankle plantarflexion moment (peak dorsiflexor moment)"),
        PeakDef("ankle", "plantarflexion_moment_peak", M, "max", "magnitude",
                "max ankle plantarflexion moment"),
        PeakDef("ankle", "power_generation_peak", P, "max", "magnitude", "max ankle power"),
        PeakDef("ankle", "power_absorption_peak", P, "neg_min", "magnitude", "-min ankle power"),
    )


PEAK_DEFS: tuple[PeakDef, ...] = _defs()
UNITS = {"angle": ("deg", "rad"), "moment": ("N m", "N m/kg"), "power": ("W", "W/kg")}


def _pick(y: np.ndarray, how: str, toe_off_pct: float) -> tuple[float, float]:
    """(value, % of the cycle where it is read) of a mean curve."""
    if how == "at_hs":
        return float(y[0]), 0.0
    if how == "max":
        i = int(np.argmax(y))
        return float(y[i]), float(PCT[i])
    if how == "neg_min":
        i = int(np.argmin(y))
        return float(-y[i]), float(PCT[i])
    if how == "rom":
        return float(y.max() - y.min()), float("nan")
    if how == "max_swing":
        sw = PCT >= toe_off_pct
        i = int(np.flatnonzero(sw)[np.argmax(y[sw])])
        return float(y[i]), float(PCT[i])
    if how == "at_toe_off":
        return float(np.interp(toe_off_pct, PCT, y)), toe_off_pct
    raise ValueError(how)


def _si_curve(curves: Curves, d: PeakDef, side: str) -> np.ndarray:
    if d.kind == "angle":
        return curves.mean(cv.ANGLE_NAME[d.joint], side)
    if d.kind == "moment":
        name = f"{d.joint}_{'plantarflexion' if d.joint == 'ankle' else 'extension'}_moment_Nm"
        return curves.mean(name, side)
    return curves.mean(f"{d.joint}_power_W", side)


def peak_metrics(curves: Curves, body_mass: float, side: str = "both") -> dict[str, dict]:
    """The 23 metrics by key ``{joint}_{metric}``: value (deg, N m or W) and per kg / in rad."""
    out = {}
    for d in PEAK_DEFS:
        value, at = _pick(_si_curve(curves, d, side), d.how, curves.toe_off_pct[side])
        unit, unit2 = UNITS[d.kind]
        second = np.radians(value) if d.kind == "angle" else value / body_mass
        out[d.key] = {"joint": d.joint, "metric": d.metric, "value": value, "unit": unit,
                      ("value_rad" if d.kind == "angle" else "value_per_kg"): float(second),
                      ("unit_si" if d.kind == "angle" else "unit_per_kg"): unit2,
                      "at_pct": None if np.isnan(at) else at, "definition": d.definition}
    return out
