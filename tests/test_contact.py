"""Geyer's own contact law (contact="geyer"): the point law, stick/slip, and a converged walk."""

from __future__ import annotations

import numpy as np
import pytest

from geyer_env.contact import (
    C_KX,
    C_KY,
    C_MU_SLIDE,
    GEYER_MAX_DT,
    contact_vector,
    point_force,
    update_mode,
)
from geyer_env.errors import ConfigError
from geyer_env.simulation import Simulation
from geyer_env.summary import summarize

BW = 80 * 9.81
CP = contact_vector("geyer", BW)


def test_gh10_contact_parameters() -> None:
    assert CP[C_KY] == pytest.approx(78480.0)   # BW / 10 mm
    assert CP[C_KX] == pytest.approx(7848.0)    # BW / 100 mm


def test_static_normal_force_is_a_linear_spring() -> None:
    # a point 5 mm deep at rest carries half the body weight: k_y * 5 mm
    fx, fz = point_force(-0.005, 0.0, 0.0, 0.0, 0.0, 0.0, CP)
    assert fz == pytest.approx(BW / 2) and fx == 0.0
    assert point_force(0.001, 0.0, 0.0, 0.0, 0.0, 0.0, CP) == (0.0, 0.0)  # above the ground


def test_normal_damping_scales_with_penetration_rate() -> None:
    f_rest = point_force(-0.005, 0.0, 0.0, 0.0, 0.0, 0.0, CP)[1]
    # sinking at v_y,max (0.03 m/s) doubles the force; leaving at v_y,max cancels it
    assert point_force(-0.005, -0.03, 0.0, 0.0, 0.0, 0.0, CP)[1] == pytest.approx(2 * f_rest)
    assert point_force(-0.005, 0.03, 0.0, 0.0, 0.0, 0.0, CP)[1] == 0.0
    assert point_force(-0.005, 0.06, 0.0, 0.0, 0.0, 0.0, CP)[1] == 0.0  # never pulls


def test_sliding_friction_opposes_motion() -> None:
    fx, fz = point_force(-0.005, 0.0, 0.0, 0.5, 0.0, 0.0, CP)
    assert fx == pytest.approx(-CP[C_MU_SLIDE] * fz)
    fx, fz = point_force(-0.005, 0.0, 0.0, -0.5, 0.0, 0.0, CP)
    assert fx == pytest.approx(CP[C_MU_SLIDE] * fz)


def test_stick_slip_transitions() -> None:
    state = np.zeros((4, 2))
    # sliding fast: stays sliding
    update_mode(-100.0, 400.0, 1.0, 0.5, state, 0, CP)
    assert state[0, 0] == 0.0
    # slow enough (< v_limit = 0.01 m/s): sticks, anchored where it is
    update_mode(-100.0, 400.0, 1.23, 0.005, state, 0, CP)
    assert state[0, 0] == 1.0 and state[0, 1] == 1.23
    # stuck: the spring pulls back to the anchor
    fx, fz = point_force(-0.005, 0.0, 1.24, 0.0, state[0, 0], state[0, 1], CP)
    assert fx == pytest.approx(-CP[C_KX] * 0.01)
    # tangential force beyond mu_stick * F_z: slips
    update_mode(0.95 * 400.0, 400.0, 1.24, 0.0, state, 0, CP)
    assert state[0, 0] == 0.0
    # lift-off resets to sliding for the next touchdown
    state[1] = (1.0, 2.0)
    update_mode(0.0, 0.0, 2.0, 0.0, state, 1, CP)
    assert state[1, 0] == 0.0


def test_geyer_contact_needs_a_small_step() -> None:
    with pytest.raises(ConfigError, match="too large for contact 'geyer'"):
        Simulation("gh2010", contact="geyer", timestep=5e-4)
    with pytest.raises(ConfigError, match="contact"):
        Simulation("gh2010", contact="rubber")
    assert Simulation("gh2010", contact="geyer").dt == GEYER_MAX_DT


def test_gh2010_walks_on_geyers_contact() -> None:
    """Table I on Geyer's own contact at 0.02 ms: GH10's cadence, speed near 1.3 m/s."""
    sim = Simulation("gh2010", contact="geyer")
    res = sim.run(8.0, record=True, record_every=100)
    s = summarize(res, sim.biped.body_weight)
    assert not s["fell"] and s["steady_state"]
    assert 1.15 < s["mean_speed_m_s"] < 1.35        # measured 1.235 m/s
    assert 95 < s["cadence_steps_per_min"] < 108    # GH10: 51 strides/min
    # MuJoCo's sphere contacts are off: all ground force comes from the law
    assert sim.model.geom_contype.max() == 0 or (sim.model.geom_contype == 2).sum() == 0


def test_env_with_geyer_contact_reproduces_the_fast_path() -> None:
    from geyer_env.env import WalkerEnv
    from geyer_env.fitness import Task

    env = WalkerEnv(max_episode_seconds=0.2, contact="geyer")
    policy = env.reflex_policy()
    obs, _ = env.reset()
    seen, total = [obs], 0.0
    done = False
    while not done:
        obs, r, term, trunc, _ = env.step(policy(obs))
        total += r
        seen.append(obs)
        done = term or trunc
    res = Simulation("default", task=Task(duration=0.2), contact="geyer").run(0.2, record=True)
    assert np.array_equal(np.array(seen[:-1]), res.records[:, 1:63])
    assert total == res.episode_return
