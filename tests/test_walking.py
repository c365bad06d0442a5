"""Walking with the reflex controller: gait, contact calibration, and the UNCONFIRMED options.

The option tests pin the findings recorded in docs/model.md: with Table I values the model walks
only with the chosen readings (unrectified swing HFL length terms, the robust trailing-leg rule,
the '+' k_lean sign), and the alternatives make it fall.
"""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from geyer_env.controllers import params as pr
from geyer_env.model import I_SITE
from geyer_env.simulation import Simulation
from geyer_env.summary import heel_strikes, summarize

K_Y_GH10 = 78480.0  # N/m per contact point, GH10 (BW / 0.01 m)


@pytest.fixture(scope="module")
def walk():
    sim = Simulation("gh2010")
    res = sim.run(10.0, record=True, record_every=10)
    return sim, res


def test_gh2010_walks_10s_with_alternating_steps(walk) -> None:
    sim, res = walk
    assert not res.fell
    right, left = heel_strikes(res.load_full, sim.dt, sim.biped.body_weight)
    assert len(right) >= 7 and len(left) >= 7
    both = sorted([(k, "r") for k in right] + [(k, "l") for k in left])
    sides = [s for _, s in both]
    assert all(a != b for a, b in zip(sides[:-1], sides[1:], strict=True))  # alternating


def test_stride_is_periodic(walk) -> None:
    sim, res = walk
    right = heel_strikes(res.load_full, sim.dt, sim.biped.body_weight)[0]
    strides = np.diff(right[3:]) * sim.dt
    assert strides.std() / strides.mean() < 0.02  # steady after the start transient


def test_contact_penetration_in_single_support_is_calibrated_to_gh10(walk) -> None:
    """Flat foot, single support while walking: GH10's point springs sink ~5 mm on average."""
    sim, res = walk
    m, idx = sim.model, sim.biped.index
    d = mujoco.MjData(m)
    qcols = [i for i, n in enumerate(res.columns) if n.startswith("qpos_")]
    t = res.column("time")
    pens = []
    for i in np.flatnonzero(t > 4.0):
        for leg, pts in enumerate((("heel_r", "ball_r"), ("heel_l", "ball_l"))):
            other = (("heel_l", "ball_l"), ("heel_r", "ball_r"))[leg]
            fz = [res.column(f"grf_{p}_z_N")[i] for p in pts]
            if min(fz) > 50 and sum(res.column(f"grf_{p}_z_N")[i] for p in other) < 1.0:
                d.qpos[:] = res.records[i, qcols]
                mujoco.mj_kinematics(m, d)
                for k in range(2):
                    z = d.site_xpos[idx[I_SITE + 2 * leg + k], 2]
                    pens.append(sim.biped.contact_radius - z)
    assert len(pens) > 200
    mean_mm = 1000 * float(np.mean(pens))
    # GH10: one foot flat on two points carrying ~BW: BW / (2 k_y) = 5.0 mm
    gh10_mm = 1000 * sim.biped.body_weight / (2 * K_Y_GH10)
    assert gh10_mm == pytest.approx(5.0, abs=0.01)
    print(f"\nmean single-support penetration {mean_mm:.2f} mm over {len(pens)} samples "
          f"(GH10 {gh10_mm:.2f} mm)")
    assert 4.0 < mean_mm < 7.0, f"mean single-support penetration {mean_mm:.2f} mm"


def test_summary_reports_gait_quality_fields(walk) -> None:
    sim, res = walk
    s = summarize(res, sim.biped.body_weight)
    assert s["steady_state"] and s["steady_strides"] >= 3
    assert 1.0 < s["peak_grf_vertical_BW"] < 6.0
    assert 0.0 < s["mean_trunk_pitch_deg"] < 15.0
    load = res.load_full[int(s["steady_window_s"][0] / sim.dt):]
    assert s["peak_grf_vertical_BW"] == pytest.approx(load.max(), rel=1e-9)


@pytest.mark.parametrize("option, value", [
    ("hfl_length_rectified", True),
    ("trailing_leg_rule", "touchdown_order"),
    ("k_lean_sign", -1),
])
def test_rejected_readings_of_unconfirmed_points_fall(option: str, value) -> None:
    p = pr.load("gh2010").with_values(**{option: value})
    res = Simulation(p).run(6.0)
    assert res.fell, f"{option}={value} was expected to fall with Table I values"


@pytest.mark.parametrize("option, value", [
    ("ta_length_rectified", False),
    ("load_filter_ms", 20.0),
    ("s0_bal_in_gate", True),
    ("initial_trunk_pitch_deg", 6.0),
])
def test_neutral_alternatives_still_walk(option: str, value) -> None:
    p = pr.load("gh2010").with_values(**{option: value})
    res = Simulation(p).run(6.0)
    assert not res.fell, f"{option}={value} fell: {res.fall_reason}"


def test_a_diverging_simulation_ends_as_a_fall_with_its_reason() -> None:
    sim = Simulation("default")
    sim.mus[0, :] = 1e15  # absurd F_max: torques blow the integration up at once
    res = sim.run(1.0, record=True)
    assert res.fell and res.fall_reason == "non_finite_state"
    assert res.steps < 10
    assert np.all(np.isfinite(res.records))


def test_young_1_3_walks_at_its_target_speed() -> None:
    """The shipped re-tuned set (experiments/young_1_3.md): 1.3 +- 0.05 m/s, no fall."""
    sim = Simulation("young-1.3-thesis")
    res = sim.run(15.0, record=True, record_every=20)
    s = summarize(res, sim.biped.body_weight)
    assert not s["fell"] and s["steady_state"]
    assert s["mean_speed_m_s"] == pytest.approx(1.3, abs=0.05)


@pytest.mark.slow
def test_young_1_3_walks_60s_at_1_3() -> None:
    sim = Simulation("young-1.3-thesis")
    res = sim.run(60.0, record=True, record_every=20)
    s = summarize(res, sim.biped.body_weight)
    assert not s["fell"] and s["time_alive_s"] == pytest.approx(60.0)
    assert s["mean_speed_m_s"] == pytest.approx(1.3, abs=0.05)


@pytest.mark.parametrize("name, speed, conditions",
                         [("aged-1.0", 1.0, ["aged"]), ("aged-1.3", 1.3, ["aged"]),
                          ("aged-1.0-thesis", 1.0, ["aged"]), ("aged-1.3-thesis", 1.3, ["aged"]),
                          ("young-1.3-metabolic", 1.3, []),
                          ("aged-1.0-metabolic", 1.0, ["aged"]),
                          ("aged-1.3-metabolic", 1.3, ["aged"])])
def test_aged_sets_walk_at_their_speed_under_the_aged_condition(name: str, speed: float,
                                                                 conditions: list[str]) -> None:
    """experiments/aged_sets.md, aged_fitness.md: re-adapted reflexes walk with the aged
    muscles (and the metabolic variant's young set with healthy ones)."""
    sim = Simulation(name, conditions=conditions)
    res = sim.run(15.0, record=True, record_every=20)
    s = summarize(res, sim.biped.body_weight)
    assert not s["fell"] and s["steady_state"]
    assert s["mean_speed_m_s"] == pytest.approx(speed, abs=0.05)
