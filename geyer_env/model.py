"""The MuJoCo biped and the mapping between MuJoCo coordinates and Geyer's quantities.

Sign conventions (stated once, used everywhere):

* MuJoCo hinge coordinates q are 0 standing straight with the foot perpendicular to the shank;
  every hinge turns about +y, so q > 0 turns the distal segment backward / the foot toe-down.
* Geyer internal angles [rad]: phi_hip = pi + q_hip (extension increases it),
  phi_knee = pi - q_knee (extension increases it), phi_ankle = pi/2 + q_ankle (plantarflexion
  increases it). Rates follow with the same signs.
* Geyer joint torques tau (positive = increasing the Geyer angle) enter MuJoCo as generalized
  forces qfrc[hip] = +tau_hip, qfrc[knee] = -tau_knee, qfrc[ankle] = +tau_ankle.
* Trunk pitch theta is the root hinge angle: forward lean positive.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import mujoco
import numpy as np

from geyer_env import paths
from geyer_env.errors import ConfigError
from geyer_env.pipeline import check_model

LEG_JOINTS = ("ankle", "knee", "hip")
#: Sign s_j with phi = offset_j + s_j * q and qfrc = s_j * tau, for ankle, knee, hip.
JOINT_SIGN = np.array([1.0, -1.0, 1.0])
JOINT_OFFSET = np.array([math.pi / 2, math.pi, math.pi])
CONTACT_POINTS = ("heel_r", "ball_r", "heel_l", "ball_l")

# Layout of the integer index array handed to the compiled kernel.
I_QPOS = 0      # 9: qpos address of root_x, root_z, root_pitch, then ankle/knee/hip r, l
I_DOF = 9       # 9: dof address, same order
I_FOOT = 18     # 2: body id of foot_r, foot_l
I_HAT = 20      # body id of the HAT
I_SITE = 21     # 4: site id heel_r, ball_r, heel_l, ball_l
I_GRF = 25      # 4: sensordata address of the contact force on heel_r, ball_r, heel_l, ball_l
N_INDEX = 29


@dataclass
class Biped:
    """The MuJoCo model with the indices and constants the simulation needs."""

    model: mujoco.MjModel
    index: np.ndarray          # int64 (N_INDEX,)
    body_mass: float           # kg
    body_weight: float         # N
    hat_weight: float          # N
    joint_inertia: np.ndarray  # (3,) ankle, knee, hip inertia of the distal chain [kg m^2]
    contact_radius: float      # m

    @property
    def dt(self) -> float:
        return float(self.model.opt.timestep)


#: Geom group of the segments' capsules: drawn, never colliding, left out of the physics model.
VISUAL_GROUP = 1


def load_biped(timestep: float | None = None, xml: str | None = None,
               visual: bool = False, foot_contact: str = "point") -> Biped:
    """Load ``assets/biped.xml`` (or the MJCF text ``xml``); optionally override its time step.

    ``visual=False`` (the physics model, what :class:`Simulation` steps) leaves out what only a
    picture needs: the geoms of VISUAL_GROUP, the cameras and the lights. MuJoCo would place
    each of them every step (about 5 % of a walking ``mj_step``); nothing else changes (the
    inertias are declared, not computed from geoms), so both models walk the same states bit
    for bit. Render with ``visual=True``. The model is refused (ConfigError) if one of the
    pipeline stages it disables would drop an element it declares
    (geyer_env.pipeline.check_model). ``foot_contact``: the foot's contact spheres
    (geyer_env.contact.FOOT_CONTACTS; "point" is the MJCF's own).
    """
    from geyer_env.contact import FOOT_CONTACTS, configure_foot_contact

    if foot_contact not in FOOT_CONTACTS:
        raise ConfigError(f"foot_contact = {foot_contact!r} is not one of: "
                          + ", ".join(FOOT_CONTACTS))
    source = str(paths.model_path()) if xml is None else "the biped's MJCF"
    spec = (mujoco.MjSpec.from_file(str(paths.model_path())) if xml is None
            else mujoco.MjSpec.from_string(xml))
    if foot_contact != "point":
        configure_foot_contact(spec, foot_contact)
    if not visual:
        for g in [g for g in spec.geoms if g.group == VISUAL_GROUP]:
            spec.delete(g)
        for e in list(spec.cameras) + list(spec.lights):
            spec.delete(e)
    m = spec.compile()
    check_model(m, source)
    if timestep is not None:
        m.opt.timestep = float(timestep)
    idx = np.zeros(N_INDEX, dtype=np.int64)
    names = ["root_x", "root_z", "root_pitch"] + [
        f"{j}_{leg}" for leg in ("r", "l") for j in LEG_JOINTS]
    for k, name in enumerate(names):
        jid = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, name)
        idx[I_QPOS + k] = m.jnt_qposadr[jid]
        idx[I_DOF + k] = m.jnt_dofadr[jid]
    for k, leg in enumerate(("r", "l")):
        idx[I_FOOT + k] = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, f"foot_{leg}")
    idx[I_HAT] = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "hat")
    for k, p in enumerate(CONTACT_POINTS):
        idx[I_SITE + k] = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, p)
        sid = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SENSOR, f"grf_{p}")
        idx[I_GRF + k] = m.sensor_adr[sid]

    g = -float(m.opt.gravity[2])
    mass = float(m.body_subtreemass[idx[I_HAT]])
    hat_mass = float(m.body_mass[idx[I_HAT]])
    # Inertia of the distal chain about each joint axis, straight leg: diagonal of the mass matrix.
    d = mujoco.MjData(m)
    mujoco.mj_forward(m, d)
    full = np.zeros((m.nv, m.nv))
    mujoco.mj_fullM(m, d, full)
    inertia = np.array([full[idx[I_DOF + 3 + j], idx[I_DOF + 3 + j]] for j in range(3)])
    radius = float(m.geom_size[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, "heel_r"), 0])
    return Biped(model=m, index=idx, body_mass=mass, body_weight=mass * g,
                 hat_weight=hat_mass * g, joint_inertia=inertia, contact_radius=radius)


_INSTABILITY = np.array([int(w) for w in (mujoco.mjtWarning.mjWARN_BADQPOS,
                                           mujoco.mjtWarning.mjWARN_BADQVEL,
                                           mujoco.mjtWarning.mjWARN_BADQACC)])


def diverged(data: mujoco.MjData) -> bool:
    """True if MuJoCo met NaN/huge values since the last reset (it then resets the state)."""
    return bool(data.warning.number[_INSTABILITY].any())


def geyer_to_q(phi: np.ndarray) -> np.ndarray:
    """MuJoCo hinge angles from Geyer angles (ankle, knee, hip) [rad]."""
    return (np.asarray(phi) - JOINT_OFFSET) * JOINT_SIGN


def q_to_geyer(q: np.ndarray) -> np.ndarray:
    """Geyer angles (ankle, knee, hip) from MuJoCo hinge angles [rad]."""
    return JOINT_OFFSET + JOINT_SIGN * np.asarray(q)


#: GH10 initial posture (Geyer's ControlInit): left leg in stance, right leg swinging forward.
INITIAL_PHI_DEG = {"r": (90.0, 175.0, 140.0), "l": (85.0, 175.0, 175.0)}
INITIAL_SPEED = 1.3  # m/s, all segments


def initial_state(biped: Biped, data: mujoco.MjData, trunk_pitch_deg: float = 0.0,
                  speed: float = INITIAL_SPEED, clearance: float | None = None) -> None:
    """Put ``data`` into the GH10 initial state (spec 1.4).

    Joint angles from INITIAL_PHI_DEG, zero joint rates, every segment moving forward at
    ``speed``, trunk pitch as given, and the lowest left contact point ``clearance`` above the
    floor (default: the lowest left contact sphere just touches: its lowest point at z = 0;
    0 for Geyer's point contact).
    """
    m, idx = biped.model, biped.index
    mujoco.mj_resetData(m, data)
    data.qpos[idx[I_QPOS + 2]] = math.radians(trunk_pitch_deg)
    for k, leg in enumerate(("r", "l")):
        q = geyer_to_q(np.radians(INITIAL_PHI_DEG[leg]))
        for j in range(3):
            data.qpos[idx[I_QPOS + 3 + 3 * k + j]] = q[j]
    data.qpos[idx[I_QPOS + 1]] = 0.0
    mujoco.mj_kinematics(m, data)
    if clearance is None:  # the spheres' lowest points (the sites are their centres' old place)
        geoms = [mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, p) for p in ("heel_l", "ball_l")]
        lowest = min(data.geom_xpos[g, 2] - m.geom_size[g, 0] for g in geoms)
        data.qpos[idx[I_QPOS + 1]] = -lowest
    else:
        lowest = min(data.site_xpos[idx[I_SITE + 2 + p], 2] for p in range(2))
        data.qpos[idx[I_QPOS + 1]] = -lowest + clearance
    data.qvel[:] = 0.0
    data.qvel[idx[I_DOF + 0]] = speed
    mujoco.mj_forward(m, data)
