"""How robust are the aged-versus-young trend counts? Pool several studies (optimiser seeds,
fitness variants) and count, per trend, how many of them confirm it.

    python experiments/trend_consensus.py STUDY [STUDY ...] [--label NAME ...] [--out FILE]

Each STUDY is a ``study.json`` that ``aged_vs_young.py`` (or ``aged_fitness.py``) wrote, or its
folder. A single optimisation's count mixes what the aged muscles cause with which optimum the
young and the aged studies happened to land in; over several studies a trend the model really
reproduces is confirmed by all (or most) of them, and one it reproduces by chance by about
half. Writes (``--out``, default stdout) a markdown table: per trend and aged model the
studies' verdicts (Y/.), the number confirming, and below it per aged model the mean count
(SD), the unanimous count (confirmed by every study), the majority count (by more than half),
and the aged-1.3 step length and cadence against the young model's in every study (older
adults at the young speed take shorter, more frequent steps).
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
from pathlib import Path

AGED = ("aged-1.0", "aged-1.3")


def load(path: str | Path) -> dict:
    p = Path(path)
    if p.is_dir():
        p = p / "study.json"
    try:
        d = json.loads(p.read_text())
    except (OSError, json.JSONDecodeError) as e:
        raise SystemExit(f"trend_consensus: {p}: not a readable study.json ({e})") from None
    if "trends" not in d or "spatiotemporal" not in d:
        raise SystemExit(f"trend_consensus: {p}: no 'trends'/'spatiotemporal' (not a study.json)")
    return d


def consensus(studies: list[dict]) -> dict:
    """Per-trend verdicts and the pooled counts of ``studies`` (parsed study.json files)."""
    metrics = [t["metric"] for t in studies[0]["trends"]]
    for s in studies[1:]:
        if [t["metric"] for t in s["trends"]] != metrics:
            raise SystemExit("trend_consensus: the studies score different trend tables")
    n = len(studies)
    rows = []
    for i, m in enumerate(metrics):
        row = {"metric": m, "expected": studies[0]["trends"][i]["expected"]}
        for a in AGED:
            v = [bool(s["trends"][i][f"{a}_confirmed"]) for s in studies]
            row[a] = v
            row[f"{a}_n"] = sum(v)
        rows.append(row)
    pooled = {}
    for a in AGED:
        counts = [sum(r[a][k] for r in rows) for k in range(n)]
        pooled[a] = {"counts": counts, "mean": statistics.fmean(counts),
                     "sd": statistics.stdev(counts) if n > 1 else 0.0,
                     "unanimous": sum(r[f"{a}_n"] == n for r in rows),
                     "majority": sum(2 * r[f"{a}_n"] > n for r in rows),
                     "never": sum(r[f"{a}_n"] == 0 for r in rows)}
    steps = []
    for s in studies:
        st = s["spatiotemporal"]
        y, o = st["young"], st["aged-1.3"]
        steps.append({"young_step_m": y["step_length_m"], "aged_step_m": o["step_length_m"],
                      "young_cadence": y["cadence_steps_per_min"],
                      "aged_cadence": o["cadence_steps_per_min"],
                      "shorter_and_more_frequent": bool(
                          o["step_length_m"] < y["step_length_m"]
                          and o["cadence_steps_per_min"] > y["cadence_steps_per_min"])})
    return {"n": n, "total": len(metrics), "rows": rows, "pooled": pooled, "steps": steps}


def markdown(res: dict, labels: list[str]) -> str:
    n, total = res["n"], res["total"]
    lines = ["Studies: " + "; ".join(f"{k + 1} = {lab}" for k, lab in enumerate(labels)), "",
             "| trend | expected | aged-1.0 | n | aged-1.3 | n |", "|---|---|---|---|---|---|"]
    for r in res["rows"]:
        cells = [f"{''.join('Y' if x else '.' for x in r[a])} | {r[f'{a}_n']}/{n}" for a in AGED]
        lines.append(f"| {r['metric']} | {r['expected']} | " + " | ".join(cells) + " |")
    lines += ["", "| | aged-1.0 | aged-1.3 |", "|---|---|---|"]
    p = res["pooled"]
    lines.append("| confirmed per study | " + " | ".join(
        ", ".join(str(c) for c in p[a]["counts"]) for a in AGED) + " |")
    lines.append("| mean (SD) | " + " | ".join(
        f"{p[a]['mean']:.1f} ({p[a]['sd']:.1f}) / {total}" for a in AGED) + " |")
    for key, text in (("unanimous", f"confirmed by all {n}"),
                      ("majority", "confirmed by more than half"),
                      ("never", "confirmed by none")):
        lines.append(f"| {text} | " + " | ".join(f"{p[a][key]}/{total}" for a in AGED) + " |")
    lines += ["", "| study | step young / aged-1.3 [m] | cadence young / aged-1.3 [steps/min] "
              "| aged-1.3 shorter and more frequent |", "|---|---|---|---|"]
    for k, s in enumerate(res["steps"]):
        lines.append(f"| {k + 1} | {s['young_step_m']:.3f} / {s['aged_step_m']:.3f} | "
                     f"{s['young_cadence']:.1f} / {s['aged_cadence']:.1f} | "
                     f"{'yes' if s['shorter_and_more_frequent'] else 'no'} |")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("studies", nargs="+", help="study.json files (or their folders)")
    p.add_argument("--label", action="append", default=None,
                   help="a label per study, in order (default: the paths)")
    p.add_argument("--out", default=None, help="write the markdown here (default: stdout)")
    p.add_argument("--json", default=None, help="also write the pooled result as JSON here")
    a = p.parse_args(argv)
    labels = a.label or a.studies
    if len(labels) != len(a.studies):
        p.error(f"{len(labels)} --label for {len(a.studies)} studies")
    res = consensus([load(s) for s in a.studies])
    md = markdown(res, labels)
    if a.out:
        Path(a.out).write_text(md + "\n")
    else:
        print(md)
    if a.json:
        Path(a.json).write_text(json.dumps({"labels": labels, **res}, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
