"""Which ageing trends survive the optimiser's seed? Three young/aged pairs per speed.

Question: re-adapted to the aged muscles (Thelen 2003, ``--condition aged``) with the same
predictive objective, model variant and stop rule as the young gait, which of the 23 ageing
trends does the model reproduce in every one of three optimiser seeds' young/aged pairs, at
1.3 and at 1.0 m/s, and does every aged set walk 60 s at its target speed? Answer:
experiments/aged_seeds.md.

    python experiments/aged_seeds.py [--seeds 1 2 3] [--speeds 1.3 1.0] [--duration 60]
        [--out runs/aged_seeds] [--reuse] [--short] [--ship]
        [--export [--budget N] [--walk-check S] [--storage-dir runs/studies]
                  [--study-suffix SUFFIX]]

For each seed S it walks ``experiments/params/young-1.3-seedS.toml`` (run ``young-seedS``) and
``experiments/params/aged-V-seedS.toml`` under the aged condition (run ``aged-V-seedS``) with
``geyer-gait simulate`` (500 Hz), analyses every run (``geyer-gait analyze``) and scores the
trends over the pairs per speed with ``geyer-gait compare-pairs``' scoring
(:mod:`geyer_env.analysis.robust_trends`: per trend the pairs confirming it, the mean effect
in units of the young seeds' spread, the verdict reproduced / contradicted / noise). Writes
OUT/aged_seeds.json (the commands, per speed the robust scoring, per run the spatio-temporal
measures and whether an aged set walks at its target +- 0.05 m/s, and the representative seed)
and OUT/aged_seeds.md (the tables). ``--short`` walks 10 s without figures (CI).

The representative seed (the one whose pair ships as ``controllers/params/aged-1.3.toml`` and
``aged-1.0.toml``) is the medoid of the seeds in the model's own gait: the seed whose young and
aged mean hip, knee and ankle curves are closest, summed RMSE over the other seeds, to theirs.
No human data and no ageing trend enter that choice. ``--ship`` writes that pair into
controllers/params (the seed files' parameters under a header that says where they come from).
``--export`` first writes the seed files themselves from the six studies (the best trial, or
the best of the first ``--budget N``; with ``--walk-check S`` the best that walks S seconds
under the study's conditions without falling, as ``study-report --walk-check``), under a header
naming the study, its trials and the stop rule's verdict).
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

import aged_vs_young  # noqa: E402
import runner  # noqa: E402

REPO = runner.REPO
PARAMS = REPO / "experiments" / "params"
SHIPPED = REPO / "controllers" / "params"
RECORD_HZ = 500
SHORT_DURATION = 10.0  # s: enough strides after the first 3 for a mean cycle
SPEED_TOL = 0.05  # m/s: the "every aged set walks 60 s at its target +- 0.05 m/s"
#: the issue's targets: trends confirmed in every seed pair, per aged speed
TARGETS = {"1.3": 12, "1.0": 14}
#: the mean curves (deg) whose seed-to-seed RMSE picks the representative seed
MEDOID_CURVES = ("hip_flexion_deg", "knee_flexion_deg", "ankle_dorsiflexion_deg")
#: (key in metrics.json or summary.json, label, format): aged_vs_young's rows, these quantities
SPATIOTEMPORAL = [row for row in aged_vs_young.SPATIOTEMPORAL if row[0] in (
    "speed_m_s", "cadence_steps_per_min", "step_length_m", "stance_pct", "double_support_pct",
    "trunk_lean_mean_deg", "cost_of_transport_umberger_J_per_kg_m")]


def plan(seeds: list[int], speeds: list[str]) -> list[tuple[str, Path, list[str], float | None]]:
    """(run name, parameter file, conditions, target speed or None for the young runs)."""
    runs: list[tuple[str, Path, list[str], float | None]] = []
    for s in seeds:
        runs.append((f"young-seed{s}", PARAMS / f"young-1.3-seed{s}.toml", [], None))
    for v in speeds:
        for s in seeds:
            runs.append((f"aged-{v}-seed{s}", PARAMS / f"aged-{v}-seed{s}.toml", ["aged"],
                         float(v)))
    missing = [str(p.relative_to(REPO)) for _, p, _, _ in runs if not p.is_file()]
    if missing:
        raise SystemExit(f"aged_seeds: missing parameter file(s): {', '.join(missing)}")
    return runs


def _reusable(run_dir: Path, duration: float, params: Path) -> bool:
    try:
        s = json.loads((run_dir / "summary.json").read_text())
    except (OSError, ValueError):
        return False
    return (Path(s.get("params_source", "")).resolve() == params.resolve()
            and runner.walked_same_set(s, params)
            and abs(s.get("time_alive_s", -1.0) - duration) < 0.01
            and (run_dir / "metrics.json").is_file())


def run(seeds: list[int], speeds: list[str], duration: float, out: Path, reuse: bool,
        short: bool) -> dict:
    from geyer_env.analysis.robust_trends import robust_trends

    if short:
        duration = min(duration, SHORT_DURATION)
    nf = ["--no-figures"] if short else []
    out.mkdir(parents=True, exist_ok=True)
    runs = plan(seeds, speeds)
    sims = [(name, runner.simulate_cmd(name, str(p), conds, duration, record_hz=RECORD_HZ))
            for name, p, conds, _ in runs
            if not (reuse and _reusable(out / name, duration, p))]
    runner.run_all([c for _, c in sims], out, parallel=2)
    fresh = {n for n, _ in sims}
    walked = {}
    for name, p, conds, v in runs:
        summary = json.loads((out / name / "summary.json").read_text())
        stale = name in fresh or not (out / name / "metrics.json").is_file()
        if not summary.get("fell") and stale:
            runner.run(["geyer-gait", "analyze", name, *nf], out)
        metrics = {} if summary.get("fell") else json.loads(
            (out / name / "metrics.json").read_text())
        both = {**summary, **metrics}
        row = {"params": str(p.relative_to(REPO)), "conditions": conds,
               "fell": bool(summary.get("fell")), "time_alive_s": summary.get("time_alive_s"),
               **{k: both.get(k) for k, _, _ in SPATIOTEMPORAL}}
        if v is not None:
            row["target_speed_m_s"] = v
            row["at_target"] = (not row["fell"] and row["speed_m_s"] is not None
                                and abs(row["speed_m_s"] - v) <= SPEED_TOL)
        walked[name] = row
    scoring = {}
    for v in speeds:
        pairs = [(out / f"young-seed{s}", out / f"aged-{v}-seed{s}") for s in seeds]
        if any(walked[y.name]["fell"] or walked[a.name]["fell"] for y, a in pairs):
            scoring[v] = {"error": "a run fell; no robust scoring"}
            continue
        res = robust_trends(pairs)
        res["target_confirmed_in_every_pair"] = TARGETS.get(v)
        scoring[v] = res
    from geyer_env.summary import package_versions

    cmds = [" ".join(runner.simulate_cmd(name, str(p), conds, duration, record_hz=RECORD_HZ))
            for name, p, conds, _ in runs] + ["geyer-gait compare-pairs " + " ".join(
        f"--pair young-seed{s} aged-{v}-seed{s}" for s in seeds) for v in speeds]
    fell = any(r["fell"] for r in walked.values())
    res = {"question": __doc__.splitlines()[0], "duration_s": duration, "short": short,
           "seeds": seeds, "speeds": speeds, "out": str(out), "commands": cmds,
           "runs": walked, "trends": scoring,
           "representative": ({"error": "a run fell; no representative seed"} if fell
                              else representative(out, seeds, speeds)),
           "versions": package_versions()}
    (out / "aged_seeds.json").write_text(json.dumps(res, indent=1) + "\n")
    (out / "aged_seeds.md").write_text(markdown(res) + "\n")
    return res


def representative(out: Path, seeds: list[int], speeds: list[str]) -> dict:
    """The medoid seed: for each seed, the sum over the other seeds, over its runs (young-seedS
    and aged-V-seedS for every speed V) and over MEDOID_CURVES of the RMSE (deg, 0-100 % of the
    gait cycle) between the two seeds' mean curves; the smallest sum wins (ties: lowest seed)."""
    runs = ["young-seed{s}", *(f"aged-{v}-seed{{s}}" for v in speeds)]
    curves = {s: [runner.mean_cycle(out / r.format(s=s), var)[1] for r in runs
                  for var in MEDOID_CURVES] for s in seeds}
    dist = {s: float(sum(np.sqrt(np.mean((a - b) ** 2)) for t in seeds if t != s
                         for a, b in zip(curves[s], curves[t], strict=True))) for s in seeds}
    best = min(seeds, key=lambda s: (dist[s], s))
    return {"rule": "medoid: smallest summed RMSE of the mean " + ", ".join(MEDOID_CURVES)
            + " curves to the other seeds' (young and every aged run)",
            "summed_rmse_deg": {str(s): dist[s] for s in seeds}, "seed": best}


def seed_header(v: str, seed: int, suffix: str = "",
                young: str | None = None) -> str:
    """Where experiments/params/aged-V-seedS.toml comes from (study aged-V-seedS``suffix``,
    started from the young file ``young``, default experiments/params/young-1.3-seedS.toml);
    the export's own header (the trial, its fitness, the study's trials and the stop rule's
    verdict) follows it."""
    study = f"aged-{v}-seed{seed}{suffix}"
    young = young or f"experiments/params/young-1.3-seed{seed}.toml"
    if Path(young).is_absolute() and Path(young).resolve().is_relative_to(REPO):
        young = str(Path(young).resolve().relative_to(REPO))
    return (f"# aged-{v}-seed{seed}: young-1.3-seed{seed} re-adapted to the aged muscles "
            "(Thelen 2003, walk it with\n# --condition aged; issue 18 item 1) at "
            f"{v} m/s, with the young seeds' objective, model variant and\n# space "
            f"(experiments/aged_seeds.md). Search: geyer-gait optimize --study {study}"
            " --sampler cmaes\n#   --trials 30000 --duration 20 --target-speed "
            f"{v} --objective gait --seed {seed} --condition aged\n#   --params "
            f"{young} --space local-rf-bfsh\n"
            "#   --converge-window 1300 --converge-tol 0.01 (archive: "
            f"experiments/studies/{study}.jsonl)\n")


def export(seeds: list[int], speeds: list[str], budget: int | None,
           storage_dir: Path, params_dir: Path = PARAMS,
           walk_s: float | None = None, suffix: str = "") -> list[Path]:
    """Write ``params_dir``/aged-V-seedS.toml from study aged-V-seedS``suffix`` (SQLite storage
    ``storage_dir``/aged-V-seedS``suffix``.db): its best trial (of its first ``budget`` trials
    when given; the best that walks ``walk_s`` seconds without falling when given) under
    :func:`seed_header`, which names the young file the study started from (its
    ``params_source``)."""
    import optuna

    from geyer_env.optimize.study import export_best, load_existing

    optuna.logging.set_verbosity(optuna.logging.WARNING)
    out = []
    for v in speeds:
        for s in seeds:
            name = f"aged-{v}-seed{s}{suffix}"
            study = load_existing(name, f"sqlite:///{storage_dir / name}.db")
            dst = params_dir / f"aged-{v}-seed{s}.toml"
            tmp = export_best(study, dst.with_suffix(".tmp"), budget=budget, walk_s=walk_s)
            young = study.user_attrs.get("params_source")
            dst.write_text(seed_header(v, s, suffix, young) + tmp.read_text())
            tmp.unlink()
            out.append(dst)
    return out


def ship_header(v: str, seed: int) -> str:
    return (f"# aged-{v}: the representative aged model at {v} m/s (issue 18 item 1), walk it "
            f"with\n# --condition aged: a copy of experiments/params/aged-{v}-seed{seed}.toml, "
            f"seed {seed} being the medoid\n# of the three optimiser seeds' young/aged gaits "
            "(experiments/aged_seeds.py, no human data in\n# that choice). Its young model is "
            f"experiments/params/young-1.3-seed{seed}.toml. The thesis' aged model\n"
            f"# is aged-{v}-thesis. The seed file's own header follows.\n")


def ship(seed: int, speeds: list[str]) -> list[Path]:
    """Write controllers/params/aged-V.toml for every speed V: the representative seed's file
    under :func:`ship_header`."""
    out = []
    for v in speeds:
        dst = SHIPPED / f"aged-{v}.toml"
        dst.write_text(ship_header(v, seed) + (PARAMS / f"aged-{v}-seed{seed}.toml").read_text())
        out.append(dst)
    return out


def markdown(res: dict) -> str:
    """The spatio-temporal table of every run and, per speed, the robust trend table."""
    names = list(res["runs"])
    lines = ["| quantity | " + " | ".join(f"`{n}`" for n in names) + " |",
             "|---" * (len(names) + 1) + "|"]
    for k, label, f in SPATIOTEMPORAL:
        lines.append(f"| {label} | "
                     + " | ".join(aged_vs_young._fmt(res["runs"][n][k], f) for n in names) + " |")
    lines.append("| walks at its target ± 0.05 m/s | " + " | ".join(
        "–" if "at_target" not in res["runs"][n] else
        ("yes" if res["runs"][n]["at_target"] else "**no**") for n in names) + " |")
    for v, sc in res["trends"].items():
        lines += ["", f"**aged-{v}** ({len(res['seeds'])} seed pairs)", ""]
        if "error" in sc:
            lines.append(sc["error"])
            continue
        n = len(sc["pairs"])
        lines += ["| trend | expected | confirmed in pairs | mean effect [young SD] | verdict |",
                  "|---|---|---|---|---|"]
        for t in sc["trends"]:
            eff = t["mean_effect_young_sd"]
            lines.append(f"| {t['metric']} | {t['expected']} | {t['confirmed_pairs']}/{n} | "
                         f"{'–' if eff is None else f'{eff:+.2f}'} | {t['verdict']} |")
        lines += ["", f"Confirmed in every pair: **{sc['confirmed_in_every_pair']}** of "
                  f"{sc['total']} (target ≥ {sc['target_confirmed_in_every_pair']}); "
                  f"contradicted in every pair: {sc['contradicted_in_every_pair']}; per pair: "
                  + ", ".join(str(p["confirmed"]) for p in sc["pairs"])
                  + f"; the first pair alone (the thesis' single-run count): "
                  f"{sc['single_run_confirmed']}."]
    rep = res.get("representative", {})
    if "seed" in rep:
        lines += ["", f"Representative seed ({rep['rule']}): **{rep['seed']}**; summed RMSE "
                  + ", ".join(f"seed {s} {d:.1f} deg" for s, d in rep["summed_rmse_deg"].items())
                  + "."]
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--seeds", type=int, nargs="+", default=[1, 2, 3])
    p.add_argument("--speeds", nargs="+", default=["1.3", "1.0"], choices=["1.3", "1.0"])
    p.add_argument("--duration", type=float, default=60.0, help="walk duration [s]")
    p.add_argument("--out", default="runs/aged_seeds")
    p.add_argument("--reuse", action="store_true",
                   help="keep runs in OUT of the same parameter file and duration")
    p.add_argument("--short", action="store_true", help="10-s walks, no figures (CI)")
    p.add_argument("--ship", action="store_true",
                   help="write the representative seed's pair to controllers/params/aged-V.toml")
    p.add_argument("--export", action="store_true",
                   help="first write experiments/params/aged-V-seedS.toml from the studies "
                        "aged-V-seedS (their best trial, or of their first --budget trials)")
    p.add_argument("--budget", type=int, default=None, metavar="N",
                   help="with --export: the best of each study's first N trials")
    p.add_argument("--walk-check", type=float, default=None, metavar="S",
                   help="with --export: the best trial whose set walks S seconds under the "
                        "study's conditions without falling")
    p.add_argument("--storage-dir", default="runs/studies",
                   help="with --export: the folder of the studies' SQLite files")
    p.add_argument("--study-suffix", default="", metavar="SUFFIX",
                   help="with --export: read the studies aged-V-seedS<SUFFIX> (e.g. '-cont', "
                        "the re-adaptations of the converged young seeds)")
    a = p.parse_args(argv)
    if a.budget is not None and not a.export:
        p.error("--budget applies to --export only")
    if a.walk_check is not None and not a.export:
        p.error("--walk-check applies to --export only")
    if a.study_suffix and not a.export:
        p.error("--study-suffix applies to --export only")
    if a.export:
        for dst in export(a.seeds, a.speeds, a.budget, Path(a.storage_dir).resolve(),
                          walk_s=a.walk_check, suffix=a.study_suffix):
            print(f"wrote {dst}")
    res = run(a.seeds, a.speeds, a.duration, Path(a.out).resolve(), a.reuse, a.short)
    print(markdown(res))
    if a.ship:
        if a.short or "seed" not in res["representative"]:
            p.error("--ship needs full-length walks in which no run fell")
        for dst in ship(res["representative"]["seed"], a.speeds):
            print(f"wrote {dst.relative_to(REPO)}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
