"""Early cut-offs (thesis 3.2.2): each rule on constructed signals, and on real walks."""

from __future__ import annotations

import math

import numpy as np
import pytest

from geyer_env import cutoffs as co
from geyer_env import observation as ob
from geyer_env.fitness import Task
from geyer_env.simulation import Simulation

QADR = np.array([3, 4, 5, 6, 7, 8])  # hinge qpos addresses: ankle, knee, hip per leg


def kp(**kw) -> np.ndarray:
    return co.Cutoffs(**kw).vector(target_speed=1.3)


def step(state, t, theta=0.1, hip_x=None, hip_z=0.95, contact=(1.0, 1.0), foot=(0.0, 0.0),
         params=None):
    obs = np.zeros(ob.SIZE)
    obs[ob.THETA] = theta
    qpos = np.zeros(9)
    for leg in range(2):  # put the foot pitch into the ankle: theta + hinges = foot
        qpos[QADR[3 * leg]] = foot[leg] - theta
    hip_x = 1.3 * t if hip_x is None else hip_x
    return co.check(obs, qpos, hip_x, hip_z, np.array(contact, float), t,
                    kp() if params is None else params, state, QADR)


def test_normal_walking_signals_pass_every_rule() -> None:
    s = co.new_state()
    assert all(step(s, k * 0.001) == 0 for k in range(200))


def test_posture_rule_on_trunk_and_hip_height() -> None:
    assert step(co.new_state(), 0.0, theta=math.radians(36)) == 1
    assert step(co.new_state(), 0.0, theta=math.radians(-16)) == 1
    assert step(co.new_state(), 0.0, hip_z=0.79) == 1
    assert step(co.new_state(), 0.0, theta=math.radians(34), hip_z=0.81) == 0


def test_hip_window_is_target_speed_times_time_plus_minus_0_3_m() -> None:
    s = co.new_state()
    assert step(s, 0.0, hip_x=0.0) == 0           # the window starts at the hip's position
    assert step(s, 2.0, hip_x=2.6 + 0.29) == 0
    assert step(s, 2.0, hip_x=2.6 + 0.31) == 2
    s = co.new_state()
    step(s, 0.0, hip_x=0.0)
    assert step(s, 1.0, hip_x=1.3 - 0.31) == 2


def test_touchdown_angle_checked_only_after_a_real_swing() -> None:
    s = co.new_state()
    step(s, 0.0, contact=(1, 1))
    step(s, 0.10, contact=(0, 1), foot=(0.9, 0.0))           # lift-off at 0.10 s
    # flicker: back on the ground after 10 ms toe-first, not a touchdown
    assert step(s, 0.11, contact=(1, 1), foot=(0.9, 0.0)) == 0
    step(s, 0.12, contact=(0, 1), foot=(0.9, 0.0))
    # a real touchdown toe-first (20 deg toe-down > 15) after 0.3 s of swing
    assert step(s, 0.42, contact=(1, 1), foot=(math.radians(20), 0.0)) == 3
    s = co.new_state()
    step(s, 0.0, contact=(1, 1))
    step(s, 0.10, contact=(0, 1), foot=(math.radians(60), 0.0))
    for k in range(1, 40):
        assert step(s, 0.10 + k * 0.01, contact=(0, 1), foot=(0.5, 0.0)) == 0
    assert step(s, 0.5, contact=(1, 1), foot=(math.radians(-20), 0.0)) == 0  # heel strike


def test_liftoff_angle_judged_once_the_swing_lasts_50_ms() -> None:
    s = co.new_state()
    step(s, 0.0, contact=(1, 1))
    flat = math.radians(2)  # lifting the foot flat (< 10 deg toe-down) is abnormal
    assert step(s, 0.100, contact=(0, 1), foot=(flat, 0.0)) == 0
    assert step(s, 0.149, contact=(0, 1), foot=(0.3, 0.0)) == 0
    assert step(s, 0.150, contact=(0, 1), foot=(0.3, 0.0)) == 4


def test_disabled_cutoffs_never_fire() -> None:
    off = co.OFF.vector(1.3)
    assert step(co.new_state(), 0.0, theta=2.0, hip_z=0.1, params=off) == 0


@pytest.fixture(scope="module")
def uncut():
    sim = Simulation("gh2010", task=Task(target_speed=1.3, duration=10.0))
    return sim.run(10.0, record=True)


def test_gh2010_at_1_3_is_cut_by_the_hip_window_when_it_leaves_it(uncut) -> None:
    """gh2010 walks at ~1.37 m/s: it leaves the 1.3 m/s +- 0.3 m window, exactly then."""
    x = uncut.column("hip_x_m")
    t = uncut.column("time")
    out = np.flatnonzero(np.abs(x - (x[0] + 1.3 * t)) > 0.3)
    assert len(out), "expected the uncut walk to leave the window"
    cut = Simulation("gh2010", task=Task(target_speed=1.3, duration=10.0),
                     cutoffs=co.Cutoffs()).run(10.0)
    assert cut.cut_off and not cut.fell and cut.fall_reason == "cutoff_hip_window"
    assert cut.steps == out[0]
    # the reward up to the cut is the same as the uncut run's over those steps
    assert cut.episode_return == pytest.approx(uncut.column("reward")[:out[0]].sum(), rel=1e-12)


def test_gh2010_passes_the_other_rules_at_its_own_speed(uncut) -> None:
    # at the target speed it actually walks, no rule fires in 10 s
    v = (uncut.column("hip_x_m")[-1] - uncut.column("hip_x_m")[0]) / 10.0
    res = Simulation("gh2010", task=Task(target_speed=v, duration=10.0),
                     cutoffs=co.Cutoffs(hip_window_m=1.0)).run(10.0)
    assert not res.fell and not res.cut_off and res.time_alive == pytest.approx(10.0)


def test_behind_best_rule_compares_whole_seconds() -> None:
    sim = Simulation("gh2010", task=Task(duration=5.0), cutoffs=co.Cutoffs(hip_window_m=5.0))
    free = sim.run(5.0)
    assert len(free.return_trace) == 5
    better = [r + 10.0 for r in free.return_trace]
    res = sim.run(5.0, best_trace=better)
    assert res.fall_reason == "cutoff_behind_best" and res.time_alive == pytest.approx(1.0)
    res = sim.run(5.0, best_trace=[r + 4.0 for r in free.return_trace])  # within the margin
    assert not res.cut_off


def test_env_with_cutoffs_terminates_like_the_fast_path() -> None:
    from geyer_env.env import WalkerEnv

    env = WalkerEnv(params="gh2010", max_episode_seconds=10.0, cutoffs=co.Cutoffs())
    policy = env.reflex_policy()
    obs, _ = env.reset()
    total, steps, info, term = 0.0, 0, {}, False
    while not term:
        obs, r, term, trunc, info = env.step(policy(obs))
        total += r
        steps += 1
        assert not trunc
    fast = Simulation("gh2010", task=Task(duration=10.0), cutoffs=co.Cutoffs()).run(10.0)
    assert info["fall_reason"] == fast.fall_reason == "cutoff_hip_window"
    assert steps == fast.steps and total == fast.episode_return
