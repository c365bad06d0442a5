"""The feet's MuJoCo contact models (parameter option ``foot_contact``; geyer_env.contact):
the MJCF's point spheres and the heel/forefoot pads whose force rises from zero with
penetration, measured on real MuJoCo (a sphere dropped with the pad's pair parameters, the
walking biped)."""

from __future__ import annotations

import re

import mujoco
import numpy as np
import pytest

from geyer_env import paths
from geyer_env.contact import FOOT_CONTACTS, SOLE_RADIUS
from geyer_env.controllers import params as pr
from geyer_env.errors import ConfigError
from geyer_env.model import CONTACT_POINTS, initial_state, load_biped
from geyer_env.simulation import Simulation
from geyer_env.summary import heel_strikes


def test_the_point_model_is_the_mjcf_s_own_contact():
    xml = re.sub(r"<!--.*?-->", "", paths.model_path().read_text(), flags=re.S)
    pair = re.search(r'<default class="foot_floor">\s*<pair ([^>]*)/>', xml).group(1)
    attrs = dict(re.findall(r'(\w+)="([^"]*)"', pair))
    point = FOOT_CONTACTS["point"]
    assert [float(x) for x in attrs["solref"].split()] == list(point.solref)
    assert [float(x) for x in attrs["solimp"].split()] == list(point.solimp)
    m = load_biped().model
    for p in CONTACT_POINTS:
        g = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, p)
        assert m.geom_size[g, 0] == point.heel_radius == point.ball_radius == SOLE_RADIUS


def test_pads_have_a_heel_and_forefoot_size_and_keep_the_sole():
    point, pad = load_biped(), load_biped(foot_contact="pad")
    dp, dq = mujoco.MjData(point.model), mujoco.MjData(pad.model)
    for b, d in ((point, dp), (pad, dq)):
        initial_state(b, d)
    fc = FOOT_CONTACTS["pad"]
    for p in CONTACT_POINTS:
        gp = mujoco.mj_name2id(point.model, mujoco.mjtObj.mjOBJ_GEOM, p)
        gq = mujoco.mj_name2id(pad.model, mujoco.mjtObj.mjOBJ_GEOM, p)
        r = pad.model.geom_size[gq, 0]
        assert r == (fc.heel_radius if p.startswith("heel") else fc.ball_radius)
        assert 0.015 <= r <= 0.035  # a heel's and a forefoot's size (SCONE: 3 cm, 2 cm)
        # in the foot's frame the lowest point of each sphere is the point model's
        lo_p = point.model.geom_pos[gp, 2] - point.model.geom_size[gp, 0]
        lo_q = pad.model.geom_pos[gq, 2] - r
        assert lo_q == pytest.approx(lo_p, abs=1e-12)
    for m in (pad.model,):
        for i in range(m.npair):
            assert list(m.pair_solimp[i]) == pytest.approx(list(fc.solimp))
            assert list(m.pair_solref[i]) == pytest.approx(list(fc.solref))
    # the initial state stands the lowest left sphere exactly on the floor, either way
    for b, d in ((point, dp), (pad, dq)):
        bottoms = [d.geom_xpos[g, 2] - b.model.geom_size[g, 0] for g in
                   (mujoco.mj_name2id(b.model, mujoco.mjtObj.mjOBJ_GEOM, n)
                    for n in ("heel_l", "ball_l"))]
        assert min(bottoms) == pytest.approx(0.0, abs=1e-12)


def _drop(name: str, v0: float = -0.4, mass: float = 10.0, seconds: float = 0.4):
    """A sphere of the heel's size and the model's pair parameters dropped onto the floor at
    ``v0`` [m/s] from just touching; returns (penetration [m], normal force [N]) per step."""
    fc = FOOT_CONTACTS[name]
    r = fc.heel_radius
    xml = f"""<mujoco><option timestep="0.0005"/>
      <worldbody><geom name="floor" type="plane" size="1 1 0.1"/>
        <body name="b" pos="0 0 {r}"><joint type="slide" axis="0 0 1"/>
          <geom name="s" type="sphere" size="{r}" mass="{mass}"/></body></worldbody>
      <contact><pair geom1="floor" geom2="s" condim="3" friction="0.9 0.9 0.005 0.0001 0.0001"
        solref="{fc.solref[0]} {fc.solref[1]}"
        solimp="{' '.join(str(x) for x in fc.solimp)}"/></contact>
      <sensor><contact geom1="floor" geom2="s" data="force" reduce="netforce"/></sensor>
    </mujoco>"""
    m = mujoco.MjModel.from_xml_string(xml)
    d = mujoco.MjData(m)
    d.qvel[0] = v0
    mujoco.mj_forward(m, d)
    pen, force = [], []
    for _ in range(int(round(seconds / m.opt.timestep))):
        mujoco.mj_step(m, d)
        pen.append(-d.qpos[0])  # the centre starts at z = r: penetration = -displacement
        force.append(d.sensordata[2])
    return np.array(pen), np.array(force)


def test_the_pad_force_rises_from_zero_with_penetration():
    pen, f = _drop("pad")
    weight = 10.0 * 9.81
    first = int(np.flatnonzero(f > 0.0)[0])
    assert f[first] < 0.05 * weight  # no jump at the first instant of touch (measured 2.6 %)
    # the force grows step by step with the penetration up to its peak (Hunt-Crossley-like)
    peak = int(np.argmax(f))
    assert peak > first + 10
    assert np.all(np.diff(f[first:peak + 1]) > 0.0)
    assert np.all(np.diff(pen[first:peak + 1]) > 0.0)
    assert np.interp(0.001, pen[first:peak + 1], f[first:peak + 1]) < 0.25 * f[peak]
    # the point model meets the same touchdown with its full damping at once: its peak is the
    # first instant of touch
    _, fp = _drop("point")
    first_p = int(np.flatnonzero(fp > 0.0)[0])
    assert int(np.argmax(fp)) == first_p
    assert fp[first_p] > 2.0 * weight and f[first] < 0.02 * fp[first_p]  # 3.6 weights
    # and both come to rest carrying the weight
    assert f[-1] == pytest.approx(weight, rel=0.01) and fp[-1] == pytest.approx(weight, rel=0.01)


def test_table1_walks_on_pads_calibrated_to_the_point_model_s_deflection():
    sim = Simulation(pr.load("default").with_values(foot_contact="pad"))
    res = sim.run(14.0, record=True, record_every=10)
    assert not res.fell
    bw = sim.biped.body_weight
    right = heel_strikes(res.load_full, sim.dt, bw)[0]
    strides = np.diff(right[3:]) * sim.dt
    assert len(strides) >= 5 and strides.std() / strides.mean() < 0.02  # periodic at 0.5 ms
    m, d = sim.model, mujoco.MjData(sim.model)
    gids = {p: mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, p) for p in CONTACT_POINTS}
    qcols = [i for i, n in enumerate(res.columns) if n.startswith("qpos_")]
    pens = []
    for i in np.flatnonzero(res.column("time") > 4.0):
        for pts, other in ((("heel_r", "ball_r"), ("heel_l", "ball_l")),
                           (("heel_l", "ball_l"), ("heel_r", "ball_r"))):
            if min(res.column(f"grf_{p}_z_N")[i] for p in pts) > 50 and \
                    sum(res.column(f"grf_{p}_z_N")[i] for p in other) < 1.0:
                d.qpos[:] = res.records[i, qcols]
                mujoco.mj_kinematics(m, d)
                pens += [m.geom_size[gids[p], 0] - d.geom_xpos[gids[p], 2] for p in pts]
    mean_mm = 1000 * float(np.mean(pens))
    print(f"\npad: mean single-support penetration {mean_mm:.2f} mm over {len(pens)} samples")
    assert len(pens) > 200 and 4.0 < mean_mm < 7.0  # the point model's band (GH10: 5.0 mm)
    # at each touchdown the foot's load starts near zero (the point model: ~0.2 BW at once)
    first = [res.load_full[k + 1, 0] for k in right[3:]]
    point = Simulation("default").run(8.0, record=True, record_every=10)
    right_p = heel_strikes(point.load_full, sim.dt, bw)[0]
    first_p = [point.load_full[k + 1, 0] for k in right_p[3:]]
    assert max(first) < 0.05 and min(first_p) > 0.1


def test_the_option_comes_from_a_parameter_file_and_is_checked(tmp_path):
    f = tmp_path / "pad.toml"
    f.write_text(pr.load("default").with_values(foot_contact="pad").to_toml("pad test"))
    sim = Simulation(str(f))
    g = mujoco.mj_name2id(sim.model, mujoco.mjtObj.mjOBJ_GEOM, "heel_r")
    assert sim.model.geom_size[g, 0] == FOOT_CONTACTS["pad"].heel_radius
    with pytest.raises(ConfigError, match="foot_contact"):
        pr.load("default").with_values(foot_contact="cushion")
    with pytest.raises(ConfigError, match="contact 'geyer' takes the point contact"):
        Simulation(str(f), contact="geyer")
    with pytest.raises(ConfigError, match="foot_contact = 'soft' is not one of: point, pad"):
        load_biped(foot_contact="soft")
