"""Does the fitness decide the aged-versus-young trends? Re-adapt all three models with one
effort term and several optimiser seeds, then score each seed's trio on the 23 trends.

    python experiments/aged_fitness.py [--effort umberger|activation2|...] [--seeds 1 2]
                                       [--trials 800] [--trial-duration 20] [--walk 60]
                                       [--limit-penalty W] [--grf-penalty W] [--grf-max BW]
                                       [--head-penalty W] [--head-height M]
                                       [--start young-1.3-thesis] [--out runs/aged_fitness]
                                       [--short] [--readapt global|local]
                                       [--aged-condition NAME ...] [--aged-start PARAMS]
                                       [--aged-space SPACE]

For each seed: three ``geyer-gait optimize`` studies from ``--start`` (default ``young-1.3-thesis``;
TPE, Table I space, one worker, so a study is reproducible from its seed): young at 1.3 m/s
healthy, aged at 1.0 and 1.3 m/s under ``--condition aged``, all with the same ``--effort``
and gait measures (``--limit-penalty``, ``--grf-penalty``, ``--head-penalty``:
geyer_env.fitness); then the
aged-versus-young study (``aged_vs_young.run_study``, ``--walk`` s walks) on the exported sets.
Hypothesis tests change only the aged studies: ``--aged-condition`` adds conditions to
``aged``, ``--aged-start`` gives them another start set and ``--aged-space`` another search
space (e.g. ``experiments/spaces/trunk-held.toml``: Table I without theta_ref, so the trunk
set-point of the start is kept). Writes OUT/seed-N/{young,aged-1.0,aged-1.3}.toml, the
studies, the study tables, and OUT/aged_fitness.{json,md}: confirmed trends, speed, cadence
and step length per seed. Studies resume, so an interrupted run continues where it stopped.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

import aged_vs_young as avy  # noqa: E402
import trend_consensus as tc  # noqa: E402
from runner import optimize_cmd, run_all  # noqa: E402

from geyer_env.cliargs import add_gait_measure_args  # noqa: E402
from geyer_env.fitness import EFFORTS  # noqa: E402

START = "young-1.3-thesis"
#: run name of the study -> (target speed [m/s], conditions)
TARGETS = {"young": ("1.3", []), "aged-1.0": ("1.0", ["aged"]), "aged-1.3": ("1.3", ["aged"])}


#: a re-adapted set counts only if its walk keeps within this of its target speed [m/s] (the
#: issue's criterion for the shipped aged sets)
SPEED_TOL = 0.05

#: how the aged models are re-adapted: "global" (TPE over the space from --start, like the
#: young one) or "local" (CMA-ES from the young set of the same seed: the aged reflexes adapt
#: to the aged muscles near the young gait)
READAPT = ("global", "local")


def study_cmd(name: str, seed: int, effort: str, trials: int, trial_duration: float,
              seed_dir: Path, start: str = START, gait_measures: dict | None = None,
              sampler: str = "tpe", tag: str = "", aged_conditions: list[str] | None = None,
              aged_space: str = "table1") -> list[str]:
    speed, conds = TARGETS[name]
    space = "table1"
    if name in avy.AGED:
        conds = conds + list(aged_conditions or [])
        space = aged_space
    return optimize_cmd(f"{name}{tag}-{effort}-s{seed}", seed_dir / "studies" / f"{name}{tag}.db",
                        sampler=sampler, trials=trials, target_speed=speed,
                        trial_duration=trial_duration, seed=seed, params=start,
                        conditions=conds, effort=effort, export=seed_dir / f"{name}{tag}.toml",
                        gait_measures=gait_measures, space=space)


def run_seed(seed: int, effort: str, trials: int, trial_duration: float, walk: float,
             out: Path, short: bool, start: str = START, gait_measures: dict | None = None,
             parallel: int = 1, readapt: str = "global", aged_trials: int | None = None,
             aged_conditions: list[str] | None = None, aged_space: str = "table1",
             aged_start: str | None = None) -> dict:
    seed_dir = out / f"seed-{seed}"
    (seed_dir / "studies").mkdir(parents=True, exist_ok=True)
    if readapt == "global":
        cmds = {n: study_cmd(n, seed, effort, trials, trial_duration, seed_dir,
                             (aged_start or start) if n in avy.AGED else start,
                             gait_measures, aged_conditions=aged_conditions,
                             aged_space=aged_space) for n in TARGETS}
        run_all(list(cmds.values()), out, parallel)
        sets = {n: str(seed_dir / f"{n}.toml") for n in TARGETS}
        study_dir = seed_dir / "study"
    else:  # the young study first, then both aged ones from its best set
        cmds = {"young": study_cmd("young", seed, effort, trials, trial_duration, seed_dir,
                                   start, gait_measures)}
        run_all(list(cmds.values()), out)
        young = str(seed_dir / "young.toml")
        for n in avy.AGED:
            cmds[n] = study_cmd(n, seed, effort, aged_trials or trials, trial_duration,
                                seed_dir, young, gait_measures, sampler="cmaes", tag="-local",
                                aged_conditions=aged_conditions, aged_space=aged_space)
        run_all([cmds[n] for n in avy.AGED], out, parallel)
        sets = {"young": young, **{n: str(seed_dir / f"{n}-local.toml") for n in avy.AGED}}
        study_dir = seed_dir / "study-local"
    try:
        res = avy.run_study(walk, study_dir, short=short, verbose=False, sets=sets,
                            aged_conditions=aged_conditions)
    except RuntimeError as e:  # a re-adapted set that falls in the long walk: reported
        return {"seed": seed, "error": str(e).splitlines()[-1],
                "optimize_commands": {n: " ".join(c) for n, c in cmds.items()}}
    st = res["spatiotemporal"]
    off = off_target({n: st[n]["speed_m_s"] for n in TARGETS})
    return {"seed": seed, "confirmed": res["confirmed"], "total": res["total"],
            "off_target": off,
            "speed_m_s": {n: st[n]["speed_m_s"] for n in TARGETS},
            "cadence_steps_per_min": {n: st[n]["cadence_steps_per_min"] for n in TARGETS},
            "step_length_m": {n: st[n]["step_length_m"] for n in TARGETS},
            "confirmed_metrics": {n: [r["metric"] for r in res["trends"] if r[f"{n}_confirmed"]]
                                  for n in avy.AGED},
            "optimize_commands": {n: " ".join(c) for n, c in cmds.items()},
            "study": str(study_dir / "study.json")}


def pooled(rows: list[dict]) -> list[dict]:
    """The seeds whose trio walked and kept every target speed (within SPEED_TOL): the ones
    the per-trend consensus pools."""
    return [r for r in rows if "study" in r and not r.get("off_target")]


def off_target(speeds: dict[str, float]) -> dict[str, float]:
    """The models of ``speeds`` (name -> measured speed [m/s]) off their target by more than
    SPEED_TOL."""
    return {n: v for n, v in speeds.items()
            if abs(v - float(TARGETS[n][0])) > SPEED_TOL + 1e-9}  # +-0.05 inclusive


def markdown(rows: list[dict], effort: str) -> str:
    lines = [f"effort = {effort}", "",
             "| seed | aged-1.0 confirmed | aged-1.3 confirmed | speed young / aged-1.0 / "
             "aged-1.3 [m/s] | cadence [steps/min] | step length [m] |",
             "|---|---|---|---|---|---|"]
    for r in rows:
        if "error" in r:
            lines.append(f"| {r['seed']} | {r['error']} | | | | |")
            continue
        trio = ("young", "aged-1.0", "aged-1.3")
        off = r.get("off_target", {})
        note = ("" if not off else " (off target, not pooled: " + ", ".join(
            f"{n} {v:.3f} m/s" for n, v in off.items()) + ")")
        lines.append(
            f"| {r['seed']}{note} | {r['confirmed']['aged-1.0']}/23 | "
            f"{r['confirmed']['aged-1.3']}/23 "
            "| " + " / ".join(f"{r['speed_m_s'][n]:.3f}" for n in trio)
            + " | " + " / ".join(f"{r['cadence_steps_per_min'][n]:.1f}" for n in trio)
            + " | " + " / ".join(f"{r['step_length_m'][n]:.3f}" for n in trio) + " |")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--effort", default="umberger", choices=EFFORTS)
    p.add_argument("--seeds", type=int, nargs="+", default=[1, 2])
    p.add_argument("--trials", type=int, default=800, help="trials per study (default 800)")
    p.add_argument("--trial-duration", type=float, default=20.0,
                   help="simulated seconds per trial (default 20)")
    p.add_argument("--walk", type=float, default=60.0,
                   help="walk of the aged-versus-young comparison [s] (default 60)")
    p.add_argument("--out", default="runs/aged_fitness", help="output folder")
    p.add_argument("--short", action="store_true", help="study in short mode (10 s, no figures)")
    p.add_argument("--start", default=START, help=f"start set of all studies (default {START})")
    # the same measure flags as geyer-gait optimize, passed on to it (its own --effort above)
    add_gait_measure_args(p, objective=False)
    p.add_argument("--readapt", choices=READAPT, default="global",
                   help="global: all three by TPE from --start (default); local: the aged ones "
                        "by CMA-ES from the young set of the same seed")
    p.add_argument("--aged-trials", type=int, default=None,
                   help="trials of the aged studies with --readapt local (default --trials)")
    p.add_argument("--aged-condition", action="append", default=None, metavar="NAME|FILE",
                   help="a condition added to 'aged' for both aged models (repeatable), e.g. "
                        "weak-plantarflexors")
    p.add_argument("--aged-start", default=None, metavar="NAME|FILE",
                   help="start set of the aged studies with --readapt global (default --start), "
                        "e.g. experiments/params/young-1.3-lean4.toml")
    p.add_argument("--aged-space", default="table1", metavar="NAME|FILE",
                   help="search space of the aged studies (default table1, as the young one), "
                        "e.g. experiments/spaces/trunk-held.toml")
    p.add_argument("--parallel", type=int, default=1,
                   help="studies run at the same time (default 1; each uses one core)")
    a = p.parse_args(argv)
    if a.trials < 1 or a.trial_duration <= 0 or a.walk <= 0 or not 1 <= a.parallel <= 3:
        p.error("--trials must be >= 1, --trial-duration and --walk > 0, --parallel 1..3")
    measures = {}
    if a.limit_penalty:
        measures["--limit-penalty"] = a.limit_penalty
    if a.grf_penalty:
        measures["--grf-penalty"] = a.grf_penalty
        if a.grf_max is not None:
            measures["--grf-max"] = a.grf_max
    if a.head_penalty:
        measures["--head-penalty"] = a.head_penalty
        if a.head_height is not None:
            measures["--head-height"] = a.head_height
    out = Path(a.out).resolve()
    if a.aged_start and a.readapt == "local":
        p.error("--aged-start is for --readapt global (local starts from the young set)")
    for key in ("start", "aged_start", "aged_space"):  # the studies run in OUT: full paths
        if getattr(a, key) and Path(getattr(a, key)).is_file():
            setattr(a, key, str(Path(getattr(a, key)).resolve()))
    rows = [run_seed(s, a.effort, a.trials, a.trial_duration, a.walk, out, a.short, a.start,
                     measures, a.parallel, a.readapt, a.aged_trials, a.aged_condition,
                     a.aged_space, a.aged_start)
            for s in a.seeds]
    md = markdown(rows, a.effort)
    scored = pooled(rows)
    if len(scored) > 1:  # per trend: how many seeds confirm it (trend_consensus.py)
        md += "\n\n" + tc.markdown(tc.consensus([tc.load(r["study"]) for r in scored]),
                                    [f"seed {r['seed']}" for r in scored])
    tag = "" if a.readapt == "global" else "_local"
    (out / f"aged_fitness{tag}.md").write_text(md + "\n")
    (out / f"aged_fitness{tag}.json").write_text(json.dumps(
        {"effort": a.effort, "trials": a.trials, "trial_duration_s": a.trial_duration,
         "walk_s": a.walk, "short": a.short, "start": a.start, "readapt": a.readapt,
         "aged_trials": a.aged_trials, "aged_conditions": a.aged_condition or [],
         "aged_space": a.aged_space, "aged_start": a.aged_start or a.start,
         "gait_measures": measures, "seeds": rows},
        indent=2) + "\n")
    print(md)
    return 0


if __name__ == "__main__":
    sys.exit(main())
