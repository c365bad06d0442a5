"""Can the aged walker confirm the literature's ageing trends at all, and at what cost?

A reachability search, not a model of ageing: the trials are scored by the trends themselves
(fitted to the answer), so a count it reaches says what the model *can* do under ``--condition
aged``, never what ageing predicts. It separates "the aged muscles cannot walk that way" from
"the effort criterion does not choose to".

    python experiments/trend_reach.py --young runs/aged_vs_young-metabolic/young \\
        --start aged-1.3-metabolic --target-speed 1.3 --out runs/trend_reach/aged-1.3 \\
        [--condition aged ...] [--space table1] [--sampler tpe|cmaes] [--trials 800] \\
        [--trial-duration 20] [--seed 1] [--walk 60] [--also-young RUN ...] [--fit-all-young]
        [--count-cap N]

Each trial walks the start set with the sampler's values (``--space``) for ``--trial-duration``
s under the conditions, with the fitness of the metabolic studies (Umberger effort, no gait
measures) as the tie-break, and is valued

* fell: time alive / duration - 1 (in [-1, 0));
* walked, mean speed off the target by more than 0.05 m/s (the rule of a valid aged model):
  0.5 (1 - min(1, |v - v_target| / v_target)) (in [0, 0.5]);
* walked on target: 1 + (trends of the 23 confirmed against ``--young``) + fitness / 100;
  with ``--fit-all-young``: 1 + (mean count against ``--young`` and every ``--also-young``
  walk) + fitness / 100 / (number of those walks), the literature's trends being differences
  between groups, not between two walkers,

so that on-target trials always rank by their count first, then by fitness. ``--count-cap N``
scores a count above N as N: the search then looks for the best fitness among the gaits that
confirm at least N (the price of N trends). The study is an
Optuna SQLite file ``OUT/study.db`` (resumable). Afterwards the ``--walk-top K`` best on-target
trials are written as ``OUT/top-k.toml``, walked ``--walk`` s (``simulate``) into ``OUT/top-k``,
analysed, and compared with ``--young`` (``compare``: the count that is reported); the best of
those walks (on target, most trends) is also compared with each ``--also-young`` walk (is the
count particular to one young model?). ``OUT/summary.md`` and ``OUT/result.json`` give
the count, the speed, the metabolic cost of transport against the start's, and the trade-off:
for each count reached in the trials, the best fitness and cost of transport among them.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

from aged_fitness import SPEED_TOL  # noqa: E402  (the +-0.05 m/s of a valid aged model)
from runner import REPO, read_json, run, simulate_cmd  # noqa: E402

STUDY = "trend-reach"
TRENDS = Path("aging") / "boyer2017_trends.csv"


def trend_rows() -> list[dict]:
    from geyer_env.analysis import reference as rf

    root = rf.default_root()
    if root is None or not (root / TRENDS).is_file():
        raise SystemExit("trend_reach: no reference folder with aging/boyer2017_trends.csv "
                         "(set GEYER_REFERENCE_DIR)")
    return rf.load_trends(root / TRENDS)


def within_target(speed: float | None, target: float) -> bool:
    """A walk's mean speed within SPEED_TOL of ``target`` (inclusive): a valid aged gait."""
    return speed is not None and abs(speed - target) <= SPEED_TOL + 1e-9


def trial_value(fell: bool, time_alive: float, duration: float, speed: float | None,
                target: float, confirmed: float | None, fitness: float) -> float:
    """The trial's value (module docstring): fallen < off target < on target, then count,
    then fitness. ``confirmed``: the (capped, possibly mean) count; ``fitness`` in [0, 100)."""
    if fell:
        return time_alive / duration - 1.0
    if not within_target(speed, target) or confirmed is None:
        err = 1.0 if speed is None else min(1.0, abs(speed - target) / target)
        return 0.5 * (1.0 - err)
    return 1.0 + confirmed + fitness / 100.0


def make_objective(youngs: list, rows: list[dict], start, space, conditions: list[str],
                   target: float, duration: float, cap: float | None = None):
    """The Optuna objective of the search (module docstring): the count against the first of
    ``youngs`` (Analyses) is recorded, the mean count over all of them is fitted."""
    from geyer_env import conditions as cn
    from geyer_env.analysis import compare as cp
    from geyer_env.analysis.cycles import result_run
    from geyer_env.analysis.report import Analysis
    from geyer_env.errors import ConfigError
    from geyer_env.fitness import Task
    from geyer_env.simulation import Simulation
    from geyer_env.summary import summarize

    task = Task(target_speed=target, duration=duration, effort="umberger")
    cond = cn.resolve(conditions)

    def objective(trial) -> float:
        values = {n: trial.suggest_float(n, r.low, r.high, log=r.log)
                  for n, r in space.ranges.items()}
        sim = Simulation(start.with_values(**values), task=task, conditions=cond)
        every = max(1, int(round(1.0 / (500 * sim.dt))))  # 500 Hz, as the studies record
        res = sim.run(duration, record=True, record_every=every)
        s = summarize(res, sim.biped.body_weight, cond)
        speed = s["mean_speed_m_s"] if s["steady_state"] else None
        confirmed = None
        trial.set_user_attr("fell", bool(res.fell))
        trial.set_user_attr("time_alive_s", float(res.time_alive))
        trial.set_user_attr("fitness", float(res.episode_return))
        trial.set_user_attr("speed_m_s", speed)
        trial.set_user_attr("cost_of_transport", s["cost_of_transport_umberger_J_per_kg_m"])
        if not res.fell and speed is not None:
            try:
                b = Analysis(result_run(res, s, sim.biped.body_mass), youngs[0].skip)
            except ConfigError:  # too few cycles to analyse
                b = None
            if b is not None:
                tables = [cp.trend_table(y, b, rows) for y in youngs]
                counts = [sum(t["confirmed"] for t in table) for table in tables]
                mean = sum(counts) / len(counts)
                confirmed = mean if cap is None else min(mean, cap)
                trial.set_user_attr("confirmed", counts[0])
                trial.set_user_attr("confirmed_mean", mean)
                trial.set_user_attr("confirmed_metrics",
                                    [t["metric"] for t in tables[0] if t["confirmed"]])
        return trial_value(res.fell, res.time_alive, duration, speed, target, confirmed,
                           res.episode_return / len(youngs))

    return objective


def on_target(trial, target: float) -> bool:
    a = trial.user_attrs
    return (trial.value is not None and not a.get("fell") and a.get("confirmed") is not None
            and within_target(a.get("speed_m_s"), target))


def trade_off(trials: list, target: float) -> list[dict]:
    """Per count reached on target: how many trials, and the best fitness and lowest cost of
    transport among them (the price of each further trend)."""
    by: dict[int, list] = {}
    for t in trials:
        if on_target(t, target):
            by.setdefault(int(t.user_attrs["confirmed"]), []).append(t)
    out = []
    for n in sorted(by):
        ts = by[n]
        cots = [t.user_attrs["cost_of_transport"] for t in ts
                if t.user_attrs.get("cost_of_transport") is not None]
        out.append({"confirmed": n, "trials": len(ts),
                    "best_fitness": max(t.user_attrs["fitness"] for t in ts),
                    "lowest_cost_of_transport": min(cots) if cots else None})
    return out


def search(args: argparse.Namespace, out: Path) -> tuple:
    """Run (or resume) the study; returns (study, start set)."""
    import optuna

    from geyer_env import conditions as cn
    from geyer_env.analysis.report import Analysis
    from geyer_env.controllers import params as pr
    from geyer_env.optimize import samplers as sm
    from geyer_env.optimize import space as spc

    start = pr.load(args.start)
    space = spc.load(args.space, cn.resolve(args.condition))
    unknown = [n for n in space.ranges if n not in pr.REFLEX]
    if unknown:
        raise SystemExit(f"trend_reach: --space {args.space}: only reflex parameters are "
                         f"searched here, not {', '.join(unknown)}")
    fitted = [args.young, *(args.also_young if args.fit_all_young else [])]
    youngs = [Analysis(y, 3) for y in fitted]
    config = {"young": str(Path(args.young).resolve()), "start": start.name,
              "fit": "all-young" if args.fit_all_young else "young",
              "fitted_young": [str(Path(y).resolve()) for y in fitted[1:]],
              "count_cap": args.count_cap,
              "start_reflex": start.reflex, "conditions": list(args.condition),
              "space": args.space, "sampler": args.sampler, "seed": args.seed,
              "target_speed_m_s": args.target_speed, "trial_duration_s": args.trial_duration}
    storage = f"sqlite:///{out / 'study.db'}"
    dists = space.distributions()
    sampler = sm.make_sampler(args.sampler, seed=args.seed, worker_seed=args.seed,
                              space=dists, start={n: start.reflex[n] for n in dists})
    optuna.logging.set_verbosity(optuna.logging.WARNING)
    study = optuna.create_study(study_name=STUDY, storage=storage, direction="maximize",
                                sampler=sampler, load_if_exists=True)
    stored = study.user_attrs.get("config")
    if stored is not None:  # searches from before --fit-all-young fitted one young walk
        stored = {"fit": "young", "fitted_young": [], "count_cap": None, **stored}
    if stored is None:
        study.set_user_attr("config", config)
        from geyer_env.summary import package_versions

        study.set_user_attr("versions", package_versions())
        study.enqueue_trial({n: min(max(start.reflex[n], d.low), d.high)
                             for n, d in dists.items()})
    elif stored != (as_stored := json.loads(json.dumps(config))):
        diff = [k for k in as_stored if stored.get(k) != as_stored[k]]
        raise SystemExit(f"trend_reach: {out / 'study.db'} holds a search with other settings "
                         f"({', '.join(diff)}); use another --out")
    done = len([t for t in study.trials if t.state.is_finished()])
    if done < args.trials:
        study.optimize(make_objective(youngs, trend_rows(), start, space, args.condition,
                                      args.target_speed, args.trial_duration, args.count_cap),
                       n_trials=args.trials - done, catch=(Exception,))
    return study, start


def compare(young: str | Path, walk: Path, figures: Path | None = None) -> dict:
    """``compare`` of ``walk`` against ``young``: its trend table (and overlay figures into
    ``figures`` when given)."""
    cmd = ["geyer-gait", "compare", str(young), str(walk), "--json"]
    cmd += ["--out", str(figures)] if figures else ["--no-figures"]
    return json.loads(run(cmd, REPO))


def walk_cmd(args: argparse.Namespace, walk: Path, params: str) -> list[str]:
    """``simulate`` of ``params`` for ``--walk`` s, its summary's fitness the trials' (Umberger
    effort at the target speed, over the walk)."""
    return simulate_cmd(str(walk), params, args.condition, args.walk) + [
        "--effort", "umberger", "--target-speed", f"{args.target_speed:g}"]


def walk_record(walk: Path, target: float) -> dict:
    """What a walk's ``summary.json`` says of it (fitness: the trials' criterion)."""
    summary = read_json(walk / "summary.json")
    return {"walk": str(walk), "fell": summary["fell"], "fitness": summary["fitness"],
            "speed_m_s": summary["mean_speed_m_s"],
            "cost_of_transport": summary["cost_of_transport_umberger_J_per_kg_m"],
            "on_target": not summary["fell"] and within_target(summary["mean_speed_m_s"],
                                                               target)}


def against_others(walk: Path, also_young: list[str]) -> dict:
    """The walk's count against each ``--also-young`` walk, their number, mean and range."""
    others = [compare(y, walk)["confirmed"] for y in also_young]
    if not others:
        return {}
    return {"against_also_young": [{"young": str(y), "confirmed": n}
                                   for y, n in zip(also_young, others, strict=True)],
            "also_young_n": len(others), "also_young_mean": sum(others) / len(others),
            "also_young_range": [min(others), max(others)]}


def walk_trial(args: argparse.Namespace, out: Path, study, start, trial, tag: str) -> dict:
    """Write ``trial``'s set as OUT/TAG.toml, walk it ``--walk`` s into OUT/TAG, score it
    against ``--young``."""
    from geyer_env.controllers import params as pr

    values = {n: v for n, v in trial.params.items() if n in pr.REFLEX}
    path = out / f"{tag}.toml"
    path.write_text(start.with_values(**values).to_toml(
        f"trend_reach.py: on-target trial {trial.number} of {len(study.trials)} "
        f"(confirmed {trial.user_attrs['confirmed']}/23 in {args.trial_duration:g} s; "
        f"start {start.name}, conditions {args.condition}, seed {args.seed}). A reachability "
        f"search scored by the trends themselves: not a model of ageing."))
    pr.load(path)
    walk = out / tag
    run(walk_cmd(args, walk, str(path)), REPO)
    res = {"trial": trial.number, "trial_confirmed": trial.user_attrs["confirmed"],
           "params": str(path), **walk_record(walk, args.target_speed)}
    if not res["fell"]:
        run(["geyer-gait", "analyze", str(walk), "--no-figures"], REPO)
        t = compare(args.young, walk, out / f"{tag}-compare")
        res["confirmed"] = t["confirmed"]
        res["metrics"] = [x["metric"] for x in t["trends"] if x["confirmed"]]
    return res


def walk_and_score(args: argparse.Namespace, out: Path, study, start) -> dict:
    """Walk the ``--walk-top`` best on-target trials; the best of them (most trends confirmed
    over the walk on target, then the trial's value) is compared with the other young walks."""
    good = sorted((t for t in study.trials if on_target(t, args.target_speed)),
                  key=lambda t: t.value, reverse=True)
    res: dict = {"trials": len(study.trials), "on_target_trials": len(good),
                 "trade_off": trade_off(study.trials, args.target_speed)}
    if not good:
        return res
    walks = [walk_trial(args, out, study, start, t, f"top-{k + 1}")
             for k, t in enumerate(good[:args.walk_top])]
    res["walked"] = walks
    _, best = max(enumerate(walks), key=lambda kw: (kw[1]["on_target"],
                                                     kw[1].get("confirmed", -1), -kw[0]))
    res.update({"best_trial": best["trial"], **{k: v for k, v in best.items() if k != "trial"}})
    if not best["fell"]:
        res.update(against_others(Path(best["walk"]), args.also_young))
    return res


def start_walk(args: argparse.Namespace, out: Path) -> dict:
    """The start set walked and scored the same way (the effort-optimal aged model)."""
    walk = out / "start-walk"
    done = read_json(walk / "summary.json") if (walk / "summary.json").is_file() else {}
    if not (done.get("effort") == "umberger" and done.get("duration_requested_s") == args.walk):
        run(walk_cmd(args, walk, args.start), REPO)
    res = walk_record(walk, args.target_speed)
    if not res["fell"]:
        run(["geyer-gait", "analyze", str(walk), "--no-figures"], REPO)
        res["confirmed"] = compare(args.young, walk)["confirmed"]
        res.update(against_others(walk, args.also_young))
    return res


def _f(x, fmt: str) -> str:
    return "–" if x is None else format(x, fmt)


def markdown(res: dict) -> str:
    c = res["config"]
    s, b = res["start"], res["search"]
    lines = [f"Reachability search (scored by the trends: not a model of ageing): start "
             f"`{c['start']}`, conditions {c['conditions']}, {c['target_speed_m_s']} m/s, "
             f"space {c['space']}, {c['sampler']} seed {c['seed']}, {b['trials']} trials of "
             f"{c['trial_duration_s']:g} s ({b['on_target_trials']} on target); young walk "
             f"`{c['young']}`"
             + (f", fitted: the mean count over it and {len(c['fitted_young'])} other young "
                "walks" if c.get("fit") == "all-young" else "")
             + (f"; counts above {c['count_cap']} scored as {c['count_cap']}"
                if c.get("count_cap") is not None else "") + ".", "",
             "| | confirmed / 23 | speed [m/s] | cost of transport [J/(kg m)] | fitness |",
             "|---|---|---|---|---|",
             f"| start | {_f(s.get('confirmed'), 'd')} | {_f(s['speed_m_s'], '.3f')} | "
             f"{_f(s['cost_of_transport'], '.2f')} | {_f(s.get('fitness'), '.2f')} |"]
    if s.get("also_young_range"):
        lo, hi = s["also_young_range"]
        lines.append(f"| start against the {s['also_young_n']} other young walks | "
                     f"{s['also_young_mean']:.1f} ({lo}–{hi}) | | | |")
    if "best_trial" in b:
        lines.append(f"| best (trial {b['best_trial']}; {b['trial_confirmed']} in the trial) | "
                     f"{'fell' if b['fell'] else _f(b.get('confirmed'), 'd')} | "
                     f"{_f(b['speed_m_s'], '.3f')} | {_f(b['cost_of_transport'], '.2f')} | "
                     f"{_f(b.get('fitness'), '.2f')} |")
        if b.get("against_also_young"):
            lo, hi = b["also_young_range"]
            lines.append(f"| best against the {b['also_young_n']} other young "
                         f"walks | {b['also_young_mean']:.1f} ({lo}–{hi}) | | | |")
    if len(b.get("walked", [])) > 1:
        lines += ["", "| walked trial | confirmed in the trial | confirmed over the walk | "
                  "speed [m/s] | cost of transport [J/(kg m)] | fitness |",
                  "|---|---|---|---|---|---|"]
        for w in b["walked"]:
            lines.append(f"| {w['trial']} | {w['trial_confirmed']} | "
                         f"{'fell' if w['fell'] else _f(w.get('confirmed'), 'd')} | "
                         f"{_f(w['speed_m_s'], '.3f')} | {_f(w['cost_of_transport'], '.2f')} | "
                         f"{_f(w.get('fitness'), '.2f')} |")
    lines += ["", "| confirmed in the trial | trials | best fitness | lowest cost of transport |",
              "|---|---|---|---|"]
    for row in b["trade_off"]:
        lines.append(f"| {row['confirmed']} | {row['trials']} | {row['best_fitness']:.2f} | "
                     f"{_f(row['lowest_cost_of_transport'], '.2f')} |")
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--young", required=True, help="the young model's walk (a simulate folder)")
    p.add_argument("--start", required=True, help="the aged start set (name or file)")
    p.add_argument("--target-speed", type=float, required=True, help="target speed [m/s]")
    p.add_argument("--condition", action="append", default=None, metavar="NAME|FILE",
                   help="conditions of the aged walker (default: aged)")
    p.add_argument("--space", default="table1", help="search space (default table1)")
    p.add_argument("--sampler", choices=("tpe", "cmaes"), default="tpe")
    p.add_argument("--trials", type=int, default=800)
    p.add_argument("--trial-duration", type=float, default=20.0, help="seconds per trial")
    p.add_argument("--seed", type=int, default=1)
    p.add_argument("--walk", type=float, default=60.0, help="seconds of the final walks")
    p.add_argument("--also-young", nargs="*", default=[], metavar="RUN",
                   help="other young walks to score the best against")
    p.add_argument("--fit-all-young", action="store_true",
                   help="fit the mean count against --young and every --also-young walk")
    p.add_argument("--walk-top", type=int, default=1, metavar="K",
                   help="walk the K best on-target trials --walk s (default 1)")
    p.add_argument("--count-cap", type=int, default=None, metavar="N",
                   help="score counts above N as N (then the fitness decides)")
    p.add_argument("--out", required=True)
    args = p.parse_args(argv)
    args.condition = args.condition or ["aged"]
    if args.trials < 1 or args.trial_duration <= 0 or args.walk <= 0 or args.walk_top < 1:
        p.error("--trials, --trial-duration, --walk and --walk-top must be positive")
    if args.count_cap is not None and not (0 <= args.count_cap <= 23):
        p.error(f"--count-cap {args.count_cap} is outside [0, 23]")
    if not (0.2 <= args.target_speed <= 3.0):
        p.error(f"--target-speed {args.target_speed} is outside [0.2, 3.0] m/s")
    from geyer_env.errors import ConfigError

    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    try:
        study, start = search(args, out)
    except ConfigError as e:  # a bad --young, --start, --space or --condition: one line
        raise SystemExit(f"trend_reach: {e}") from None
    res = {"config": study.user_attrs["config"], "versions": study.user_attrs.get("versions"),
           "start": start_walk(args, out), "search": walk_and_score(args, out, study, start)}
    (out / "result.json").write_text(json.dumps(res, indent=2) + "\n")
    text = markdown(res)
    (out / "summary.md").write_text(text)
    print(text, end="")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
