"""Named objectives (controllers/objectives, geyer_env.fitness): the predictive gait objective's
terms, each kept apart per episode, checked against the real walk's recorded series; the
objective chosen on the command line, in the env and in a study; the CMA-ES stop rule."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import optuna
import pytest
from optuna.distributions import FloatDistribution
from optuna.trial import TrialState, create_trial

from geyer_env.cutoffs import Cutoffs
from geyer_env.env import WalkerEnv
from geyer_env.errors import ConfigError
from geyer_env.fitness import OBJECTIVES, TERMS, Task, load_objective
from geyer_env.optimize.study import converged
from geyer_env.simulation import Simulation

REPO = Path(__file__).resolve().parent.parent
DUR = 2.0


def cli(*args: str, cwd: Path) -> subprocess.CompletedProcess:
    env = dict(os.environ, PYTHONPATH=str(REPO))
    return subprocess.run([sys.executable, "-m", "geyer_env.cli", *args], capture_output=True,
                          text=True, cwd=cwd, env=env, timeout=300)


def test_every_shipped_objective_loads_with_every_weight_and_a_source():
    for name in OBJECTIVES:
        weights, sources = load_objective(name)
        task = Task(objective=name)
        assert task.weights() == weights
        assert sources, name  # where the weights come from is written down
    gait = Task(objective="gait")
    assert gait.effort == "wang" and gait.w_limit > 0 and gait.w_ankle_limit > 0
    assert gait.w_grf > 0 and gait.w_head > 0 and gait.w_activation > 0
    # the thesis' objective is the fitness every earlier study and shipped set used
    thesis = Task()
    assert (thesis.objective, thesis.effort, thesis.w_speed, thesis.w_effort) == \
        ("thesis", "force", 0.3, 0.2)
    assert all(getattr(thesis, w) == 0.0 for w in ("w_limit", "w_ankle_limit", "w_grf",
                                                     "w_head", "w_activation"))


def test_an_explicit_weight_overrides_the_objective():
    t = Task(objective="gait", w_head=0.0, effort="umberger")
    assert t.w_head == 0.0 and t.effort == "umberger"
    assert t.w_limit == load_objective("gait")[0]["w_limit"]
    assert t.differs_from_objective() == {"w_head": 0.0, "effort": "umberger"}


@pytest.mark.parametrize("text, words", [
    ("[objective]\nw_speed = 0.3\n", ["lacks", "effort"]),
    ("[objective]\nw_sped = 0.3\n", ["unknown objective field", "w_sped"]),
    ("[weights]\n", ["unknown table", "weights"]),
    ("[objective\n", ["malformed TOML"]),
])
def test_a_malformed_objective_file_is_refused_in_one_line(tmp_path, text, words):
    f = tmp_path / "obj.toml"
    f.write_text(text)
    with pytest.raises(ConfigError) as e:
        Task(objective=str(f))
    assert all(w in str(e.value) for w in words) and "\n" not in str(e.value)


def test_an_unknown_objective_names_the_shipped_ones():
    with pytest.raises(ConfigError, match="thesis") as e:
        Task(objective="fastest")
    assert "gait" in str(e.value)
    f = Path(__file__).parent / "data" / "no-such-objective.toml"
    with pytest.raises(ConfigError):
        Task(objective=str(f))


def test_out_of_range_weight_in_a_file_names_the_field(tmp_path):
    weights, _ = load_objective("gait")
    weights["w_activation"] = -1.0
    f = tmp_path / "neg.toml"
    f.write_text("[objective]\n" + "".join(
        f"{k} = {json.dumps(v)}\n" for k, v in weights.items()))
    with pytest.raises(ConfigError, match=r"w_activation = -1.0 is outside .*\[0, 100\]"):
        Task(objective=str(f))


def test_the_step_mean_speed_measure_charges_each_steps_mean_speed_on_a_real_walk():
    """gait-step-speed (speed_measure "step_mean", SCONE's GaitMeasure): on a recorded 10-s walk
    of young-1.3, the speed term is exactly the sum over the steps completed, each new foot
    contact (heel + ball force >= 0.1 BW) at least 0.1 s after the last one, of 100 (t_step /
    T) w_speed min(((v_step - v_target) / v_target)^2, 1), v_step the step's mean hip speed;
    one charge per step at the walk's cadence. The walk itself and every other term are those
    of `gait`, and the within-step rise and fall of the speed, which `gait` charges, is not
    charged: the step-mean term is below the instantaneous one."""
    from geyer_env.fitness import MIN_STEP_DURATION, STEP_LOAD_THRESHOLD

    dur = 10.0
    walks = {}
    for obj in ("gait", "gait-step-speed"):
        sim = Simulation("young-1.3", task=Task(1.3, dur, objective=obj))
        walks[obj] = sim, sim.run(dur, record=True, record_every=1)
    sim, res = walks["gait-step-speed"]
    base = walks["gait"][1]
    same = [i for i, name in enumerate(res.columns) if name not in ("reward", "penalty_speed")]
    assert np.array_equal(res.records[:, same], base.records[:, same], equal_nan=True)
    assert not res.fell
    c, bw, w = res.column, sim.biped.body_weight, Task(objective="gait-step-speed").w_speed
    loaded = [(c(f"grf_heel_{s}_z_N") + c(f"grf_ball_{s}_z_N")) >= STEP_LOAD_THRESHOLD * bw
              for s in "rl"]
    v = c("hip_vx_m_s")
    dist = t_step = charge = 0.0
    steps = 0
    for k in range(len(v)):
        dist += v[k] * res.dt
        t_step += res.dt
        new = k > 0 and any(loaded[j][k] and not loaded[j][k - 1] for j in range(2))
        if new and t_step >= MIN_STEP_DURATION:
            err = (dist / t_step - 1.3) / 1.3
            charge += 100.0 * t_step / dur * w * min(err * err, 1.0)
            steps += 1
            dist = t_step = 0.0
    assert res.terms["speed"] == pytest.approx(charge, rel=1e-12, abs=1e-12)
    assert 15 <= steps <= 22  # 10 s at about 115 steps/min
    assert 0.0 < res.terms["speed"] < base.terms["speed"]
    for term in TERMS:
        if term != "speed":
            assert res.terms[term] == base.terms[term], term
    assert res.episode_return == pytest.approx(
        base.episode_return + base.terms["speed"] - res.terms["speed"], abs=1e-9)
    # the env pays the same per-step charges as the fast path (3 s)
    env = WalkerEnv("young-1.3", max_episode_seconds=3.0, objective="gait-step-speed",
                    frame_skip=10, action_mode="residual")
    env.reset(seed=0)
    total, done, info = 0.0, False, {}
    while not done:
        _, r, term, trunc, info = env.step(np.zeros(env.action_space.shape))
        total += r
        done = term or trunc
    fast = Simulation("young-1.3", task=Task(1.3, 3.0, objective="gait-step-speed")).run(3.0)
    assert total == pytest.approx(fast.episode_return, abs=1e-9)
    assert info["fitness_terms"]["speed"] == pytest.approx(fast.terms["speed"], abs=1e-12)


def test_a_bad_speed_measure_is_refused_naming_the_field(tmp_path):
    weights, _ = load_objective("gait")
    weights["speed_measure"] = "stride"
    f = tmp_path / "bad.toml"
    f.write_text("[objective]\n" + "".join(
        f"{k} = {json.dumps(v)}\n" for k, v in weights.items()))
    with pytest.raises(ConfigError, match="objective.speed_measure = 'stride' is not one of: "
                                          "instantaneous, step_mean") as e:
        Task(objective=str(f))
    assert "\n" not in str(e.value)
    with pytest.raises(ConfigError, match="speed_measure = 'step_mean' needs speed_mode"):
        Task(objective="gait-self-selected", speed_measure="step_mean")
    assert Task(objective="gait").speed_record().get("speed_measure") is None
    assert Task(objective="gait-step-speed").speed_record()["speed_measure"] == "step_mean"


@pytest.fixture(scope="module")
def gait_walk():
    sim = Simulation("young-1.3-thesis", task=Task(duration=DUR, objective="gait"))
    return sim, sim.run(DUR, record=True)


def test_the_terms_add_up_to_the_fitness(gait_walk):
    _, res = gait_walk
    t = res.terms
    assert list(t) == list(TERMS)
    penalties = sum(v for k, v in t.items() if k != "alive")
    assert t["alive"] == pytest.approx(100.0, abs=1e-9)  # alive for the whole episode
    assert t["alive"] - penalties == pytest.approx(res.episode_return, abs=1e-9)
    assert all(t[k] > 0 for k in TERMS)  # every term of the gait objective scores this walk


def test_each_term_is_its_measure_on_the_recorded_walk(gait_walk):
    """Recompute every penalty from the recorded series (the soft-limit moments, the feet's
    vertical forces, the head acceleration, activations, Wang's metabolic rate)."""
    sim, res = gait_walk
    task, bw, c = sim.task, sim.biped.body_weight, res.column
    scale = 100.0 * sim.dt / task.duration

    def pair(a: str, b: str) -> np.ndarray:
        return 0.5 * (np.abs(c(a)) + np.abs(c(b))) / bw

    knee = pair("tau_limit_knee_r_Nm", "tau_limit_knee_l_Nm")
    ankle = pair("tau_limit_ankle_r_Nm", "tau_limit_ankle_l_Nm")
    excess = sum(np.maximum((c(f"grf_heel_{s}_z_N") + c(f"grf_ball_{s}_z_N")) / bw
                            - task.grf_max, 0.0) for s in "rl") * 0.5
    head = c("head_acc_m_s2") / sim.g
    acts = np.stack([c(n) for n in res.columns if n.startswith("A_")], axis=1)
    alpha = np.mean(acts ** 3, axis=1)
    cot = c("metabolic_wang_W") / (sim.biped.body_mass * sim.g * task.target_speed)
    expect = {"limit_knee": task.w_limit * knee, "limit_ankle": task.w_ankle_limit * ankle,
              "grf": task.w_grf * excess, "head": task.w_head * head,
              "activation": task.w_activation * alpha, "effort": task.w_effort * cot}
    for name, series in expect.items():
        assert res.terms[name] == pytest.approx(scale * series.sum(), rel=1e-9), name
    assert res.terms["limit_knee"] > 0.05  # young-1.3-thesis leans on its knee limit (the artefact)


def test_the_thesis_objective_scores_the_same_walk_as_before(gait_walk):
    _, gait = gait_walk
    thesis = Simulation("young-1.3-thesis", task=Task(duration=DUR)).run(DUR, record=True)
    assert np.array_equal(thesis.records[:, 1:60], gait.records[:, 1:60])  # same motion
    assert thesis.terms["limit_knee"] == 0.0 and thesis.terms["effort"] > 0
    assert thesis.episode_return > gait.episode_return


def test_the_env_scores_with_its_objective_like_the_fast_path(gait_walk):
    _, res = gait_walk
    env = WalkerEnv("young-1.3-thesis", max_episode_seconds=DUR, objective="gait", frame_skip=10,
                    action_mode="residual")
    env.reset(seed=0)
    total, info = 0.0, {}
    done = False
    while not done:
        _, r, term, trunc, info = env.step(np.zeros(env.action_space.shape))
        total += r
        done = term or trunc
    assert total == pytest.approx(res.episode_return, abs=1e-9)
    assert info["fitness_terms"] == pytest.approx(res.terms, abs=1e-9)


def test_simulate_writes_the_objective_and_its_terms(tmp_path):
    r = cli("simulate", "--params", "young-1.3-thesis", "--duration", "1", "--objective", "gait",
            "--head-penalty", "0", "--out", "walk", "--quiet", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    s = json.loads((tmp_path / "walk" / "summary.json").read_text())
    assert s["objective"] == "gait" and s["effort"] == "wang"
    assert s["fitness_weights"]["w_head"] == 0.0 and s["fitness_weights"]["w_limit"] > 0
    assert set(s["fitness_terms"]) == set(TERMS) and s["fitness_terms"]["head"] == 0.0
    penalties = sum(v for k, v in s["fitness_terms"].items() if k != "alive")
    assert s["fitness_terms"]["alive"] - penalties == pytest.approx(s["fitness"], abs=1e-8)
    r = cli("simulate", "--params", "young-1.3-thesis", "--duration", "1", "--objective", "quick",
            "--out", "bad", "--quiet", cwd=tmp_path)
    assert r.returncode != 0 and "objective 'quick' not found" in r.stderr


def test_a_study_records_its_objective_and_every_trials_terms(tmp_path):
    args = ["optimize", "--study", "g", "--sampler", "random", "--trials", "2",
            "--target-speed", "1.3", "--duration", "1", "--params", "young-1.3-thesis", "--quiet"]
    r = cli(*args, "--objective", "gait", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    storage = f"sqlite:///{tmp_path / 'runs' / 'studies' / 'g.db'}"
    study = optuna.load_study(study_name="g", storage=storage)
    assert study.user_attrs["objective"] == "gait" and study.user_attrs["effort"] == "wang"
    for t in study.trials:
        terms = t.user_attrs["terms"]
        assert set(terms) == set(TERMS)
        assert terms["alive"] - sum(v for k, v in terms.items() if k != "alive") == \
            pytest.approx(t.value, abs=1e-6)
    start = Simulation("young-1.3-thesis", task=Task(1.3, 1.0, objective="gait"),
                       cutoffs=Cutoffs()).run(1.0)
    assert study.trials[0].value == start.episode_return
    r = cli(*args[:6], "3", *args[7:], "--objective", "thesis", cwd=tmp_path)
    assert r.returncode == 2 and "--objective gait" in r.stderr
    assert len(optuna.load_study(study_name="g", storage=storage).trials) == 2


def _trials(values: list[float]) -> list:
    dist = {"x": FloatDistribution(0.0, 1.0)}
    out = []
    for i, v in enumerate(values):
        t = create_trial(params={"x": 0.5}, distributions=dist, value=v,
                         state=TrialState.COMPLETE)
        t.number = i
        out.append(t)
    return out


def test_the_stop_rule_waits_for_a_flat_window():
    rising = _trials([1.0, 2.0, 3.0, 4.0, 5.0])
    assert converged(rising, window=3, tol=0.5) is None  # best rose 3 over the last 3
    flat = _trials([1.0, 5.0, 5.5, 4.0, 5.25, 5.75])
    stop = converged(flat, window=3, tol=0.5)  # best 5.75 against 5.5 before the window
    assert stop is not None and stop["gain_over_window"] == 0.25
    assert converged(flat, window=3, tol=0.25) is None  # 0.25 is not less than 0.25
    assert converged(flat[:3], window=3, tol=1.0) is None  # not more trials than the window


def test_a_cmaes_study_stops_when_converged_and_says_so(tmp_path):
    r = cli("optimize", "--study", "c", "--sampler", "cmaes", "--trials", "60",
            "--target-speed", "1.3", "--duration", "0.5", "--params", "young-1.3-thesis",
            "--space", "local", "--sigma0", "0.05", "--converge-window", "4",
            "--converge-tol", "100", "--quiet", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    assert "converged" in r.stdout
    study = optuna.load_study(study_name="c",
                              storage=f"sqlite:///{tmp_path / 'runs/studies/c.db'}")
    done = [t for t in study.trials if t.state == TrialState.COMPLETE]
    assert 5 <= len(done) < 60
    assert study.user_attrs["converged"]["window"] == 4
    assert study.user_attrs["runs"][-1]["sigma0"] == 0.05  # the step is stored with the run
    # the exported set's header says where the study stood: its trials and the rule's verdict
    r = cli("study-report", "c", "--export", "c.toml", "--out", "rep", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    gain = study.user_attrs["converged"]["gain_over_window"]
    assert (f"# study state: {len(study.trials)} trials ({len(done)} complete, 0 failed), "
            f"stopped by the rule: best up by {gain:.4f} < 100 over its last 4 complete trials"
            in (tmp_path / "c.toml").read_text())
    below = study.user_attrs["converged"]["best"] - study.user_attrs["converged"][
        "median_over_window"]
    assert (f"their median {below:.4f} below the best (settle 1000)"
            in (tmp_path / "c.toml").read_text())
    # resumed under a settle check the window does not meet, the study runs on (to the trial
    # cap here) and no longer says it was stopped by the rule
    n = len(study.trials)
    r = cli("optimize", "--study", "c", "--sampler", "cmaes", "--trials", str(n + 3),
            "--target-speed", "1.3", "--duration", "0.5", "--params", "young-1.3-thesis",
            "--space", "local", "--sigma0", "0.05", "--converge-window", "4",
            "--converge-tol", "100", "--converge-settle", "1e-9", "--quiet", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    study = optuna.load_study(study_name="c",
                              storage=f"sqlite:///{tmp_path / 'runs/studies/c.db'}")
    assert len(study.trials) == n + 3 and study.user_attrs["converged"] is None
    assert "converged" not in r.stdout
    for flag, value, words in (("--sigma0", "0.9", "[0.0001, 0.5]"),
                               ("--converge-window", "0", "1..10000000"),
                               ("--converge-settle", "200", "(0, 100]")):
        bad = cli("optimize", "--study", "d", "--sampler", "cmaes", "--trials", "2",
                  "--target-speed", "1.3", flag, value, "--quiet", cwd=tmp_path)
        assert bad.returncode == 2 and words in bad.stderr
    bad = cli("optimize", "--study", "d", "--sampler", "tpe", "--trials", "2",
              "--target-speed", "1.3", "--sigma0", "0.1", "--quiet", cwd=tmp_path)
    assert bad.returncode == 2 and "cmaes only" in bad.stderr


def test_cmaes_popsize_sets_the_trials_per_generation_and_is_stored_with_the_run(tmp_path):
    """--popsize N: CMA-ES draws N trials per generation (Optuna records each trial's
    generation), the run's record keeps N, a resume keeps it, and a value out of range, with
    another sampler or other than the study's is refused naming the flag."""
    r = cli("optimize", "--study", "p", "--sampler", "cmaes", "--trials", "9",
            "--target-speed", "1.3", "--duration", "0.5", "--params", "young-1.3-thesis",
            "--space", "local", "--sigma0", "0.05", "--popsize", "4", "--quiet", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    study = optuna.load_study(study_name="p",
                              storage=f"sqlite:///{tmp_path / 'runs/studies/p.db'}")
    generations = [next(v for k, v in t.system_attrs.items() if k.endswith(":generation"))
                   for t in study.trials[1:]]  # trial 0 is the starting set, not drawn
    assert generations == [0, 0, 0, 0, 1, 1, 1, 1]
    assert study.user_attrs["runs"][-1]["popsize"] == 4
    # a resume keeps the population of the stored CMA-ES state: without --popsize it runs on
    # with 4 and records 4; a different --popsize is refused, not silently ignored
    args = ["optimize", "--study", "p", "--sampler", "cmaes", "--target-speed", "1.3",
            "--duration", "0.5", "--params", "young-1.3-thesis", "--space", "local",
            "--sigma0", "0.05", "--quiet"]
    r = cli(*args, "--trials", "13", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    study = optuna.load_study(study_name="p",
                              storage=f"sqlite:///{tmp_path / 'runs/studies/p.db'}")
    generations = [next(v for k, v in t.system_attrs.items() if k.endswith(":generation"))
                   for t in study.trials[1:]]
    assert generations == [0, 0, 0, 0, 1, 1, 1, 1, 2, 2, 2, 2]
    assert study.user_attrs["runs"][-1]["popsize"] == 4
    r = cli(*args, "--trials", "20", "--popsize", "8", cwd=tmp_path)
    assert r.returncode == 2 and "--popsize 8: study 'p' already runs CMA-ES with 4" in r.stderr
    url = f"sqlite:///{tmp_path / 'runs/studies/p.db'}"
    assert len(optuna.load_study(study_name="p", storage=url).trials) == 13  # nothing ran
    # a study whose state predates the stored population: its run record holds it
    optuna.load_study(study_name="p", storage=url).set_user_attr("cma_popsize", {})
    r = cli(*args, "--trials", "17", "--popsize", "4", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    study = optuna.load_study(study_name="p", storage=url)
    assert [next(v for k, v in t.system_attrs.items() if k.endswith(":generation"))
            for t in study.trials[13:]] == [3, 3, 3, 3]
    assert study.user_attrs["runs"][-1]["popsize"] == 4
    for sampler, value, words in (("cmaes", "1", "--popsize 1 is outside 2..10000"),
                                  ("tpe", "8", "--popsize applies to --sampler cmaes only")):
        bad = cli("optimize", "--study", "q", "--sampler", sampler, "--trials", "2",
                  "--target-speed", "1.3", "--popsize", value, "--quiet", cwd=tmp_path)
        assert bad.returncode == 2 and words in bad.stderr, bad.stderr


def test_young_1_3_walks_its_speed_off_the_knee_limit_the_thesis_set_hangs_on():
    """The shipped young-1.3 (the gait-step-speed objective's optimum, issue 17) over 20 s: no
    fall, 1.3 +- 0.05 m/s, a better gait-objective score than young-1.3-thesis, and a small
    fraction of the support young-1.3-thesis takes from the soft knee limit."""
    from geyer_env.controllers import params as pr
    from geyer_env.paths import data_dir
    from geyer_env.summary import summarize

    header = (data_dir("controllers") / "params" / "young-1.3.toml").read_text()
    assert "`gait-step-speed` objective" in header
    assert pr.load("young-1.3").options["foot_contact"] == "pad"
    out = {}
    for name in ("young-1.3", "young-1.3-thesis"):
        sim = Simulation(name, task=Task(1.3, 20.0, objective="gait"))
        res = sim.run(20.0, record=True, record_every=20)
        out[name] = res, summarize(res, sim.biped.body_weight)
    (new, s_new), (old, _) = out["young-1.3"], out["young-1.3-thesis"]
    assert not new.fell and abs(s_new["mean_speed_m_s"] - 1.3) < 0.05
    assert new.episode_return > old.episode_return
    assert new.terms["limit_knee"] < 0.25 * old.terms["limit_knee"]


def test_the_stop_rule_waits_for_the_window_median_to_reach_the_best():
    """A best sampled early while most later trials still fall (their fitness far below) does
    not stop the search: the window's median must lie within ``settle`` of the best."""
    lucky = _trials([1.0, 97.9, 20.0, 30.0, 97.0, 40.0])  # best before the window, flat since
    assert converged(lucky, window=4, tol=0.01) is None  # median 35 is 62.9 below the best
    assert converged(lucky, window=4, tol=0.01, settle=70.0)["median_over_window"] == 35.0
    settled = _trials([1.0, 97.9, 97.85, 97.88, 97.7, 97.89])
    stop = converged(settled, window=4, tol=0.01)  # median 97.865, within 10 x 0.01 of 97.9
    assert stop is not None and stop["settle"] == pytest.approx(0.1)
    assert stop["median_over_window"] == pytest.approx(97.865)
    assert converged(settled, window=4, tol=0.01, settle=0.03) is None  # 0.035 below
