"""The env's RL modes: ``frame_skip`` and ``action_mode`` ("muscles", "residual", "exo"), each
checked by Gymnasium's checker, against the fast path, and in an async vector env."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import geyer_env  # noqa: F401  (registers the env)
from geyer_env.env import ACTION_MODES, WalkerEnv
from geyer_env.errors import ConfigError
from geyer_env.simulation import Simulation

MODES = {"muscles": {}, "residual": {}, "exo": {"conditions": ["exo-ankle"]}}


@pytest.mark.parametrize("mode", list(ACTION_MODES))
@pytest.mark.parametrize("frame_skip", [1, 10])
def test_gymnasium_env_checker_passes_in_every_mode(mode: str, frame_skip: int) -> None:
    env = WalkerEnv(max_episode_seconds=0.2, action_mode=mode, frame_skip=frame_skip,
                    **MODES[mode])
    check_env(env, skip_render_check=True)
    assert env.metadata["render_fps"] == pytest.approx(2000.0 / frame_skip)


def test_residual_mode_with_zero_action_is_the_reflex_walk_bit_for_bit() -> None:
    env = WalkerEnv(max_episode_seconds=1.0, action_mode="residual")
    sim = Simulation("default", task=env.task)
    res = sim.run(1.0, record=True)
    obs, _ = env.reset()
    zero = np.zeros(14)
    rows = []
    total = 0.0
    done = False
    while not done:
        rows.append(obs)
        obs, r, term, trunc, info = env.step(zero)
        total += r
        done = term or trunc
    assert trunc and not term and len(rows) == res.steps
    obs_cols = [i for i, c in enumerate(res.columns) if c.startswith("obs_")]
    assert np.array_equal(np.array(rows), res.records[:, obs_cols])
    assert total == res.episode_return


def test_residual_mode_adds_to_the_reflexes_and_clips() -> None:
    env = WalkerEnv(max_episode_seconds=0.1, action_mode="residual")
    ref = WalkerEnv(max_episode_seconds=0.1, action_mode="residual")
    env.reset()
    ref.reset()
    push = np.zeros(14)
    push[1] = 0.3   # TA_r up
    push[3] = -2.0  # VAS_r beyond the range: clipped to the floor
    *_, info = env.step(push)
    *_, base = ref.step(np.zeros(14))
    assert info["stimulation"][1] == pytest.approx(min(1.0, base["stimulation"][1] + 0.3))
    assert info["stimulation"][3] == 0.01
    assert np.array_equal(np.delete(info["stimulation"], [1, 3]),
                          np.delete(base["stimulation"], [1, 3]))


def test_exo_mode_applies_the_commanded_torque_within_the_declared_peak() -> None:
    env = WalkerEnv(max_episode_seconds=0.5, action_mode="exo", conditions=["exo-ankle"],
                    frame_skip=10)
    assert env.action_space.shape == (2,)  # both ankles
    assert env.action_space.low.tolist() == [0.0, 0.0]
    assert env.action_space.high.tolist() == [30.0, 30.0]  # exo-ankle's peak_torque_Nm
    env.reset()
    *_, info = env.step(np.array([12.5, 0.0]))
    assert info["device_torque_Nm"][0] == 12.5 and info["device_torque_Nm"][3] == 0.0
    *_, info = env.step(np.array([99.0, -5.0]))  # outside: clipped to [0, peak]
    assert info["device_torque_Nm"][0] == 30.0 and info["device_torque_Nm"][3] == 0.0
    # the profile is off: a zero command gives zero torque all episode long
    env.reset()
    done = False
    while not done:
        *_, term, trunc, info = env.step(np.zeros(2))
        assert not info["device_torque_Nm"].any()
        done = term or trunc


def test_exo_mode_needs_a_device_condition() -> None:
    with pytest.raises(ConfigError, match="exo"):
        WalkerEnv(action_mode="exo")
    with pytest.raises(ConfigError, match="action_mode"):
        WalkerEnv(action_mode="torques")
    with pytest.raises(ConfigError, match="frame_skip"):
        WalkerEnv(frame_skip=0)


def test_frame_skip_holds_the_action_and_sums_the_reward() -> None:
    """One step with frame_skip=10 is ten steps of frame_skip=1 with the same action."""
    a = np.full(14, 0.2)
    fine = WalkerEnv(max_episode_seconds=0.2)
    coarse = WalkerEnv(max_episode_seconds=0.2, frame_skip=10)
    fine.reset()
    coarse.reset()
    for _ in range(3):
        rewards = []
        for _ in range(10):
            obs_f, r, *_ = fine.step(a)
            rewards.append(r)
        obs_c, r_c, *_, info = coarse.step(a)
        assert np.array_equal(obs_f, obs_c)
        assert r_c == pytest.approx(sum(rewards), rel=1e-12, abs=1e-15)
    assert info["time"] == pytest.approx(30 * 0.0005)


def test_frame_skip_truncates_at_the_episode_length() -> None:
    env = WalkerEnv(max_episode_seconds=0.1, frame_skip=30, action_mode="residual")
    env.reset()
    n = 0
    trunc = False
    while not trunc:
        *_, term, trunc, info = env.step(np.zeros(14))
        assert not term
        n += 1
    assert n == 7 and info["time"] == pytest.approx(0.1)  # 200 physics steps, last one short


def test_async_vector_env_steps_every_mode() -> None:
    for mode, kw in MODES.items():
        envs = gym.make_vec("geyer_env/Walker-v0", num_envs=2, vectorization_mode="async",
                            max_episode_seconds=0.05, frame_skip=5, action_mode=mode, **kw)
        try:
            obs, _ = envs.reset(seed=1)
            assert obs.shape == (2, 62)
            for _ in range(3):
                obs, rew, term, trunc, _ = envs.step(envs.action_space.sample() * 0
                                                     + (0.05 if mode == "muscles" else 0.0))
            assert np.all(np.isfinite(obs)) and rew.shape == (2,)
        finally:
            envs.close()
