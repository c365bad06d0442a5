"""MuJoCo's trimmed pipeline (geyer_env.pipeline): same gaits bit for bit, no stage timers while
stepping, disabled stages that refuse elements they would drop, and the contact as declared."""

from __future__ import annotations

import json
import re
import sys
import threading
from pathlib import Path

import mujoco
import numpy as np
import pytest

from geyer_env import paths
from geyer_env.errors import ConfigError
from geyer_env.model import CONTACT_POINTS, load_biped
from geyer_env.pipeline import (
    DISABLED_STAGES,
    check_model,
    disabled,
    no_stage_timers,
    stage_timer_installed,
)
from geyer_env.simulation import Simulation

sys.path.insert(0, str(Path(__file__).resolve().parent))
import trajectories  # noqa: E402

REF = json.loads(trajectories.FILE.read_text())
XML = paths.model_path().read_text()


@pytest.mark.parametrize("name", list(REF["cases"]))
def test_shipped_gaits_walk_bit_for_bit_as_recorded(name: str) -> None:
    """Every shipped parameter set (and the contact, time-step and condition paths) walks
    exactly as recorded by the code before the pipeline was trimmed: same hash of every
    recorded row, same end state to the last bit."""
    if mujoco.__version__ != REF["mujoco"]:
        pytest.skip(f"fingerprints recorded with mujoco {REF['mujoco']}, "
                    f"this is {mujoco.__version__}")
    want = REF["cases"][name]
    case = {k: want[k] for k in ("params", "conditions", "duration", "timestep", "contact",
                                 "seed") if k in want and want[k] is not None}
    got = trajectories.fingerprint(case)
    assert got["steps"] == want["steps"] and got["fall_reason"] == want["fall_reason"]
    q_got, q_want = (np.array([float.fromhex(v) for v in f["qpos_end"]]) for f in (got, want))
    assert got["qpos_end"] == want["qpos_end"], (
        f"{name}: end qpos differs by up to {np.max(np.abs(q_got - q_want)):.3g}")
    assert got["qvel_end"] == want["qvel_end"]
    assert got["return"] == want["return"]
    assert got["records_sha256"] == want["records_sha256"]
    assert got["load_sha256"] == want["load_sha256"]


def test_the_recorded_cases_cover_every_shipped_parameter_set() -> None:
    assert set(trajectories.shipped_sets()) <= set(REF["cases"])


# ---- stage timers ------------------------------------------------------------------------------
def test_stage_timers_are_off_while_stepping_and_restored_after() -> None:
    m = load_biped().model
    d = mujoco.MjData(m)
    assert stage_timer_installed()  # the mujoco package installs one at import
    mujoco.mj_step(m, d, nstep=10)
    timed = d.timer[mujoco.mjtTimer.mjTIMER_STEP].number
    assert timed == 10
    with no_stage_timers():
        assert not stage_timer_installed()
        with no_stage_timers():  # re-entrant
            assert not stage_timer_installed()
        assert not stage_timer_installed()
        before = d.timer[mujoco.mjtTimer.mjTIMER_POS_COLLISION].duration
        mujoco.mj_step(m, d, nstep=10)
        assert d.timer[mujoco.mjtTimer.mjTIMER_POS_COLLISION].duration == before  # no clock read
    assert stage_timer_installed()
    before = d.timer[mujoco.mjtTimer.mjTIMER_POS_COLLISION].duration
    mujoco.mj_step(m, d, nstep=10)
    assert d.timer[mujoco.mjtTimer.mjTIMER_POS_COLLISION].duration > before


def test_stage_timers_come_back_after_threads_overlap() -> None:
    inside = threading.Barrier(3, timeout=30)  # the two threads and this one
    leave_a, left_a = threading.Event(), threading.Event()

    def hold(leave: threading.Event | None, left: threading.Event | None) -> None:
        with no_stage_timers():
            inside.wait()
            if leave is not None:
                leave.wait(30)
        if left is not None:
            left.set()

    a = threading.Thread(target=hold, args=(leave_a, left_a))
    b_leave = threading.Event()
    b = threading.Thread(target=hold, args=(b_leave, None))
    a.start()
    b.start()
    inside.wait()  # both threads are inside
    assert not stage_timer_installed()
    leave_a.set()  # the first one out must not restore the timers under the other
    assert left_a.wait(30)
    assert not stage_timer_installed()
    b_leave.set()
    a.join(30)
    b.join(30)
    assert stage_timer_installed()


def test_simulation_and_env_step_without_timers_and_leave_them_installed() -> None:
    from geyer_env.env import WalkerEnv

    collision = mujoco.mjtTimer.mjTIMER_POS_COLLISION  # counts calls always, time if timed
    sim = Simulation("default")
    sim.run(0.05)
    assert sim.data.timer[collision].number >= 100
    assert sim.data.timer[collision].duration == 0.0
    env = WalkerEnv(max_episode_seconds=0.01)
    policy = env.reflex_policy()
    obs, _ = env.reset()
    for _ in range(5):
        obs, *_ = env.step(policy(obs))
    assert env.sim.data.timer[collision].number >= 5
    assert env.sim.data.timer[collision].duration == 0.0
    assert stage_timer_installed()
    mujoco.mj_step(sim.model, sim.data)  # outside, MuJoCo's own timers work as usual
    assert sim.data.timer[collision].duration > 0.0


# ---- disabled stages refuse what they would drop ----------------------------------------------
SWALLOWED = {
    # name: (edit of the MJCF text, the stage named in the error)
    "colliding geom": (lambda x: x.replace(
        '<geom name="floor" type="plane"', '<geom name="floor" contype="1" type="plane"'),
        "contype"),
    "joint limit": (lambda x: x.replace('<joint name="knee_r"/>',
                                        '<joint name="knee_r" limited="true" range="-2 0.1"/>'),
                    "limit"),
    "actuator": (lambda x: x.replace("<sensor>", '<actuator><motor joint="hip_r"/></actuator>'
                                     "<sensor>"), "actuation"),
    "joint damping": (lambda x: x.replace('<joint name="hip_l"/>',
                                          '<joint name="hip_l" damping="1"/>'), "damper"),
    "joint spring": (lambda x: x.replace('<joint name="hip_l"/>',
                                         '<joint name="hip_l" stiffness="10"/>'), "spring"),
    "friction loss": (lambda x: x.replace('<joint name="ankle_l"/>',
                                          '<joint name="ankle_l" frictionloss="0.5"/>'),
                      "frictionloss"),
    "equality": (lambda x: x.replace("<sensor>", '<equality><joint joint1="hip_r" '
                                     'joint2="hip_l"/></equality><sensor>'), "equality"),
}


@pytest.mark.parametrize("case", list(SWALLOWED))
def test_an_element_a_disabled_stage_would_drop_is_refused_at_load(case: str) -> None:
    edit, stage = SWALLOWED[case]
    xml = edit(XML)
    assert xml != XML
    mujoco.MjModel.from_xml_string(xml)  # valid MJCF: only the check refuses it
    with pytest.raises(ConfigError, match=stage) as err:
        load_biped(xml=xml)
    assert "\n" not in str(err.value)


def test_a_stage_switched_back_on_accepts_its_elements() -> None:
    xml = SWALLOWED["joint damping"][0](XML).replace('damper="disable"', "")
    m = load_biped(xml=xml).model
    assert not disabled(m, "damper") and m.dof_damping.max() == 1.0


def test_the_shipped_model_disables_exactly_the_documented_stages() -> None:
    m = load_biped().model
    for flag in DISABLED_STAGES:
        assert disabled(m, flag), flag
    assert not disabled(m, "contact") and not disabled(m, "warmstart")
    assert not disabled(m, "sensor")
    check_model(m)
    assert m.npair == 4 and not m.geom_contype.any() and not m.geom_conaffinity.any()


# ---- the contact in effect is the one declared ------------------------------------------------
def declared_pair() -> dict[str, np.ndarray]:
    tag = re.search(r'<default class="foot_floor">.*?<pair ([^>]*)/>', XML, re.S).group(1)
    attrs = dict(re.findall(r'(\w+)="([^"]*)"', tag))
    return {k: np.array([float(v) for v in attrs[k].split()]) for k in
            ("solref", "solimp", "friction")} | {"condim": np.array([int(attrs["condim"])])}


def test_the_contacts_simulated_use_the_declared_solref_friction_and_solimp() -> None:
    want = declared_pair()
    assert want["solref"].tolist() == [0.03, 1.0]
    sim = Simulation("young-1.3-thesis")
    sim.run(1.5)
    d = sim.data
    assert d.ncon >= 1  # mid-walk: a foot is on the ground
    for c in d.contact[:d.ncon]:
        names = {mujoco.mj_id2name(sim.model, mujoco.mjtObj.mjOBJ_GEOM, g) for g in c.geom}
        assert "floor" in names and names - {"floor"} <= set(CONTACT_POINTS)
        assert np.array_equal(c.solref, want["solref"])
        assert np.array_equal(c.solimp, want["solimp"])
        assert np.array_equal(c.friction, want["friction"])
        assert c.dim == want["condim"][0]
    # no geom carries a contact parameter of its own that could be mixed in
    no_comments = re.sub(r"<!--.*?-->", "", XML, flags=re.S)
    contact_class = re.search(r'<default class="contact">.*?</default>', no_comments,
                              re.S).group(0)
    assert "solref" not in contact_class and "friction" not in contact_class
    assert np.all(sim.model.geom_solref == sim.model.geom_solref[0])  # all left at the default


def test_geyer_contact_switches_mujocos_contact_off() -> None:
    sim = Simulation("gh2010", contact="geyer")
    res = sim.run(0.3, record=True, record_every=50)
    assert disabled(sim.model, "contact")
    assert sim.data.ncon == 0 and not sim.data.sensordata.any()
    fz = res.column("grf_heel_l_z_N") + res.column("grf_ball_l_z_N")
    assert fz.max() > 0.5 * sim.biped.body_weight  # the law carries the stance leg
    assert not Simulation("gh2010").model.opt.disableflags & mujoco.mjtDisableBit.mjDSBL_CONTACT


# ---- the bench's replay ------------------------------------------------------------------------
@pytest.mark.parametrize("kw", [{"params": "young-1.3-thesis"},
                                {"params": "default", "conditions": ["push", "exo-ankle"]},
                                {"params": "gh2010", "contact": "geyer"}],
                         ids=["young-1.3-thesis", "push+exo", "geyer-contact"])
def test_replaying_the_logged_forces_repeats_the_walk_bit_for_bit(kw: dict) -> None:
    """MuJoCo alone, fed each step's logged qfrc/xfrc_applied from the walk's initial state,
    walks the same states: the bench's bare step is timed on walking states."""
    from geyer_env import kernel as kn
    from geyer_env.bench import _set_state, _state, stock_model

    sim = Simulation(**kw)
    res = sim.run(0.3 if kw.get("contact") == "geyer" else 3.0, log_applied=True)
    assert res.applied.shape == (res.steps, sim.model.nv + 6 * sim.model.nbody)
    end = sim.data.qpos.copy(), sim.data.qvel.copy()
    sim.reset()
    start = _state(sim.model, sim.data)
    for m in (sim.model, stock_model(sim)):
        d = mujoco.MjData(m)
        _set_state(m, d, start)
        kn.replay_steps(kn.MJ_STEP, m._address, d._address, res.applied, d.qfrc_applied,
                        d.xfrc_applied, True)
        assert np.array_equal(d.qpos, end[0]) and np.array_equal(d.qvel, end[1])
    # a replay that drops the forces does not: the check can fail
    d = mujoco.MjData(sim.model)
    _set_state(sim.model, d, start)
    kn.replay_steps(kn.MJ_STEP, sim.model._address, d._address, np.zeros_like(res.applied),
                    d.qfrc_applied, d.xfrc_applied, True)
    assert not np.array_equal(d.qpos, end[0])


def test_the_stock_model_is_the_model_before_the_pipeline_was_trimmed() -> None:
    from geyer_env.bench import stock_model

    sim = Simulation("default")
    stock = stock_model(sim)
    assert stock.npair == 0 and not any(stock.opt.disableflags & int(b)
                                        for b in DISABLED_STAGES.values())
    spheres = [mujoco.mj_name2id(stock, mujoco.mjtObj.mjOBJ_GEOM, p) for p in CONTACT_POINTS]
    assert (stock.geom_contype[spheres] == 2).all() and (stock.geom_conaffinity[spheres] == 1).all()
    assert np.array_equal(stock.geom_solref[spheres], np.tile([0.03, 1.0], (4, 1)))


def test_a_model_changed_at_run_time_is_refused_before_it_walks() -> None:
    from geyer_env.pipeline import enable

    sim = Simulation("default")
    sim.model.dof_damping[3] = 2.0  # a joint damper, but the damper stage is disabled
    with pytest.raises(ConfigError, match="damper"):
        sim.run(0.01)
    enable(sim.model, "damper")
    res = sim.run(0.01)
    assert res.steps == 20
