"""The self-selected speed mode (geyer_env.fitness, controllers/objectives/gait-self-selected):
no target speed, the effort a cost per distance paid once at the episode's end, a speed term
below v_min only; the same return from Simulation, the env and a study; the mode on the
command line and in summary.json; malformed modes refused in one line."""

from __future__ import annotations

import json

import numpy as np
import optuna
import pytest

from geyer_env import cli
from geyer_env.cutoffs import Cutoffs
from geyer_env.env import WalkerEnv
from geyer_env.errors import ConfigError
from geyer_env.fitness import TERMS, Task, load_objective
from geyer_env.simulation import Simulation

SS = "gait-self-selected"
SET = "young-1.3-thesis"  # walks at about 1.3 m/s
DUR = 2.0


def penalties(terms: dict) -> float:
    return sum(v for k, v in terms.items() if k != "alive")


@pytest.fixture(scope="module")
def walk():
    sim = Simulation(SET, task=Task(duration=DUR, objective=SS))
    return sim, sim.run(DUR, record=True)


def test_the_shipped_objective_is_gaits_weights_without_a_target_speed():
    ss, sources = load_objective(SS)
    gait, _ = load_objective("gait")
    assert ss["speed_mode"] == "self_selected" and ss["v_min"] == 0.5
    assert {k: v for k, v in ss.items() if k not in ("speed_mode", "v_min")} == \
        {k: v for k, v in gait.items() if k not in ("speed_mode", "v_min")}
    assert "speed_mode" in sources and "not a human figure" in sources["v_min"]
    assert gait["speed_mode"] == "target" and load_objective("thesis")[0]["speed_mode"] == "target"
    assert Task(objective=SS).self_selected and not Task(objective="gait").self_selected


def test_the_effort_is_the_cost_per_distance_of_the_recorded_walk(walk):
    """100 (t/T) w_effort E / (m g d) from the recorded Wang rate and hip velocity."""
    sim, res = walk
    task, c, dt = sim.task, res.column, sim.dt
    assert res.steps == round(DUR / dt) and not res.fall_reason
    energy = np.sum(c("metabolic_wang_W")) * dt  # J
    distance = np.sum(c("hip_vx_m_s")) * dt      # m
    t = res.steps * dt
    mg = sim.biped.body_mass * sim.g
    expect = 100.0 * t / task.duration * task.w_effort * energy / (mg * distance)
    assert res.terms["effort"] == pytest.approx(expect, rel=1e-9)
    assert np.all(c("penalty_effort") == 0.0)  # nothing is paid per step
    # the target-speed version (gait) would pay at 1.3 m/s, not at the walk's own speed
    assert abs(distance / t - 1.3) > 0.005
    assert res.self_selected["hip_distance_m"] == pytest.approx(distance, rel=1e-12)
    assert res.self_selected["metabolic_energy_J"] == pytest.approx(energy, rel=1e-9)
    assert res.self_selected["cost_of_transport"] == pytest.approx(energy / (mg * distance),
                                                                   rel=1e-9)
    assert list(res.terms) == list(TERMS)
    assert res.terms["alive"] - penalties(res.terms) == pytest.approx(res.episode_return,
                                                                        abs=1e-9)
    assert res.return_trace[-1] == res.episode_return  # the trace ends at the return


def test_the_speed_term_is_zero_above_v_min_and_scored_below_it(walk):
    sim, res = walk
    v = res.column("hip_vx_m_s")
    assert v.min() > sim.task.v_min and res.terms["speed"] == 0.0
    slow_sim = Simulation(SET, task=Task(duration=DUR, objective=SS, v_min=2.0))
    slow = slow_sim.run(DUR, record=True)
    assert np.array_equal(slow.records[:, 1:60], res.records[:, 1:60])  # the same motion
    shortfall = np.minimum(((v - 2.0) / 2.0) ** 2, 1.0)
    scale = 100.0 * sim.dt / DUR
    assert slow.terms["speed"] > 1.0
    assert slow.terms["speed"] == pytest.approx(scale * sim.task.w_speed * shortfall.sum(),
                                                rel=1e-9)
    # below v_min the distance is floored at v_min * t: the effort grows as d / (v_min t)
    d = slow.self_selected["hip_distance_m"]
    assert slow.self_selected["distance_floored"] and d < 2.0 * DUR
    assert slow.terms["effort"] == pytest.approx(res.terms["effort"] * d / (2.0 * DUR),
                                                 rel=1e-9)


def test_the_target_speed_never_enters_it():
    """Target speeds far from the walk's give the same return with the cut-offs on (the hip
    window trails v_min only); in target mode the same walk is cut off."""
    out = {}
    for v in (0.8, 1.6):
        out[v] = Simulation(SET, task=Task(v, DUR, objective=SS), cutoffs=Cutoffs()).run(DUR)
    assert out[0.8].episode_return == out[1.6].episode_return
    assert out[0.8].terms == out[1.6].terms and not out[0.8].fall_reason
    free = Simulation(SET, task=Task(0.8, DUR, objective=SS)).run(DUR)
    assert free.episode_return == out[0.8].episode_return
    target = Simulation(SET, task=Task(0.8, DUR, objective="gait"), cutoffs=Cutoffs()).run(DUR)
    assert target.fall_reason == "cutoff_hip_window"
    tv = Task(0.8, objective=SS).vector(), Task(1.6, objective=SS).vector()
    assert np.flatnonzero(tv[0] != tv[1]).tolist() == [0]  # only the unused target speed


def _env_return(env: WalkerEnv) -> tuple[float, dict, dict]:
    env.reset(seed=0)
    total, info, done = 0.0, {}, False
    zero = np.zeros(env.action_space.shape)
    while not done:
        _, r, term, trunc, info = env.step(zero)
        total += r
        done = term or trunc
    return total, info, r


@pytest.mark.parametrize("v_min, cut", [(0.5, False), (2.0, True)])
def test_the_env_gives_the_simulations_return_exactly(v_min, cut):
    """At the time limit and at a cut-off (the hip behind a point moving at v_min = 2 m/s),
    step by step and with the cost per distance in the last step's reward."""
    dur = 1.0
    task = Task(duration=dur, objective=SS, v_min=v_min)
    res = Simulation(SET, task=task, cutoffs=Cutoffs()).run(dur)
    assert (res.fall_reason == "cutoff_hip_window") == cut
    env = WalkerEnv(SET, max_episode_seconds=dur, objective=SS, v_min=v_min,
                    action_mode="residual", cutoffs=Cutoffs())
    total, info, last = _env_return(env)
    assert total == res.episode_return
    assert info["fitness_terms"] == res.terms
    # the cost per distance is all paid in the last step's reward
    assert res.terms["effort"] > 0.0 and info["penalty_effort"] == res.terms["effort"]
    assert last == pytest.approx(info["reward_alive"] - info["penalty_speed"]
                                 - info["penalty_gait"] - info["penalty_effort"], abs=1e-12)
    assert last < 0.0 < info["reward_alive"]


def test_behind_best_compares_the_returns_had_the_episodes_ended():
    free = Simulation(SET, task=Task(duration=3.0, objective=SS)).run(3.0)
    assert len(free.return_trace) == 3 and free.return_trace[-1] == free.episode_return
    sim = Simulation(SET, task=Task(duration=3.0, objective=SS), cutoffs=Cutoffs())
    near = sim.run(3.0, best_trace=[r + 4.0 for r in free.return_trace])
    assert near.episode_return == free.episode_return
    cut = sim.run(3.0, best_trace=[r + 6.0 for r in free.return_trace])
    assert cut.fall_reason == "cutoff_behind_best" and cut.time_alive == pytest.approx(1.0)
    assert cut.episode_return == cut.return_trace[0]
    assert cut.episode_return == pytest.approx(free.return_trace[0], abs=1e-9)
    assert cut.episode_return < free.episode_return - 30.0  # the rest of the alive reward lost
    assert cut.terms["alive"] - penalties(cut.terms) == pytest.approx(cut.episode_return,
                                                                        abs=1e-9)


def test_simulate_writes_the_mode_into_summary_json(tmp_path, capsys):
    out = tmp_path / "walk"
    assert cli.main(["simulate", "--params", SET, "--duration", "1", "--objective", SS,
                     "--out", str(out), "--quiet"]) == 0
    s = json.loads((out / "summary.json").read_text())
    assert (s["speed_mode"], s["v_min_m_s"], s["target_speed_m_s"]) == ("self_selected", 0.5,
                                                                        None)
    assert s["objective"] == SS and s["fitness_weights"]["speed_mode"] == "self_selected"
    assert s["fitness_weights"]["v_min"] == 0.5
    assert s["self_selected"]["cost_of_transport"] > 0 and s["fitness_terms"]["effort"] > 0
    assert s["fitness_terms"]["alive"] - penalties(s["fitness_terms"]) == \
        pytest.approx(s["fitness"], abs=1e-8)
    capsys.readouterr()
    assert cli.main(["simulate", "--params", SET, "--duration", "1", "--objective", SS,
                     "--target-speed", "1.3", "--out", str(tmp_path / "bad"), "--quiet"]) == 2
    err = capsys.readouterr().err
    assert "--target-speed 1.3 m/s contradicts" in err and err.count("\n") == 1
    assert not (tmp_path / "bad").exists()
    assert cli.main(["simulate", "--params", SET, "--duration", "0.5", "--out",
                     str(tmp_path / "t"), "--quiet"]) == 0
    s = json.loads((tmp_path / "t" / "summary.json").read_text())
    assert (s["speed_mode"], s["v_min_m_s"], s["target_speed_m_s"]) == ("target", None, 1.3)
    assert "self_selected" not in s


def test_a_self_selected_study_records_its_mode_and_needs_no_target_speed(tmp_path, capsys):
    url = f"sqlite:///{tmp_path / 's.db'}"
    args = ["optimize", "--study", "s", "--storage", url, "--sampler", "random", "--trials",
            "2", "--duration", "1", "--params", SET, "--quiet"]
    assert cli.main([*args, "--objective", SS]) == 0, capsys.readouterr().err
    study = optuna.load_study(study_name="s", storage=url)
    a = study.user_attrs
    assert (a["speed_mode"], a["v_min_m_s"], a["target_speed_m_s"]) == ("self_selected", 0.5,
                                                                        None)
    start = Simulation(SET, task=Task(duration=1.0, objective=SS), cutoffs=Cutoffs()).run(1.0)
    assert study.trials[0].value == start.episode_return
    for t in study.trials:
        terms = t.user_attrs["terms"]
        assert terms["alive"] - penalties(terms) == pytest.approx(t.value, abs=1e-6)
        assert t.user_attrs["self_selected"]["time_alive_s"] > 0
    capsys.readouterr()
    for extra, words in ((["--objective", "gait", "--target-speed", "1.3"], "speed_mode"),
                         (["--objective", SS, "--target-speed", "1.3"], "contradicts"),
                         (["--objective", "gait"], "--target-speed is required")):
        argv = [*args[:8], "3", *args[9:], *extra]
        assert cli.main(argv) == 2
        err = capsys.readouterr().err
        assert words in err and err.count("\n") == 1, err
    assert len(optuna.load_study(study_name="s", storage=url).trials) == 2


@pytest.mark.parametrize("line, words", [
    ('speed_mode = "fastest"', ["objective.speed_mode = 'fastest'", "target, self_selected"]),
    ("v_min = 5.0", ["objective.v_min = 5 m/s", "[0.1, 2] m/s"]),
    ("v_min = 0.0", ["objective.v_min = 0 m/s", "[0.1, 2] m/s"]),
    ('v_min = "slow"', ["objective.v_min = 'slow' is not a number"]),
    ('speed_mode = "self_selected"\neffort = "force"', ["effort = 'force'", "self_selected",
                                                         "umberger, wang"]),
])
def test_a_bad_speed_mode_or_v_min_is_refused_in_one_line(tmp_path, line, words):
    weights, _ = load_objective(SS)
    keys = {ln.split(" = ")[0] for ln in line.splitlines()}
    f = tmp_path / "obj.toml"
    f.write_text("[objective]\n" + line + "\n" + "".join(
        f"{k} = {json.dumps(v)}\n" for k, v in weights.items() if k not in keys))
    with pytest.raises(ConfigError) as e:
        Task(objective=str(f))
    assert all(w in str(e.value) for w in words) and "\n" not in str(e.value), str(e.value)


def test_explicit_fields_are_checked_too():
    with pytest.raises(ConfigError, match=r"speed_mode = 'sideways' is not one of"):
        Task(objective="gait", speed_mode="sideways")
    with pytest.raises(ConfigError, match=r"v_min = 3.0 is outside its allowed range \[0.1, 2\]"):
        Task(objective=SS, v_min=3.0)
    with pytest.raises(ConfigError, match="no cost per distance"):
        Task(objective=SS, effort="activation3")
    assert Task(objective="gait", speed_mode="self_selected").self_selected
