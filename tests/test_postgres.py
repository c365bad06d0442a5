"""geyer-gait optimize on a real PostgreSQL server: two worker processes on one study, resume.

The server is ``GEYER_TEST_POSTGRES_URL`` (``.ci/run`` starts one on loopback and exports it);
when that is unset, a throw-away server is started from local binaries (``tests/pg_server.py``),
and without those the tests skip with the reason.
"""

from __future__ import annotations

import os
import subprocess
import sys
import uuid
from pathlib import Path

import optuna
import pg_server
import pytest
from optuna.trial import TrialState

REPO = Path(__file__).resolve().parent.parent

optuna.logging.set_verbosity(optuna.logging.WARNING)


def cli(*args: str, cwd: Path, timeout: float = 300) -> subprocess.CompletedProcess:
    env = dict(os.environ, PYTHONPATH=str(REPO))
    return subprocess.run([sys.executable, "-m", "geyer_env.cli", *args], capture_output=True,
                          text=True, cwd=cwd, env=env, timeout=timeout)


def optimize_args(study: str, url: str, trials: int) -> list[str]:
    return ["optimize", "--study", study, "--storage", url, "--sampler", "random",
            "--trials", str(trials), "--workers", "2", "--target-speed", "1.3",
            "--duration", "1", "--quiet"]


@pytest.fixture(scope="module")
def pg_url():
    url = os.environ.get(pg_server.ENV)
    if url:
        yield url
        return
    pytest.importorskip("psycopg2", reason="psycopg2 is not installed (pip install '.[test]')")
    why = pg_server.unavailable()
    if why:
        pytest.skip(why)
    with pg_server.server() as url:
        yield url


def finished(study: optuna.Study) -> list[optuna.trial.FrozenTrial]:
    return [t for t in study.get_trials() if t.state in (TrialState.COMPLETE, TrialState.FAIL)]


def test_two_workers_run_one_postgresql_study_and_a_second_run_continues_it(pg_url, tmp_path):
    name = f"pg2-{uuid.uuid4().hex[:8]}"  # the CI database lives for the whole run
    try:
        r = cli(*optimize_args(name, pg_url, 6), cwd=tmp_path)
        assert r.returncode == 0, r.stderr
        study = optuna.load_study(study_name=name, storage=pg_url)
        trials = study.get_trials()
        assert len(finished(study)) == 6 and len(trials) == 6, \
            [(t.number, t.state.name) for t in trials]
        assert not [t for t in trials if t.state == TrialState.RUNNING]
        assert trials[0].user_attrs["role"] == "start"
        # each trial records the worker process that ran it ("host:pid")
        workers = {t.user_attrs["worker"] for t in trials}
        assert len(workers) == 2, workers
        assert study.user_attrs["runs"][0]["workers"] == 2
        assert not (tmp_path / "runs").exists()  # nothing written beside the server's database

        r = cli(*optimize_args(name, pg_url, 8), cwd=tmp_path)
        assert r.returncode == 0, r.stderr
        study = optuna.load_study(study_name=name, storage=pg_url)
        again = study.get_trials()
        assert len(finished(study)) == 8 and len(again) == 8
        assert not [t for t in again if t.state == TrialState.RUNNING]
        assert [(t.number, t.params, t.value) for t in again[:6]] == \
            [(t.number, t.params, t.value) for t in trials]  # the same study, continued
        assert len(study.user_attrs["runs"]) == 2
        assert [t.user_attrs.get("role") for t in again].count("start") == 1
    finally:
        try:
            optuna.delete_study(study_name=name, storage=pg_url)
        except KeyError:
            pass


def bad_storage(url: str, tmp_path: Path) -> str:
    r = cli("optimize", "--study", "bad", "--storage", url, "--sampler", "random",
            "--trials", "2", "--target-speed", "1.3", "--duration", "1", "--quiet",
            cwd=tmp_path, timeout=120)
    err = r.stderr.strip()
    assert r.returncode == 2, (r.returncode, err)
    assert len(err.splitlines()) == 1 and "cannot open storage" in err, err
    assert not (tmp_path / "runs").exists()
    return err


def test_unreachable_postgresql_is_one_line_and_exit_2(tmp_path):
    pytest.importorskip("psycopg2", reason="psycopg2 is not installed (pip install '.[test]')")
    port = pg_server.free_port(first=56432)  # nothing listens there
    err = bad_storage(f"postgresql+psycopg2://u:secret@127.0.0.1:{port}/x", tmp_path)
    assert "OperationalError" in err and "secret" not in err, err


def test_missing_postgresql_database_is_one_line_and_exit_2(pg_url, tmp_path):
    url = pg_url.rsplit("/", 1)[0] + "/no_such_database"
    err = bad_storage(url, tmp_path)
    assert "no_such_database" in err, err
