"""A study as a text file: archive an Optuna study to JSON lines and restore it, resumable.

A long optimisation outlives the machine it started on only if its storage does. A SQLite study
of a few thousand CMA-ES trials is tens of MB, most of it the sampler's pickled state repeated on
every trial; the archive keeps every trial (number, state, value, parameters, user and system
attributes, times) and the sampler's state only on the newest ``keep_sampler_state`` complete
trials, which is all that Optuna's CMA-ES reads back (it restores from the newest complete trial
that has it). One line per trial, appended in trial order, so that a version-controlled archive
grows by its new trials only.

``slim_failed`` writes a failed trial as its number, state, times and user attributes (the
failure reason) only, without its parameters and sampler attributes. Optuna's CMA-ES and the
study commands read failed trials for nothing but their number (``--budget`` counts trial
numbers; the stop rule and the samplers count complete trials), so a restored slim archive
resumes exactly as the full one; it is for studies that lost thousands of trials to a broken
installation, whose sampled-but-never-walked parameters would otherwise dominate the file.

``restore`` writes the trials into a new study of any RDB storage; ``geyer-gait optimize`` with
the study's own command then continues it as if it had never moved: same trial numbers, same
sampler state, same next samples.

Format (``FORMAT``): line 1 a header object {"format", "study_name", "direction", "user_attrs",
"system_attrs", "distributions", "n_trials", "versions"}; then one object per trial {"number",
"state", "value", "params", "user_attrs", "system_attrs", "datetime_start",
"datetime_complete"}, with "distributions" only where a trial's differ from the header's.
"""

from __future__ import annotations

import json
import os
import re
from datetime import datetime
from pathlib import Path
from typing import Any

import optuna
from optuna.distributions import distribution_to_json, json_to_distribution
from optuna.trial import FrozenTrial, TrialState

from geyer_env.errors import ConfigError

FORMAT = "geyer-gait-study-archive-1"
#: System attributes that hold a sampler's pickled state (Optuna's CMA-ES: "cma:<hash>:optimizer:i")
SAMPLER_STATE = re.compile(r"^cma:.*optimizer:\d+$")
#: How many of the newest trials keep the sampler's state by default.
KEEP_SAMPLER_STATE = 50


def _time(t: datetime | None) -> str | None:
    return None if t is None else t.isoformat()


def _dists(trial: FrozenTrial) -> dict[str, str]:
    return {k: distribution_to_json(d) for k, d in trial.distributions.items()}


def _row(t: FrozenTrial, header_dists: dict[str, str], keep_state: set[int],
         slim_failed: bool) -> dict[str, Any]:
    """One trial as an archive row: the sampler's state only if ``t.number`` is in
    ``keep_state``; distributions only where they differ from the header's; a failed trial
    without parameters and system attributes when ``slim_failed``."""
    slim = slim_failed and t.state == TrialState.FAIL
    row: dict[str, Any] = {
        "number": t.number, "state": t.state.name, "value": None if slim else t.value,
        "params": {} if slim else t.params, "user_attrs": t.user_attrs,
        "system_attrs": {} if slim else {
            k: v for k, v in t.system_attrs.items()
            if t.number in keep_state or not SAMPLER_STATE.match(k)},
        "datetime_start": _time(t.datetime_start),
        "datetime_complete": _time(t.datetime_complete)}
    d = {} if slim else _dists(t)
    if d != {k: header_dists.get(k) for k in d}:
        row["distributions"] = d
    return row


def archive(study: optuna.Study, path: str | Path,
            keep_sampler_state: int = KEEP_SAMPLER_STATE,
            slim_failed: bool = False) -> dict[str, Any]:
    """Write ``study`` to ``path`` (JSON lines, written to a temporary file and then renamed,
    so an existing archive is replaced whole or not at all). Running and waiting trials are
    stored as they are; failed ones without parameters when ``slim_failed``. Returns
    {"path", "n_trials", "n_failed", "bytes"}."""
    from geyer_env.optimize.study import package_versions

    if keep_sampler_state < 1:
        raise ConfigError(f"--keep-sampler-state must be >= 1, got {keep_sampler_state}")
    trials = study.get_trials(deepcopy=False)
    header_dists: dict[str, str] = {}
    for t in trials:
        if t.state == TrialState.COMPLETE:
            header_dists = _dists(t)
            break
    complete = [t for t in trials if t.state in (TrialState.COMPLETE, TrialState.PRUNED)]
    newest = {t.number for t in complete[-keep_sampler_state:]}
    n_failed = sum(t.state == TrialState.FAIL for t in trials)
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(path.name + ".tmp")
    with tmp.open("w") as f:
        head = {"format": FORMAT, "study_name": study.study_name,
                "direction": study.direction.name, "user_attrs": study.user_attrs,
                "system_attrs": study._storage.get_study_system_attrs(study._study_id),
                "distributions": header_dists,
                "n_trials": len(trials), "versions": package_versions()}
        f.write(json.dumps(head, sort_keys=True) + "\n")
        for t in trials:
            f.write(json.dumps(_row(t, header_dists, newest, slim_failed), sort_keys=True) + "\n")
    os.replace(tmp, path)
    return {"path": str(path), "n_trials": len(trials), "n_failed": n_failed,
            "bytes": path.stat().st_size}


def read_archive(path: Path) -> tuple[dict[str, Any], list[dict[str, Any]]]:
    """The archive's header and trial rows, checked (one-line ConfigError naming the line)."""
    if not path.is_file():
        raise ConfigError(f"study archive {path} does not exist")
    lines = path.read_text().splitlines()
    rows = []
    for i, line in enumerate(lines, start=1):
        try:
            rows.append(json.loads(line))
        except json.JSONDecodeError as e:
            raise ConfigError(f"study archive {path}, line {i}: not JSON ({e.msg})") from None
    if not rows or not isinstance(rows[0], dict) or rows[0].get("format") != FORMAT:
        raise ConfigError(f"study archive {path}, line 1: 'format' must be {FORMAT!r}")
    head, trials = rows[0], rows[1:]
    if head.get("n_trials") != len(trials):
        raise ConfigError(f"study archive {path}: header says n_trials {head.get('n_trials')}, "
                          f"the file holds {len(trials)} (truncated?)")
    for i, r in enumerate(trials):
        if not isinstance(r, dict) or r.get("number") != i:
            raise ConfigError(f"study archive {path}, line {i + 2}: 'number' must be {i}")
        if r.get("state") not in TrialState.__members__:
            raise ConfigError(f"study archive {path}, line {i + 2}: 'state' must be one of "
                              f"{', '.join(TrialState.__members__)}, got {r.get('state')!r}")
    return head, trials


def _frozen(r: dict[str, Any], header_dists: dict[str, str]) -> FrozenTrial:
    dists = r.get("distributions", {k: header_dists[k] for k in r["params"]})
    state = TrialState[r["state"]]
    t0, t1 = r["datetime_start"], r["datetime_complete"]
    return FrozenTrial(
        number=r["number"], state=state,
        value=r["value"] if state == TrialState.COMPLETE else None,
        datetime_start=None if t0 is None else datetime.fromisoformat(t0),
        datetime_complete=None if t1 is None else datetime.fromisoformat(t1),
        params=r["params"], distributions={k: json_to_distribution(v) for k, v in dists.items()},
        user_attrs=r["user_attrs"], system_attrs=r["system_attrs"], intermediate_values={},
        trial_id=r["number"])


def restore(path: str | Path, storage: str, study_name: str | None = None) -> optuna.Study:
    """Create the study of archive ``path`` in ``storage`` (a URL), under its own name or
    ``study_name``. Refuses (ConfigError, storage untouched) when that study already exists or
    the archive is malformed."""
    path = Path(path)
    head, rows = read_archive(path)
    name = study_name or head["study_name"]
    from geyer_env.optimize.study import sqlite_file

    db = sqlite_file(storage)
    if db is not None:
        db.parent.mkdir(parents=True, exist_ok=True)
    if name in optuna.get_all_study_names(storage):
        raise ConfigError(f"study {name!r} already exists in {storage}; restore under another "
                          "--study name or into another --storage")
    try:
        trials = [_frozen(r, head["distributions"]) for r in rows]
    except (KeyError, TypeError, ValueError) as e:
        raise ConfigError(f"study archive {path}: malformed trial ({type(e).__name__}: {e})") \
            from None
    study = optuna.create_study(study_name=name, storage=storage,
                                direction=head["direction"].lower())
    for k, v in head["user_attrs"].items():
        study.set_user_attr(k, v)
    for k, v in head["system_attrs"].items():
        study._storage.set_study_system_attr(study._study_id, k, v)
    study.add_trials(trials)
    return study
