"""Whole-model physics with real MuJoCo (spec 9.4): signs, static contact, energy, delays,
determinism."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

from geyer_env import kernel as kn
from geyer_env import observation as ob
from geyer_env.conditions import no_conditions
from geyer_env.controllers import params as pr
from geyer_env.controllers import reflex as rf
from geyer_env.fitness import Task
from geyer_env.joint_limits import LIMITS
from geyer_env.metabolics import muscle_table
from geyer_env.model import (
    CONTACT_POINTS,
    I_DOF,
    I_GRF,
    I_QPOS,
    I_SITE,
    JOINT_OFFSET,
    JOINT_SIGN,
    geyer_to_q,
    initial_state,
    load_biped,
    q_to_geyer,
)
from geyer_env.muscles import (
    GAS,
    GEOMETRY,
    GLU,
    HAM,
    HFL,
    L_MTU_REF,
    MUSCLES,
    SOL,
    TA,
    VAS,
    default_muscle_params,
    mtu_geometry,
)
from geyer_env.pipeline import check_model, enable
from geyer_env.simulation import Simulation

LEGS = ("r", "l")
JOINTS = ("ankle", "knee", "hip")
BW = 784.8                 # body weight [N], 80 kg * 9.81
BW_OVER_HAT = 80.0 / 53.5  # body weight / HAT weight


# ---------------------------------------------------------------------------------------------
# helpers
# ---------------------------------------------------------------------------------------------
def qadr(idx: np.ndarray, leg: int, j: int) -> int:
    return int(idx[I_QPOS + 3 + 3 * leg + j])


def dadr(idx: np.ndarray, leg: int, j: int) -> int:
    return int(idx[I_DOF + 3 + 3 * leg + j])


def set_pose(biped, d: mujoco.MjData, phi_deg: dict[str, tuple[float, float, float]],
             root_z: float = 0.0, pitch_deg: float = 0.0) -> None:
    """Reset ``d`` and put the legs at the given Geyer angles (degrees)."""
    m, idx = biped.model, biped.index
    mujoco.mj_resetData(m, d)
    d.qpos[idx[I_QPOS + 1]] = root_z
    d.qpos[idx[I_QPOS + 2]] = math.radians(pitch_deg)
    for leg, name in enumerate(LEGS):
        q = geyer_to_q(np.radians(phi_deg[name]))
        for j in range(3):
            d.qpos[qadr(idx, leg, j)] = q[j]
    mujoco.mj_forward(m, d)


def geyer_angles(biped, d: mujoco.MjData) -> np.ndarray:
    """(2, 3) Geyer angles [rad] of the right and left leg."""
    idx = biped.index
    return np.array([q_to_geyer(np.array([d.qpos[qadr(idx, leg, j)] for j in range(3)]))
                     for leg in range(2)])


def body_pos(m: mujoco.MjModel, d: mujoco.MjData, name: str) -> np.ndarray:
    return d.xpos[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, name)].copy()


def site_pos(m: mujoco.MjModel, d: mujoco.MjData, name: str) -> np.ndarray:
    return d.site_xpos[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, name)].copy()


def zero_g_air_biped():
    biped = load_biped()
    biped.model.opt.gravity[:] = 0.0
    return biped, mujoco.MjData(biped.model)


AIR_POSE = {"r": (90.0, 150.0, 180.0), "l": (90.0, 150.0, 180.0)}


# ---------------------------------------------------------------------------------------------
# (a) sign tests (spec 9.4-1)
# ---------------------------------------------------------------------------------------------
def test_geyer_angle_mapping_matches_segment_geometry():
    biped = load_biped()
    m, d = biped.model, mujoco.MjData(biped.model)
    np.testing.assert_allclose(q_to_geyer(np.zeros(3)), np.radians([90.0, 180.0, 180.0]))
    phi = np.radians([97.0, 151.0, 203.0])
    np.testing.assert_allclose(q_to_geyer(geyer_to_q(phi)), phi, atol=1e-15)
    np.testing.assert_array_equal(JOINT_SIGN, [1.0, -1.0, 1.0])
    np.testing.assert_allclose(JOINT_OFFSET, [math.pi / 2, math.pi, math.pi])

    # hip flexed to 140 deg, trunk upright: the knee is ahead of the hip
    set_pose(biped, d, {"r": (90.0, 180.0, 140.0), "l": (90.0, 180.0, 200.0)}, root_z=2.0)
    hip = body_pos(m, d, "thigh_r")
    assert body_pos(m, d, "shank_r")[0] - hip[0] == pytest.approx(0.5 * math.sin(math.radians(40)))
    # hip extended to 200 deg: the left knee is behind the hip
    assert body_pos(m, d, "shank_l")[0] - body_pos(m, d, "thigh_l")[0] == pytest.approx(
        -0.5 * math.sin(math.radians(20)))

    # knee flexed to 150 deg with a vertical thigh: the ankle is behind the knee
    set_pose(biped, d, {"r": (90.0, 150.0, 180.0), "l": (90.0, 180.0, 180.0)}, root_z=2.0)
    assert body_pos(m, d, "foot_r")[0] - body_pos(m, d, "shank_r")[0] == pytest.approx(
        -0.5 * math.sin(math.radians(30)))
    # straight left leg: ankle exactly below the hip, foot horizontal (ankle 90 deg)
    assert body_pos(m, d, "foot_l")[0] == pytest.approx(body_pos(m, d, "thigh_l")[0], abs=1e-12)
    assert site_pos(m, d, "ball_l")[2] == pytest.approx(site_pos(m, d, "heel_l")[2], abs=1e-12)

    # ankle 110 deg = plantarflexed: toe below heel; ankle 70 deg: toe above heel
    set_pose(biped, d, {"r": (110.0, 180.0, 180.0), "l": (70.0, 180.0, 180.0)}, root_z=2.0)
    drop = 0.2 * math.sin(math.radians(20))
    assert site_pos(m, d, "ball_r")[2] - site_pos(m, d, "heel_r")[2] == pytest.approx(-drop)
    assert site_pos(m, d, "ball_l")[2] - site_pos(m, d, "heel_l")[2] == pytest.approx(+drop)

    # forward trunk pitch: the HAT top moves forward
    set_pose(biped, d, AIR_POSE, root_z=2.0, pitch_deg=10.0)
    hat_com = d.xipos[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "hat")]
    assert hat_com[0] - body_pos(m, d, "hat")[0] == pytest.approx(0.35 * math.sin(math.radians(10)))


@pytest.mark.parametrize("leg", [0, 1], ids=LEGS)
@pytest.mark.parametrize("j", [0, 1, 2], ids=JOINTS)
def test_positive_geyer_torque_increases_geyer_angle(j, leg):
    """+1 N m (Geyer sign) applied as qfrc = JOINT_SIGN * tau, zero g, in the air."""
    biped, d = zero_g_air_biped()
    m, idx = biped.model, biped.index
    set_pose(biped, d, AIR_POSE, root_z=2.0)
    phi0 = geyer_angles(biped, d)
    # the documented mapping, written out: hip +tau, knee -tau, ankle +tau
    sign = {0: +1.0, 1: -1.0, 2: +1.0}[j]
    assert JOINT_SIGN[j] == sign
    for _ in range(50):
        d.qfrc_applied[:] = 0.0
        d.qfrc_applied[dadr(idx, leg, j)] = sign * 1.0
        mujoco.mj_step(m, d)
        assert d.ncon == 0
    dphi = geyer_angles(biped, d) - phi0
    assert dphi[leg, j] > 1e-4, f"{JOINTS[j]}_{LEGS[leg]} moved by {dphi[leg, j]:.3g} rad"
    # and the reverse torque reverses the motion
    set_pose(biped, d, AIR_POSE, root_z=2.0)
    for _ in range(50):
        d.qfrc_applied[:] = 0.0
        d.qfrc_applied[dadr(idx, leg, j)] = -sign * 1.0
        mujoco.mj_step(m, d)
    assert (geyer_angles(biped, d) - phi0)[leg, j] < -1e-4


# (muscle, joint, expected sign of the Geyer-angle change)
MUSCLE_ACTIONS = [
    (SOL, 0, +1),  # plantarflexes
    (TA, 0, -1),   # dorsiflexes
    (VAS, 1, +1),  # extends the knee
    (GLU, 2, +1),  # extends the hip
    (HFL, 2, -1),  # flexes the hip
]


@pytest.mark.parametrize("leg", [0, 1], ids=LEGS)
@pytest.mark.parametrize("muscle, j, direction", MUSCLE_ACTIONS,
                         ids=[MUSCLES[a[0]] for a in MUSCLE_ACTIONS])
def test_pure_muscle_force_through_kernel_moves_joint_anatomically(muscle, j, direction, leg):
    """F_MTU of one muscle -> kernel.act torques -> MuJoCo motion in the anatomical direction."""
    biped, d = zero_g_air_biped()
    m, idx = biped.model, biped.index
    set_pose(biped, d, AIR_POSE, root_z=2.0)
    phi0 = geyer_angles(biped, d)

    moment = np.zeros((2, 7, 3))
    l_mtu = np.zeros(7)
    for lg in range(2):
        mtu_geometry(phi0[lg], GEOMETRY, L_MTU_REF, l_mtu, moment[lg])
    force = 20.0
    obs = np.zeros(ob.SIZE)
    obs[ob.PHI:ob.PHI + 6] = phi0.ravel()  # inside the soft limits: no limit torque
    aux = np.zeros(kn.N_AUX)
    aux[kn.A_FMTU + 7 * leg + muscle] = force
    params = pr.table1()
    rp, ro = params.reflex_vector(), params.option_vector()
    dsteps, buf, gait = rf.new_state(biped.dt, ro)
    mstate = np.zeros((2, 14))
    mstate[0, :] = 0.01
    mstate[1, :] = 0.05
    qfrc = np.zeros(m.nv)
    kn.act(obs, aux, moment, default_muscle_params(), mstate, np.zeros(14), False, 0.0,
           biped.dt, rp, ro, BW_OVER_HAT, BW, dsteps, buf, gait, biped.joint_inertia,
           LIMITS.copy(), True, qfrc, idx, Task().vector(),
           muscle_table(default_muscle_params()), *no_conditions(biped.dt), d.xfrc_applied, True)
    # the kernel's generalized forces are exactly JOINT_SIGN * moment * F on that leg
    expected = np.zeros(m.nv)
    for jj in range(3):
        expected[dadr(idx, leg, jj)] = JOINT_SIGN[jj] * moment[leg, muscle, jj] * force
    np.testing.assert_allclose(qfrc, expected, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(aux[kn.A_TAU_LIM:kn.A_TAU_LIM + 6], 0.0)
    assert np.sign(moment[leg, muscle, j]) == direction

    for _ in range(50):
        d.qfrc_applied[:] = qfrc
        mujoco.mj_step(m, d)
    dphi = geyer_angles(biped, d) - phi0
    assert direction * dphi[leg, j] > 1e-4, (
        f"{MUSCLES[muscle]}_{LEGS[leg]} moved {JOINTS[j]} by {dphi[leg, j]:.3g} rad")


def test_kernel_observation_angles_follow_the_documented_mapping():
    sim = Simulation("default")
    res = sim.run(0.05, record=True)
    for name in LEGS:
        for j, joint in enumerate(JOINTS):
            q = res.column(f"qpos_{joint}_{name}")
            qd = res.column(f"qvel_{joint}_{name}")
            np.testing.assert_allclose(res.column(f"obs_phi_{joint}_{name}"),
                                       JOINT_OFFSET[j] + JOINT_SIGN[j] * q, atol=1e-14)
            np.testing.assert_allclose(res.column(f"obs_dphi_{joint}_{name}"),
                                       JOINT_SIGN[j] * qd, atol=1e-14)
    np.testing.assert_allclose(res.column("obs_theta"), res.column("qpos_root_pitch"))
    # initial state: GH10 angles (spec 1.4) at t = 0
    row0 = {c: res.records[0, i] for i, c in enumerate(res.columns)}
    for name, angles in (("l", (85.0, 175.0, 175.0)), ("r", (90.0, 175.0, 140.0))):
        for j, joint in enumerate(JOINTS):
            assert row0[f"obs_phi_{joint}_{name}"] == pytest.approx(math.radians(angles[j]))


# ---------------------------------------------------------------------------------------------
# (b) static contact of a rigid rig (spec 2.3, 9.4-3)
# ---------------------------------------------------------------------------------------------
K_RIG = 5000.0  # N m/rad hinge springs: rigid skeleton
C_RIG = 50.0    # N m s/rad


def settle_rigid_rig(phi_deg, pitch_deg: float, duration: float = 3.0, drop: float = 0.0):
    """Stand (or drop from ``drop`` metres) a rigid copy of the biped and let it settle.

    Returns (biped, data, per-point site positions over time (n, 4, 3)).
    """
    biped = load_biped()
    m, idx = biped.model, biped.index
    m.opt.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    enable(m, "spring", "damper")  # the model disables both (it has none): the rig needs them
    d = mujoco.MjData(m)
    set_pose(biped, d, phi_deg, pitch_deg=pitch_deg)
    for leg in range(2):
        for j in range(3):
            jid = [i for i in range(m.njnt) if m.jnt_qposadr[i] == qadr(idx, leg, j)][0]
            m.jnt_stiffness[jid] = K_RIG
            m.qpos_spring[qadr(idx, leg, j)] = d.qpos[qadr(idx, leg, j)]
            m.dof_damping[dadr(idx, leg, j)] = C_RIG
    check_model(m)    # lowest contact sphere just touching the floor
    lowest = min(d.site_xpos[idx[I_SITE + p], 2] for p in range(4))
    d.qpos[idx[I_QPOS + 1]] = -lowest + biped.contact_radius + drop
    mujoco.mj_forward(m, d)
    n = int(round(duration / m.opt.timestep))
    sites = np.empty((n, 4, 3))
    for k in range(n):
        mujoco.mj_step(m, d)
        sites[k] = d.site_xpos[idx[I_SITE:I_SITE + 4]]
    mujoco.mj_forward(m, d)
    return biped, d, sites


RIG_CASES = {
    # both feet flat, body leaning 3 deg forward so heel and ball share the load
    "double_support": ({"r": (87.0, 180.0, 180.0), "l": (87.0, 180.0, 180.0)}, 3.0,
                       ("heel_r", "ball_r", "heel_l", "ball_l")),
    # left foot flat under a straight leg, right leg held in the GH10 swing posture
    "single_support": ({"r": (90.0, 175.0, 140.0), "l": (90.0, 180.0, 180.0)}, 0.0,
                       ("heel_l", "ball_l")),
    # passive drop (spec 9.4-3): the double-support rig released 3 cm above the floor
    "drop_3cm": ({"r": (87.0, 180.0, 180.0), "l": (87.0, 180.0, 180.0)}, 3.0,
                 ("heel_r", "ball_r", "heel_l", "ball_l"), 0.03),
}


@pytest.mark.parametrize("case", list(RIG_CASES))
def test_rigid_rig_settles_with_body_weight_on_soft_contacts(case):
    phi_deg, pitch, loaded_expected, *drop = RIG_CASES[case]
    biped, d, sites = settle_rigid_rig(phi_deg, pitch, drop=drop[0] if drop else 0.0)
    m, idx = biped.model, biped.index
    bw = biped.body_weight
    assert bw == pytest.approx(BW, rel=1e-12)
    forces = np.array([d.sensordata[idx[I_GRF + p]:idx[I_GRF + p] + 3] for p in range(4)])
    fz = forces[:, 2]
    loaded = [p for p in range(4) if fz[p] > 0.05 * bw]
    pen_mm = (biped.contact_radius - sites[-1, :, 2]) * 1e3
    gh10_mm = fz / (bw / 0.01) * 1e3  # GH10 linear spring k_y = BW / 10 mm per point
    window = int(round(1.0 / m.opt.timestep))
    drift_mm = (sites[-window:, :, 0].max(axis=0) - sites[-window:, :, 0].min(axis=0)) * 1e3
    report = "; ".join(
        f"{CONTACT_POINTS[p]}: Fz {fz[p]:.1f} N, pen {pen_mm[p]:.2f} mm "
        f"(GH10 {gh10_mm[p]:.2f} mm), drift {drift_mm[p]:.3f} mm" if p in loaded
        else f"{CONTACT_POINTS[p]}: Fz {fz[p]:.1f} N, {-pen_mm[p]:.0f} mm clear"
        for p in range(4))
    mean_pen = float(np.mean(pen_mm[loaded])) if loaded else float("nan")
    report += f"; mean pen over loaded points {mean_pen:.2f} mm; sum Fz/BW {fz.sum() / bw:.5f}"
    print(f"\n[{case}] {report}")

    assert tuple(CONTACT_POINTS[p] for p in loaded) == loaded_expected, report
    assert np.max(np.abs(d.qvel)) < 0.05, f"not settled: max |qvel| {np.max(np.abs(d.qvel))}"
    assert fz.sum() == pytest.approx(bw, rel=0.01), report
    assert abs(forces[:, 0].sum()) < 0.01 * bw, report
    for p in loaded:
        assert 1.0 <= pen_mm[p] <= 10.0, report
        assert drift_mm[p] < 1.0, report
    assert mean_pen >= 1.5, report
    # the other points are in the air: no force at all
    for p in set(range(4)) - set(loaded):
        assert fz[p] == 0.0 and pen_mm[p] < 0.0, report


def test_initial_state_places_left_foot_on_floor():
    biped = load_biped()
    m, idx = biped.model, biped.index
    d = mujoco.MjData(m)
    initial_state(biped, d)
    z = np.array([d.site_xpos[idx[I_SITE + p], 2] for p in range(4)])
    assert min(z[2], z[3]) == pytest.approx(biped.contact_radius, abs=1e-12)
    assert z[0] > biped.contact_radius and z[1] > biped.contact_radius  # right foot in the air
    assert d.qvel[idx[I_DOF]] == pytest.approx(1.3)
    np.testing.assert_allclose(np.degrees(geyer_angles(biped, d)),
                               [[90.0, 175.0, 140.0], [85.0, 175.0, 175.0]], atol=1e-12)


# ---------------------------------------------------------------------------------------------
# (c) energy conservation in free fall
# ---------------------------------------------------------------------------------------------
def test_free_fall_conserves_mechanical_energy():
    biped = load_biped()
    m, idx = biped.model, biped.index
    m.opt.enableflags |= mujoco.mjtEnableBit.mjENBL_ENERGY
    d = mujoco.MjData(m)
    set_pose(biped, d, {"r": (90.0, 175.0, 160.0), "l": (95.0, 170.0, 185.0)}, root_z=2.0)
    d.qvel[dadr(idx, 0, 2)] = 0.5    # small swing of the right hip
    d.qvel[dadr(idx, 1, 1)] = -0.5   # and of the left knee
    d.qfrc_applied[:] = 0.0
    mujoco.mj_forward(m, d)
    e0 = d.energy.copy()
    n = int(round(0.3 / m.opt.timestep))
    for _ in range(n):
        mujoco.mj_step(m, d)
        assert d.ncon == 0
    mujoco.mj_forward(m, d)
    e1 = d.energy.copy()
    exchanged = e0[0] - e1[0]           # potential energy turned into kinetic energy
    drift = e1.sum() - e0.sum()
    # semi-implicit Euler on the COM alone loses n * M g^2 dt^2 / 2 (exact for free fall)
    euler_loss = n * biped.body_mass * 9.81 ** 2 * m.opt.timestep ** 2 / 2
    print(f"\n[energy] E0 {e0.sum():.3f} J, E1 {e1.sum():.3f} J, drift {drift:.4f} J "
          f"= {drift / exchanged:.3%} of the {exchanged:.1f} J exchanged "
          f"({drift / e0.sum():.4%} of total); Euler COM estimate -{euler_loss:.4f} J")
    assert exchanged > 300.0  # it really fell ~0.44 m
    assert abs(drift) <= 0.005 * exchanged
    assert abs(drift) <= 0.005 * e0.sum()
    # and the loss is the integrator's, not a spurious force: matches the COM estimate
    assert drift == pytest.approx(-euler_loss, rel=0.05)


# ---------------------------------------------------------------------------------------------
# (d) neural delays of the reflex controller (spec 5.4, 9.4-4)
# ---------------------------------------------------------------------------------------------
# (muscle, leg, sensor slot in obs, delay [s], expected stimulation after the step to 0.5)
DELAY_CASES = [
    ("SOL", 1, ob.F + 7 + SOL, 0.020, 0.01 + 1.2 * 0.5),
    ("GAS", 1, ob.F + 7 + GAS, 0.020, 0.01 + 1.1 * 0.5),
    ("VAS", 1, ob.F + 7 + VAS, 0.010, 0.09 + 1.15 * 0.5),
    ("GLU", 0, ob.F + 0 + GLU, 0.005, 0.01 + 0.4 * 0.5),
    ("HAM", 0, ob.F + 0 + HAM, 0.005, 0.01 + 0.65 * 0.5),
]


@pytest.mark.parametrize("dt", [0.0005, 0.001])
@pytest.mark.parametrize("muscle, leg, slot, delay, s_new", DELAY_CASES,
                         ids=[f"{c[0]}_{'stance' if c[1] else 'swing'}" for c in DELAY_CASES])
def test_force_step_reaches_stimulation_after_exact_delay(muscle, leg, slot, delay, s_new, dt):
    params = pr.table1()
    rp, ro = params.reflex_vector(), params.option_vector()
    n, buf, gait = rf.new_state(dt, ro)
    delay_steps = {0.020: 20, 0.010: 10, 0.005: 5}[delay] * int(round(0.001 / dt))
    obs = np.zeros(ob.SIZE)
    obs[ob.LOAD + 1] = 1.0   # left foot carries body weight: leg 1 in stance
    obs[ob.GRF + 1] = 1.0
    stim = np.zeros(14)
    i = 7 * leg + MUSCLES.index(muscle)
    k0 = 100
    hist = []
    for k in range(k0 + delay_steps + 20):
        if k == k0:
            obs[slot] = 0.5
        rf.reflex_step(obs, k * dt, dt, rp, ro, BW_OVER_HAT, BW, n, buf, gait, stim)
        hist.append(stim[i])
    hist = np.array(hist)
    assert gait[rf.G_STANCE + 1] == 1.0 and gait[rf.G_STANCE] == 0.0
    s_old = hist[k0 - 1]
    assert s_old != pytest.approx(s_new)
    # unchanged through k0 + delay - 1, changed exactly at k0 + delay, then constant
    np.testing.assert_array_equal(hist[k0:k0 + delay_steps], s_old)
    assert hist[k0 + delay_steps] == pytest.approx(s_new, abs=1e-12)
    np.testing.assert_allclose(hist[k0 + delay_steps:], s_new, rtol=0, atol=1e-12)


def test_delay_steps_table():
    ro = pr.table1().option_vector()
    for dt, (long_n, mid_n, short_n) in ((0.0005, (40, 20, 10)), (0.001, (20, 10, 5))):
        n = rf.delay_steps(dt, ro)
        assert n[rf.D_F_SOL] == n[rf.D_F_GAS] == n[rf.D_L_TA] == long_n
        assert n[rf.D_F_VAS] == n[rf.D_PHI_K] == n[rf.D_DPHI_K] == mid_n
        for k in (rf.D_F_HAM, rf.D_F_GLU, rf.D_L_HFL, rf.D_L_HAM, rf.D_THETA, rf.D_DTHETA,
                  rf.D_DPHI_H):
            assert n[k] == short_n
        # ground-force signals are one step late already
        assert n[rf.D_LOAD] == short_n - 1


# ---------------------------------------------------------------------------------------------
# (e) determinism
# ---------------------------------------------------------------------------------------------
def test_simulation_runs_are_deterministic_and_do_not_leak_state():
    sim = Simulation("default")
    first = sim.run(1.0, record=True)
    second = Simulation("default").run(1.0, record=True)
    assert first.records.shape == (2000, len(first.columns))
    assert np.array_equal(first.records, second.records)
    assert np.array_equal(first.load_full, second.load_full)
    assert first.episode_return == second.episode_return

    # a different parameter set and a different time step in between
    other = Simulation(pr.load("default").with_values(G_SOL=1.6, k_lean=2.0)).run(1.0,
                                                                                 record=True)
    assert not np.array_equal(other.records, first.records)
    Simulation("default", timestep=0.001).run(0.5, record=True)

    again_same_object = sim.run(1.0, record=True)
    again_new_object = Simulation("default").run(1.0, record=True)
    assert np.array_equal(again_same_object.records, first.records)
    assert np.array_equal(again_new_object.records, first.records)
    assert again_same_object.episode_return == first.episode_return


@pytest.mark.parametrize("tau_ms", [0.1, 1.0, 20.0])
@pytest.mark.parametrize("dt", [0.0005, 0.002])
def test_load_filter_is_a_stable_first_order_lag(tau_ms: float, dt: float) -> None:
    """A load step through the optional low-pass: no overshoot, 63 % after one time constant."""
    from geyer_env import observation as ob
    from geyer_env.controllers import params as pr
    from geyer_env.controllers import reflex

    p = pr.table1().with_values(load_filter_ms=tau_ms)
    ro = p.option_vector()
    n, buf, gait = reflex.new_state(dt, ro)
    obs = np.zeros(ob.SIZE)
    stim = np.zeros(14)
    steps = max(4, int(round(5 * tau_ms * 1e-3 / dt)) + 2)
    trace = []
    for k in range(steps):
        obs[ob.LOAD + 1] = 0.0 if k == 0 else 1.0
        reflex.reflex_step(obs, k * dt, dt, p.reflex_vector(), ro, 80 / 53.5, 784.8, n, buf,
                           gait, stim)
        trace.append(gait[reflex.G_LOAD_FILT + 1])
    trace = np.array(trace)
    assert np.all(np.diff(trace) >= 0) and trace.max() <= 1.0 + 1e-12
    k_tau = tau_ms * 1e-3 / dt
    if k_tau >= 2:  # one time constant after the step: 1 - 1/e
        assert trace[int(round(k_tau))] == pytest.approx(1 - np.exp(-1), abs=1e-9)
