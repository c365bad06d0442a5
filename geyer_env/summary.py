"""Gait summary of a run: strides from heel strikes, steady-state speed, cadence, peaks.

Heel strikes are detected from the vertical ground reaction force of each foot at the full
simulation rate: a touchdown is an onset of load above 1 N after at least 50 ms without load
(shorter losses of contact are flicker, not steps). The first three strides of the right leg are
the start transient (thesis 4.2.4) and are excluded from the steady-state metrics; the steady
part runs from the 4th to the last right heel strike, i.e. over whole strides.
"""

from __future__ import annotations

import hashlib
import importlib.metadata
import platform
from typing import Any

import numpy as np

from geyer_env.controllers.reflex import CONTACT_THRESHOLD_N, MIN_SWING_FOR_STEP_S

SKIP_STRIDES = 3


def heel_strikes(load_bw: np.ndarray, dt: float, body_weight: float,
                 min_swing_s: float = MIN_SWING_FOR_STEP_S) -> list[np.ndarray]:
    """Step indices of the heel strikes of each foot (list of two int arrays: right, left).

    ``load_bw``: (n, 2) vertical GRF per foot in body weights, one row per time step ``dt``.
    """
    out = []
    min_gap = int(round(min_swing_s / dt))
    for leg in range(2):
        on = load_bw[:, leg] * body_weight > CONTACT_THRESHOLD_N
        idx = np.flatnonzero(on[1:] & ~on[:-1]) + 1
        offs = np.flatnonzero(~on[1:] & on[:-1]) + 1
        strikes = []
        for i in idx:
            prev_off = offs[offs < i]
            if len(prev_off) and i - prev_off[-1] >= min_gap:
                strikes.append(i)
        out.append(np.array(strikes, dtype=np.int64))
    return out


def summarize(result, body_weight: float, conditions=None) -> dict[str, Any]:
    """Gait metrics of a :class:`geyer_env.simulation.Result` recorded with ``record=True``.

    ``conditions`` (a :class:`geyer_env.conditions.ConditionSet`): adds ``conditions`` (each
    one's name, source and resolved fields) and, with a device, ``device`` (its torque, power
    and work; see :func:`device_summary`)."""
    dt = result.dt
    t = result.column("time")
    com_x = result.column("com_x_m")
    theta = result.column("obs_theta")
    strikes = heel_strikes(result.load_full, dt, body_weight)
    right = strikes[0]
    all_strikes = np.sort(np.concatenate(strikes))
    out: dict[str, Any] = {
        "fell": bool(result.fell),
        "fall_reason": result.fall_reason or None,
        "time_alive_s": round(result.time_alive, 6),
        "distance_m": float(com_x[-1] - com_x[0]) if len(com_x) else 0.0,
        "steps": int(len(all_strikes)),
        "fitness": float(result.episode_return),
    }
    steady = len(right) >= SKIP_STRIDES + 2
    out["steady_state"] = bool(steady)
    if steady:
        k0, k1 = int(right[SKIP_STRIDES]), int(right[-1])
        n_strides = len(right) - 1 - SKIP_STRIDES
    else:  # too short: fall back to the whole run after the first heel strike
        k0 = int(all_strikes[0]) if len(all_strikes) else 0
        k1 = result.steps - 1
        n_strides = 0
    rows = slice(k0 // result.record_every, k1 // result.record_every + 1)
    duration = max((k1 - k0) * dt, dt)
    distance = float(np.interp(k1 * dt, t, com_x) - np.interp(k0 * dt, t, com_x))
    steps_in = int(np.sum((all_strikes >= k0) & (all_strikes < k1)))
    out["steady_window_s"] = [round(k0 * dt, 6), round(k1 * dt, 6)]
    out["steady_strides"] = int(n_strides)
    out["mean_speed_m_s"] = distance / duration
    out["cadence_steps_per_min"] = 60.0 * steps_in / duration if steady else None
    out["stride_time_s"] = duration / n_strides if n_strides else None
    out["stride_length_m"] = distance / n_strides if n_strides else None
    out["step_length_m"] = distance / steps_in if (steady and steps_in) else None
    load = result.load_full[k0:k1 + 1]
    out["peak_grf_vertical_BW"] = float(load.max()) if len(load) else None
    out["mean_trunk_pitch_deg"] = float(np.degrees(theta[rows].mean())) if len(t) else None
    # metabolic rate (gross, basal included) and cost of transport over the same window
    mass = body_weight / 9.81
    speed = out["mean_speed_m_s"]
    for model in ("umberger", "wang"):
        power = float(result.column(f"metabolic_{model}_W")[rows].mean()) if len(t) else None
        out[f"metabolic_power_{model}_W"] = power
        out[f"cost_of_transport_{model}_J_per_kg_m"] = (
            power / (mass * speed) if power is not None and speed > 0.05 else None)
    if conditions:
        out["conditions"] = conditions.records()
        if conditions.exo is not None:
            out["device"] = device_summary(result, conditions.exo, (k0, k1), n_strides)
    return out


def device_summary(result, exo: dict[str, Any], window: tuple[int, int],
                   n_strides: int) -> dict[str, Any]:
    """Torque, power and work of the joint device, per leg (``r``, ``l``) and both together.

    Peak torque over the whole run; mean power [W] and positive, negative and net work [J]
    over the steady window (step indices ``window``); net work per stride of the leg over the
    ``n_strides`` strides of that window. Work is integrated every time step in the kernel.
    """
    t = result.column("time")
    joint = exo["joint"]
    k0, k1 = window
    t0, t1 = k0 * result.dt, k1 * result.dt
    span = max(t1 - t0, result.dt)
    out: dict[str, Any] = {"joint": joint, "side": exo["side"],
                           "declared_peak_torque_Nm": exo["peak_torque_Nm"],
                           "steady_window_s": [round(t0, 6), round(t1, 6)]}
    total = {"mean_power_W": 0.0, "positive_work_J": 0.0, "negative_work_J": 0.0,
             "net_work_J": 0.0, "net_work_whole_run_J": 0.0}
    for leg in ("r", "l"):
        tau = result.column(f"tau_exo_{joint}_{leg}_Nm")
        w = result.column(f"work_exo_{leg}_J")
        wp = result.column(f"work_exo_positive_{leg}_J")
        net = float(np.interp(t1, t, w) - np.interp(t0, t, w)) if len(t) else 0.0
        pos = float(np.interp(t1, t, wp) - np.interp(t0, t, wp)) if len(t) else 0.0
        d = {"peak_torque_Nm": float(np.max(np.abs(tau))) if len(tau) else 0.0,
             "mean_power_W": net / span, "positive_work_J": pos, "negative_work_J": net - pos,
             "net_work_J": net, "net_work_whole_run_J": float(w[-1]) if len(w) else 0.0,
             "net_work_per_stride_J": net / n_strides if n_strides else None}
        out[leg] = d
        for k in total:
            total[k] += d[k]
    out["both"] = total
    return out


def package_versions(extra: tuple[str, ...] = ()) -> dict[str, str]:
    """Versions of the packages that determine the numbers (plus ``extra`` distributions)."""
    out = {"python": platform.python_version()}
    for name in ("geyer-env", "mujoco", "numpy", "numba", "gymnasium", *extra):
        try:
            out[name] = importlib.metadata.version(name)
        except importlib.metadata.PackageNotFoundError:
            out[name] = "not installed"
    return out


def file_sha256(path) -> str:
    return hashlib.sha256(open(path, "rb").read()).hexdigest()
