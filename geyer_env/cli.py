"""Command line: ``geyer-gait simulate``, ``bench``, ``optimize``, ``study-report``,
``analyze``, ``compare`` and ``render``."""

from __future__ import annotations

import argparse
import json
import os
import sys
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "egl")

from geyer_env.cliargs import (  # noqa: E402 (after MUJOCO_GL)
    add_gait_measure_args,
    gait_measure_kwargs,
    positive,
)


class _Parser(argparse.ArgumentParser):
    """argparse with one-line errors."""

    def error(self, message: str):  # type: ignore[override]
        self.exit(2, f"{self.prog}: error: {message}\n")


def build_parser() -> argparse.ArgumentParser:
    p = _Parser(prog="geyer-gait", description="Geyer & Herr (2010) neuromuscular walker.")
    sub = p.add_subparsers(dest="command", required=True, parser_class=_Parser)

    s = sub.add_parser("simulate", help="walk from the GH10 initial state and write the results")
    s.add_argument("--params", default="default",
                   help="shipped parameter set name (gh2010, default, ...) or a TOML file")
    s.add_argument("--set", action="append", default=None, metavar="NAME=VALUE",
                   help="change one reflex parameter or option of --params for this run, e.g. "
                        "--set G_TA=2.0 (repeatable; checked against its allowed range and "
                        "recorded in summary.json as params_overrides)")
    s.add_argument("--duration", type=positive("--duration"), default=10.0,
                   help="simulated seconds (default 10)")
    s.add_argument("--out", default=None, help="output folder (default runs/<params>)")
    s.add_argument("--video", action="store_true", help="also write walk.mp4")
    s.add_argument("--record-hz", type=positive("--record-hz"), default=200.0,
                   help="sampling rate of timeseries.csv (default 200 Hz; <= 1/timestep)")
    s.add_argument("--timestep", type=positive("--timestep"), default=None,
                   help="physics time step in s (default: the model's, 0.0005)")
    s.add_argument("--target-speed", type=positive("--target-speed"), default=None,
                   help="target speed of the fitness [m/s] (default 1.3; refused with a "
                        "self-selected objective such as gait-self-selected: no target speed)")
    s.add_argument("--seed", type=int, default=0,
                   help="seed of the conditions' random numbers (spasticity), stored with the "
                        "results (the model is otherwise deterministic)")
    s.add_argument("--condition", action="append", default=None, metavar="NAME|FILE",
                   help="apply a condition (shipped name such as aged, exo-ankle, or a TOML "
                        "file); repeat to combine")
    add_gait_measure_args(s)
    s.add_argument("--contact", choices=("mujoco", "geyer"), default="mujoco",
                   help="ground contact: MuJoCo's soft contact (default) or Geyer's own law "
                        "(needs --timestep <= 2e-05; that is its default)")
    s.add_argument("--quiet", action="store_true", help="no progress bar")

    b = sub.add_parser("bench", help="time a bare mj_step against the full step")
    b.add_argument("--json", action="store_true", help="print one JSON line")
    b.add_argument("--duration", type=positive("--duration"), default=5.0,
                   help="simulated seconds per timing (default 5)")
    b.add_argument("--repeats", type=int, default=5, help="timings per path (median, default 5)")
    b.add_argument("--timestep", type=positive("--timestep"), default=None,
                   help="physics time step in s (default: the model's)")
    b.add_argument("--params", default="default", help="parameter set to walk with")
    b.add_argument("--contact", choices=("mujoco", "geyer"), default="mujoco",
                   help="ground contact model (default mujoco)")
    b.add_argument("--condition", action="append", default=None, metavar="NAME|FILE",
                   help="apply a condition (repeatable)")
    b.add_argument("--memory-check", type=float, default=30.0,
                   help="simulated seconds of the memory check (0 = skip; default 30)")

    o = sub.add_parser("optimize", help="tune the reflex parameters on an Optuna study")
    o.add_argument("--study", required=True, help="study name (default storage "
                   "runs/studies/NAME.db)")
    o.add_argument("--storage", default=None, help="Optuna storage URL (default: sqlite file "
                   "runs/studies/NAME.db)")
    o.add_argument("--sampler", required=True, choices=["gbrt-ei", "cmaes", "tpe", "random"])
    o.add_argument("--trials", type=int, required=True,
                   help="total number of trials the study should reach")
    o.add_argument("--workers", type=int, default=1, help="worker processes (default 1)")
    o.add_argument("--target-speed", type=positive("--target-speed"), default=None,
                   help="target speed of the fitness [m/s]: required with a target-speed "
                        "objective (thesis, gait), refused with a self-selected one "
                        "(gait-self-selected: the walker chooses its own speed)")
    o.add_argument("--duration", type=positive("--duration"), default=10.0,
                   help="simulated seconds per trial (default 10)")
    o.add_argument("--params", default="default", help="starting set: name or TOML file")
    o.add_argument("--space", default="table1", help="parameter space: name or TOML file "
                   "(default table1: GH10 Table I ranges)")
    o.add_argument("--condition", action="append", default=None, metavar="NAME|FILE",
                   help="apply a condition to every trial (repeatable); a space file may name "
                        "its fields, e.g. [space.\"exo.peak_torque_Nm\"]")
    o.add_argument("--seed", type=int, default=0, help="sampler seed (default 0)")
    o.add_argument("--export", default=None, help="write the best parameters to this TOML file")
    o.add_argument("--heartbeat", type=int, default=5,
                   help="heartbeat interval of running trials [s] (grace period 3x; default 5)")
    add_gait_measure_args(o)
    o.add_argument("--sigma0", type=positive("--sigma0"), default=None, metavar="F",
                   help="CMA-ES' initial step size as a fraction of each parameter's range "
                        "(default: Optuna's 1/6)")
    o.add_argument("--popsize", type=int, default=None, metavar="N",
                   help="CMA-ES' population: trials per generation, in 2..10000 (default: "
                        "Optuna's 4 + floor(3 ln n) for n parameters); a larger population "
                        "searches more globally (IPOP-CMA-ES restarts double it)")
    o.add_argument("--converge-window", type=int, default=None, metavar="N",
                   help="stop before --trials once the best fitness rose by less than "
                        "--converge-tol over the last N complete trials (default: off)")
    o.add_argument("--converge-tol", type=positive("--converge-tol"), default=0.01,
                   metavar="F", help="fitness points of the --converge-window rule "
                   "(default 0.01)")
    o.add_argument("--converge-settle", type=positive("--converge-settle"), default=None,
                   metavar="F", help="the --converge-window rule also waits until the median "
                   "fitness of those N trials lies within F points of the best (default 10 x "
                   "--converge-tol): a lucky early best does not stop a search whose trials "
                   "still mostly fall")
    o.add_argument("--no-cutoffs", action="store_true",
                   help="run every trial to the end (default: the thesis' early cut-offs: "
                        "posture, hip window, foot angles, behind the best trial)")
    o.add_argument("--quiet", action="store_true", help="no progress bar")

    r = sub.add_parser("study-report", help="figures and a CSV of a study's trials")
    r.add_argument("study", help="study name")
    r.add_argument("--storage", default=None, help="Optuna storage URL (default: sqlite file "
                   "runs/studies/NAME.db)")
    r.add_argument("--out", default=None, help="output folder (default runs/studies/NAME)")
    r.add_argument("--export", default=None, metavar="FILE",
                   help="also write the best trial's parameters to this TOML file")
    r.add_argument("--budget", type=int, default=None, metavar="N",
                   help="with --export: the best of the study's first N trials (compare studies "
                        "at the same number of evaluations)")
    r.add_argument("--walk-check", type=float, default=None, metavar="S",
                   help="with --export: the best trial whose set walks S seconds under the "
                        "study's conditions without falling (trials are walked best first; "
                        "those that fell are named in the header)")
    r.add_argument("--header", default=None, metavar="FILE",
                   help="with --export: a text file whose lines open the exported file's "
                        "header as comments (what the set is, how to walk it, the search "
                        "command), before the generated lines")
    a = sub.add_parser("study-archive", help="write a study to a JSON-lines archive that "
                       "study-restore turns back into a resumable study (for version control "
                       "or another machine)")
    a.add_argument("study", help="study name")
    a.add_argument("--storage", default=None, help="Optuna storage URL (default: sqlite file "
                   "runs/studies/NAME.db)")
    a.add_argument("--out", required=True, metavar="FILE", help="archive to write (replaced "
                   "whole: written to FILE.tmp, then renamed)")
    a.add_argument("--keep-sampler-state", type=int, default=50, metavar="N",
                   help="keep the sampler's pickled state on the newest N complete trials "
                        "only (CMA-ES restores from the newest; default 50)")
    a.add_argument("--slim-failed", action="store_true",
                   help="write failed trials as number, state, times and failure reason only "
                        "(no parameters): trial numbers, --budget and the resumed search are "
                        "unchanged, the file is much smaller")
    rs = sub.add_parser("study-restore", help="recreate a study from a study-archive file; "
                        "optimize then continues it")
    rs.add_argument("archive", help="archive file written by study-archive")
    rs.add_argument("--study", default=None, help="name of the restored study (default: the "
                    "archived name)")
    rs.add_argument("--storage", default=None, help="Optuna storage URL (default: sqlite file "
                    "runs/studies/NAME.db)")
    from geyer_env.analysis.cli import add_subcommands

    add_subcommands(sub)
    return p


def cmd_simulate(args: argparse.Namespace) -> int:
    import numpy as np

    from geyer_env import MODEL_VERSION, paths
    from geyer_env import conditions as cn
    from geyer_env.controllers import params as pr
    from geyer_env.errors import ConfigError
    from geyer_env.fitness import Task, target_speed_for
    from geyer_env.simulation import Simulation
    from geyer_env.summary import file_sha256, package_versions, summarize

    params = pr.load(args.params)
    if params.defaulted:
        print(f"note: {params.defaulted_note()}", file=sys.stderr)
    overrides = dict(pr.parse_assignment(t) for t in args.set or [])
    if overrides:
        params = params.with_values(**overrides)
    conditions = cn.resolve(args.condition)
    measures = gait_measure_kwargs(args)
    target = target_speed_for(measures["objective"], args.target_speed, default=1.3)
    task = Task(target_speed=target, duration=args.duration, **measures)
    sim = Simulation(params, timestep=args.timestep, task=task, contact=args.contact,
                     conditions=conditions, seed=args.seed)
    dt = sim.dt
    if args.record_hz > 1.0 / dt + 1e-9:
        raise ConfigError(f"--record-hz {args.record_hz:g} exceeds the simulation rate "
                          f"{1.0 / dt:g} Hz")
    every = max(1, int(round(1.0 / (args.record_hz * dt))))
    out = Path(args.out or Path("runs") / "+".join([params.name] + conditions.names))
    out.mkdir(parents=True, exist_ok=True)

    bar = None
    if not args.quiet:
        from tqdm import tqdm

        bar = tqdm(total=round(args.duration, 3), unit="s", desc="simulating",
                   bar_format="{desc}: {percentage:3.0f}%|{bar}| {n:.1f}/{total:.1f} s "
                              "[{elapsed}<{remaining}]", file=sys.stderr)

    def progress(t: float) -> None:
        if bar is not None:
            bar.n = round(t, 3)
            bar.refresh()

    res = sim.run(args.duration, record=True, record_every=every, progress=progress)
    if bar is not None:
        bar.close()

    summary = summarize(res, sim.biped.body_weight, conditions)
    summary.setdefault("conditions", [])
    summary.update({
        "params_name": params.name,
        "params_source": params.source,
        "params_overrides": overrides,
        "params_defaulted_tables": list(params.defaulted),
        "reflex": params.to_dict()["reflex"],  # with the swing-knee gains of rf_bfsh
        "options": params.options,
        "seed": args.seed,
        "duration_requested_s": args.duration,
        "timestep_s": dt,
        "contact": args.contact,
        "objective": task.objective,
        "effort": task.effort,
        "gait_measures": task.gait_measure_record(),
        "fitness_weights": task.weights(),
        # the fitness' terms summed over the walk (fitness points; fitness = alive - the rest)
        "fitness_terms": res.terms,
        # speed_mode, v_min_m_s and target_speed_m_s (None when self-selected)
        **task.speed_record(),
        # self-selected: what its cost per distance came from (energy, hip distance, ...)
        **({"self_selected": res.self_selected} if task.self_selected else {}),
        "record_hz": 1.0 / (every * dt),
        "model_version": MODEL_VERSION,
        "model_sha256": file_sha256(paths.model_path()),
        "versions": package_versions(),
        "timeseries": "timeseries.csv",
    })
    header = ",".join(res.columns)
    np.savetxt(out / "timeseries.csv", res.records, delimiter=",", header=header, comments="",
               fmt="%.9g")
    if args.video:
        from geyer_env.model import load_biped
        from geyer_env.render import write_video

        qcols = [i for i, c in enumerate(res.columns) if c.startswith("qpos_")]
        n = write_video(out / "walk.mp4", load_biped(visual=True).model, res.records[:, qcols],
                        res.column("time"))
        summary["video"] = "walk.mp4"
        summary["video_frames"] = n
    (out / "summary.json").write_text(json.dumps(summary, indent=2) + "\n")
    status = f"fell ({summary['fall_reason']}) at" if summary["fell"] else "walked"
    speed = summary["mean_speed_m_s"]
    cad = summary["cadence_steps_per_min"]
    print(f"{status} {summary['time_alive_s']:.2f} s, {summary['distance_m']:.2f} m, "
          f"mean speed {speed:.3f} m/s"
          + (f", cadence {cad:.1f} steps/min" if cad is not None else "")
          + f"; results in {out}")
    return 0


def cmd_bench(args: argparse.Namespace) -> int:
    from geyer_env.bench import format_table, measure
    from geyer_env.errors import ConfigError

    if args.repeats < 1:
        raise ConfigError(f"--repeats must be >= 1, got {args.repeats}")
    r = measure(duration=args.duration, repeats=args.repeats, params=args.params,
                timestep=args.timestep, memory_check_s=args.memory_check,
                contact=args.contact, conditions=args.condition)
    if args.json:
        print(json.dumps(r))
    else:
        print(format_table(r))
    return 0


def cmd_optimize(args: argparse.Namespace) -> int:
    from geyer_env.optimize.study import Config, optimize

    try:
        r = optimize(Config(study=args.study, storage=args.storage, sampler=args.sampler,
                            trials=args.trials, workers=args.workers,
                            target_speed=args.target_speed, duration=args.duration,
                            params=args.params, space=args.space, seed=args.seed,
                            export=args.export, heartbeat=args.heartbeat, quiet=args.quiet,
                            cutoffs=not args.no_cutoffs, sigma0=args.sigma0,
                            popsize=args.popsize,
                            converge_window=args.converge_window,
                            converge_tol=args.converge_tol,
                            converge_settle=args.converge_settle,
                            conditions=tuple(args.condition or ()),
                            **gait_measure_kwargs(args)))
    except KeyboardInterrupt:
        print("geyer-gait optimize: interrupted; run the same command again to continue",
              file=sys.stderr)
        return 130
    best = "none" if r["best"] is None else f"{r['best']:.4f} (trial {r['best_number']})"
    print(f"study {r['study']}: {r['complete']} complete, {r['fail']} failed trials; best "
          f"fitness {best}; storage {r['storage']}"
          + (f"; best parameters in {r['export']}" if "export" in r else "")
          + (f", best conditions in {', '.join(r['export_conditions'])}"
             if "export_conditions" in r else "")
          + (f"; converged: best rose {r['converged']['gain_over_window']:.4g} over the last "
             f"{r['converged']['window']} complete trials" if r.get("converged") else ""))
    return 0


def cmd_study_report(args: argparse.Namespace) -> int:
    from geyer_env.errors import ConfigError
    from geyer_env.optimize.report import write_report

    if args.budget is not None and args.export is None:
        raise ConfigError("--budget applies to --export only")
    if args.walk_check is not None and args.export is None:
        raise ConfigError("--walk-check applies to --export only")
    if args.header is not None and args.export is None:
        raise ConfigError("--header applies to --export only")
    preamble = "" if args.header is None else _read_header(args.header)
    if args.export is not None:  # first: a bad --budget is refused before anything is written
        import optuna

        from geyer_env.optimize.study import export_best, load_existing

        optuna.logging.set_verbosity(optuna.logging.WARNING)
        path = export_best(load_existing(args.study, args.storage), args.export,
                           budget=args.budget, walk_s=args.walk_check, preamble=preamble)
        print(f"best parameters written to {path}")
    out = write_report(args.study, storage=args.storage, out=args.out)
    print(f"report of study {args.study} in {out}")
    return 0


def _read_header(path: str) -> str:
    """The text of ``study-report --header FILE`` (UTF-8), refused with a one-line error when
    the file is missing, not text or empty."""
    from geyer_env.errors import ConfigError

    try:
        text = Path(path).read_text(encoding="utf-8")
    except FileNotFoundError:
        raise ConfigError(f"--header {path}: no such file") from None
    except (OSError, UnicodeDecodeError) as e:
        raise ConfigError(f"--header {path}: not a readable UTF-8 text file ({e})") from None
    if not text.strip():
        raise ConfigError(f"--header {path}: the file is empty")
    return text


def cmd_study_archive(args: argparse.Namespace) -> int:
    import optuna

    from geyer_env.optimize.archive import archive
    from geyer_env.optimize.study import load_existing

    optuna.logging.set_verbosity(optuna.logging.WARNING)
    r = archive(load_existing(args.study, args.storage), args.out, args.keep_sampler_state,
                args.slim_failed)
    slim = f", {r['n_failed']} failed without parameters" if args.slim_failed else ""
    print(f"study {args.study}: {r['n_trials']} trials archived in {r['path']} "
          f"({r['bytes'] / 1024:.0f} KiB{slim})")
    return 0


def cmd_study_restore(args: argparse.Namespace) -> int:
    import optuna

    from geyer_env.optimize.archive import read_archive, restore
    from geyer_env.optimize.study import check_study_name, storage_url

    optuna.logging.set_verbosity(optuna.logging.WARNING)
    name = args.study or read_archive(Path(args.archive))[0]["study_name"]
    check_study_name(name)
    url = storage_url(name, args.storage)
    study = restore(args.archive, url, name)
    print(f"study {name} restored with {len(study.trials)} trials into {url}")
    return 0


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    from geyer_env.errors import ConfigError

    commands = {"simulate": cmd_simulate, "bench": cmd_bench, "optimize": cmd_optimize,
                "study-report": cmd_study_report, "study-archive": cmd_study_archive,
                "study-restore": cmd_study_restore}
    from geyer_env.analysis import cli as analysis_cli

    commands.update(dict.fromkeys(analysis_cli.COMMANDS, analysis_cli.run))
    try:
        return commands[args.command](args)
    except ConfigError as e:
        print(f"geyer-gait {args.command}: error: {e}", file=sys.stderr)
        return 2
    except OSError as e:
        print(f"geyer-gait {args.command}: error: {e}", file=sys.stderr)
        return 2
    except RuntimeError as e:  # optimize: OptimizeError (a worker failed)
        if type(e).__name__ != "OptimizeError":
            raise
        print(f"geyer-gait {args.command}: error: {e}", file=sys.stderr)
        return 1


if __name__ == "__main__":
    sys.exit(main())
