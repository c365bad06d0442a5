"""Soft joint limits of GH10 (Geyer's NMS_Model_MechInit; spec 1.3).

Past a limit, tau = -k_lim * dphi * (1 + sgn(dphi) * dphi_dt / w_max), applied only while the
bracket is positive (it vanishes once the joint moves back out faster than w_max). Angles are
Geyer angles [rad]; the torque is positive when it increases the Geyer angle.
"""

from __future__ import annotations

import math

import numpy as np

from geyer_env.compiled import step_jit

K_LIMIT = 0.3 * 180.0 / math.pi      # 0.3 N m/deg = 17.19 N m/rad
W_MAX = math.radians(1.0)            # 1 deg/s = 0.01745 rad/s
#: (lower, upper) limit per joint: ankle 70..130 deg, knee <= 175 deg, hip <= 230 deg.
LIMITS = np.array([
    [math.radians(70.0), math.radians(130.0)],
    [-np.inf, math.radians(175.0)],
    [-np.inf, math.radians(230.0)],
])


@step_jit
def soft_limit_torque(phi: float, dphi: float, lo: float, hi: float, inertia: float,
                      dt: float, cap: bool) -> float:
    """Torque [N m] of the soft limit at Geyer angle ``phi`` [rad] and rate ``dphi`` [rad/s].

    With ``cap``, the damping part is limited to ``inertia * |dphi| / dt`` so that one explicit
    step of length ``dt`` cannot reverse the joint velocity (the raw law has a time constant far
    below 0.5 ms because w_max is only 1 deg/s).
    """
    if phi > hi:
        d = phi - hi
        sgn = 1.0
    elif phi < lo:
        d = phi - lo
        sgn = -1.0
    else:
        return 0.0
    if 1.0 + sgn * dphi / W_MAX <= 0.0:
        return 0.0
    spring = -K_LIMIT * d
    damp = -K_LIMIT * d * sgn * dphi / W_MAX
    if cap:
        c = inertia * abs(dphi) / dt
        if damp > c:
            damp = c
        elif damp < -c:
            damp = -c
    return spring + damp
