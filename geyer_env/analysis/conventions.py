"""The one place where Geyer's model quantities become clinical gait-lab quantities.

Geyer's internal angles (rad; spec 0.4 and 7.3) and torques (positive = increasing the Geyer
angle: ankle plantarflexion, knee extension, hip extension) are converted to the sign
conventions of the human reference data (``geyer_env/reference/PROVENANCE.md``):

===============================  ================================================  ==========
clinical variable                from the model                                    unit
===============================  ================================================  ==========
hip_flexion_deg                  180 deg - phi_hip (thigh against the HAT)          deg
thigh_inclination_deg            hip flexion - theta (thigh against the vertical,  deg
                                 forward positive)
knee_flexion_deg                 180 deg - phi_knee                                deg
ankle_dorsiflexion_deg           90 deg - phi_ankle (0 = foot perpendicular to the  deg
                                 shank, the model's quiet-standing angle)
trunk_forward_lean_deg           theta (HAT against the vertical)                  deg
hip_extension_moment_Nm_per_kg   +tau_hip / m                                      N m/kg
knee_extension_moment_Nm_per_kg  +tau_knee / m                                     N m/kg
ankle_plantarflexion_moment_...  +tau_ankle / m                                    N m/kg
{joint}_power_W_per_kg           tau_joint * dphi_joint / m (generated positive)   W/kg
grf_vertical_BW                  sum of the foot's heel and ball z forces / BW     BW
grf_anteroposterior_BW           sum of the foot's heel and ball x forces / BW     BW
                                 (forward positive)
===============================  ================================================  ==========

The net joint moment is the torque the model applies at the joint, muscles plus soft joint
limits (``tau_muscle_*`` + ``tau_limit_*``): the model knows it exactly, so no inverse dynamics
is needed. It is the internal moment of the clinical convention (an extensor moment extends).
Because the Geyer torque and the Geyer angle share their sign, ``tau * dphi`` is the power the
joint's actuators deliver: positive when generated, negative when absorbed.

Forward kinematics of the planar skeleton from the recorded MuJoCo coordinates ``qpos_*``
(stick figures, footprints) lives here too: hip at (root_x, root_z); segment angles from the
vertical accumulate root_pitch + q_hip + q_knee, and the foot line turns by q_ankle.
"""

from __future__ import annotations

import math

import numpy as np

from geyer_env.muscles import EXTRA_MUSCLE_PARAMS, EXTRA_MUSCLES, GH10_MUSCLES, MUSCLES

#: Every muscle a run may have recorded: GH10's seven, then RF and BFSH (rf_bfsh muscle set).
ALL_MUSCLES: tuple[str, ...] = MUSCLES + EXTRA_MUSCLES


def run_muscles(has) -> tuple[str, ...]:
    """The muscles of a recorded run, from ``has(column)``: GH10's seven, or nine when it has
    RF's stimulation column (a run of the rf_bfsh muscle set)."""
    return ALL_MUSCLES if has("S_RF_r") else MUSCLES

JOINTS = ("hip", "knee", "ankle")
LEGS = ("r", "l")

#: Segment lengths [m] (GH10; spec 1.1): thigh, shank, foot ankle -> ball, heel behind the
#: ankle, HAT from the hip to its top.
THIGH = 0.5
SHANK = 0.5
FOOT_BALL = 0.16
FOOT_HEEL = 0.04
HAT = 0.8

#: Clinical angle name, moment name (per kg) and power name per joint.
ANGLE_NAME = {"hip": "hip_flexion_deg", "knee": "knee_flexion_deg",
              "ankle": "ankle_dorsiflexion_deg"}
MOMENT_NAME = {"hip": "hip_extension_moment_Nm_per_kg",
               "knee": "knee_extension_moment_Nm_per_kg",
               "ankle": "ankle_plantarflexion_moment_Nm_per_kg"}
POWER_NAME = {j: f"{j}_power_W_per_kg" for j in JOINTS}

#: The variables :func:`leg_signals` returns, besides the per-muscle ones.
KINEMATICS = ("hip_flexion_deg", "thigh_inclination_deg", "knee_flexion_deg",
              "ankle_dorsiflexion_deg", "trunk_forward_lean_deg")
KINETICS = tuple(MOMENT_NAME[j] for j in JOINTS) + tuple(POWER_NAME[j] for j in JOINTS)
KINETICS_SI = tuple(f"{j}_{'plantarflexion' if j == 'ankle' else 'extension'}_moment_Nm"
                    for j in JOINTS) + tuple(f"{j}_power_W" for j in JOINTS)
LIMIT_MOMENTS = tuple(f"{j}_limit_moment_Nm_per_kg" for j in JOINTS)
GRF = ("grf_vertical_BW", "grf_anteroposterior_BW")


def muscle_variables(muscle: str) -> tuple[str, ...]:
    """Names of one muscle's cycle variables: stimulation, activation, force in N and /F_max."""
    return (f"stim_{muscle}", f"act_{muscle}", f"force_{muscle}_N", f"force_{muscle}_per_Fmax")


def all_variables() -> list[str]:
    """Every variable name :func:`leg_signals` produces, in a stable order."""
    out = list(KINEMATICS) + list(KINETICS) + list(KINETICS_SI) + list(LIMIT_MOMENTS) + list(GRF)
    for m in ALL_MUSCLES:
        out += muscle_variables(m)
    return out


# ---- angles and moments ------------------------------------------------------------------------

def hip_flexion_deg(phi_hip):
    """Clinical hip flexion [deg] from Geyer's hip angle [rad] (thigh against the HAT)."""
    return np.degrees(math.pi - np.asarray(phi_hip))


def knee_flexion_deg(phi_knee):
    """Clinical knee flexion [deg] from Geyer's knee angle [rad]."""
    return np.degrees(math.pi - np.asarray(phi_knee))


def ankle_dorsiflexion_deg(phi_ankle):
    """Clinical ankle dorsiflexion [deg] from Geyer's ankle angle [rad]."""
    return np.degrees(math.pi / 2 - np.asarray(phi_ankle))


def thigh_inclination_deg(phi_hip, theta):
    """Thigh against the vertical [deg], forward (flexed) positive: hip flexion minus lean."""
    return hip_flexion_deg(phi_hip) - np.degrees(np.asarray(theta))


def trunk_forward_lean_deg(theta):
    """Trunk (HAT) forward lean [deg] from Geyer's pitch theta [rad]."""
    return np.degrees(np.asarray(theta))


def clinical_angles(phi_ankle, phi_knee, phi_hip, theta) -> dict[str, np.ndarray]:
    """All clinical angles [deg] from Geyer's internal angles and trunk pitch [rad]."""
    return {"hip_flexion_deg": hip_flexion_deg(phi_hip),
            "thigh_inclination_deg": thigh_inclination_deg(phi_hip, theta),
            "knee_flexion_deg": knee_flexion_deg(phi_knee),
            "ankle_dorsiflexion_deg": ankle_dorsiflexion_deg(phi_ankle),
            "trunk_forward_lean_deg": trunk_forward_lean_deg(theta)}


def clinical_moment(tau_geyer, joint: str):
    """Clinical internal moment [same unit as the input] from a Geyer joint torque.

    Hip and knee: extension positive; ankle: plantarflexion positive. These are exactly the
    Geyer torque signs, so the value is unchanged; the function exists so that every sign is
    decided here.
    """
    if joint not in JOINTS:
        raise ValueError(f"unknown joint {joint!r}")
    return np.asarray(tau_geyer, dtype=float) * 1.0


def joint_power(tau_geyer, dphi_geyer):
    """Joint power [W] = moment x angular velocity, positive when generated."""
    return np.asarray(tau_geyer, dtype=float) * np.asarray(dphi_geyer, dtype=float)


# ---- per-leg signals of a run ------------------------------------------------------------------

def f_max(summary: dict | None = None) -> dict[str, float]:
    """F_max per muscle [N]: the run's (``summary['muscles']['F_max']``) if recorded, else GH10."""
    out = {m: (GH10_MUSCLES | EXTRA_MUSCLE_PARAMS)[m][0] for m in ALL_MUSCLES}
    rec = ((summary or {}).get("muscles") or {}).get("F_max")
    if isinstance(rec, dict):
        out.update({k: float(v) for k, v in rec.items() if k in out})
    return out


def leg_signals(col, leg: str, body_mass: float, body_weight: float,
                fmax: dict[str, float] | None = None,
                muscles: tuple[str, ...] = MUSCLES) -> dict[str, np.ndarray]:
    """Every clinical variable of one leg at every recorded sample.

    ``col(name)`` returns a recorded column of ``timeseries.csv`` (e.g. ``Run.column``);
    ``muscles``: those recorded (:func:`run_muscles`).
    """
    fmax = fmax or f_max()
    s = leg
    phi = {j: col(f"obs_phi_{j}_{s}") for j in JOINTS}
    dphi = {j: col(f"obs_dphi_{j}_{s}") for j in JOINTS}
    theta = col("obs_theta")
    out = clinical_angles(phi["ankle"], phi["knee"], phi["hip"], theta)
    for j in JOINTS:
        tau_m, tau_l = col(f"tau_muscle_{j}_{s}_Nm"), col(f"tau_limit_{j}_{s}_Nm")
        moment = clinical_moment(tau_m + tau_l, j)
        power = joint_power(tau_m + tau_l, dphi[j])
        si_name = f"{j}_{'plantarflexion' if j == 'ankle' else 'extension'}_moment_Nm"
        out[si_name] = moment
        out[MOMENT_NAME[j]] = moment / body_mass
        out[f"{j}_power_W"] = power
        out[POWER_NAME[j]] = power / body_mass
        out[f"{j}_limit_moment_Nm_per_kg"] = clinical_moment(tau_l, j) / body_mass
    fz = col(f"grf_heel_{s}_z_N") + col(f"grf_ball_{s}_z_N")
    fx = col(f"grf_heel_{s}_x_N") + col(f"grf_ball_{s}_x_N")
    out["grf_vertical_BW"] = fz / body_weight
    out["grf_anteroposterior_BW"] = fx / body_weight
    for m in muscles:
        stim, act, force = col(f"S_{m}_{s}"), col(f"A_{m}_{s}"), col(f"F_MTU_{m}_{s}_N")
        names = muscle_variables(m)
        out[names[0]] = stim
        out[names[1]] = act
        out[names[2]] = force
        out[names[3]] = force / fmax[m]
    return out


# ---- forward kinematics ------------------------------------------------------------------------

def segment_points(root_x, root_z, pitch, q_hip, q_knee, q_ankle) -> dict[str, np.ndarray]:
    """Planar points (x forward, z up) [m] of one leg and the HAT from MuJoCo coordinates.

    Every argument may be an array (one value per sample); each returned point has shape
    ``(..., 2)``: ``hip``, ``knee``, ``ankle``, ``heel``, ``ball`` and ``head`` (top of the HAT).
    The hinges turn about +y, so a positive angle turns the distal segment backward (spec 0.4,
    ``assets/biped.xml``): a segment at angle a from the downward vertical points to
    (-sin a, -cos a).
    """
    root_x, root_z, pitch = (np.asarray(a, dtype=float) for a in (root_x, root_z, pitch))
    a_thigh = pitch + np.asarray(q_hip, dtype=float)
    a_shank = a_thigh + np.asarray(q_knee, dtype=float)
    a_foot = a_shank + np.asarray(q_ankle, dtype=float)
    hip = np.stack([root_x, root_z], axis=-1)
    down = lambda a: np.stack([-np.sin(a), -np.cos(a)], axis=-1)  # noqa: E731
    knee = hip + THIGH * down(a_thigh)
    ankle = knee + SHANK * down(a_shank)
    foot_dir = np.stack([np.cos(a_foot), -np.sin(a_foot)], axis=-1)
    heel = ankle - FOOT_HEEL * foot_dir
    ball = ankle + FOOT_BALL * foot_dir
    head = hip + HAT * np.stack([np.sin(pitch), np.cos(pitch)], axis=-1)
    return {"hip": hip, "knee": knee, "ankle": ankle, "heel": heel, "ball": ball, "head": head}


def run_points(col, leg: str) -> dict[str, np.ndarray]:
    """:func:`segment_points` of one leg for every recorded sample of a run."""
    return segment_points(col("qpos_root_x"), col("qpos_root_z"), col("qpos_root_pitch"),
                          col(f"qpos_hip_{leg}"), col(f"qpos_knee_{leg}"),
                          col(f"qpos_ankle_{leg}"))
