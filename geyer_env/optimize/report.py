"""``geyer-gait study-report``: the thesis' figures of a study and a CSV of all its trials.

Written into ``--out`` (default ``runs/studies/<study>/``):

* ``fitness.png``: the fitness of every trial in trial order with the best so far (thesis
  Fig. 3.7); failed trials are marked at the bottom.
* ``parameters.png``: one panel per parameter of the space: value against fitness, coloured by
  trial number (dark = early, light = late), the current range drawn as solid lines and earlier,
  narrower ranges dotted, the starting value dashed red and the best trial's value green
  (thesis Fig. 3.5).
* ``trials.csv``: one row per trial: number, state, value, start and duration, role (``start``
  for the enqueued starting set), sampler, fell, fall_reason, time_alive_s, fail_reason,
  retry_of, then one column per parameter.
"""

from __future__ import annotations

import csv
import math
from pathlib import Path
from typing import Any

import optuna
from optuna.trial import FrozenTrial, TrialState

from geyer_env.controllers.params import TUNABLE, TUNABLE_NAMES
from geyer_env.optimize.study import STUDIES_DIR, load_existing, retried_numbers

CSV_FIXED = ["number", "state", "value", "datetime_start", "duration_s", "role", "sampler",
             "fell", "fall_reason", "time_alive_s", "fail_reason", "retry_of", "worker"]


def fail_reason(t: FrozenTrial, retried: set[int], retry_of: dict[int, int]) -> str:
    if t.state != TrialState.FAIL:
        return ""
    reason = t.user_attrs.get("fail_reason")
    if reason:
        return str(reason)
    if t.number in retried:
        again = [k for k, v in retry_of.items() if v == t.number]
        return ("worker lost (heartbeat stale)"
                + (f"; queued again as trial {min(again)}" if again else ""))
    return "unknown"


def _names(space: Any, trials: list[Any]) -> list[str]:
    """Parameters to show: the space's (or, without one, the trials'), reflex parameters in
    Table I order, then condition fields (e.g. exo.peak_torque_Nm) in the order met."""
    have = list(space) or [n for t in trials for n in t.params]
    extra = list(dict.fromkeys(n for n in have if n not in TUNABLE))
    return [n for n in TUNABLE_NAMES if n in have] + extra


def _unit(name: str) -> str:
    if name in TUNABLE:
        return TUNABLE[name].unit
    from geyer_env.conditions import TABLES

    table, _, key = name.split(":")[-1].partition(".")
    specs = TABLES.get(table.split("[")[0], ({},))[0]
    return specs[key].unit if key in specs else "?"


def trial_rows(study: optuna.Study) -> tuple[list[str], list[dict[str, Any]]]:
    trials = study.get_trials(deepcopy=False)
    retried = retried_numbers(trials)
    retry_of = {t.number: t.system_attrs["retry_history"][-1] for t in trials
                if t.system_attrs.get("retry_history")}
    names = _names([], trials)
    rows = []
    for t in trials:
        dur = (t.datetime_complete - t.datetime_start).total_seconds() \
            if t.datetime_complete and t.datetime_start else ""
        row: dict[str, Any] = {
            "number": t.number, "state": t.state.name,
            "value": "" if t.value is None else repr(float(t.value)),
            "datetime_start": t.datetime_start.isoformat() if t.datetime_start else "",
            "duration_s": dur, "role": t.user_attrs.get("role", ""),
            "sampler": t.user_attrs.get("sampler", ""),
            "fell": t.user_attrs.get("fell", ""), "fall_reason": t.user_attrs.get("fall_reason",
                                                                                  ""),
            "time_alive_s": t.user_attrs.get("time_alive_s", ""),
            "fail_reason": fail_reason(t, retried, retry_of),
            "retry_of": retry_of.get(t.number, ""), "worker": t.user_attrs.get("worker", ""),
        }
        for n in names:
            row[n] = repr(float(t.params[n])) if n in t.params else ""
        rows.append(row)
    return CSV_FIXED + names, rows


def write_csv(study: optuna.Study, path: Path) -> int:
    header, rows = trial_rows(study)
    with path.open("w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=header)
        w.writeheader()
        w.writerows(rows)
    return len(rows)


def _complete(study: optuna.Study) -> list[FrozenTrial]:
    return [t for t in study.get_trials(deepcopy=False, states=(TrialState.COMPLETE,))
            if t.value is not None and math.isfinite(t.value)]


def plot_fitness(study: optuna.Study, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    done = sorted(_complete(study), key=lambda t: t.number)
    failed = [t.number for t in study.get_trials(deepcopy=False, states=(TrialState.FAIL,))]
    fig, ax = plt.subplots(figsize=(8, 4.5))
    if done:
        xs = [t.number for t in done]
        ys = [t.value for t in done]
        best, b = [], -math.inf
        for y in ys:
            b = max(b, y)
            best.append(b)
        ax.scatter(xs, ys, s=10, color="tab:blue", alpha=0.6, label="trial fitness")
        ax.step(xs, best, where="post", color="goldenrod", lw=2, label="best so far")
        if failed:
            lo = min(ys)
            ax.scatter(failed, [lo] * len(failed), marker="x", color="tab:red", s=14,
                       label="failed trial")
    ax.set_xlabel("trial")
    ax.set_ylabel("fitness (episode return, 100 = unreachable best)")
    a = study.user_attrs
    speed = (f"self-selected speed (v_min {a.get('v_min_m_s')} m/s)"
             if a.get("speed_mode") == "self_selected"
             else f"target {a.get('target_speed_m_s')} m/s")
    ax.set_title(f"study {study.study_name}: {speed}, {a.get('duration_s')} s per trial")
    ax.grid(alpha=0.3)
    ax.legend(loc="lower right")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def plot_parameters(study: optuna.Study, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    a = study.user_attrs
    space = a.get("space", {})
    history = a.get("space_history", [])
    start = dict(a.get("start_reflex", {}))
    done = _complete(study)
    for t in done:  # condition fields start at the starting trial's values
        if t.user_attrs.get("role") == "start":
            start.update({n: v for n, v in t.params.items() if n not in TUNABLE})
    names = _names(space, done)
    ncol = min(4, max(1, len(names)))
    nrow = max(1, math.ceil(len(names) / ncol))
    fig, axes = plt.subplots(nrow, ncol, figsize=(3.4 * ncol + 1.0, 2.5 * nrow + 0.6),
                             squeeze=False, layout="constrained")
    n_max = max([t.number for t in done], default=1)
    best = max(done, key=lambda t: t.value) if done else None
    sc = None
    for k, ax in enumerate(axes.flat):
        if k >= len(names):
            ax.axis("off")
            continue
        n = names[k]
        pts = [(t.params.get(n, start.get(n)), t.value, t.number) for t in done]
        pts = [p for p in pts if p[0] is not None]
        if pts:
            sc = ax.scatter([p[0] for p in pts], [p[1] for p in pts], c=[p[2] for p in pts],
                            cmap="viridis", vmin=0, vmax=n_max, s=9)
        for h in history[:-1]:
            old = h["space"].get(n)
            if old:
                for x in old[:2]:
                    ax.axvline(x, color="grey", ls=":", lw=1)
        if n in space:
            for x in space[n][:2]:
                ax.axvline(x, color="black", lw=1)
            if space[n][2]:
                ax.set_xscale("log")
        if n in start:
            ax.axvline(start[n], color="tab:red", ls="--", lw=1)
        if best is not None:
            ax.axvline(best.params.get(n, start.get(n, math.nan)), color="tab:green", lw=1.5)
        ax.set_title(f"{n} [{_unit(n)}]", fontsize=9)
        ax.tick_params(labelsize=7)
        if k % ncol == 0:
            ax.set_ylabel("fitness", fontsize=8)
    if sc is not None:
        fig.colorbar(sc, ax=axes, shrink=0.6, label="trial number")
    fig.suptitle(f"study {study.study_name}: range (black), earlier range (dotted), start "
                 "(red dashed), best (green)", fontsize=10)
    fig.savefig(path, dpi=100)
    plt.close(fig)


def write_report(study_name: str, storage: str | None = None, out: str | Path | None = None) \
        -> Path:
    """Write fitness.png, parameters.png and trials.csv; returns the folder."""
    optuna.logging.set_verbosity(optuna.logging.WARNING)
    study = load_existing(study_name, storage)
    folder = Path(out) if out else STUDIES_DIR / study_name
    folder.mkdir(parents=True, exist_ok=True)
    write_csv(study, folder / "trials.csv")
    plot_fitness(study, folder / "fitness.png")
    plot_parameters(study, folder / "parameters.png")
    return folder
