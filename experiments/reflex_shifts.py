"""What does the re-adaptation change? The aged models' reflex parameters against their young
model's, pooled over studies.

    python experiments/reflex_shifts.py STUDY [STUDY ...] [--label NAME ...] [--out FILE]
                                        [--json FILE]

Each STUDY is a ``study.json`` that ``aged_vs_young.py`` (or ``aged_fitness.py``) wrote, or its
folder; its ``sets`` name the three parameter sets (shipped names or files). The trend counts of
``trend_consensus.py`` vary from one optimum to the next; what the optimiser does to the
reflexes when the muscles age may be more consistent. Per Table I parameter and aged model:
in how many studies it rises and falls, the median change (aged - young, in the parameter's
unit) and that change in units of the spread of the distinct young sets (SD_young), and in how
many aged sets it sits at a bound of the Table I search space (within 1 % of the range:
the optimiser wanted more than the space allows). Rows are ordered by the consistency of the
change, the most one-sided first. Writes (``--out``, default stdout) a markdown table.
"""

from __future__ import annotations

import statistics
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

from trend_consensus import AGED, load  # noqa: E402

#: a value within this fraction of its search range from a bound counts as at the bound
AT_BOUND = 0.01


def _sets(study: dict) -> dict:
    from geyer_env.controllers import params as pr

    sets = study.get("sets") or {}
    if any(n not in sets for n in ("young", *AGED)):
        raise SystemExit(f"reflex_shifts: {study['_dir']}: its study.json names no 'sets' for "
                         f"young, {', '.join(AGED)}")
    return {n: pr.load(sets[n]) for n in ("young", *AGED)}


def shifts(studies: list[dict]) -> dict:
    """Per reflex parameter: young values and per aged model the changes over ``studies``."""
    from geyer_env.controllers.params import REFLEX_NAMES
    from geyer_env.optimize import space as sp

    ranges = sp.load("table1").ranges
    sets = [_sets(s) for s in studies]
    distinct = {tuple(round(x, 12) for x in s["young"].reflex_vector()): s["young"] for s in sets}
    rows = []
    for name in REFLEX_NAMES:
        young = [s["young"].reflex[name] for s in sets]
        spread = [y.reflex[name] for y in distinct.values()]
        sd = statistics.stdev(spread) if len(spread) > 2 else 0.0
        row = {"name": name, "young_median": statistics.median(young),
               "young_min": min(young), "young_max": max(young), "sd_young": sd}
        r = ranges.get(name)
        for a in AGED:
            aged = [s[a].reflex[name] for s in sets]
            d = [x - y for x, y in zip(aged, young, strict=True)]
            med = statistics.median(d)
            row[a] = {"up": sum(x > 0 for x in d), "down": sum(x < 0 for x in d),
                      "median_change": med, "median_change_sd": med / sd if sd > 0 else None,
                      "at_low": None if r is None else sum(
                          x <= r.low + AT_BOUND * (r.high - r.low) for x in aged),
                      "at_high": None if r is None else sum(
                          x >= r.high - AT_BOUND * (r.high - r.low) for x in aged)}
        rows.append(row)
    n = len(studies)
    rows.sort(key=lambda r: -sum(abs(r[a]["up"] - r[a]["down"]) for a in AGED))
    return {"n": n, "n_young": len(distinct), "rows": rows}


def _num(x: float) -> str:
    return f"{x:.3g}"


def markdown(res: dict, labels: list[str]) -> str:
    n = res["n"]
    lines = ["Studies: " + "; ".join(f"{k + 1} = {lab}" for k, lab in enumerate(labels)), "",
             f"Changes aged − young over {n} studies ({res['n_young']} distinct young sets); "
             "SD_young: their spread; at bound: aged sets within 1 % of a Table I search bound "
             "(low / high).", "",
             "| parameter | young median (range) | aged-1.0 up / down | median change (SD_young) "
             "| at bound | aged-1.3 up / down | median change (SD_young) | at bound |",
             "|---|---|---|---|---|---|---|---|"]
    for r in res["rows"]:
        cells = []
        for a in AGED:
            c = r[a]
            sd = "" if c["median_change_sd"] is None else f" ({c['median_change_sd']:+.1f})"
            bound = "–" if c["at_low"] is None else f"{c['at_low']} / {c['at_high']}"
            cells.append(f"{c['up']} / {c['down']} | {c['median_change']:+.3g}{sd} | {bound}")
        lines.append(f"| {r['name']} | {_num(r['young_median'])} ({_num(r['young_min'])}–"
                     f"{_num(r['young_max'])}) | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    from runner import studies_main

    return studies_main(__doc__, "the shifts", lambda paths: shifts([load(s) for s in paths]),
                        markdown, argv)


if __name__ == "__main__":
    sys.exit(main())
