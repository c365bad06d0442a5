"""Metabolic energy models (Umberger 2003, Wang 2012): values by hand, and on a real walk."""

from __future__ import annotations

import math

import numpy as np
import pytest

from geyer_env import kernel as kn
from geyer_env.fitness import Task
from geyer_env.metabolics import (
    BASAL_UMBERGER,
    BASAL_WANG,
    FAST_TWITCH,
    M_MASS,
    MET_NONE,
    MET_UMBERGER,
    MET_WANG,
    muscle_rates,
    muscle_table,
)
from geyer_env.muscles import P_LOPT, SOL, VAS, default_muscle_params
from geyer_env.simulation import Simulation
from geyer_env.summary import summarize

MUS = default_muscle_params()
TABLE = muscle_table(MUS)


def test_muscle_mass_from_fmax_and_optimal_length() -> None:
    # SOL: 1059.7 kg/m^3 * 4000 N / 0.25 MPa * 0.04 m = 0.678 kg
    assert TABLE[M_MASS, SOL] == pytest.approx(1059.7 * 4000 / 0.25e6 * 0.04)
    assert TABLE[M_MASS, VAS] == pytest.approx(1059.7 * 6000 / 0.25e6 * 0.08)


def test_resting_muscle_costs_the_umberger_floor_and_almost_nothing_in_wang() -> None:
    l_opt = MUS[P_LOPT, SOL]
    u, w = muscle_rates(0.0, 0.0, l_opt, 0.0, 0.0, MUS, TABLE, SOL)
    assert u == pytest.approx(TABLE[M_MASS, SOL] * 1.0)  # h_AM + h_SL >= 1 W/kg
    assert w == pytest.approx(0.0, abs=1e-12)


def test_isometric_full_activation_by_hand() -> None:
    i = SOL
    l_opt = MUS[P_LOPT, i]
    f_max = 4000.0
    m = TABLE[M_MASS, i]
    u, w = muscle_rates(1.0, 1.0, l_opt, 0.0, f_max, MUS, TABLE, i)
    # Umberger: u = 1 recruits with f_ST' = f_ST sin(pi/2)/(f_ST + f_FT) = f_ST
    ft = FAST_TWITCH["SOL"]
    assert u == pytest.approx(m * 1.5 * (25 + 128 * ft))
    # Wang: activation + maintenance at l = l_opt (g = 1), no work, no shortening heat
    lam = 1 - ft
    assert w == pytest.approx(m * (40 * lam + 133 * (1 - lam)) + m * (74 * lam + 111 * (1 - lam)))


def test_shortening_costs_more_than_isometric_and_does_work() -> None:
    i = VAS
    l_opt = MUS[P_LOPT, i]
    iso = muscle_rates(0.5, 0.5, l_opt, 0.0, 1000.0, MUS, TABLE, i)
    short = muscle_rates(0.5, 0.5, l_opt, -0.3, 1000.0, MUS, TABLE, i)
    assert short[0] > iso[0] and short[1] > iso[1]
    # the Wang work term alone: F_CE * 0.3 m/s, F_CE = F_MTU here (f_L = 1, no PE/BE)
    assert short[1] - iso[1] >= 0.3 * 1000.0 * (1 + 0.25) - 1e-9


@pytest.mark.parametrize("state", [(0.3, 0.6, 0.9, -0.2, 900.0), (0.9, 0.2, 1.2, 0.1, 2500.0)])
def test_asking_for_one_rate_gives_it_unchanged_and_the_other_nan(state) -> None:
    u, a, l_rel, v_rel, f = state
    i = VAS
    args = (u, a, l_rel * MUS[P_LOPT, i], v_rel * MUS[P_LOPT, i], f, MUS, TABLE, i)
    both = muscle_rates(*args)
    umb = muscle_rates(*args, MET_UMBERGER)
    wang = muscle_rates(*args, MET_WANG)
    assert umb[0] == both[0] and math.isnan(umb[1])  # bit for bit, not approximately
    assert wang[1] == both[1] and math.isnan(wang[0])
    assert all(math.isnan(x) for x in muscle_rates(*args, MET_NONE))


def test_the_kernel_computes_the_rates_on_recorded_rows_and_for_the_effort_term() -> None:
    """Unrecorded steps skip the rates unless the effort scores one; the motion, the return and
    the recorded rates do not depend on which steps are recorded."""
    task = Task(duration=1.0, effort="umberger")
    every = Simulation("gh2010", task=task).run(1.0, record=True)
    sparse = Simulation("gh2010", task=task).run(1.0, record=True, record_every=7)
    bare = Simulation("gh2010", task=task).run(1.0)
    assert every.episode_return == sparse.episode_return == bare.episode_return
    # the last, unrecorded step: only the scored rate was computed
    sim = Simulation("gh2010", task=task)
    sim.run(0.5)
    assert np.isfinite(sim.aux[kn.A_MET_UMB]) and math.isnan(sim.aux[kn.A_MET_WANG])
    sim = Simulation("gh2010", task=Task(duration=1.0))
    sim.run(0.5)
    assert math.isnan(sim.aux[kn.A_MET_UMB]) and math.isnan(sim.aux[kn.A_MET_WANG])
    for name in ("metabolic_umberger_W", "metabolic_wang_W", "obs_theta"):
        assert np.isfinite(every.column(name)).all()
        assert (every.column(name)[::7] == sparse.column(name)).all()


def test_effort_term_selects_the_metabolic_model() -> None:
    with pytest.raises(ValueError, match="effort"):
        Task(effort="calories")
    a = Simulation("gh2010", task=Task(duration=1.0)).run(1.0, record=True)
    b = Simulation("gh2010", task=Task(duration=1.0, effort="umberger")).run(1.0, record=True)
    assert a.records[:, a.columns.index("time")].tolist() == b.column("time").tolist()
    # same motion (the effort only scores it), different penalty
    assert (a.column("obs_theta") == b.column("obs_theta")).all()
    mass = 80.0
    expected = b.column("metabolic_umberger_W") / (mass * 9.81 * 1.3)
    assert b.column("effort").tolist() == pytest.approx(a.column("effort").tolist())
    pen = b.column("penalty_effort") / (100 * 0.0005 / 1.0 * 0.2)
    assert pen.tolist() == pytest.approx(expected.tolist(), rel=1e-9)


def test_walking_cost_of_transport_is_in_the_human_range() -> None:
    """Gross metabolic cost of walking ~1.3 m/s is about 3-4 J/(kg m) in adults."""
    sim = Simulation("gh2010")
    res = sim.run(12.0, record=True, record_every=10)
    s = summarize(res, sim.biped.body_weight)
    for model, basal in (("umberger", BASAL_UMBERGER), ("wang", BASAL_WANG)):
        cot = s[f"cost_of_transport_{model}_J_per_kg_m"]
        power = s[f"metabolic_power_{model}_W"]
        assert 2.0 < cot < 6.0, f"{model}: {cot:.2f} J/(kg m)"
        assert power > basal * 80.0  # walking costs more than resting
        assert cot == pytest.approx(power / (80.0 * s["mean_speed_m_s"]))
