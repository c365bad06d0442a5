"""Geyer's own ground contact law (GH10 / NMS_Model_MechInit; spec 2.1-2.3), per contact point.

The default contact of the model is MuJoCo's soft contact on the heel and ball spheres. With
``contact="geyer"`` the spheres stop colliding and each of the four points gets this law
instead, computed in the kernel and applied to the foot as an external force:

* normal (vertical): F_z = k_y * d * (1 + d_dot / v_y,max) with penetration d = -z > 0 and
  d_dot = -z_dot, zero when d <= 0 or when the bracket is negative (point leaving the ground
  faster than v_y,max);
* tangential, two states: sliding F_x = -mu_slide * F_z * sgn(x_dot), which turns into sticking
  when |x_dot| < v_limit (the anchor x0 is the current position); sticking
  F_x = -k_x * dx * (1 + sgn(dx) * x_dot / v_x,max), dx = x - x0, which turns into sliding when
  |F_x| > mu_stick * F_z. A point starts in sliding at every touchdown.

The law is stiff (the normal damping coefficient k_y * d / v_y,max reaches 2.6e4 N s/m at 1 cm,
the stiction damping k_x * |dx| / v_x,max over 1e4 N s/m on a foot point of well under 1 kg)
and is stepped explicitly. Measured here with Table I: at 0.05 ms the stiction force chatters
and the gait degrades (0.39 m/s, a fall after 9.8 s); at 0.02 ms the walk has converged
(1.2347 m/s against 1.2348 m/s at 0.01 ms). So the time step is at most 0.02 ms.
Units: N, m, m/s; x forward, z up, ground at z = 0.
"""

from __future__ import annotations

import numpy as np

from geyer_env.compiled import step_jit

BW_GH10 = 80.0 * 9.81  # N
#: Layout of the contact parameter vector.
C_MODEL, C_KY, C_VYMAX, C_KX, C_VXMAX, C_MU_SLIDE, C_MU_STICK, C_VLIMIT = range(8)
MODELS = ("mujoco", "geyer")
#: Largest time step [s] at which the explicit Geyer law is stable and converged here.
GEYER_MAX_DT = 2e-5


def contact_vector(model: str, body_weight: float = BW_GH10) -> np.ndarray:
    """Parameters of the contact law: GH10's values, stiffnesses scaled to the body weight."""
    if model not in MODELS:
        from geyer_env.errors import ConfigError

        raise ConfigError(f"contact = {model!r} is not one of: {', '.join(MODELS)}")
    v = np.zeros(8)
    v[C_MODEL] = MODELS.index(model)
    v[C_KY] = body_weight / 0.01   # 78 480 N/m: a point carrying BW sinks 10 mm
    v[C_VYMAX] = 0.03
    v[C_KX] = body_weight / 0.1    # 7 848 N/m
    v[C_VXMAX] = 0.03
    v[C_MU_SLIDE] = 0.8
    v[C_MU_STICK] = 0.9
    v[C_VLIMIT] = 0.01
    return v


@step_jit
def point_force(z: float, vz: float, x: float, vx: float, sticking: float, x0: float,
                cp: np.ndarray) -> tuple:
    """(F_x, F_z) of the ground on a point at height z [m] moving at (vx, vz) [m/s]."""
    d = -z
    if d <= 0.0:
        return 0.0, 0.0
    bracket = 1.0 + (-vz) / cp[C_VYMAX]
    if bracket <= 0.0:
        return 0.0, 0.0
    fz = cp[C_KY] * d * bracket
    if sticking > 0.5:
        dx = x - x0
        sgn = 1.0 if dx > 0.0 else (-1.0 if dx < 0.0 else 0.0)
        fx = -cp[C_KX] * dx * (1.0 + sgn * vx / cp[C_VXMAX])
    else:
        sgn = 1.0 if vx > 0.0 else (-1.0 if vx < 0.0 else 0.0)
        fx = -cp[C_MU_SLIDE] * fz * sgn
    return fx, fz


@step_jit
def update_mode(fx: float, fz: float, x: float, vx: float, state: np.ndarray, p: int,
                cp: np.ndarray) -> None:
    """Stick/slip transition of point ``p`` after a step; ``state[p] = (sticking, x0)``."""
    if fz <= 0.0:  # in the air: the next touchdown starts sliding
        state[p, 0] = 0.0
        return
    if state[p, 0] > 0.5:
        if abs(fx) > cp[C_MU_STICK] * fz:
            state[p, 0] = 0.0
    elif abs(vx) < cp[C_VLIMIT]:
        state[p, 0] = 1.0
        state[p, 1] = x
