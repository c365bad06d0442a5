"""geyer-gait optimize / study-report: real short studies on SQLite, resume, SIGKILL, samplers.

Real studies are kept small (<= 6 trials of 1 s simulated, <= 2 workers; the SIGKILL tests
walk 60 s per trial, ~2 s wall, so there is a trial to kill mid-walk) so the suite stays cheap on
a 2-core machine.
"""

from __future__ import annotations

import csv
import json
import os
import signal
import subprocess
import sys
import time
import warnings
from contextlib import nullcontext
from pathlib import Path

import gymnasium as gym
import numpy as np
import optuna
import pytest
from optuna.distributions import FloatDistribution
from optuna.trial import TrialState

from geyer_env import MODEL_VERSION
from geyer_env.cli import main
from geyer_env.controllers import params as pr
from geyer_env.errors import ConfigError
from geyer_env.fitness import Task
from geyer_env.optimize import samplers as sm
from geyer_env.optimize import space as spc
from geyer_env.optimize import study as st
from geyer_env.simulation import Simulation

REPO = Path(__file__).resolve().parent.parent
V, DUR = 1.3, 1.0  # target speed and simulated seconds of the test studies

optuna.logging.set_verbosity(optuna.logging.WARNING)


def cli(*args: str, cwd: Path, timeout: float = 300) -> subprocess.CompletedProcess:
    env = dict(os.environ, PYTHONPATH=str(REPO))
    return subprocess.run([sys.executable, "-m", "geyer_env.cli", *args], capture_output=True,
                          text=True, cwd=cwd, env=env, timeout=timeout)


def optimize_args(study: str, sampler: str, trials: int, *extra: str) -> list[str]:
    return ["optimize", "--study", study, "--sampler", sampler, "--trials", str(trials),
            "--target-speed", str(V), "--duration", str(DUR), "--quiet", *extra]


def load(cwd: Path, name: str) -> optuna.Study:
    storage = optuna.storages.RDBStorage(f"sqlite:///{cwd / 'runs' / 'studies' / name}.db")
    return optuna.load_study(study_name=name, storage=storage)


def assert_finished(study: optuna.Study, n: int) -> None:
    trials = study.get_trials()
    assert all(t.state in (TrialState.COMPLETE, TrialState.FAIL) for t in trials), \
        [(t.number, t.state.name) for t in trials]
    assert st.counts(study)["counted"] == n


def write_space(path: Path, ranges: dict[str, tuple[float, float]]) -> Path:
    path.write_text("".join(f"[space.{n}]\nlow = {lo!r}\nhigh = {hi!r}\n\n"
                            for n, (lo, hi) in ranges.items()))
    return path


# ----------------------------------------------------------------------------- space files


def test_shipped_table1_space_is_table_i_with_finite_bounds_and_holds_the_start_set():
    space = spc.load("table1")
    assert space.names == list(pr.REFLEX_NAMES)  # all 22, Table I order
    r = space.ranges
    assert (r["G_SOL"].low, r["G_SOL"].high) == (0.97, 2.17)
    assert (r["G_VAS"].low, r["G_VAS"].high) == (0.82, 13.5)
    assert (r["k_bw"].low, r["k_bw"].high) == (1.0, 5.0)  # printed 1.3 excludes the value 1.2
    assert all(np.isfinite([x.low, x.high]).all() and not x.log for x in r.values())
    space.check_start(pr.load("default"))
    space.check_start(pr.load("gh2010"))


@pytest.mark.parametrize("text, message", [
    ("[space.G_SOL\nlow = 1", "malformed TOML"),
    ("[space.G_FOO]\nlow = 0.1\nhigh = 1.0\n", "unknown reflex parameter 'G_FOO'"),
    ("[space.G_SOL]\nlow = 2.0\nhigh = 2.0\n", "must be below high"),
    ("[space.G_SOL]\nlow = 2.5\nhigh = 1.0\n", "must be below high"),
    ("[space.S0_VAS]\nlow = 0.0\nhigh = 1.5\n", "outside S0_VAS's allowed range"),
    ("[space.G_SOL]\nlow = 1.0\n", "missing 'high'"),
    ("[space.G_SOL]\nlow = 1.0\nhigh = 2.0\nstep = 0.1\n", "unknown key"),
    ("[space.G_SOL]\nlow = 0.0\nhigh = 2.0\nlog = true\n", "log = true needs low > 0"),
    ("[space.G_SOL]\nlow = \"a\"\nhigh = 2.0\n", "must be a finite number"),
    ("[other]\nx = 1\n", "unknown table"),
    ("", "no [space.NAME] tables"),
    ("drop = [\"theta_ref\"]\n[space.G_SOL]\nlow = 1.0\nhigh = 2.0\n", "needs a base space"),
    ("base = \"table1\"\ndrop = [\"G_FOO\"]\n", "drop names ['G_FOO']"),
    ("base = \"table1\"\ndrop = \"theta_ref\"\n", "drop must be a list"),
    ("base = \"nosuch\"\n", "space 'nosuch' not found"),
    ("base = \"space.toml\"\n", "nested base spaces"),  # itself: a loop
])
def test_bad_space_files_raise_one_line_config_errors(tmp_path, text, message):
    f = tmp_path / "space.toml"
    f.write_text(text)
    with pytest.raises(ConfigError) as e:
        spc.load(f)
    assert message in str(e.value) and "\n" not in str(e.value)


def test_a_space_written_as_changes_to_table1_is_table1_with_those_changes(tmp_path):
    table1 = spc.load("table1").ranges
    sub = tmp_path / "sub"
    sub.mkdir()
    (sub / "held.toml").write_text('base = "table1"\ndrop = ["theta_ref", "k_d"]\n')
    (tmp_path / "wide.toml").write_text(  # a base by path, relative to this file, then changes
        'base = "sub/held.toml"\n[space.k_p]\nlow = 0.5\nhigh = 22.0\n'
        '[space.G_SOL]\nlow = 0.5\nhigh = 3.0\nlog = true\n')
    held = spc.load(sub / "held.toml")
    assert held.ranges == {n: r for n, r in table1.items() if n not in ("theta_ref", "k_d")}
    wide = spc.load(tmp_path / "wide.toml")
    assert wide.names == [n for n in pr.REFLEX_NAMES if n not in ("theta_ref", "k_d")]
    assert wide.ranges["k_p"] == spc.Range(0.5, 22.0) and \
        wide.ranges["G_SOL"] == spc.Range(0.5, 3.0, True)
    assert {n: r for n, r in wide.ranges.items() if n not in ("k_p", "G_SOL")} == \
        {n: r for n, r in held.ranges.items() if n not in ("k_p", "G_SOL")}
    # the experiments' spaces are such files: Table I without theta_ref, Table I with k_p from 0.5
    trunk = spc.load(REPO / "experiments" / "spaces" / "trunk-held.toml")
    assert trunk.ranges == {n: r for n, r in table1.items() if n != "theta_ref"}
    low = spc.load(REPO / "experiments" / "spaces" / "low-balance-gain.toml")
    assert low.ranges == {**table1, "k_p": spc.Range(0.5, table1["k_p"].high)}


# ----------------------------------------------------------------------------- samplers


def synthetic_study(sampler: optuna.samplers.BaseSampler, space: dict, n: int,
                    study: optuna.Study | None = None) -> optuna.Study:
    """A cheap quadratic objective on ``space`` (no simulation)."""
    if study is None:
        study = optuna.create_study(direction="maximize", sampler=sampler)
    else:
        study.sampler = sampler

    def objective(trial):
        x = {k: trial.suggest_float(k, d.low, d.high, log=d.log) for k, d in space.items()}
        for k, d in space.items():
            assert d.low <= x[k] <= d.high
        return -sum((v - 0.3) ** 2 for v in x.values())

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        study.optimize(objective, n_trials=n)
    return study


def test_skopt_gbrt_ei_works_with_the_installed_numpy_and_scikit_learn():
    """Catches a breaking scikit-optimize / scikit-learn / numpy upgrade (see the shim)."""
    sm.apply_skopt_shim()
    sm.apply_skopt_shim()  # idempotent
    from skopt import Optimizer

    opt = Optimizer([(0.0, 1.0), (1.0, 2.0)], base_estimator="GBRT", acq_func="EI",
                    n_initial_points=4, random_state=0)
    for _ in range(8):
        x = opt.ask()
        opt.tell(x, float((x[0] - 0.3) ** 2 + (x[1] - 1.2) ** 2))
    x = opt.ask()
    assert 0.0 <= x[0] <= 1.0 and 1.0 <= x[1] <= 2.0
    assert len(opt.models) > 0  # the GBRT surrogate was fitted


def test_gbrt_ei_sampler_proposes_valid_model_points_after_the_initial_trials():
    space = {"a": FloatDistribution(0.0, 1.0), "b": FloatDistribution(0.01, 2.0, log=True),
             "c": FloatDistribution(-1.0, 1.0)}
    sampler = sm.GbrtEiSampler(space, seed=3, n_initial_points=5, n_candidates=2000)
    study = synthetic_study(sampler, space, 12)
    marked = [t.number for t in study.trials if sm.GBRT_ATTR in t.system_attrs]
    assert marked == list(range(5, 12))  # every trial after the initial 5 is model-based
    assert study.trials[-1].system_attrs[sm.GBRT_ATTR]["n_fit"] == 11
    # the surrogate is not random: with a fixed seed the proposals repeat
    again = synthetic_study(sm.GbrtEiSampler(space, seed=3, n_initial_points=5,
                                             n_candidates=2000), space, 12)
    assert [t.params for t in again.trials] == [t.params for t in study.trials]


def test_gbrt_ei_tells_running_trials_as_pending_so_workers_do_not_repeat_a_point():
    space = {"a": FloatDistribution(0.0, 1.0), "b": FloatDistribution(0.0, 1.0)}
    study = synthetic_study(sm.RandomSampler(seed=0), space, 6)
    sampler = sm.GbrtEiSampler(space, seed=1, n_initial_points=5, n_candidates=2000)
    study.sampler = sampler
    # two asks without a tell, as two workers would do at once
    t1 = study.ask()
    p1 = {k: t1.suggest_float(k, d.low, d.high) for k, d in space.items()}
    t2 = study.ask()
    p2 = {k: t2.suggest_float(k, d.low, d.high) for k, d in space.items()}
    info1 = study._storage.get_trial(t1._trial_id).system_attrs[sm.GBRT_ATTR]
    info2 = study._storage.get_trial(t2._trial_id).system_attrs[sm.GBRT_ATTR]
    assert (info1["n_fit"], info1["n_pending"]) == (6, 0)
    assert (info2["n_fit"], info2["n_pending"]) == (6, 1)  # t1 was told as pending
    assert p1 != p2


@pytest.mark.parametrize("name", sm.SAMPLERS)
def test_every_sampler_copes_with_a_widened_and_a_grown_space(name):
    """Thesis 3.2.5: widen ranges and go on; past trials stay and the sampler keeps working."""
    narrow = {"a": FloatDistribution(0.0, 1.0), "b": FloatDistribution(1.0, 2.0)}
    wide = {"a": FloatDistribution(-1.0, 2.0), "b": FloatDistribution(1.0, 3.0),
            "c": FloatDistribution(0.0, 1.0)}
    start = {"a": 0.5, "b": 1.5, "c": 0.5}

    def make(space):
        s = sm.make_sampler(name, seed=1, worker_seed=2, space=space, start=start)
        if isinstance(s, sm.GbrtEiSampler):
            s._n_initial = 4
        return s

    study = synthetic_study(make(narrow), narrow, 8)
    study = synthetic_study(make(wide), wide, 8, study)
    assert len(study.trials) == 16
    assert all(t.state == TrialState.COMPLETE for t in study.trials)
    later = study.trials[8:]
    assert any(t.params["a"] < 0.0 or t.params["a"] > 1.0 or t.params["b"] > 2.0
               for t in later)  # the new ranges are used
    if name == "gbrt-ei":  # the widened space is modelled jointly, with the old trials
        assert later[-1].system_attrs[sm.GBRT_ATTR]["n_fit"] == 15
    if name == "cmaes":  # still CMA-ES after the change, not its random fallback
        key = f"cma:{sm.space_key(wide)}:generation"
        assert key in later[-1].system_attrs


def test_unknown_or_missing_sampler_is_a_config_error():
    with pytest.raises(ConfigError, match="unknown sampler"):
        sm.check_available("bayes")


# ----------------------------------------------------------------------------- real studies


@pytest.fixture(scope="module")
def random_study(tmp_path_factory) -> Path:
    """4 trials of 1 s, random sampler, 2 workers, with an export."""
    cwd = tmp_path_factory.mktemp("random")
    r = cli(*optimize_args("walk", "random", 4, "--workers", "2", "--seed", "7",
                           "--export", "best.toml"), cwd=cwd)
    assert r.returncode == 0, r.stderr
    assert "4 complete" in r.stdout or "failed" in r.stdout
    return cwd


def test_first_trial_is_the_start_set_with_the_simulation_and_env_return(random_study):
    """The trial value is the episode return: Simulation and the Gymnasium env agree exactly."""
    study = load(random_study, "walk")
    first = study.trials[0]
    start = pr.load("default")
    assert first.user_attrs["role"] == "start"
    assert [t.user_attrs.get("role") for t in study.trials].count("start") == 1
    assert first.params == {n: start.reflex[n] for n in pr.REFLEX_NAMES}
    sim = Simulation(start, task=Task(target_speed=V, duration=DUR)).run(DUR).episode_return
    assert first.value == sim
    env = gym.make("geyer_env/Walker-v0", params=start, target_speed=V,
                   max_episode_seconds=DUR)
    policy = env.unwrapped.reflex_policy()
    obs, _ = env.reset()
    total, done = 0.0, False
    while not done:
        obs, reward, terminated, truncated, _ = env.step(policy(obs))
        total += reward
        done = terminated or truncated
    env.close()
    assert first.value == total


def test_study_records_its_task_space_seed_and_versions(random_study):
    study = load(random_study, "walk")
    a = study.user_attrs
    assert a["target_speed_m_s"] == V and a["duration_s"] == DUR
    assert a["params"] == "default" and a["seed"] == 7
    assert a["model_version"] == MODEL_VERSION
    for pkg in ("optuna", "scikit-optimize", "mujoco", "numpy"):
        assert pkg in a["versions"]
    assert a["space"] == spc.load("table1").to_attr()
    assert a["runs"][0]["sampler"] == "random" and a["runs"][0]["workers"] == 2
    assert_finished(study, 4)
    workers = {t.user_attrs["worker"] for t in study.trials}
    assert len(workers) == 2  # two processes ran trials
    assert len({tuple(t.params.values()) for t in study.trials}) == 4


def test_export_round_trips_through_simulate(random_study):
    study = load(random_study, "walk")
    best = max((t for t in study.trials if t.state == TrialState.COMPLETE),
               key=lambda t: t.value)
    exported = pr.load(random_study / "best.toml")
    assert exported.reflex == pr.load("default").with_values(**best.params).reflex
    r = cli("simulate", "--params", "best.toml", "--duration", str(DUR), "--target-speed",
            str(V), "--out", "sim", "--quiet", cwd=random_study)
    assert r.returncode == 0, r.stderr
    summary = json.loads((random_study / "sim" / "summary.json").read_text())
    assert summary["fitness"] == best.value


def test_study_report_writes_figures_and_the_trial_csv(random_study, monkeypatch):
    monkeypatch.chdir(random_study)
    assert main(["study-report", "walk"]) == 0
    out = random_study / "runs" / "studies" / "walk"  # default: next to the study's db
    for f in ("fitness.png", "parameters.png"):
        assert (out / f).stat().st_size > 10_000
    rows = list(csv.DictReader((out / "trials.csv").open()))
    assert [int(r["number"]) for r in rows] == [0, 1, 2, 3]
    assert rows[0]["role"] == "start" and rows[0]["state"] == "COMPLETE"
    assert float(rows[0]["G_SOL"]) == 1.2
    assert {"value", "fail_reason", "fall_reason", "k_lean"} <= set(rows[0])


def test_study_report_exports_the_best_of_the_first_n_trials(random_study, monkeypatch):
    """--export --budget N: the best trial numbered below N, its values, the budget in the header;
    a budget beyond the study is refused before anything is written."""
    monkeypatch.chdir(random_study)
    study = load(random_study, "walk")
    for n in (1, 3, 4):
        assert main(["study-report", "walk", "--out", "rep", "--export", f"b{n}.toml",
                     "--budget", str(n)]) == 0
        best = max((t for t in study.trials if t.number < n and t.state == TrialState.COMPLETE),
                   key=lambda t: (t.value, -t.number))
        exported = pr.load(random_study / f"b{n}.toml")
        assert exported.reflex == pr.load("default").with_values(**best.params).reflex
        text = (random_study / f"b{n}.toml").read_text()
        assert f"best of its first {n} trials" in text
        assert (f"study state: {len(study.trials)} trials ({len(study.trials)} complete, "
                "0 failed), not stopped by the rule") in text
    assert main(["study-report", "walk", "--out", "rep2", "--export", "b9.toml",
                 "--budget", "9"]) == 2
    assert not (random_study / "b9.toml").exists() and not (random_study / "rep2").exists()


def test_study_report_walk_check_exports_the_best_trial_that_does_not_fall(random_study,
                                                                            tmp_path):
    """--export --walk-check S: the trials are walked best first for S seconds (longer than
    their 1-s evaluation); the export is the first that does not fall, every better trial fell
    within S and is named in the header with the time it fell. A copy of the study gets one
    more trial, a random set (it stopped within 1 s) scored above all, to be passed over."""
    import shutil

    from geyer_env.optimize.study import trial_params

    db = tmp_path / "walk.db"
    shutil.copy(random_study / "runs" / "studies" / "walk.db", db)
    storage = f"sqlite:///{db}"
    study = optuna.load_study(study_name="walk", storage=storage)
    done = [t for t in study.trials if t.state == TrialState.COMPLETE]
    short = min(done, key=lambda t: t.user_attrs["time_alive_s"])
    assert short.user_attrs["time_alive_s"] < 1.0
    study.add_trial(optuna.trial.create_trial(
        params=short.params, distributions=short.distributions,
        value=max(t.value for t in done) + 1.0, user_attrs=short.user_attrs))
    walk = 4.0
    out = tmp_path / "w.toml"
    assert main(["study-report", "walk", "--storage", storage, "--out", str(tmp_path / "rep"),
                 "--export", str(out), "--walk-check", str(walk)]) == 0
    text = out.read_text()
    assert f"the best that walks {walk:g} s without falling; passed over: trial" in text
    exported = pr.load(out)
    ranked = sorted((t for t in study.get_trials() if t.state == TrialState.COMPLETE),
                    key=lambda t: (-t.value, t.number))
    k = next(i for i, t in enumerate(ranked)
             if trial_params(study, t).reflex == exported.reflex)
    assert k >= 1 and ranked[0].number == len(study.trials) - 1
    assert not Simulation(exported).run(walk).fell
    for t in ranked[:k]:
        res = Simulation(trial_params(study, t)).run(walk)
        assert res.fell and f"trial {t.number} fell at {res.time_alive:.1f} s" in text
    bad = tmp_path / "x.toml"
    for check in ("-1", "nan"):
        assert main(["study-report", "walk", "--storage", storage, "--out",
                     str(tmp_path / "repx"), "--export", str(bad), "--walk-check", check]) == 2
    assert main(["study-report", "walk", "--storage", storage, "--out", str(tmp_path / "repx"),
                 "--walk-check", "3"]) == 2
    assert not bad.exists() and not (tmp_path / "repx").exists()


def test_study_report_header_file_opens_the_exported_header(random_study, tmp_path):
    """--export --header FILE: the file's lines (with or without a leading '#') open the
    exported file's comments, the generated header follows unchanged and the set reads back
    to the same values; a missing or empty header file, or --header without --export, is a
    one-line error and nothing is written."""
    storage = f"sqlite:///{random_study / 'runs' / 'studies' / 'walk.db'}"
    plain = tmp_path / "plain.toml"
    assert main(["study-report", "walk", "--storage", storage, "--out", str(tmp_path / "r0"),
                 "--export", str(plain)]) == 0
    head = tmp_path / "head.txt"
    head.write_text("walk-1: the set of this test, walk it with --condition none\n"
                    "# Search: geyer-gait optimize --study walk\n\n", encoding="utf-8")
    out = tmp_path / "h.toml"
    assert main(["study-report", "walk", "--storage", storage, "--out", str(tmp_path / "r1"),
                 "--export", str(out), "--header", str(head)]) == 0
    lines = out.read_text().splitlines()
    assert lines[:2] == ["# walk-1: the set of this test, walk it with --condition none",
                         "# Search: geyer-gait optimize --study walk"]
    assert lines[2:] == plain.read_text().splitlines()
    assert pr.load(out).reflex == pr.load(plain).reflex
    empty = tmp_path / "empty.txt"
    empty.write_text(" \n")
    bad = tmp_path / "bad.toml"
    for header, export in ((tmp_path / "missing.txt", True), (empty, True), (head, False)):
        args = ["study-report", "walk", "--storage", storage, "--out", str(tmp_path / "rx"),
                "--header", str(header)] + (["--export", str(bad)] if export else [])
        assert main(args) == 2
    assert not bad.exists() and not (tmp_path / "rx").exists()


@pytest.mark.parametrize("sampler", ["gbrt-ei", "cmaes", "tpe"])
def test_short_study_per_sampler_resumes_to_the_new_total(tmp_path, sampler):
    r = cli(*optimize_args("s", sampler, 3), cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    study = load(tmp_path, "s")
    assert_finished(study, 3)
    first = study.trials[0]
    r = cli(*optimize_args("s", sampler, 5), cwd=tmp_path)  # continue to 5 in all
    assert r.returncode == 0, r.stderr
    study = load(tmp_path, "s")
    assert_finished(study, 5)
    assert study.trials[0].value == first.value and study.trials[0].params == first.params
    assert [t.user_attrs.get("role") for t in study.trials].count("start") == 1
    assert {t.user_attrs["sampler"] for t in study.trials} == {sampler}
    assert len(study.user_attrs["runs"]) == 2


def test_widening_a_range_keeps_the_past_trials(tmp_path):
    narrow = write_space(tmp_path / "narrow.toml", {"G_SOL": (1.1, 1.3), "G_VAS": (1.0, 1.3)})
    wide = write_space(tmp_path / "wide.toml", {"G_SOL": (0.97, 2.17), "G_VAS": (0.82, 13.5)})
    assert cli(*optimize_args("w", "tpe", 3, "--space", str(narrow)),
               cwd=tmp_path).returncode == 0
    r = cli(*optimize_args("w", "tpe", 5, "--space", str(wide)), cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    study = load(tmp_path, "w")
    assert_finished(study, 5)
    assert [t.distributions["G_SOL"].high for t in study.trials] == [1.3] * 3 + [2.17] * 2
    hist = study.user_attrs["space_history"]
    assert [h["from_trial"] for h in hist] == [0, 3]
    # changing the scale of a sampled parameter is refused before anything is written
    logs = tmp_path / "log.toml"
    logs.write_text("[space.G_SOL]\nlow = 0.97\nhigh = 2.17\nlog = true\n")
    r = cli(*optimize_args("w", "tpe", 6, "--space", str(logs)), cwd=tmp_path)
    assert r.returncode == 2 and "log" in r.stderr and len(r.stderr.strip().splitlines()) == 1
    assert len(load(tmp_path, "w").trials) == 5


def test_a_trial_that_raises_fails_with_its_reason_and_the_study_goes_on(tmp_path,
                                                                          monkeypatch):
    """In-process (one worker loop, no subprocess): every 2nd trial raises."""
    calls = {"n": 0}
    real = st.evaluate

    def flaky(params, task, *args):
        calls["n"] += 1
        if calls["n"] % 2 == 0:
            raise RuntimeError("simulated divergence")
        return real(params, task, *args)

    monkeypatch.setattr(st, "evaluate", flaky)
    storage = st.open_storage(f"sqlite:///{tmp_path / 'f.db'}")
    study = optuna.create_study(study_name="f", storage=storage, direction="maximize",
                                sampler=optuna.samplers.RandomSampler(seed=0))
    space = spc.load("table1")
    start = pr.load("default")
    st.run_trials(study, lambda gate: st.make_objective(space, start, Task(V, DUR), "random",
                                                        gate), 4)
    states = [t.state for t in study.trials]
    assert states == [TrialState.COMPLETE, TrialState.FAIL] * 2
    assert study.trials[1].user_attrs["fail_reason"] == "RuntimeError: simulated divergence"
    rows = {r["number"]: r for r in csv.DictReader(
        _csv(study, tmp_path / "t.csv").open())}
    assert rows["1"]["fail_reason"] == "RuntimeError: simulated divergence"


def test_a_trial_has_a_heartbeat_before_it_names_its_worker(tmp_path, monkeypatch):
    """Optuna's heartbeat thread writes the first beat asynchronously, and a RUNNING trial with
    no beat never goes stale; so the objective beats before it records the worker (a command
    killed in between left a trial its next run waited for for ever)."""
    import sqlite3

    db = tmp_path / "b.db"
    seen = {}

    def evaluate(*args, **kw):  # the simulation: the worker is recorded by now
        with sqlite3.connect(db) as c:
            seen["beats"] = c.execute("SELECT COUNT(*) FROM trial_heartbeats").fetchone()[0]
        raise RuntimeError("killed here")

    monkeypatch.setattr(st, "evaluate", evaluate)
    study = optuna.create_study(study_name="b", storage=st.open_storage(f"sqlite:///{db}"),
                                direction="maximize")
    with warnings.catch_warnings():  # "heartbeat ... supposed to be used with Study.optimize"
        warnings.simplefilter("ignore", UserWarning)
        trial = study.ask()  # no heartbeat thread: only the objective can beat
    objective = st.make_objective(spc.load("table1"), pr.load("default"), Task(V, DUR), "random")
    with pytest.raises(RuntimeError, match="killed here"):
        objective(trial)
    assert "worker" in study.trials[0].user_attrs and seen == {"beats": 1}


def _csv(study, path):
    from geyer_env.optimize.report import write_csv

    write_csv(study, path)
    return path


# ----------------------------------------------------------------------------- SIGKILL


def _wait_running_trial(db: Path, name: str, timeout: float = 120.0):
    """Poll the study's SQLite file until a trial is walking in a worker; (trial number, worker
    pid) of the one that started last.

    Walking: RUNNING, with its worker, its heartbeat and its sampled parameters recorded (so the
    worker has left the gate and the suggests, and is in the simulation). The file is read with
    plain read-only SQLite: an Optuna storage opened here would create the tables itself and
    could race the command creating them (it then fails and never creates the study).
    """
    import sqlite3
    from contextlib import closing

    query = """SELECT t.number, a.value_json FROM trials t
               JOIN studies s ON s.study_id = t.study_id
               JOIN trial_user_attributes a ON a.trial_id = t.trial_id AND a.key = 'worker'
               JOIN trial_heartbeats h ON h.trial_id = t.trial_id
               WHERE s.study_name = ? AND t.state = 'RUNNING'
                 AND EXISTS (SELECT 1 FROM trial_params p WHERE p.trial_id = t.trial_id)
               ORDER BY t.datetime_start DESC, t.number DESC LIMIT 1"""
    t0 = time.monotonic()
    last_error: Exception | None = None
    polls = 0
    while time.monotonic() - t0 < timeout:
        polls += 1
        if db.is_file():
            try:
                with closing(sqlite3.connect(f"file:{db}?mode=ro", uri=True, timeout=5)) as c:
                    row = c.execute(query, (name,)).fetchone()
                if row is not None:
                    return row[0], int(json.loads(row[1]).rsplit(":", 1)[1])
            except sqlite3.Error as e:  # tables not created yet, a writer mid-checkpoint, ...
                last_error = e
        time.sleep(0.02)
    raise AssertionError(f"no walking trial of study {name!r} seen in {timeout:g} s "
                         f"({polls} polls, last error: {last_error!r})")


def _walking_trials(tmp_path: Path, duration: float = 20.0) -> list[str]:
    """Flags that make every trial a full walk of ``duration`` s (20 s: ~0.6 s wall on an idle
    core): a narrow space around Table I, no cut-offs (random points of the wide space mostly
    fall within milliseconds of wall time)."""
    space = tmp_path / "narrow.toml"
    space.write_text("[space.G_SOL]\nlow = 1.19\nhigh = 1.21\n")
    return ["--space", str(space), "--no-cutoffs", "--duration", f"{duration:g}"]


def _popen(args: list[str], cwd: Path, **kw) -> subprocess.Popen:
    env = dict(os.environ, PYTHONPATH=str(REPO))
    return subprocess.Popen([sys.executable, "-m", "geyer_env.cli", *args], cwd=cwd, env=env,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, **kw)


def test_sigkill_of_a_worker_mid_trial_loses_nothing_and_its_trial_is_rerun(tmp_path):
    # every trial walks 60 s (~2 s wall on an idle core, more under load): the trial the poll
    # picks has just started its simulation and is still walking when the kill lands
    args = optimize_args("k", "random", 6, "--workers", "2", "--heartbeat", "1",
                         *_walking_trials(tmp_path, 60.0))
    p = _popen(args, tmp_path)
    number, pid = _wait_running_trial(tmp_path / "runs" / "studies" / "k.db", "k")
    os.kill(pid, signal.SIGKILL)
    out, err = p.communicate(timeout=300)
    assert p.returncode == 0, err
    r = cli(*args, cwd=tmp_path)  # running it again finds the study complete
    assert r.returncode == 0, r.stderr
    study = load(tmp_path, "k")
    assert_finished(study, 6)
    killed = study.trials[number]
    assert killed.state == TrialState.FAIL, [(t.number, t.state.name) for t in study.trials]
    assert "died" in killed.user_attrs["fail_reason"]
    retry = [t for t in study.trials if t.system_attrs.get("failed_trial") == number]
    assert len(retry) == 1 and retry[0].state == TrialState.COMPLETE
    assert "fail_reason" not in retry[0].user_attrs and retry[0].user_attrs["worker"] != \
        killed.user_attrs["worker"]
    # the same point again (a kill during the suggests leaves only some values stored)
    assert retry[0].params.items() >= killed.params.items()
    if killed.user_attrs.get("role") == "start":  # the narrow space has G_SOL only
        assert retry[0].params == {"G_SOL": pr.load("default").reflex["G_SOL"]}
    assert sum(t.state == TrialState.COMPLETE for t in study.trials) == 6


def test_sigkill_of_the_whole_command_then_rerun_completes_through_the_heartbeat(tmp_path):
    args = optimize_args("h", "random", 5, "--workers", "2", "--heartbeat", "1",
                         *_walking_trials(tmp_path, 60.0))  # still walking when killed
    p = _popen(args, tmp_path, start_new_session=True)
    number, _ = _wait_running_trial(tmp_path / "runs" / "studies" / "h.db", "h")
    os.killpg(p.pid, signal.SIGKILL)  # parent and workers: nobody is left to clean up
    p.communicate(timeout=60)
    study = load(tmp_path, "h")
    assert study.trials[number].state == TrialState.RUNNING
    r = cli(*args, cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    study = load(tmp_path, "h")
    assert_finished(study, 5)
    assert study.trials[number].state == TrialState.FAIL  # stale heartbeat (grace 3 s)
    retry = [t for t in study.trials if t.system_attrs.get("failed_trial") == number]
    assert len(retry) == 1 and retry[0].state == TrialState.COMPLETE


@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGKILL], ids=["SIGTERM", "SIGKILL"])
def test_killing_the_command_ends_its_workers_and_a_rerun_completes(tmp_path, sig):
    """kill (SIGTERM) or kill -9 of the optimize process alone, not its process group: its
    worker ends too (it used to go on running trials on its own), and running the command
    again finishes what it was running. 50 trials of 60-s walks: an orphaned worker would still
    be walking them long after the 30 s this test waits."""
    flags = ["--workers", "1", "--heartbeat", "1", *_walking_trials(tmp_path, 60.0)]
    p = _popen(optimize_args("w", "random", 50, *flags), tmp_path)
    _, pid = _wait_running_trial(tmp_path / "runs" / "studies" / "w.db", "w")
    os.kill(p.pid, sig)
    p.communicate(timeout=60)
    assert p.returncode == -sig or p.returncode == 128 + sig, p.returncode
    t0 = time.monotonic()
    while time.monotonic() - t0 < 30:
        try:
            os.kill(pid, 0)  # a zombie still answers: reap it if it is ours (it is not)
        except ProcessLookupError:
            break
        time.sleep(0.1)
    else:
        os.kill(pid, signal.SIGKILL)
        raise AssertionError(f"worker {pid} still alive 30 s after its parent got {sig!r}")
    r = cli(*optimize_args("w", "random", 3, *flags), cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    study = load(tmp_path, "w")
    assert not [t for t in study.trials if t.state == TrialState.RUNNING]
    assert sum(t.state == TrialState.COMPLETE for t in study.trials) >= 3


# ----------------------------------------------------------------------------- bad input


@pytest.mark.parametrize("case", ["bad_toml", "unknown_param", "min_ge_max", "out_of_range",
                                  "unknown_sampler", "unreachable_storage", "condition",
                                  "bad_params", "bad_name", "start_outside"])
def test_bad_input_is_one_line_exit_2_and_writes_no_study(tmp_path, monkeypatch, capsys,
                                                          case):
    monkeypatch.chdir(tmp_path)
    space = tmp_path / "space.toml"
    extra: list[str] = []
    sampler = "random"
    name = "bad"
    if case == "bad_toml":
        space.write_text("[space.G_SOL]\nlow = 1.0\nhigh = \n")
    elif case == "unknown_param":
        write_space(space, {"G_XYZ": (0.1, 1.0)})
    elif case == "min_ge_max":
        write_space(space, {"G_SOL": (2.0, 1.0)})
    elif case == "out_of_range":
        write_space(space, {"S0_VAS": (0.0, 2.0)})
    elif case == "start_outside":
        write_space(space, {"k_bw": (1.3, 5.0)})  # Table I as printed: excludes 1.2
    else:
        write_space(space, {"G_SOL": (1.0, 2.0)})
    if case == "unknown_sampler":
        sampler = "bayes"
    if case == "unreachable_storage":
        extra = ["--storage", "postgresql+psycopg2://u:p@127.0.0.1:1/x"]
    if case == "condition":
        extra = ["--condition", "weak_soleus"]
    if case == "bad_params":
        extra = ["--params", "no_such_set"]
    if case == "bad_name":
        name = "../escape"
    argv = ["optimize", "--study", name, "--sampler", sampler, "--trials", "2",
            "--target-speed", "1.3", "--duration", "1", "--space", str(space), "--quiet",
            *extra]
    with pytest.raises(SystemExit) if case == "unknown_sampler" else nullcontext() as ex:
        rc = main(argv)
    if case == "unknown_sampler":
        rc = ex.value.code
    err = capsys.readouterr().err.strip()
    assert rc == 2
    assert len(err.splitlines()) == 1 and "error" in err, err
    assert not (tmp_path / "runs").exists()
    assert "p@" not in err  # no password in the message


def test_study_report_of_a_missing_study_is_an_error_and_creates_nothing(tmp_path,
                                                                         monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    assert main(["study-report", "nope"]) == 2
    assert "no study 'nope'" in capsys.readouterr().err
    assert not (tmp_path / "runs").exists()


def test_resume_with_another_target_speed_is_refused(random_study, capsys, monkeypatch):
    monkeypatch.chdir(random_study)
    argv = optimize_args("walk", "random", 5)
    argv[argv.index("--target-speed") + 1] = "1.0"
    assert main(argv) == 2
    assert "--target-speed 1.3" in capsys.readouterr().err
    assert len(load(random_study, "walk").trials) == 4


def test_a_study_from_before_an_option_existed_resumes(random_study, tmp_path, capsys,
                                                        monkeypatch):
    """An option missing from a study's stored start set did not exist when it was created, so
    it had its default (GH2010's behaviour): the study resumes; a stored option that differs
    from --params is refused."""
    import shutil

    work = tmp_path / "copy"
    shutil.copytree(random_study, work)
    opts = dict(load(work, "walk").user_attrs["start_options"])
    del opts["lead_leg_hip_drive"]  # as stored by a study created before that option
    load(work, "walk").set_user_attr("start_options", opts)
    monkeypatch.chdir(work)
    assert main(optimize_args("walk", "random", 5)) == 0
    assert len(load(work, "walk").trials) == 5
    opts["trailing_leg_rule"] = "touchdown_order"  # another start set than --params default
    load(work, "walk").set_user_attr("start_options", opts)
    capsys.readouterr()
    assert main(optimize_args("walk", "random", 6)) == 2
    assert "differs from it" in capsys.readouterr().err
    assert len(load(work, "walk").trials) == 5


def test_a_study_from_before_a_reflex_gain_existed_resumes():
    """A nine-muscle study's stored start set from before the SCONE gains (G_HAMRF, l_off_HAMRF,
    G_RF_stance) lacks them: they had their defaults, so it resumes; a stored value that
    differs from --params is refused."""
    start = pr.load("gh2010-rf-bfsh")
    stored = dict(start.to_dict()["reflex"])
    for name in ("G_HAMRF", "l_off_HAMRF", "G_RF_stance"):
        del stored[name]  # as stored by a study created before these gains
    study = optuna.create_study(direction="maximize")
    study.set_user_attr("params", start.name)
    study.set_user_attr("start_reflex", stored)
    study.set_user_attr("start_options", dict(start.options))
    space = spc.load("local-rf-bfsh")
    st._check_resume(study, start, Task(), space)
    with pytest.raises(ConfigError, match="differs from it"):
        st._check_resume(study, start.with_values(G_HAMRF=1.0), Task(), space)
    study.set_user_attr("start_reflex", stored | {"G_RF": 2.5})
    with pytest.raises(ConfigError, match="differs from it"):
        st._check_resume(study, start, Task(), space)


def test_in_memory_storage_is_refused():
    with pytest.raises(ConfigError, match="in-memory"):
        st.sqlite_file("sqlite:///:memory:")


# ----------------------------------------------------------------------------- early cut-offs


def test_trials_record_which_cutoff_ended_them_and_when(tmp_path):
    """Thesis 3.2.2: gh2010 (~1.37 m/s) leaves a 1.0 m/s +- 0.3 m hip window within 4 s."""
    from geyer_env.cutoffs import Cutoffs

    name, speed, dur = "cut", 1.0, 4.0
    r = cli("optimize", "--study", name, "--sampler", "random", "--trials", "3",
            "--target-speed", str(speed), "--duration", str(dur), "--params", "gh2010",
            "--quiet", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    study = load(tmp_path, name)
    assert study.user_attrs["cutoffs"] == Cutoffs().to_dict()
    trials = sorted(study.get_trials(), key=lambda t: t.number)
    for t in trials:
        a = t.user_attrs
        assert {"stop_reason", "stop_time_s", "cut_off", "return_trace"} <= set(a)
        if a["stop_reason"]:
            assert a["stop_time_s"] < dur
        else:
            assert a["stop_time_s"] == pytest.approx(dur)
    first = trials[0]  # the enqueued start set: cut by the hip window, value = return so far
    assert first.user_attrs["stop_reason"] == "cutoff_hip_window"
    ref = Simulation("gh2010", task=Task(target_speed=speed, duration=dur),
                     cutoffs=Cutoffs()).run(dur)
    assert first.value == ref.episode_return
    assert first.user_attrs["stop_time_s"] == pytest.approx(ref.time_alive)
    # resuming with the cut-offs switched off is refused: values would not be comparable
    r = cli("optimize", "--study", name, "--sampler", "random", "--trials", "4",
            "--target-speed", str(speed), "--duration", str(dur), "--params", "gh2010",
            "--quiet", "--no-cutoffs", cwd=tmp_path)
    assert r.returncode == 2 and "cut-offs" in r.stderr


def test_metabolic_effort_study_scores_with_the_umberger_model(tmp_path):
    name, dur = "met", 2.0
    r = cli("optimize", "--study", name, "--sampler", "random", "--trials", "2",
            "--target-speed", "1.3", "--duration", str(dur), "--effort", "umberger",
            "--quiet", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    study = load(tmp_path, name)
    assert study.user_attrs["effort"] == "umberger"
    first = sorted(study.get_trials(), key=lambda t: t.number)[0]
    from geyer_env.cutoffs import Cutoffs

    ref = Simulation("default", task=Task(target_speed=1.3, duration=dur, effort="umberger"),
                     cutoffs=Cutoffs()).run(dur)
    force = Simulation("default", task=Task(target_speed=1.3, duration=dur),
                       cutoffs=Cutoffs()).run(dur)
    assert first.value == ref.episode_return != force.episode_return
    r = cli("optimize", "--study", name, "--sampler", "random", "--trials", "3",
            "--target-speed", "1.3", "--duration", str(dur), "--quiet", cwd=tmp_path)
    assert r.returncode == 2 and "--effort" in r.stderr
