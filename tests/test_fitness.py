"""The fitness' optional gait measures (geyer_env.fitness): the knee-limit moment, the
vertical ground reaction force above a threshold and the head acceleration, and the activation
efforts, scored on real walks of the real model."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import optuna
import pytest

from geyer_env.cutoffs import Cutoffs
from geyer_env.errors import ConfigError
from geyer_env.fitness import Task, head_acceleration
from geyer_env.simulation import Simulation

REPO = Path(__file__).resolve().parent.parent
DUR = 2.0


def cli(*args: str, cwd: Path) -> subprocess.CompletedProcess:
    env = dict(os.environ, PYTHONPATH=str(REPO))
    return subprocess.run([sys.executable, "-m", "geyer_env.cli", *args], capture_output=True,
                          text=True, cwd=cwd, env=env, timeout=300)


@pytest.fixture(scope="module")
def walks():
    """young-1.3-thesis for 2 s scored without and with the gait measures (same motion)."""
    off = Simulation("young-1.3-thesis", task=Task(duration=DUR))
    on = Simulation("young-1.3-thesis",
                    task=Task(duration=DUR, w_limit=2.0, w_grf=3.0, grf_max=1.2))
    return off, off.run(DUR, record=True), on, on.run(DUR, record=True)


def test_gait_penalty_of_each_step_is_the_knee_limit_moment_and_grf_excess(walks):
    _, _, sim, res = walks
    bw = sim.biped.body_weight
    lam = 0.5 * (np.abs(res.column("tau_limit_knee_r_Nm"))
                 + np.abs(res.column("tau_limit_knee_l_Nm"))) / bw
    fz = {s: res.column(f"grf_heel_{s}_z_N") + res.column(f"grf_ball_{s}_z_N") for s in "rl"}
    gam = 0.5 * sum(np.clip(fz[s] / bw - 1.2, 0.0, None) for s in "rl")
    scale = 100.0 * sim.dt / DUR
    expected = scale * (2.0 * lam + 3.0 * gam)
    got = res.column("penalty_gait")
    assert got == pytest.approx(expected, rel=1e-12, abs=1e-15)
    # both measures act in this walk (the knee reaches its soft limit at the end of swing,
    # heel strike loads a foot with more than 1.2 body weights) and vanish between
    assert (lam > 0).any() and (gam > 0).any() and (got == 0).any()
    # reward = alive - speed - effort - gait, every step
    assert res.column("reward") == pytest.approx(
        res.column("reward_alive") - res.column("penalty_speed") - res.column("penalty_effort")
        - got, rel=1e-12, abs=1e-15)


def test_gait_measures_score_the_walk_without_changing_it(walks):
    _, off, _, on = walks
    q = [i for i, c in enumerate(off.columns) if c.startswith("qpos_")]
    assert np.array_equal(off.records[:, q], on.records[:, q])
    assert not off.column("penalty_gait").any()
    penalty = on.column("penalty_gait").sum()
    assert penalty > 0.1
    assert on.episode_return == pytest.approx(off.episode_return - penalty, abs=1e-9)


@pytest.mark.parametrize("field, value", [("w_limit", -1.0), ("w_grf", float("nan")),
                                          ("grf_max", 0.0), ("w_limit", 1e3),
                                          ("w_head", -0.5), ("head_height", 0.9)])
def test_out_of_range_gait_measure_weights_are_refused_by_name(field, value):
    with pytest.raises(ConfigError, match=rf"{field} = .* outside its allowed range \["):
        Task(**{field: value})


def test_simulate_records_its_gait_measures_in_the_summary(tmp_path):
    r = cli("simulate", "--params", "young-1.3-thesis", "--duration", "1", "--limit-penalty", "2",
            "--grf-penalty", "1", "--grf-max", "1.3", "--out", "walk", "--quiet", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    s = json.loads((tmp_path / "walk" / "summary.json").read_text())
    assert s["gait_measures"] == {"w_limit": 2.0, "w_grf": 1.0, "grf_max_bw": 1.3,
                                  "w_head": 0.0, "head_height_m": 0.65, "w_ankle_limit": 0.0,
                                  "w_activation": 0.0}
    r = cli("simulate", "--params", "young-1.3-thesis", "--duration", "1", "--grf-max", "0.1",
            "--out", "bad", "--quiet", cwd=tmp_path)
    assert r.returncode != 0 and "grf_max" in r.stderr and "[0.5, 10]" in r.stderr


def test_a_study_scores_trials_with_its_gait_measures_and_keeps_them(tmp_path):
    args = ["optimize", "--study", "gm", "--sampler", "random", "--trials", "1",
            "--target-speed", "1.3", "--duration", "1", "--params", "young-1.3-thesis", "--quiet"]
    r = cli(*args, "--limit-penalty", "2", "--grf-penalty", "1", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    storage = f"sqlite:///{tmp_path / 'runs' / 'studies' / 'gm.db'}"
    study = optuna.load_study(study_name="gm", storage=storage)
    assert (study.user_attrs["w_limit"], study.user_attrs["w_grf"],
            study.user_attrs["grf_max_bw"]) == (2.0, 1.0, 1.5)
    task = Task(target_speed=1.3, duration=1.0, w_limit=2.0, w_grf=1.0)
    ref = Simulation("young-1.3-thesis", task=task, cutoffs=Cutoffs()).run(1.0)
    plain = Simulation("young-1.3-thesis", task=Task(target_speed=1.3, duration=1.0),
                       cutoffs=Cutoffs()).run(1.0)
    assert study.trials[0].value == ref.episode_return < plain.episode_return
    # resuming with another weight would mix incomparable values: refused, nothing lost
    r = cli(*args[:6], "2", *args[7:], "--limit-penalty", "1", "--grf-penalty", "1",
            cwd=tmp_path)
    assert r.returncode == 2 and "--limit-penalty" in r.stderr
    assert len(optuna.load_study(study_name="gm", storage=storage).trials) == 1


def test_exported_set_names_the_fitness_it_was_found_with(tmp_path):
    r = cli("optimize", "--study", "ex", "--sampler", "random", "--trials", "1",
            "--target-speed", "1.3", "--duration", "1", "--params", "young-1.3-thesis", "--quiet",
            "--effort", "umberger", "--limit-penalty", "2", "--condition", "aged",
            "--seed", "7", "--export", "best.toml", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    text = (tmp_path / "best.toml").read_text()
    assert ("# fitness: objective thesis, effort umberger, gait measures w_limit 2 "
            "w_ankle_limit 0 w_grf 0\n# grf_max 1.5 BW w_head 0 head_height 0.65 m "
            "w_activation 0; conditions [aged], seed 7") in text


# ---- head stability (Veerkamp et al. 2021) ------------------------------------------------------

def test_head_point_kinematics_of_a_rigid_trunk():
    """Pure rotation about a fixed hip: centripetal h w^2 towards the hip, tangential h alpha."""
    ax, az = head_acceleration(0.0, 0.0, 0.0, 2.0, 0.0, 0.5)  # upright, spinning at 2 rad/s
    assert (ax, az) == pytest.approx((0.0, -2.0))
    ax, az = head_acceleration(0.3, -0.1, 0.0, 0.0, 4.0, 0.5)  # angular acceleration only
    assert (ax, az) == pytest.approx((0.3 + 2.0, -0.1))
    th = 0.4  # leaning forward: tangential direction (cos, -sin), centripetal -(sin, cos)
    ax, az = head_acceleration(0.0, 0.0, th, 1.0, 1.0, 1.0)
    assert (ax, az) == pytest.approx((np.cos(th) - np.sin(th), -np.sin(th) - np.cos(th)))


@pytest.fixture(scope="module")
def head_walks():
    """young-1.3-thesis for 2 s, plain and with a head penalty at a 0.7 m head."""
    off = Simulation("young-1.3-thesis", task=Task(duration=DUR, head_height=0.7))
    on = Simulation("young-1.3-thesis", task=Task(duration=DUR, w_head=1.5, head_height=0.7))
    return off.run(DUR, record=True), on, on.run(DUR, record=True)


def test_recorded_head_acceleration_is_the_derivative_of_the_head_velocity(head_walks):
    """The recorded |a_head| at step k is the acceleration that took the state from step k-1
    to k (MuJoCo's Euler step: v_k = v_(k-1) + dt qacc): it must equal the finite difference of
    the head point's velocity computed from the recorded hip and trunk velocities."""
    res, sim, _ = head_walks
    h, dt = 0.7, sim.dt
    theta = res.column("obs_theta")
    dth = res.column("obs_dtheta")
    vx = res.column("hip_vx_m_s") + h * dth * np.cos(theta)
    vz = res.column("hip_vz_m_s") - h * dth * np.sin(theta)
    # hip acceleration, trunk angular acceleration: exactly the velocity change of the step
    for col, v in (("hip_ax_m_s2", res.column("hip_vx_m_s")), ("hip_az_m_s2",
                   res.column("hip_vz_m_s")), ("trunk_ddtheta_rad_s2", dth)):
        assert res.column(col)[1:] == pytest.approx(np.diff(v) / dt, rel=1e-6, abs=1e-6)
    fd = np.hypot(np.diff(vx), np.diff(vz)) / dt
    got = res.column("head_acc_m_s2")[1:]
    # the finite difference uses the trunk angle of one end of the step: O(dt) apart
    assert np.median(np.abs(got - fd)) < 1e-3 * np.median(got)
    # walking shakes the head: of the order of 1-10 m/s^2 on average, spikes at heel strike
    assert 0.5 < got.mean() < 20.0 and got.max() > 3 * got.mean()


def test_head_penalty_is_the_head_acceleration_in_g(head_walks):
    off, sim, on = head_walks
    q = [i for i, c in enumerate(off.columns) if c.startswith("qpos_")]
    assert np.array_equal(off.records[:, q], on.records[:, q])  # scoring only
    scale = 100.0 * sim.dt / DUR
    expected = scale * 1.5 * on.column("head_acc_m_s2") / 9.81
    assert on.column("penalty_gait") == pytest.approx(expected, rel=1e-12, abs=1e-15)
    assert on.episode_return == pytest.approx(
        off.episode_return - on.column("penalty_gait").sum(), abs=1e-9)


@pytest.mark.parametrize("effort, p", [("activation2", 2), ("activation3", 3)])
def test_activation_effort_is_the_mean_power_of_the_activations(effort, p):
    sim = Simulation("young-1.3-thesis", task=Task(duration=1.0, effort=effort))
    res = sim.run(1.0, record=True)
    act = np.stack([res.column(c) for c in res.columns if c.startswith("A_")], axis=1)
    assert act.shape[1] == 14
    expected = 100.0 * sim.dt / 1.0 * 0.2 * (act ** p).mean(axis=1)
    assert res.column("penalty_effort") == pytest.approx(expected, rel=1e-12, abs=1e-15)
    assert (expected > 0).all()


def test_head_measure_and_activation_effort_from_the_command_line(tmp_path):
    r = cli("simulate", "--params", "young-1.3-thesis", "--duration", "0.5", "--head-penalty", "2",
            "--head-height", "0.6", "--effort", "activation2", "--out", "walk", "--quiet",
            cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    s = json.loads((tmp_path / "walk" / "summary.json").read_text())
    assert s["gait_measures"]["w_head"] == 2.0 and s["gait_measures"]["head_height_m"] == 0.6
    assert s["effort"] == "activation2"
    r = cli("simulate", "--params", "young-1.3-thesis", "--duration", "0.5", "--head-height", "0.9",
            "--out", "bad", "--quiet", cwd=tmp_path)
    assert r.returncode != 0 and "head_height" in r.stderr and "[0, 0.8]" in r.stderr
