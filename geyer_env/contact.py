"""Ground contact: the foot's MuJoCo contact spheres (``FOOT_CONTACTS``), and Geyer's own law
(GH10 / NMS_Model_MechInit; spec 2.1-2.3), per contact point.

**Foot contact models** (the parameter-file option ``foot_contact``): the default ``point`` is
the MJCF's, 5 mm spheres under the heel and the ball with a contact impedance that is all but
constant (solimp 0.9 -> 0.95 over 1 mm), so a touchdown meets the contact's full damping at its
first instant: the vertical force jumps to about a quarter body weight within one step. ``pad``
gives the spheres a real heel's and forefoot's size (SCONE's GH2010 models: heel radius 3 cm,
toes 2 cm) and lets the impedance ramp from MuJoCo's minimum (1e-4) to 0.95 over the first
``PAD_WIDTH`` of penetration, so the force, spring and damper alike, rises from zero with
penetration (penetration-scaled damping, as Hunt-Crossley's law has it); its time constant is
calibrated to GH10's static deflection (tests/test_contact.py). The spheres' lowest points stay
where the point model's are (the sole 5 mm below the foot's axis), so the foot's geometry and
the sites, which mark the contact points for Geyer's law and the analysis, do not change.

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

from dataclasses import dataclass

import numpy as np

from geyer_env.compiled import step_jit

BW_GH10 = 80.0 * 9.81  # N


@dataclass(frozen=True)
class FootContact:
    """One foot-contact model: sphere radii [m] and MuJoCo's contact parameters of the
    foot-floor pairs (solref: time constant [s], damping ratio; solimp: dmin, dmax, width [m],
    midpoint, power)."""

    heel_radius: float
    ball_radius: float
    solref: tuple[float, float]
    solimp: tuple[float, float, float, float, float]
    doc: str


#: Penetration over which the pad's impedance ramps up [m]: calibrated with the time constant
#: 0.03 s so that a flat foot in single support while walking (Table I) sinks as far as on the
#: point model, 5.7 mm (GH10's springs: 5.0 mm; a 1 cm ramp gives 8.9 mm, 6 mm 6.6 mm,
#: 3 mm 5.5 mm; a shorter time constant, 0.02 s, makes Table I fall).
PAD_WIDTH = 0.004
FOOT_CONTACTS = {
    "point": FootContact(0.005, 0.005, (0.03, 1.0), (0.9, 0.95, 0.001, 0.5, 2.0),
                         "the MJCF's 5 mm spheres, constant impedance (the default)"),
    "pad": FootContact(0.03, 0.02, (0.03, 1.0), (0.0001, 0.95, PAD_WIDTH, 0.5, 2.0),
                       "heel 3 cm / ball 2 cm spheres, impedance ramping from zero over 4 mm"),
}
#: Radius of the MJCF's contact spheres [m] (the point model's).
SOLE_RADIUS = 0.005


def configure_foot_contact(spec, name: str) -> None:
    """Give an MjSpec of the biped the foot contact ``name`` (FOOT_CONTACTS), before compiling.

    Each sphere's centre is raised by its radius' growth so that its lowest point, foot level,
    stays the point model's; the four foot-floor pairs get the model's solref and solimp."""
    fc = FOOT_CONTACTS[name]
    for g in spec.geoms:
        if g.name in ("heel_r", "heel_l", "ball_r", "ball_l"):
            r = fc.heel_radius if g.name.startswith("heel") else fc.ball_radius
            g.pos[2] += r - g.size[0]
            g.size[0] = r
    for p in spec.pairs:
        p.solref[:] = fc.solref
        p.solimp[:] = fc.solimp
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
