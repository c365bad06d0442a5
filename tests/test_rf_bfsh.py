"""The rf_bfsh muscle set (rectus femoris and biceps femoris short head per leg): paths and signs
through MuJoCo, the swing-knee reflex laws on constructed inputs, the env's 18 stimulations,
conditions, and a 20 s walk of the shipped gh2010-rf-bfsh set through summary and analyze."""

from __future__ import annotations

import json
import math
import os
import re
import subprocess
import sys
from pathlib import Path

import mujoco
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

from geyer_env import conditions as cn
from geyer_env import kernel as kn
from geyer_env import observation as ob
from geyer_env.analysis.cli import main as gait_main
from geyer_env.controllers import params as pr
from geyer_env.controllers import reflex as rf
from geyer_env.env import WalkerEnv
from geyer_env.errors import ConfigError
from geyer_env.fitness import Task
from geyer_env.joint_limits import LIMITS
from geyer_env.metabolics import FAST_TWITCH, muscle_table
from geyer_env.model import I_DOF, I_QPOS, JOINT_SIGN, geyer_to_q, load_biped, q_to_geyer
from geyer_env.muscles import (
    BFSH,
    GEOMETRY,
    HAM,
    RF,
    default_muscle_params,
    geometry_table,
    l_mtu_ref,
    mtu_geometry,
    muscle_index,
    muscle_labels,
)
from geyer_env.simulation import Simulation
from geyer_env.summary import summarize

REPO = Path(__file__).resolve().parent.parent
NINE = pr.load("default").with_values(muscle_set="rf_bfsh")
ANKLE, KNEE, HIP = range(3)
BW = 784.8
BW_OVER_HAT = 80.0 / 53.5


def leg_geometry(phi_deg: tuple[float, float, float]) -> tuple[np.ndarray, np.ndarray]:
    lm, moment = np.zeros(9), np.zeros((9, 3))
    mtu_geometry(np.radians(phi_deg), geometry_table("rf_bfsh"), l_mtu_ref("rf_bfsh"), lm,
                 moment)
    return lm, moment


# ---- paths ------------------------------------------------------------------------------------
def test_the_gh10_rows_and_indices_are_unchanged_and_the_new_ones_follow():
    g = geometry_table("rf_bfsh")
    np.testing.assert_array_equal(g[:7], GEOMETRY)
    mus7, mus9 = default_muscle_params(), default_muscle_params("rf_bfsh")
    np.testing.assert_array_equal(mus9[:, :14], mus7)
    assert muscle_labels(18)[14:] == ["RF_r", "BFSH_r", "RF_l", "BFSH_l"]
    assert [muscle_index(leg, m) for leg in (0, 1) for m in (RF, BFSH)] == [14, 15, 16, 17]
    # Song & Geyer 2015's F_max, l_opt, l_slack
    assert tuple(mus9[[0, 2, 3], 14]) == (1200.0, 0.08, 0.35)
    assert tuple(mus9[[0, 2, 3], 17]) == (350.0, 0.12, 0.10)


@pytest.mark.parametrize("posture", [(90, 180, 180), (80, 120, 150), (100, 150, 200)])
def test_rf_flexes_the_hip_and_extends_the_knee_bfsh_flexes_the_knee_only(posture):
    lm, moment = leg_geometry(posture)
    assert moment[RF, HIP] < 0.0 < moment[RF, KNEE] and moment[RF, ANKLE] == 0.0
    assert moment[BFSH, KNEE] < 0.0 and moment[BFSH, HIP] == 0.0 == moment[BFSH, ANKLE]
    assert moment[RF, HIP] == pytest.approx(-0.08)
    assert moment[BFSH, KNEE] == pytest.approx(-0.04)
    # lengths change as the moment arms say (virtual work: dl/dphi = -r)
    for m, j in ((RF, HIP), (RF, KNEE), (BFSH, KNEE)):
        step = np.zeros(3)
        step[j] = 1e-6
        lm2, _ = leg_geometry(tuple(np.array(posture) + np.degrees(step)))
        rho = geometry_table("rf_bfsh")[m, j, 4]
        assert (lm2[m] - lm[m]) / 1e-6 == pytest.approx(-rho * moment[m, j], rel=1e-4)


def air_biped():
    biped = load_biped()
    biped.model.opt.gravity[:] = 0.0
    d = mujoco.MjData(biped.model)
    d.qpos[biped.index[I_QPOS + 1]] = 2.0
    for leg in range(2):
        q = geyer_to_q(np.radians((90.0, 150.0, 170.0)))
        for j in range(3):
            d.qpos[biped.index[I_QPOS + 3 + 3 * leg + j]] = q[j]
    mujoco.mj_forward(biped.model, d)
    return biped, d


@pytest.mark.parametrize("muscle, moves", [(RF, {HIP: -1, KNEE: +1}), (BFSH, {KNEE: -1})],
                         ids=["RF", "BFSH"])
def test_a_pure_force_moves_the_joints_in_mujoco_as_anatomy_says(muscle, moves):
    """F_MTU of RF or BFSH alone -> kernel.act torques -> MuJoCo motion (zero gravity)."""
    biped, d = air_biped()
    m, idx = biped.model, biped.index
    leg = 1
    phi0 = np.array([q_to_geyer(np.array([d.qpos[idx[I_QPOS + 3 + 3 * lg + j]]
                                          for j in range(3)])) for lg in range(2)])
    moment = np.zeros((2, 9, 3))
    lm = np.zeros(9)
    for lg in range(2):
        mtu_geometry(phi0[lg], geometry_table("rf_bfsh"), l_mtu_ref("rf_bfsh"), lm, moment[lg])
    obs = np.zeros(ob.size(18))
    obs[ob.PHI:ob.PHI + 6] = phi0.ravel()
    aux = np.zeros(kn.n_aux(18))
    aux[kn.A_X_FMTU + 2 * leg + muscle - 7] = 30.0
    mus = default_muscle_params("rf_bfsh")
    mstate = np.zeros((2, 18))
    mstate[0] = 0.01
    mstate[1] = 0.05
    dsteps, buf, gait = rf.new_state(biped.dt, NINE.option_vector())
    qfrc = np.zeros(m.nv)
    kc = cn.ConditionSet().kernel(biped.dt, 0, 18)
    cst, hbuf = kc.new_state()
    kn.act(obs, aux, moment, mus, mstate, np.zeros(18), False, 0.0, biped.dt,
           NINE.controller_vector(), NINE.option_vector(), BW_OVER_HAT, BW, dsteps, buf, gait,
           biped.joint_inertia, LIMITS.copy(), True, qfrc, idx, Task().vector(),
           muscle_table(mus), kc.cmus, kc.cdev, cst, hbuf, d.xfrc_applied, True, False, None,
           np.zeros(18))
    for j in range(3):
        assert qfrc[idx[I_DOF + 3 + 3 * leg + j]] == pytest.approx(
            JOINT_SIGN[j] * moment[leg, muscle, j] * 30.0, rel=1e-12)
    assert not qfrc[[idx[I_DOF + 3 + j] for j in range(3)]].any()  # the other leg
    # each joint's share alone turns that joint the anatomical way (together, a biarticular
    # muscle's two torques also drive each other's joint through the free-floating chain)
    start = d.qpos.copy()
    for j, sign in moves.items():
        d.qpos[:] = start
        d.qvel[:] = 0.0
        only = np.zeros(m.nv)
        k = idx[I_DOF + 3 + 3 * leg + j]
        only[k] = qfrc[k]
        for _ in range(50):
            d.qfrc_applied[:] = only
            mujoco.mj_step(m, d)
        phi = q_to_geyer(np.array([d.qpos[idx[I_QPOS + 3 + 3 * leg + i]] for i in range(3)]))
        assert sign * (phi[j] - phi0[leg, j]) > 1e-4


# ---- reflex laws --------------------------------------------------------------------------------
def constant_input(params: pr.ReflexParams, load: float, l_rf: float, f_ham: float,
                   dphi_k: float, steps: int = 60, l_ham: float = 1.0,
                   theta: float = 0.0) -> np.ndarray:
    """Stimulations after ``steps`` steps (every delay line full) of a constant observation
    (every other muscle's l_CE 1 l_opt, HAM's ``l_ham``; trunk pitch ``theta``, at rest)."""
    dt = 0.0005
    ro = params.option_vector()
    n, buf, gait = rf.new_state(dt, ro)
    obs = np.zeros(ob.size(params.n_muscles))
    obs[ob.PHI:ob.PHI + 6] = np.radians([90.0, 150.0, 170.0] * 2)
    obs[ob.DPHI + 1] = obs[ob.DPHI + 4] = dphi_k
    obs[ob.LOAD] = obs[ob.LOAD + 1] = load
    obs[ob.L:ob.L + 14] = 1.0
    obs[ob.L + HAM] = obs[ob.L + 7 + HAM] = l_ham
    obs[ob.THETA] = theta
    obs[ob.F + 4] = obs[ob.F + 11] = f_ham  # HAM
    if params.n_muscles == 18:
        obs[ob.L_X] = obs[ob.L_X + 2] = l_rf
    stim = np.empty(params.n_muscles)
    for k in range(steps):
        rf.reflex_step(obs, k * dt, dt, params.controller_vector(), ro, BW_OVER_HAT, BW, n, buf,
                       gait, stim)
    return stim


def test_rf_length_and_bfsh_ham_force_laws_in_swing_exactly():
    p = NINE.with_values(G_RF=2.5, l_off_RF=0.9, G_BFSH=1.5, F_off_BFSH=0.1)
    stim = constant_input(p, load=0.0, l_rf=1.1, f_ham=0.3, dphi_k=-4.0)
    assert stim[14] == stim[16] == pytest.approx(0.01 + 2.5 * (1.1 - 0.9), abs=1e-15)
    assert stim[15] == stim[17] == pytest.approx(0.01 + 1.5 * (0.3 - 0.1), abs=1e-15)
    # rectified: below the offsets only S0
    stim = constant_input(p, load=0.0, l_rf=0.8, f_ham=0.05, dphi_k=-4.0)
    assert stim[14] == stim[15] == 0.01


def test_the_knee_velocity_laws_brake_flexion_rf_and_extension_bfsh():
    p = NINE.with_values(rf_swing_law="knee_velocity", bfsh_swing_law="knee_velocity",
                         G_RF_knee_v=0.2, G_BFSH_knee_v=0.15)
    flexing = constant_input(p, load=0.0, l_rf=1.5, f_ham=0.5, dphi_k=-3.0)
    assert flexing[14] == pytest.approx(0.01 + 0.2 * 3.0) and flexing[15] == 0.01
    extending = constant_input(p, load=0.0, l_rf=1.5, f_ham=0.5, dphi_k=2.0)
    assert extending[14] == 0.01 and extending[15] == pytest.approx(0.01 + 0.15 * 2.0)


def test_the_swing_knee_laws_are_silent_in_stance_and_leave_the_gh10_muscles_alone():
    p = NINE.with_values(G_RF=3.0, l_off_RF=0.5, G_BFSH=2.0)
    stance = constant_input(p, load=1.0, l_rf=1.2, f_ham=0.4, dphi_k=-3.0)
    assert (stance[14:] == 0.01).all()
    for load in (0.0, 1.0):
        nine = constant_input(p, load=load, l_rf=1.2, f_ham=0.4, dphi_k=-3.0)
        seven = constant_input(pr.load("default"), load=load, l_rf=1.2, f_ham=0.4, dphi_k=-3.0)
        np.testing.assert_array_equal(nine[:14], seven)


# SCONE's two nine-muscle ingredients (G_HAMRF, G_RF_stance), off at their default 0
RF_DRIVE = {  # rf_swing_law: (its gains, its swing drive above S0 on the inputs below)
    "length": ({"G_RF": 2.5, "l_off_RF": 0.9}, 2.5 * (1.1 - 0.9)),
    "knee_velocity": ({"G_RF_knee_v": 0.2}, 0.2 * 3.0),
}


@pytest.mark.parametrize("law", list(RF_DRIVE))
def test_ham_length_inhibits_rf_in_swing_above_its_offset_for_either_rf_law(law):
    """RF = S0 + drive - G_HAMRF [l_HAM - l_off_HAMRF]+ (SCONE v9's HAM->RF length reflex)."""
    gains, drive = RF_DRIVE[law]
    base = NINE.with_values(rf_swing_law=law, **gains)
    inputs = dict(load=0.0, l_rf=1.1, f_ham=0.3, dphi_k=-3.0, l_ham=1.0)
    off = constant_input(base, **inputs)
    assert off[14] == off[16] == 0.01 + drive  # G_HAMRF = 0 by default: as before
    on = constant_input(base.with_values(G_HAMRF=0.5, l_off_HAMRF=0.85), **inputs)
    assert on[14] == on[16] == 0.01 + (drive - 0.5 * (1.0 - 0.85))  # inside the clip range
    assert off[14] - on[14] == pytest.approx(0.5 * (1.0 - 0.85), abs=1e-15)
    np.testing.assert_array_equal(np.delete(on, [14, 16]), np.delete(off, [14, 16]))
    short = constant_input(base.with_values(G_HAMRF=0.5, l_off_HAMRF=1.05), **inputs)
    np.testing.assert_array_equal(short, off)  # HAM shorter than the offset: rectified away


@pytest.mark.parametrize("gating, s0_in_gate", [("load_fraction", False),
                                                ("load_fraction", True),
                                                ("k_bw_load", False)])
def test_rf_in_stance_takes_the_gated_hip_flexor_share_of_the_balance_pd(gating, s0_in_gate):
    """RF = S0 + G_RF_stance pd_hfl gate in stance (SCONE's stance RF pelvis-tilt reflex), with
    HFL's gate and PD term; BFSH stays S0; G_RF_stance = 0 leaves RF at S0 exactly."""
    p = NINE.with_values(balance_gating=gating, s0_bal_in_gate=s0_in_gate)
    load, theta = 0.5, -0.05  # leaning back: the hip flexors' PD share is positive
    r = p.reflex
    pd_hfl = rf._balance_pd(theta - r["theta_ref"], 0.0, r["k_p"], r["k_d"],
                            p.options["glu_kp_factor"])[2]
    gate = min(load * BW_OVER_HAT, 1.0) if gating == "load_fraction" else r["k_bw"] * load
    assert pd_hfl > 0.1 and 0.5 < gate < 1.0
    off = constant_input(p, load=load, l_rf=1.2, f_ham=0.4, dphi_k=-3.0, theta=theta)
    assert (off[14:] == 0.01).all()
    on = constant_input(p.with_values(G_RF_stance=1.5), load=load, l_rf=1.2, f_ham=0.4,
                        dphi_k=-3.0, theta=theta)
    assert on[14] == on[16] == pytest.approx(0.01 + 1.5 * pd_hfl * gate, abs=1e-15)
    assert on[14] < 1.0 and on[15] == on[17] == 0.01
    np.testing.assert_array_equal(on[:14], off[:14])
    # the gated PD term only: HFL's own stance stimulation also holds S0_BAL (and delta_S)
    leading = 0 if on[6] < on[13] else 1
    hfl = (r["S0_BAL"] + pd_hfl) * gate if s0_in_gate else r["S0_BAL"] + pd_hfl * gate
    assert on[7 * leading + 6] == pytest.approx(hfl, abs=1e-15)


def test_a_file_without_the_scone_gains_walks_bit_for_bit_as_with_them_written_as_zero(
        tmp_path):
    shipped = pr.params_dir() / "gh2010-rf-bfsh.toml"
    text = shipped.read_text()
    assert not any(n in text for n in ("G_HAMRF", "l_off_HAMRF", "G_RF_stance"))
    p = pr.load(shipped)
    assert (p.knee["G_HAMRF"], p.knee["l_off_HAMRF"], p.knee["G_RF_stance"]) == (0.0, 0.85, 0.0)
    zero = tmp_path / "zero.toml"  # an offset has no effect while its gain is 0
    zero.write_text(text.replace("[reflex]\n", "[reflex]\nG_HAMRF = 0.0\nl_off_HAMRF = 0.6\n"
                                             "G_RF_stance = 0.0\n", 1))
    q = pr.load(zero)
    assert q.knee["l_off_HAMRF"] == 0.6 and q.knee["G_HAMRF"] == q.knee["G_RF_stance"] == 0.0
    a, b = (Simulation(s).run(1.0, record=True) for s in (p, q))
    assert a.steps == b.steps == 2000
    np.testing.assert_array_equal(a.records, b.records)
    assert a.episode_return == b.episode_return


@pytest.mark.parametrize("name, value, allowed", [
    ("G_HAMRF", -0.5, "[0, 200]"), ("G_HAMRF", 250.0, "[0, 200]"),
    ("l_off_HAMRF", -0.1, "[0, 2]"), ("l_off_HAMRF", 2.5, "[0, 2]"),
    ("G_RF_stance", -1.0, "[0, 10]"), ("G_RF_stance", 12.0, "[0, 10]"),
    ("G_RF_stance", math.nan, "[0, 10]")])
def test_out_of_range_scone_gains_are_one_line_errors_naming_field_and_range(
        tmp_path, name, value, allowed):
    with pytest.raises(ConfigError) as e:
        pr.from_mapping({"reflex": {name: value}})
    msg = str(e.value)
    assert msg == f"[reflex] {name} = {value!r} is outside its allowed range {allowed}"
    with pytest.raises(ConfigError, match=rf"{name} .*{re.escape(allowed)}"):
        NINE.with_values(**{name: value})
    if math.isfinite(value):
        f = tmp_path / "bad.toml"
        f.write_text(f"[reflex]\n{name} = {value}\n")
        with pytest.raises(ConfigError) as e:
            pr.load(f)
        assert "\n" not in str(e.value) and str(e.value).endswith(msg)
    with pytest.raises(ConfigError, match=rf"\[reflex\] {name} must be a number in "
                                          rf"{re.escape(allowed)}"):
        pr.from_mapping({"reflex": {name: "1"}})


# ---- parameters ---------------------------------------------------------------------------------
def test_swing_knee_gains_load_from_reflex_default_and_round_trip(tmp_path):
    assert pr.load("gh2010").knee == {k: s.value for k, s in pr.KNEE.items()}
    assert "G_RF" not in pr.load("gh2010").to_toml()  # a GH10 set's file does not change
    p = pr.load("gh2010-rf-bfsh")
    assert p.n_muscles == 18 and p.controller_vector().shape == (31,)
    f = tmp_path / "x.toml"
    f.write_text(p.with_values(G_BFSH=0.7).to_toml())
    back = pr.load(f)
    assert back.knee["G_BFSH"] == 0.7 and back.options["muscle_set"] == "rf_bfsh"
    with pytest.raises(ConfigError, match="G_RF"):
        pr.from_mapping({"reflex": {"G_RF": -1.0}})
    assert pr.parse_assignment("G_RF=1.5") == ("G_RF", 1.5)


# ---- env ---------------------------------------------------------------------------------------
@pytest.mark.parametrize("mode", ["muscles", "residual"])
def test_env_has_18_stimulations_with_rf_bfsh_and_14_without(mode):
    e9 = WalkerEnv(params=NINE, action_mode=mode, max_episode_seconds=0.05)
    e7 = WalkerEnv(params="default", action_mode=mode, max_episode_seconds=0.05)
    assert e9.action_space.shape == (18,) and e7.action_space.shape == (14,)
    assert e9.observation_space.shape == (74,) and e7.observation_space.shape == (62,)
    check_env(e9, skip_render_check=True)
    o, _ = e9.reset()
    a = e9.action_space.sample()
    o, r, term, trunc, info = e9.step(a)
    assert o.shape == (74,) and info["stimulation"].shape == (18,) and math.isfinite(r)


def test_env_reflex_policy_and_zero_residual_reproduce_the_fast_path_with_18_muscles():
    sim = Simulation(NINE)
    res = sim.run(0.3, record=True)
    env = WalkerEnv(params=NINE, max_episode_seconds=0.3)
    pol = env.reflex_policy()
    o, _ = env.reset()
    res_env = WalkerEnv(params=NINE, action_mode="residual", max_episode_seconds=0.3)
    o2, _ = res_env.reset()
    for _ in range(res.steps):
        o, *_ = env.step(pol(o))
        o2, *_ = res_env.step(np.zeros(18))
    np.testing.assert_array_equal(env.sim.data.qpos, sim.data.qpos)
    np.testing.assert_array_equal(res_env.sim.data.qpos, sim.data.qpos)


# ---- conditions and metabolics -------------------------------------------------------------------
def test_groups_reach_rf_and_bfsh_and_naming_them_needs_the_nine_muscle_set():
    aged = cn.resolve(["aged"])
    mus7 = aged.apply_muscles(default_muscle_params())
    mus9 = aged.apply_muscles(default_muscle_params("rf_bfsh"))
    np.testing.assert_array_equal(mus9[:, :14], mus7)
    assert (mus9[:, 14:] != default_muscle_params("rf_bfsh")[:, 14:]).any()  # "all" takes them
    weak_rf = cn.from_mapping({"muscles": [{"target": "RF", "F_max_factor": 0.5}]}, name="w")
    sim = Simulation(NINE, conditions=[weak_rf])
    assert sim.mus[0, 14] == sim.mus[0, 16] == 600.0 and sim.mus[0, 15] == 350.0
    with pytest.raises(ConfigError, match="RF.*gh2010"):
        Simulation("default", conditions=[weak_rf])
    assert FAST_TWITCH["RF"] == pytest.approx(0.6135)
    assert FAST_TWITCH["BFSH"] == pytest.approx(0.471)


def test_spasticity_on_rf_reaches_its_stimulation_column():
    spas = cn.from_mapping({"spasticity": [{"target": "RF", "tone": 0.2}]}, name="s")
    res = Simulation(NINE, conditions=[spas]).run(0.5, record=True)
    assert (res.column("S_RF_r") >= 0.21 - 1e-12).all()
    base = Simulation(NINE).run(0.5, record=True)
    assert base.column("S_RF_r").min() < 0.2


# ---- a 20 s walk through summary and analyze -----------------------------------------------------
@pytest.fixture(scope="module")
def walk(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("nine") / "walk"
    env = dict(os.environ, PYTHONPATH=str(REPO))
    r = subprocess.run([sys.executable, "-m", "geyer_env.cli", "simulate", "--params",
                        "gh2010-rf-bfsh", "--duration", "20", "--record-hz", "200", "--out",
                        str(out), "--quiet"], capture_output=True, text=True, env=env,
                       timeout=900)
    assert r.returncode == 0, r.stderr
    return out


def test_the_shipped_nine_muscle_set_walks_20_s_with_its_swing_knee_braked(walk: Path):
    s = json.loads((walk / "summary.json").read_text())
    assert not s["fell"] and s["time_alive_s"] == 20.0
    assert s["options"]["muscle_set"] == "rf_bfsh" and "G_RF" in s["reflex"]
    header = (walk / "timeseries.csv").open().readline().strip().split(",")
    for m in ("RF_r", "BFSH_l"):
        assert f"S_{m}" in header and f"obs_F_{m}" in header
    assert 0.9 < s["mean_speed_m_s"] < 1.8


def test_analyze_reports_every_metric_and_rf_and_bfsh_on_a_nine_muscle_walk(walk: Path):
    assert gait_main(["analyze", str(walk)]) == 0
    m = json.loads((walk / "metrics.json").read_text())
    timing = m["reference"]["stim_timing"]
    assert {"RF", "BFSH", "SOL"} <= set(timing)
    assert timing["RF"]["emg_muscle"] == "RECFEM" and "emg_muscle" not in timing["BFSH"]
    assert timing["RF"]["envelope"] == "emg_RF_norm_to_C4_peak"
    # GH10 swings the knee to 91 deg (docs/model.md); RF brakes it
    assert 50.0 < m["peaks"]["knee_peak_flexion_swing"]["value"] < 80.0
    for fig in ("stimulation.png", "muscle_forces.png"):
        assert (walk / "figures" / fig).stat().st_size > 0


def test_an_optimiser_space_may_name_the_swing_knee_gains():
    from geyer_env.optimize import space as sp

    s = sp.from_mapping({"space": {"G_RF": {"low": 1.0, "high": 3.0},
                                   "G_SOL": {"low": 1.0, "high": 1.5}}})
    assert s.names == ["G_SOL", "G_RF"]  # Table I first, then the swing-knee gains
    start = pr.load("gh2010-rf-bfsh")
    assert s.start_values(start) == {"G_SOL": 1.2, "G_RF": start.knee["G_RF"]}
    with pytest.raises(ConfigError, match="G_RF"):
        sp.from_mapping({"space": {"G_RF": {"low": 1.0, "high": 200.0}}})


def test_the_shipped_local_rf_bfsh_space_is_local_plus_the_swing_knee_gains():
    from geyer_env.optimize import space as sp

    local, rfb = sp.load("local").ranges, sp.load("local-rf-bfsh").ranges
    assert set(rfb) - set(local) == {"G_RF", "l_off_RF", "G_BFSH", "F_off_BFSH"}
    assert all(rfb[k] == local[k] for k in local)
    rfb_optimum = REPO / "experiments" / "human_gait" / "young-rfb-seed2.toml"
    for name in (rfb_optimum, "gh2010-rf-bfsh"):  # its studies' optimum and robust start
        sp.load("local-rf-bfsh").check_start(pr.load(name))


@pytest.mark.parametrize("space, extra, start", [
    ("local-knee-v", {"G_RF_knee_v": (0.0, 1.5), "G_BFSH_knee_v": (0.0, 1.0)}, "start-kvkv"),
    ("local-rf-knee-v", {"G_RF_knee_v": (0.0, 1.5), "G_BFSH": (0.0, 2.0),
                         "F_off_BFSH": (0.0, 0.3)}, "start-rfkv")])
def test_the_shipped_knee_velocity_spaces_are_local_plus_the_active_brakes(space, extra, start):
    """The spaces of the swing-knee brake studies (experiments/human_gait.md) are local plus the
    gains of the laws their start switches on, and no gain of a law it switches off; their
    studies' starts, and young-kvkv-seed3 (the braked optimum) for local-knee-v, lie inside."""
    from geyer_env.optimize import space as sp

    local, kv = sp.load("local").ranges, sp.load(space)
    assert space in sp.shipped() and all(kv.ranges[k] == local[k] for k in local)
    assert {k: (kv.ranges[k].low, kv.ranges[k].high) for k in set(kv.ranges) - set(local)} == extra
    kv.check_start(pr.load(REPO / "experiments" / "human_gait" / f"{start}.toml"))
    if space == "local-knee-v":
        kv.check_start(pr.load(REPO / "experiments" / "human_gait" / "young-kvkv-seed3.toml"))


@pytest.mark.parametrize("space, changed, start", [
    ("space-hamrect.toml", {"G_HFL": (1.0, 4.0)}, "start-hamrect.toml"),
    ("space-rf-brake-on.toml", {"G_RF_knee_v": (0.2, 1.5)}, "start-kvkv.toml")])
def test_the_issue_17_study_spaces_are_local_knee_v_with_one_range_moved(space, changed, start):
    """The spaces of young-hamrect-seedS (GH10's printed swing HFL law needs a far larger HFL
    length gain) and of the diagnostic young-rfon-seed3 (RF's brake held on) are local-knee-v
    with exactly one range moved; their studies' starts lie inside."""
    from geyer_env.optimize import space as sp

    hg = REPO / "experiments" / "human_gait"
    base, moved = sp.load("local-knee-v").ranges, sp.load(hg / space)
    assert set(moved.ranges) == set(base)
    got = {k: (r.low, r.high) for k, r in moved.ranges.items() if r != base[k]}
    assert got == changed
    moved.check_start(pr.load(hg / start))


def test_the_rectified_hfl_start_is_the_braked_seed_with_the_printed_law():
    """start-hamrect.toml is young-kvkv-seed3 with the HAM->HFL term of swing HFL rectified
    (ham_hfl_rectified) and the HFL length reflex raised by hand (G_HFL, l_off_HFL), nothing else
    changed. Its other gains do not walk with the printed law: young-kvkv-seed3 rectified as
    is falls within 5 s; the start walks 20 s at 1.3 +- 0.05 m/s."""
    hg = REPO / "experiments" / "human_gait"
    start, braked = pr.load(hg / "start-hamrect.toml"), pr.load(hg / "young-kvkv-seed3.toml")
    s, b = start.to_dict(), braked.to_dict()
    assert {k for k, v in s["reflex"].items() if v != b["reflex"][k]} == {"G_HFL", "l_off_HFL"}
    assert {k for k, v in s["options"].items() if v != b["options"][k]} == {"ham_hfl_rectified"}
    assert start.options["ham_hfl_rectified"] is True
    fell = Simulation(braked.with_values(ham_hfl_rectified=True),
                      task=Task(1.3, 5.0, objective="gait")).run(5.0)
    assert fell.fell, fell.fall_reason
    sim = Simulation(start, task=Task(1.3, 20.0, objective="gait"))
    res = sim.run(20.0, record=True, record_every=20)
    speed = summarize(res, sim.biped.body_weight)["mean_speed_m_s"]
    assert not res.fell and abs(speed - 1.3) < 0.05, (res.fall_reason, speed)


def test_the_shipped_scone_space_is_local_rf_bfsh_plus_the_scone_gains():
    from geyer_env.optimize import space as sp

    rfb, scone = sp.load("local-rf-bfsh"), sp.load("local-rf-bfsh-scone")
    assert "local-rf-bfsh-scone" in sp.shipped()
    assert set(scone.ranges) - set(rfb.ranges) == {"G_HAMRF", "l_off_HAMRF", "G_RF_stance"}
    assert all(scone.ranges[k] == rfb.ranges[k] for k in rfb.ranges)
    got = {k: (scone.ranges[k].low, scone.ranges[k].high, scone.ranges[k].log)
           for k in ("G_HAMRF", "l_off_HAMRF", "G_RF_stance")}
    assert got == {"G_HAMRF": (0.0, 8.0, False), "l_off_HAMRF": (0.6, 1.1, False),
                   "G_RF_stance": (0.0, 3.0, False)}
    assert scone.names[-3:] == ["G_HAMRF", "l_off_HAMRF", "G_RF_stance"]
    rfb_optimum = REPO / "experiments" / "human_gait" / "young-rfb-seed2.toml"
    for name in (rfb_optimum, "gh2010-rf-bfsh"):  # the gains' defaults lie inside
        scone.check_start(pr.load(name))
