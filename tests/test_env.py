"""Tests of the Gymnasium environment ``geyer_env/Walker-v0`` (geyer_env.env.WalkerEnv).

Every test simulates at most 1 s of model time (2000 env steps at the default 0.5 ms step).
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import geyer_env
from geyer_env import observation as ob
from geyer_env.controllers.reflex import ReflexPolicy
from geyer_env.env import WalkerEnv
from geyer_env.errors import ConfigError
from geyer_env.fitness import Task
from geyer_env.simulation import Simulation

ENV_ID = "geyer_env/Walker-v0"
EPISODE_S = 1.0
DT = 0.0005
EPISODE_STEPS = 2000
MUSCLES_OFF = np.full(14, 0.01)


def run_episode(env: gym.Env, policy, max_steps: int = EPISODE_STEPS) -> dict:
    """Drive ``env`` from reset with ``policy(obs) -> action``; collect everything per step.

    ``obs`` holds the observation seen *before* each step (the one the policy acted on).
    """
    obs, _ = env.reset()
    out = {"obs": [], "stim": [], "rewards": [], "infos": [], "terminated": [],
           "truncated": []}
    for _ in range(max_steps):
        out["obs"].append(obs)
        obs, reward, terminated, truncated, info = env.step(policy(obs))
        out["stim"].append(info["stimulation"])
        out["rewards"].append(reward)
        out["infos"].append(info)
        out["terminated"].append(terminated)
        out["truncated"].append(truncated)
        if terminated or truncated:
            break
    out["obs"] = np.array(out["obs"])
    out["stim"] = np.array(out["stim"])
    ret = 0.0
    for r in out["rewards"]:  # in order, like the kernel's running sum
        ret += r
    out["return"] = ret
    return out


@pytest.fixture(scope="module")
def reflex_episode() -> dict:
    """One 1 s episode of the registered env driven by its own reflex policy."""
    env = gym.make(ENV_ID, max_episode_seconds=EPISODE_S)
    try:
        return run_episode(env, env.unwrapped.reflex_policy())
    finally:
        env.close()


@pytest.fixture(scope="module")
def fast_path_result():
    """The same 1 s run on the compiled fast path, recorded every step."""
    return Simulation("default", task=Task(duration=EPISODE_S)).run(EPISODE_S, record=True)


@pytest.fixture(scope="module")
def muscles_off_episode() -> dict:
    """All stimulations at their minimum 0.01: the biped cannot hold itself up."""
    env = WalkerEnv(max_episode_seconds=EPISODE_S)
    try:
        return run_episode(env, lambda _obs: MUSCLES_OFF.copy())
    finally:
        env.close()


@pytest.fixture
def env():
    e = WalkerEnv(max_episode_seconds=EPISODE_S)
    yield e
    e.close()


# ---- 1. registration and spaces ----------------------------------------------------------------

def test_import_registers_walker_v0_and_make_builds_a_walker_env():
    assert ENV_ID in gym.registry
    e = gym.make(ENV_ID)
    try:
        assert isinstance(e.unwrapped, WalkerEnv)
        assert geyer_env.env.WalkerEnv is WalkerEnv
    finally:
        e.close()


def test_action_space_is_14_stimulations_in_0p01_to_1_and_observation_has_62_entries():
    e = gym.make(ENV_ID)
    try:
        a = e.action_space
        assert isinstance(a, gym.spaces.Box)
        assert a.shape == (14,)
        np.testing.assert_array_equal(a.low, np.full(14, 0.01))
        np.testing.assert_array_equal(a.high, np.ones(14))
        o = e.observation_space
        assert isinstance(o, gym.spaces.Box)
        assert o.shape == (62,) == (ob.SIZE,)
        obs, info = e.reset()
        assert obs.shape == (62,)
        assert o.contains(obs)
        assert isinstance(info, dict)
        assert e.unwrapped.dt == pytest.approx(DT)
    finally:
        e.close()


# ---- 2. gymnasium's env checker ----------------------------------------------------------------

# gymnasium's style advice on the space bounds (not errors): the stimulation range [0.01, 1] and
# the unbounded sensor values are part of the model.
@pytest.mark.filterwarnings("ignore:.*symmetric and normalized space:UserWarning")
@pytest.mark.filterwarnings("ignore:.*Box observation space m:UserWarning")
def test_gymnasium_env_checker_passes():
    e = WalkerEnv(max_episode_seconds=0.05)
    try:
        check_env(e, skip_render_check=True)
    finally:
        e.close()


# ---- 3. rendering ------------------------------------------------------------------------------

def test_rgb_array_render_returns_a_640x480_frame_showing_the_biped_and_the_floor():
    e = gym.make(ENV_ID, render_mode="rgb_array")
    try:
        e.reset()
        for _ in range(5):
            e.step(MUSCLES_OFF.copy())
        frame = e.render()
    finally:
        e.close()
    assert isinstance(frame, np.ndarray)
    assert frame.shape == (480, 640, 3)
    assert frame.dtype == np.uint8
    assert frame.std() > 10.0
    n_colours = len(np.unique(frame.reshape(-1, 3), axis=0))
    assert n_colours >= 50
    # the floor (lower part) looks different from the sky at the top of the frame
    assert abs(frame[-40:].astype(float).mean() - frame[:40].astype(float).mean()) > 10.0
    # the tracked biped sits in the middle third: its red right leg is there and nowhere else
    px = frame.astype(int)
    red = (px[..., 0] > px[..., 1] + 60) & (px[..., 0] > px[..., 2] + 60)
    third = 640 // 3
    assert red[:, third:2 * third].sum() > 200
    assert red[:, :third].sum() + red[:, 2 * third:].sum() < 0.1 * red.sum()


def test_render_without_render_mode_returns_none(env):
    env.reset()
    assert env.render() is None


# ---- 4. bit-exact reproduction of the fast path ------------------------------------------------

def test_fast_path_walks_the_full_second_without_falling(fast_path_result):
    assert not fast_path_result.fell
    assert fast_path_result.steps == EPISODE_STEPS
    assert fast_path_result.records.shape[0] == EPISODE_STEPS


def test_reflex_policy_env_observations_equal_fast_path_records_exactly(
        reflex_episode, fast_path_result):
    rec = fast_path_result.records
    assert reflex_episode["obs"].shape == (EPISODE_STEPS, 62)
    assert fast_path_result.columns[1:63] == [f"obs_{n}" for n in ob.names()]
    assert np.array_equal(reflex_episode["obs"], rec[:, 1:63])


def test_reflex_policy_env_stimulations_equal_fast_path_records_exactly(
        reflex_episode, fast_path_result):
    cols = [i for i, c in enumerate(fast_path_result.columns) if c.startswith("S_")]
    assert len(cols) == 14
    recorded = fast_path_result.records[:, cols]
    assert reflex_episode["stim"].shape == (EPISODE_STEPS, 14)
    assert np.array_equal(reflex_episode["stim"], recorded)
    # the reflexes are doing something: not all muscles at the floor value
    assert recorded.max() > 0.1


def test_reflex_policy_episode_return_equals_fast_path_episode_return_exactly(
        reflex_episode, fast_path_result):
    assert reflex_episode["return"] == fast_path_result.episode_return
    per_step = fast_path_result.column("reward")
    assert np.array_equal(np.array(reflex_episode["rewards"]), per_step)


def test_episode_truncates_exactly_at_step_2000_without_terminating(reflex_episode):
    terminated = reflex_episode["terminated"]
    truncated = reflex_episode["truncated"]
    assert len(truncated) == EPISODE_STEPS
    assert not any(terminated)
    assert not any(truncated[:-1])
    assert truncated[-1] is True
    last = reflex_episode["infos"][-1]
    assert last["fall_reason"] == ""
    assert last["time"] == pytest.approx(EPISODE_S)


def test_reflex_policy_is_a_fresh_reflex_policy_with_the_env_time_step():
    e = WalkerEnv()
    try:
        p1, p2 = e.reflex_policy(), e.reflex_policy()
        assert isinstance(p1, ReflexPolicy)
        assert p1 is not p2
        assert p1.dt == e.dt
        assert p1.step_index == 0
    finally:
        e.close()


# ---- 5. the return is the fitness --------------------------------------------------------------

def test_reward_terms_in_info_sum_to_the_reward_every_step(reflex_episode, muscles_off_episode):
    for episode in (reflex_episode, muscles_off_episode):
        for reward, info in zip(episode["rewards"], episode["infos"], strict=True):
            assert isinstance(reward, float)
            combined = info["reward_alive"] - info["penalty_speed"] - info["penalty_effort"]
            assert abs(reward - combined) <= 1e-12
            assert info["reward_alive"] == pytest.approx(100.0 * DT / EPISODE_S)
            assert info["penalty_speed"] >= 0.0
            assert info["penalty_effort"] >= 0.0


def test_reflex_episode_return_is_a_fitness_below_the_best_of_100(reflex_episode):
    assert 0.0 < reflex_episode["return"] < 100.0


def test_muscles_off_biped_collapses_before_one_second_with_a_fall_reason(muscles_off_episode):
    n = len(muscles_off_episode["rewards"])
    assert n < EPISODE_STEPS
    assert muscles_off_episode["terminated"][-1] is True
    assert muscles_off_episode["truncated"][-1] is False
    assert not any(muscles_off_episode["terminated"][:-1])
    reason = muscles_off_episode["infos"][-1]["fall_reason"]
    assert isinstance(reason, str) and reason != ""
    assert all(info["fall_reason"] == "" for info in muscles_off_episode["infos"][:-1])


def test_falling_episode_earns_less_return_than_the_walking_reflex_episode(
        reflex_episode, muscles_off_episode):
    assert muscles_off_episode["return"] < reflex_episode["return"]


# ---- 6. bad input ------------------------------------------------------------------------------

def test_step_with_wrong_action_shape_raises_config_error_naming_the_shape(env):
    env.reset()
    with pytest.raises(ConfigError, match=r"\(14,\)") as exc:
        env.step(np.full(13, 0.5))
    assert "(13,)" in str(exc.value)


def test_step_with_nan_action_raises_config_error_naming_the_allowed_range(env):
    env.reset()
    action = np.full(14, 0.5)
    action[3] = np.nan
    with pytest.raises(ConfigError, match=r"\[0\.01, 1\]"):
        env.step(action)


def test_config_error_is_a_value_error():
    assert issubclass(ConfigError, ValueError)


@pytest.mark.parametrize(
    ("kwargs", "mentions"),
    [
        ({"render_mode": "human"}, "render_mode"),
        ({"target_speed": -1.0}, "target_speed"),
        ({"max_episode_seconds": 0.0}, "max_episode_seconds"),
    ],
    ids=["render_mode_human", "negative_target_speed", "zero_episode_length"],
)
def test_invalid_constructor_arguments_raise_config_error(kwargs, mentions):
    with pytest.raises(ConfigError, match=mentions):
        WalkerEnv(**kwargs)


# ---- 7. clipping -------------------------------------------------------------------------------

def test_out_of_range_actions_are_clipped_to_the_stimulation_range(env):
    env.reset()
    _, _, _, _, info = env.step(np.full(14, 5.0))
    np.testing.assert_array_equal(info["stimulation"], np.ones(14))
    _, _, _, _, info = env.step(np.full(14, -1.0))
    np.testing.assert_array_equal(info["stimulation"], np.full(14, 0.01))
    mixed = np.array([5.0, -1.0, 0.5, 0.01, 1.0, 0.0, 0.3] * 2)
    _, _, _, _, info = env.step(mixed)
    np.testing.assert_array_equal(info["stimulation"], np.clip(mixed, 0.01, 1.0))


# ---- 8. determinism ----------------------------------------------------------------------------

def test_reset_twice_gives_the_same_initial_observation(env):
    obs1, info1 = env.reset()
    obs2, info2 = env.reset(seed=123)
    assert np.array_equal(obs1, obs2)
    assert np.all(np.isfinite(obs1))
    assert info1["hip_height"] == info2["hip_height"]


def test_reset_after_a_partial_episode_restarts_identically(env):
    n = 200
    first = run_episode(env, env.reflex_policy(), max_steps=n)
    assert len(first["rewards"]) == n
    obs_reset, _ = env.reset()
    assert np.array_equal(obs_reset, first["obs"][0])
    second = run_episode(env, env.reflex_policy(), max_steps=n)
    assert np.array_equal(second["obs"], first["obs"])
    assert np.array_equal(second["stim"], first["stim"])
    assert second["rewards"] == first["rewards"]
    # the partial episode really moved the biped away from its initial state
    assert not np.array_equal(first["obs"][-1], first["obs"][0])
