"""``geyer-gait compare-pairs``: the 23 ageing trends over several young/aged pairs, scored
against the spread between the young models.

One young optimum against its re-adapted aged model confirms a count of trends that mixes what
the ageing does with which optimum the optimiser's seed found (experiments/trend_consensus.md:
one young optimum "confirms" 11.5 +- 2.1 of 23 trends against another). Given the pairs of
several seeds (each a young run and its aged run, walked and recorded by ``simulate``), this
reports per trend:

* ``confirmed_pairs`` / ``contradicted_pairs``: in how many pairs aged - young has the
  literature's sign (:mod:`geyer_env.analysis.compare`'s directions) or the opposite one;
* ``young_sd``: the metric's sample SD over the distinct young runs (the seeds' spread);
* ``mean_effect_young_sd``: the mean over pairs of sign * (aged - young) / young_sd, positive in
  the literature's direction (None with fewer than two distinct young runs or a zero spread);
* ``verdict``: ``reproduced`` when every pair confirms it, ``contradicted`` when every pair
  contradicts it, else ``noise``.

The headline is ``confirmed_in_every_pair``; ``single_run_confirmed`` is the first pair's count,
the number the thesis reports from one run.
"""

from __future__ import annotations

import statistics
from pathlib import Path

from geyer_env.analysis import compare as cp
from geyer_env.analysis import reference as rf
from geyer_env.analysis.report import Analysis
from geyer_env.errors import ConfigError


def _trend_rows(reference: str | Path | None):
    root = Path(reference) if reference else rf.default_root()
    if root is not None and root.is_file():
        root = root.parent
    path = root / "aging" / "boyer2017_trends.csv" if root is not None else None
    if path is None or not path.is_file():
        raise ConfigError("no reference folder with aging/boyer2017_trends.csv found; give "
                          "--reference (or set GEYER_REFERENCE_DIR)")
    return rf.load_trends(path), path


def robust_trends(pairs: list[tuple[str | Path, str | Path]],
                  reference: str | Path | None = None, skip_strides: int = 3) -> dict:
    """Score the trends over ``pairs`` of (young run, aged run) directories (module docstring)."""
    if len(pairs) < 1:
        raise ConfigError("compare-pairs needs at least one --pair YOUNG AGED")
    rows, path = _trend_rows(reference)
    cache: dict[str, Analysis] = {}

    def analysis(run: str | Path) -> Analysis:
        key = str(Path(run).resolve())
        if key not in cache:
            cache[key] = Analysis(run, skip_strides)
        return cache[key]

    tables = [cp.trend_table(analysis(y), analysis(a), rows) for y, a in pairs]
    young_runs = {str(Path(y).resolve()) for y, _ in pairs}
    n_young = len(young_runs)
    out_trends = []
    for i, first in enumerate(tables[0]):
        sign = 1 if first["expected"] == "increase" else -1
        diffs = [sign * (t[i]["b"] - t[i]["a"]) for t in tables]
        young = {str(Path(y).resolve()): t[i]["a"] for (y, _), t in zip(pairs, tables,
                                                                        strict=True)}
        sd = statistics.stdev(young.values()) if n_young >= 2 else None
        effects = [d / sd for d in diffs] if sd else None
        confirmed = sum(t[i]["confirmed"] for t in tables)
        contradicted = sum(d < 0 for d in diffs)
        verdict = ("reproduced" if confirmed == len(tables) else
                   "contradicted" if contradicted == len(tables) else "noise")
        out_trends.append({
            "metric": first["metric"], "expected": first["expected"], "unit": first["unit"],
            "confirmed_pairs": confirmed, "contradicted_pairs": contradicted,
            "n_pairs": len(tables), "young": [t[i]["a"] for t in tables],
            "aged": [t[i]["b"] for t in tables], "young_sd": sd,
            "effects_young_sd": effects,
            "mean_effect_young_sd": statistics.fmean(effects) if effects else None,
            "verdict": verdict, "direction_source": first["direction_source"],
            "doubtful": first["doubtful"]})
    return {
        "pairs": [{"young": str(y), "aged": str(a), "confirmed": sum(r["confirmed"] for r in t),
                   "total": len(t)} for (y, a), t in zip(pairs, tables, strict=True)],
        "trends": out_trends,
        "confirmed_in_every_pair": sum(t["verdict"] == "reproduced" for t in out_trends),
        "contradicted_in_every_pair": sum(t["verdict"] == "contradicted" for t in out_trends),
        "single_run_confirmed": sum(r["confirmed"] for r in tables[0]),
        "total": len(out_trends), "n_young": n_young, "trend_source": str(path)}


def format_table(res: dict) -> str:
    """The robust trend table as text."""
    n = len(res["pairs"])
    lines = [f"pair {k + 1}: {p['young']} -> {p['aged']}: {p['confirmed']} of {p['total']}"
             for k, p in enumerate(res["pairs"])]
    lines.append(f"{'metric':38s} {'expected':9s} {'confirmed':>9s} {'effect/SD_young':>15s}"
                 "  verdict")
    for t in res["trends"]:
        eff = t["mean_effect_young_sd"]
        lines.append(f"{t['metric']:38s} {t['expected']:9s} {t['confirmed_pairs']:>5d}/{n:<3d} "
                     f"{'' if eff is None else f'{eff:+.2f}':>15s}  {t['verdict']}")
    lines.append(f"confirmed in every pair: {res['confirmed_in_every_pair']} of {res['total']} "
                 f"(contradicted in every pair: {res['contradicted_in_every_pair']}); the first "
                 f"pair alone: {res['single_run_confirmed']} of {res['total']}")
    return "\n".join(lines)
