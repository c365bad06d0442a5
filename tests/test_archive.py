"""study-archive / study-restore: a study as JSON lines, restored on another storage, resumed
exactly as the original (real CMA-ES studies of real walks on real SQLite storages)."""

from __future__ import annotations

import json

import optuna
from test_optimize import cli, load, optimize_args  # the optimize tests' study helpers


def test_an_archived_study_restores_elsewhere_and_continues_as_the_original(tmp_path):
    """study-archive -> study-restore on another storage gives the same trials, and optimize
    continues the restored study exactly as it continues the original: same numbers, same
    CMA-ES samples, same fitness (the sampler's state travels on the newest trials only)."""
    a, b = tmp_path / "a", tmp_path / "b"
    a.mkdir(), b.mkdir()
    r = cli(*optimize_args("s", "cmaes", 16, "--seed", "3"), cwd=a)
    assert r.returncode == 0, r.stderr
    arch = tmp_path / "s.jsonl"
    r = cli("study-archive", "s", "--out", str(arch), "--keep-sampler-state", "3", cwd=a)
    assert r.returncode == 0 and "16 trials archived" in r.stdout, r.stderr
    rows = [json.loads(line) for line in arch.read_text().splitlines()]
    assert rows[0]["format"] == "geyer-gait-study-archive-1" and rows[0]["n_trials"] == 16
    with_state = [row["number"] for row in rows[1:]
                  if any(":optimizer:" in k for k in row["system_attrs"])]
    assert with_state and min(with_state) >= 13  # only the newest 3 trials keep it
    r = cli("study-restore", str(arch), cwd=b)
    assert r.returncode == 0, r.stderr
    orig, copy = load(a, "s"), load(b, "s")
    assert [(t.number, t.state, t.value, t.params, t.user_attrs) for t in orig.trials] == \
        [(t.number, t.state, t.value, t.params, t.user_attrs) for t in copy.trials]
    assert copy.user_attrs == orig.user_attrs
    for cwd in (a, b):  # the same resume command on both
        r = cli(*optimize_args("s", "cmaes", 24, "--seed", "3"), cwd=cwd)
        assert r.returncode == 0, r.stderr
    orig, copy = load(a, "s"), load(b, "s")
    assert len(orig.trials) == len(copy.trials) == 24
    assert [(t.params, t.value) for t in orig.trials[16:]] == \
        [(t.params, t.value) for t in copy.trials[16:]]
    assert len({json.dumps(t.params, sort_keys=True) for t in copy.trials[16:]}) > 1


def test_a_slim_archive_drops_failed_trials_parameters_and_resumes_as_the_original(tmp_path):
    """--slim-failed: failed trials (here sampled, then failed, as a dead worker leaves them)
    keep their numbers and failure reason but no parameters; the sampler's state stays on the
    newest complete trials even when newer trials failed; the restored study resumes with the
    original's CMA-ES samples and fitness."""
    a, b = tmp_path / "a", tmp_path / "b"
    a.mkdir(), b.mkdir()
    assert cli(*optimize_args("s", "cmaes", 16, "--seed", "3"), cwd=a).returncode == 0
    study = load(a, "s")
    dists = study.trials[0].distributions
    for _ in range(4):  # four newer trials than any complete one, all failed
        t = study.ask(dists)
        t.set_user_attr("fail_reason", "worker process died during the trial")
        study.tell(t, state=optuna.trial.TrialState.FAIL)
    full, slim = tmp_path / "full.jsonl", tmp_path / "slim.jsonl"
    assert cli("study-archive", "s", "--out", str(full), "--keep-sampler-state", "3",
               cwd=a).returncode == 0
    r = cli("study-archive", "s", "--out", str(slim), "--keep-sampler-state", "3",
            "--slim-failed", cwd=a)
    assert r.returncode == 0 and "20 trials archived" in r.stdout, r.stderr
    assert "4 failed without parameters" in r.stdout
    assert slim.stat().st_size < full.stat().st_size
    rows = [json.loads(line) for line in slim.read_text().splitlines()][1:]
    failed = [row for row in rows if row["state"] == "FAIL"]
    assert [row["number"] for row in failed] == [16, 17, 18, 19]
    assert all(row["params"] == {} and row["system_attrs"] == {} and
               row["user_attrs"]["fail_reason"].startswith("worker") for row in failed)
    with_state = [row["number"] for row in rows
                  if any(":optimizer:" in k for k in row["system_attrs"])]
    assert with_state and set(with_state) <= {13, 14, 15}  # the newest 3 complete trials
    assert cli("study-restore", str(slim), cwd=b).returncode == 0
    orig, copy = load(a, "s"), load(b, "s")
    assert [(t.number, t.state) for t in orig.trials] == [(t.number, t.state) for t in copy.trials]
    assert [(t.value, t.params) for t in orig.trials if t.state.name == "COMPLETE"] == \
        [(t.value, t.params) for t in copy.trials if t.state.name == "COMPLETE"]
    for cwd in (a, b):
        assert cli(*optimize_args("s", "cmaes", 26, "--seed", "3"), cwd=cwd).returncode == 0
    orig, copy = load(a, "s"), load(b, "s")
    assert len(orig.trials) == len(copy.trials) == 26
    assert [(t.params, t.value) for t in orig.trials[20:]] == \
        [(t.params, t.value) for t in copy.trials[20:]]


def test_study_restore_refuses_a_bad_archive_or_an_existing_study(tmp_path):
    """A malformed or truncated archive, or a name already taken: one-line error, exit 2, and
    the storage holds nothing new."""
    r = cli(*optimize_args("s", "random", 2), cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    arch = tmp_path / "s.jsonl"
    assert cli("study-archive", "s", "--out", str(arch), cwd=tmp_path).returncode == 0
    r = cli("study-restore", str(arch), cwd=tmp_path)  # s exists already
    assert r.returncode == 2 and "already exists" in r.stderr
    assert len(r.stderr.strip().splitlines()) == 1
    lines = arch.read_text().splitlines()
    bad = {"cut.jsonl": "\n".join(lines[:-1]) + "\n",
           "notjson.jsonl": lines[0] + "\n{oops\n",
           "format.jsonl": "\n".join([lines[0].replace("archive-1", "archive-9")] + lines[1:])}
    for name, text in bad.items():
        (tmp_path / name).write_text(text)
        r = cli("study-restore", name, "--study", "t", cwd=tmp_path)
        assert r.returncode == 2 and len(r.stderr.strip().splitlines()) == 1, (name, r.stderr)
        assert "study-restore: error: study archive" in r.stderr, r.stderr
    assert optuna.get_all_study_names(
        f"sqlite:///{tmp_path / 'runs' / 'studies' / 't.db'}") == []
    assert len(load(tmp_path, "s").trials) == 2
