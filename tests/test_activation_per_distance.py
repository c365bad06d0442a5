"""Activation charged per distance (``activation_per = "distance"``, the objective
gait-self-selected-per-distance): the mean cubed activation paid once at the episode's end as
100 (t/T) w_activation v_ref A / d, from the real walk's recorded activations; every other term
and the motion as in gait-self-selected; the same return from Simulation and the env; recorded
in summary.json and a study, and a study refuses to resume under the other charge; bad values
refused in one line."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import optuna
import pytest

from geyer_env.cutoffs import Cutoffs
from geyer_env.env import WalkerEnv
from geyer_env.errors import ConfigError
from geyer_env.fitness import Task, load_objective
from geyer_env.optimize import study as st
from geyer_env.simulation import Simulation

PD = "gait-self-selected-per-distance"
SS = "gait-self-selected"
SET = "young-1.3-thesis"
DUR = 2.0
REPO = Path(__file__).resolve().parents[1]
MUSCLES = ("SOL", "TA", "GAS", "VAS", "HAM", "GLU", "HFL")


@pytest.fixture(scope="module")
def walks():
    out = {}
    for name in (PD, SS):
        sim = Simulation(SET, task=Task(duration=DUR, objective=name))
        out[name] = (sim, sim.run(DUR, record=True))
    return out


def test_the_shipped_objective_is_gait_self_selected_with_activation_per_distance():
    pd, sources = load_objective(PD)
    ss, _ = load_objective(SS)
    assert pd["activation_per"] == "distance" and ss["activation_per"] == "time"
    assert {k: v for k, v in pd.items() if k not in ("activation_per", "v_ref")} == \
        {k: v for k, v in ss.items() if k not in ("activation_per", "v_ref")}
    assert pd["v_ref"] == 1.37 and "Table I" in sources["v_ref"]
    assert load_objective("gait")[0]["activation_per"] == "time"
    assert load_objective("thesis")[0]["activation_per"] == "time"


def test_the_activation_is_paid_per_distance_from_the_recorded_activations(walks):
    sim, res = walks[PD]
    task, dt = sim.task, sim.dt
    assert res.steps == round(DUR / dt) and not res.fall_reason
    acts = np.stack([res.column(f"A_{m}_{s}") for s in "rl" for m in MUSCLES])
    integral = np.sum(np.mean(acts ** 3, axis=0)) * dt          # A [s]
    distance = np.sum(res.column("hip_vx_m_s")) * dt             # d [m]
    t = res.steps * dt
    expect = 100.0 * t / task.duration * task.w_activation * task.v_ref * integral / distance
    assert res.terms["activation"] == pytest.approx(expect, rel=1e-9)
    assert res.self_selected["activation_integral_s"] == pytest.approx(integral, rel=1e-9)
    assert res.self_selected["activation_per_distance_s_per_m"] == pytest.approx(
        integral / distance, rel=1e-9)
    assert res.terms["alive"] - sum(v for k, v in res.terms.items() if k != "alive") == \
        pytest.approx(res.episode_return, abs=1e-9)
    assert res.return_trace[-1] == res.episode_return


def test_it_is_the_per_time_charge_times_v_ref_over_the_mean_speed(walks):
    """The controller does not see the objective: the same motion, every other term the same,
    and the activation term scaled by v_ref / v_mean (here the walk is slower than v_ref, so
    it pays more per metre than per second)."""
    (sim, pd), (_, ss) = walks[PD], walks[SS]
    motion = [i for i, c in enumerate(pd.columns) if not c.startswith(("penalty", "reward"))]
    assert len(motion) > 200 and np.array_equal(pd.records[:, motion], ss.records[:, motion])
    for k in pd.terms:
        if k != "activation":
            assert pd.terms[k] == ss.terms[k], k
    v = ss.self_selected["mean_speed_m_s"]
    assert abs(v - sim.task.v_ref) > 0.05
    assert pd.terms["activation"] == pytest.approx(ss.terms["activation"] * sim.task.v_ref / v,
                                                   rel=1e-9)
    assert pd.episode_return == pytest.approx(
        ss.episode_return - (pd.terms["activation"] - ss.terms["activation"]), abs=1e-9)


def test_the_env_gives_the_simulations_return_exactly():
    dur = 1.0
    res = Simulation(SET, task=Task(duration=dur, objective=PD), cutoffs=Cutoffs()).run(dur)
    env = WalkerEnv(SET, max_episode_seconds=dur, objective=PD, action_mode="residual",
                    cutoffs=Cutoffs())
    env.reset(seed=0)
    total, done, zero = 0.0, False, np.zeros(env.action_space.shape)
    while not done:
        _, r, term, trunc, info = env.step(zero)
        total += r
        done = term or trunc
    assert total == res.episode_return
    assert info["fitness_terms"] == res.terms
    # the last step pays the cost per distance (effort) and the activation per distance (gait)
    assert info["penalty_effort"] == res.terms["effort"]
    assert info["penalty_gait"] > res.terms["activation"] > 0.0


def test_summary_and_study_record_it_and_a_study_refuses_the_other_charge(tmp_path: Path):
    r = subprocess.run([sys.executable, "-m", "geyer_env.cli", "simulate", "--params", SET,
                        "--duration", "0.5", "--objective", PD, "--out", str(tmp_path / "walk"),
                        ], capture_output=True, text=True, cwd=REPO, timeout=600)
    assert r.returncode == 0, r.stderr
    s = json.loads((tmp_path / "walk" / "summary.json").read_text())
    assert s["activation_per"] == "distance" and s["v_ref_m_s"] == 1.37
    assert s["self_selected"]["activation_integral_s"] > 0.0
    # a real study: the record, then a resume under the per-time charge is refused
    storage = f"sqlite:///{tmp_path / 'pd.db'}"
    r = subprocess.run([sys.executable, "-m", "geyer_env.cli", "optimize", "--study", "pd",
                        "--storage", storage, "--sampler", "random", "--trials", "2",
                        "--duration", "0.3", "--objective", PD, "--params", SET, "--seed", "1",
                        "--quiet"], capture_output=True, text=True, cwd=REPO, timeout=600)
    assert r.returncode == 0, r.stderr
    study = optuna.load_study(study_name="pd", storage=storage)
    assert study.user_attrs["activation_per"] == "distance"
    assert study.user_attrs["v_ref_m_s"] == 1.37
    start = st.pr.load(SET)
    space = st.spc.load("local")
    st._check_resume(study, start, Task(duration=0.3, objective=PD), space)  # the same: fine
    with pytest.raises(ConfigError, match="activation_per 'distance'"):
        st._check_resume(study, start, Task(duration=0.3, objective=PD, activation_per="time"),
                         space)
    with pytest.raises(ConfigError, match="v_ref"):
        st._check_resume(study, start, Task(duration=0.3, objective=PD, v_ref=1.0), space)
    assert len(study.trials) == 2  # nothing lost


@pytest.mark.parametrize("line, match", [
    ('activation_per = "weekly"', r"objective.activation_per = 'weekly' is not one of: time, "
                                  "distance"),
    ("v_ref = 9.0", r"objective.v_ref = 9 m/s is outside its allowed range \[0.1, 3\] m/s"),
])
def test_bad_values_in_an_objective_file_are_refused_in_one_line(tmp_path: Path, line, match):
    text = (REPO / "controllers" / "objectives" / f"{PD}.toml").read_text()
    key = line.split(" = ")[0]
    bad = "\n".join(line if ln.startswith(f"{key} = ") else ln for ln in text.splitlines())
    f = tmp_path / "bad.toml"
    f.write_text(bad)
    with pytest.raises(ConfigError, match=match) as e:
        load_objective(str(f))
    assert "\n" not in str(e.value)


def test_per_distance_in_target_mode_is_refused():
    with pytest.raises(ConfigError, match="needs speed_mode = 'self_selected'"):
        Task(objective="gait", activation_per="distance")


def test_the_young_sensitivity_set_walks_60s_at_its_documented_speed():
    """experiments/self_selected/young-ss-pd.toml (the young self-selected optimum with the
    activation charged per distance; docs/optimisation.md): its header names the objective and
    the study; over 60 s it walks without falling at 0.93 m/s, as documented (no faster than
    the per-second objective's young optimum, 0.92)."""
    f = REPO / "experiments" / "self_selected" / "young-ss-pd.toml"
    head = f.read_text().split("[reflex]")[0]
    assert "objective gait-self-selected-per-distance" in head
    assert "Best trial of study 'young-ss-pd' (the best that walks 60 s" in head
    assert "stopped by the rule" in head and "NOT a model set" in head
    sim = Simulation(str(f), task=Task(duration=60.0, objective=PD))
    res = sim.run(60.0)
    assert not res.fall_reason and res.steps * sim.dt == pytest.approx(60.0)
    assert res.self_selected["mean_speed_m_s"] == pytest.approx(0.93, abs=0.02)


def _check_derived_sensitivity_set(name: str, start: str, conditions: list[str],
                                   speed: float) -> None:
    """experiments/self_selected/NAME.toml: its study's archive starts from exactly the set
    ``start`` (a file of experiments/self_selected), its header names the objective, the
    conditions, the study and the stop rule's verdict, it keeps the start's options, and under
    ``conditions`` it walks 60 s without falling at ``speed`` +- 0.02 m/s."""
    import json

    from geyer_env.controllers import params as pr

    f = REPO / "experiments" / "self_selected" / f"{name}.toml"
    first = pr.load(REPO / "experiments" / "self_selected" / f"{start}.toml")
    head = f.read_text().split("[reflex]")[0]
    assert "objective gait-self-selected-per-distance" in head
    assert f"conditions [{', '.join(conditions)}]" in head
    assert f"Best trial of study '{name}' (the best that walks 60 s" in head
    assert "stopped by the rule" in head and "NOT a model set" in head
    with (REPO / "experiments" / "studies" / f"{name}.jsonl").open() as arch:
        assert json.loads(arch.readline())["user_attrs"]["start_reflex"] == \
            first.to_dict()["reflex"]
    assert pr.load(f).options == first.options
    sim = Simulation(str(f), conditions=conditions, task=Task(duration=60.0, objective=PD))
    res = sim.run(60.0)
    assert not res.fall_reason and res.steps * sim.dt == pytest.approx(60.0)
    assert res.self_selected["mean_speed_m_s"] == pytest.approx(speed, abs=0.02)


def test_the_aged_sensitivity_set_is_young_ss_pd_re_adapted_and_walks_faster():
    """experiments/self_selected/aged-ss-pd.toml (young-ss-pd re-adapted under the aged
    condition with the same objective; docs/optimisation.md) walks 60 s under --condition aged
    at 1.12 m/s, as documented: faster than its young start (0.93), the measured answer under
    this objective."""
    _check_derived_sensitivity_set("aged-ss-pd", "young-ss-pd", ["aged"], 1.12)


def test_the_young_set_searched_again_from_the_aged_optimum_walks_at_its_documented_speed():
    """experiments/self_selected/young-ss-pd-from-aged.toml (young-ss-pd's command started from
    aged-ss-pd.toml, no condition; docs/optimisation.md) walks 60 s at 0.955 m/s, as
    documented: the young model, from the aged search's basin, still walks slower than the aged
    model there (1.12)."""
    _check_derived_sensitivity_set("young-ss-pd-from-aged", "aged-ss-pd", [], 0.955)
