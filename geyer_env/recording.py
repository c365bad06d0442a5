"""Names and units of the recorded time series, and writing it to disk."""

from __future__ import annotations

from geyer_env.muscles import JOINTS, LEGS, muscle_labels

#: Contact points in the order of the GRF columns.
POINTS = ("heel_r", "ball_r", "heel_l", "ball_l")


def aux_names(n_muscles: int = 14) -> list[str]:
    """Column names of the kernel's auxiliary vector (kernel.A_* layout), with units; with 18
    muscles the RF and BFSH columns follow all others (kernel.A_X_*)."""
    labels = muscle_labels(n_muscles)
    mus, extra = labels[:14], labels[14:]
    joints = [f"{j}_{leg}" for leg in LEGS for j in JOINTS]
    out: list[str] = []
    out += [f"S_{m}" for m in mus]
    out += [f"A_{m}" for m in mus]
    out += [f"F_MTU_{m}_N" for m in mus]
    out += [f"l_CE_{m}_m" for m in mus]
    out += [f"v_CE_{m}_m_s" for m in mus]
    out += [f"l_MTU_{m}_m" for m in mus]
    out += [f"tau_muscle_{j}_Nm" for j in joints]
    out += [f"tau_limit_{j}_Nm" for j in joints]
    for p in POINTS:
        out += [f"grf_{p}_x_N", f"grf_{p}_z_N"]
    out += ["com_x_m", "com_z_m", "com_vx_m_s", "com_vz_m_s"]
    out += ["hip_x_m", "hip_z_m", "hip_vx_m_s", "hip_vz_m_s"]
    out += [f"contact_{leg}" for leg in LEGS]
    out += [f"stance_{leg}" for leg in LEGS]
    out += [f"trailing_{leg}" for leg in LEGS]
    out += [f"theta_TO_{leg}_rad" for leg in LEGS]
    out += ["reward", "reward_alive", "penalty_speed", "penalty_effort", "effort", "fall_code"]
    out += ["metabolic_umberger_W", "metabolic_wang_W"]
    # conditions (geyer_env.conditions)
    out += [f"spastic_factor_{m}" for m in mus]
    out += [f"tau_exo_{j}_Nm" for j in joints]
    out += [f"power_exo_{leg}_W" for leg in LEGS]
    out += [f"work_exo_{leg}_J" for leg in LEGS]
    out += [f"work_exo_positive_{leg}_J" for leg in LEGS]
    out += [f"gait_phase_{leg}_pct" for leg in LEGS]
    out += ["push_force_N"]
    out += ["penalty_gait"]
    out += ["hip_ax_m_s2", "hip_az_m_s2", "trunk_ddtheta_rad_s2", "head_acc_m_s2"]
    if extra:  # the same per-muscle columns for RF and BFSH (kernel.A_X_STIM ...)
        for pattern in ("S_{}", "A_{}", "F_MTU_{}_N", "l_CE_{}_m", "v_CE_{}_m_s", "l_MTU_{}_m",
                        "spastic_factor_{}"):
            out += [pattern.format(m) for m in extra]
    return out
