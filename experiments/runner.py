"""Run ``geyer-gait`` commands from the experiment scripts, as a user would in a shell.

The scripts call the command line (not the Python API) so that every result they show can be
reproduced with the commands they print. ``run`` uses this checkout's package, whatever is
installed; ``simulate_cmd`` builds a ``simulate`` command line.
"""

from __future__ import annotations

import argparse
import csv
import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parent.parent
#: module run by ``python -m`` for each geyer-gait sub-command
MODULES = {"simulate": "geyer_env.cli", "optimize": "geyer_env.cli", "bench": "geyer_env.cli",
           "analyze": "geyer_env.analysis.cli", "compare": "geyer_env.analysis.cli",
           "render": "geyer_env.analysis.cli"}


def env() -> dict:
    """The environment of the sub-processes: this checkout first on PYTHONPATH, headless GL."""
    path = os.environ.get("PYTHONPATH")
    return dict(os.environ, PYTHONPATH=str(REPO) + (os.pathsep + path if path else ""),
                MUJOCO_GL=os.environ.get("MUJOCO_GL", "egl"))


def run(cmd: list[str], cwd: Path) -> str:
    """Run ``geyer-gait SUB ...`` (cmd[0] == "geyer-gait") in ``cwd``; its stdout, or raise."""
    if cmd[0] == "geyer-gait":
        cmd = [sys.executable, "-m", MODULES[cmd[1]], *cmd[1:]]
    r = subprocess.run(cmd, capture_output=True, text=True, cwd=cwd, env=env())
    if r.returncode != 0:
        raise RuntimeError(f"{' '.join(cmd)} failed ({r.returncode}): {r.stderr.strip()}")
    return r.stdout


def run_all(cmds: list[list[str]], cwd: Path, parallel: int = 1) -> list[str]:
    """:func:`run` each command, ``parallel`` at a time (separate processes); their stdouts in
    order, or raise with the first failure once all have finished."""
    if parallel <= 1:
        return [run(c, cwd) for c in cmds]
    from concurrent.futures import ThreadPoolExecutor

    with ThreadPoolExecutor(max_workers=parallel) as pool:
        futures = [pool.submit(run, c, cwd) for c in cmds]
        return [f.result() for f in futures]


def simulate_cmd(out: str, params: str, conditions: list[str], duration: float,
                 record_hz: int = 500, seed: int | None = None) -> list[str]:
    """``geyer-gait simulate`` of ``params`` under ``conditions`` into folder ``out``."""
    cmd = ["geyer-gait", "simulate", "--params", params]
    for c in conditions:
        cmd += ["--condition", c]
    if seed is not None:
        cmd += ["--seed", str(seed)]
    return cmd + ["--duration", f"{duration:g}", "--record-hz", str(record_hz), "--out", out,
                  "--quiet"]


def optimize_cmd(study: str, storage: Path, *, sampler: str, trials: int, target_speed: str,
                 trial_duration: float, seed: int, params: str, conditions: list[str],
                 effort: str | None, export: Path, gait_measures: dict | None = None,
                 space: str = "table1", objective: str | None = None,
                 converge: tuple[int, float] | None = None,
                 sigma0: float | None = None) -> list[str]:
    """``geyer-gait optimize`` as the experiments run it: one worker (reproducible from the
    seed), the ``space`` (default the Table I space), a SQLite file ``storage``, the best set
    exported to ``export``; ``objective`` and ``effort`` None: the command's defaults (the
    thesis' objective; the objective's effort).
    ``gait_measures``: {flag: value} of the fitness' optional gait measures, e.g.
    {"--limit-penalty": 2.0}. ``converge``: (window, tol) of the stop rule
    (``--converge-window``, ``--converge-tol``; ``trials`` is then the cap). ``sigma0``: CMA-ES'
    initial step (``--sigma0``, a fraction of each parameter's range; None: the sampler's
    default)."""
    cmd = ["geyer-gait", "optimize", "--study", study, "--storage", f"sqlite:///{storage}",
           "--sampler", sampler, "--trials", str(trials), "--workers", "1",
           "--target-speed", target_speed, "--duration", f"{trial_duration:g}",
           "--seed", str(seed), "--params", params, "--space", space,
           "--export", str(export), "--quiet"]
    if objective is not None:
        cmd += ["--objective", objective]
    if effort is not None:
        cmd += ["--effort", effort]
    for c in conditions:
        cmd += ["--condition", c]
    for flag, value in (gait_measures or {}).items():
        cmd += [flag, f"{value:g}"]
    if converge is not None:
        cmd += ["--converge-window", str(converge[0]), "--converge-tol", f"{converge[1]:g}"]
    if sigma0 is not None:
        cmd += ["--sigma0", f"{sigma0:g}"]
    return cmd


def set_label(params: str) -> str:
    """A parameter set's short name: a shipped set's name, a TOML file's stem."""
    return Path(params).stem if params.endswith(".toml") else params


def split_case(case: str, flag: str = "--sets") -> tuple[str, dict]:
    """``NAME_OR_FILE[:KEY=VALUE,...]`` as (set, changes), each change checked like a
    parameter file's value; raises ConfigError naming ``flag`` on a malformed case."""
    from geyer_env.controllers import params as pr
    from geyer_env.errors import ConfigError

    name, _, sets = case.partition(":")
    if not name:
        raise ConfigError(f"{flag} {case!r}: expected NAME_OR_FILE[:KEY=VALUE,...]")
    return name, dict(pr.parse_assignment(t) for t in sets.split(",")) if sets else {}


def load_case(case: str, flag: str = "--sets"):
    """A case (:func:`split_case`): a shipped set or a TOML file (relative to the working
    directory or to the repository) with its changes applied, and its label:
    :func:`set_label`, then the changes as written."""
    from geyer_env.controllers import params as pr

    name, changes = split_case(case, flag)
    rel = REPO / name
    p = pr.load(rel if not Path(name).exists() and rel.is_file() else name)
    if changes:
        p = p.with_values(**changes)
    sets = case.partition(":")[2]
    return p, set_label(name) + (f" ({sets})" if sets else "")


def walked_same_set(summary: dict, params: str | Path) -> bool:
    """Whether a run's summary.json records the reflex values and options of ``params`` (a
    shipped name or a file) as they are now: a run is reused for the same set, not for a file
    of the same name whose values changed since."""
    from geyer_env.controllers import params as pr

    try:
        now = pr.load(params)
    except Exception:  # noqa: BLE001 - an unreadable set is not the one walked
        return False
    return (summary.get("reflex") == now.to_dict()["reflex"]
            and summary.get("options") == dict(now.options))


def read_json(path: Path) -> dict:
    return json.loads(Path(path).read_text())


def mean_cycle(run_dir: Path, variable: str, side: str = "both") -> tuple[np.ndarray, ...]:
    """(gait cycle %, mean, SD) of ``variable`` from the ``cycles.csv`` that analyze wrote."""
    pct, mean, sd = [], [], []
    with (Path(run_dir) / "cycles.csv").open() as f:
        for row in csv.DictReader(f):
            if row["variable"] == variable and row["side"] == side:
                pct.append(float(row["gait_cycle_pct"]))
                mean.append(float(row["mean"]))
                sd.append(float(row["sd"]))
    if not pct:
        raise KeyError(f"{variable} ({side}) is not in {run_dir}/cycles.csv")
    return np.array(pct), np.array(mean), np.array(sd)


#: (key, label, format) of the gait columns the example tables start with
GAIT_COLUMNS = [("fell", "fell", ""), ("time_alive_s", "time alive [s]", ".1f"),
                ("speed_m_s", "speed [m/s]", ".3f"),
                ("cadence_steps_per_min", "cadence [steps/min]", ".1f"),
                ("step_length_m", "step length [m]", ".3f")]


def _cell(value, fmt: str) -> str:
    if value is None:
        return "–"
    if isinstance(value, bool):
        return "yes" if value else "no"
    return format(value, fmt)


def markdown_table(rows: list[dict], columns: list[tuple[str, str, str]]) -> str:
    """A markdown table, one line per row (its ``name`` first), columns (key, label, format);
    a missing value is "–", a bool "yes"/"no"."""
    lines = ["| run | " + " | ".join(label for _, label, _ in columns) + " |",
             "|---" * (len(columns) + 1) + "|"]
    for r in rows:
        lines.append(f"| {r['name']} | "
                     + " | ".join(_cell(r.get(k), f) for k, _, f in columns) + " |")
    return "\n".join(lines)


def example_arguments(doc: str, name: str, short_help: str) -> argparse.ArgumentParser:
    """The arguments every example script shares: --duration, --out, --figure, --short,
    --replot (``name``: the default folder runs/NAME and figure NAME.png)."""
    p = argparse.ArgumentParser(description=doc.splitlines()[0])
    p.add_argument("--duration", type=float, default=30.0, help="walk duration [s] (default 30)")
    p.add_argument("--out", default=f"runs/{name}", help="output folder")
    p.add_argument("--figure", default=None, help=f"figure path (default OUT/{name}.png)")
    p.add_argument("--short", action="store_true", help=short_help)
    p.add_argument("--replot", action="store_true",
                   help="only redraw the figure from the results already in OUT")
    return p


def studies_arguments(doc: str, what: str = "the result") -> argparse.ArgumentParser:
    """The arguments of the scripts that read several studies: STUDY ..., --label (one per
    study), --out (markdown, default stdout) and --json (``what`` as JSON)."""
    p = argparse.ArgumentParser(description=doc.splitlines()[0])
    p.add_argument("studies", nargs="+", help="study folders (or their study.json)")
    p.add_argument("--label", action="append", default=None, help="a label per study, in order")
    p.add_argument("--out", default=None, help="write the markdown here (default: stdout)")
    p.add_argument("--json", default=None, help=f"also write {what} as JSON here")
    return p


def study_labels(p: argparse.ArgumentParser, a: argparse.Namespace,
                 default: list[str]) -> list[str]:
    """``--label`` values, or ``default``; a parser error unless there is one per study."""
    labels = a.label or default
    if len(labels) != len(a.studies):
        p.error(f"{len(labels)} --label for {len(a.studies)} studies")
    return labels


def studies_main(doc: str, what: str, analyse, markdown, argv: list[str] | None = None) -> int:
    """The command line of the scripts that pool studies: ``analyse(paths)`` of the STUDY
    arguments gives the result, ``markdown(result, labels)`` its report (see
    :func:`studies_arguments`, :func:`write_report`)."""
    p = studies_arguments(doc, what)
    a = p.parse_args(argv)
    labels = study_labels(p, a, a.studies)
    res = analyse(a.studies)
    write_report(markdown(res, labels), {"labels": labels, **res}, a)
    return 0


def write_report(md: str, data: dict, a: argparse.Namespace) -> None:
    """The markdown to ``--out`` (or stdout) and ``data`` to ``--json`` if given."""
    if a.out:
        Path(a.out).write_text(md + "\n")
    else:
        print(md)
    if a.json:
        Path(a.json).write_text(json.dumps(data, indent=2) + "\n")


def save_figure(fig, path: Path) -> Path:
    """Write a matplotlib figure (110 dpi) and close it."""
    import matplotlib.pyplot as plt

    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
