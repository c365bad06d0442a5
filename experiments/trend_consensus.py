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

Where every study gives its trend values and the models' mean trunk forward lean
(``trunk_lean_mean_deg`` of its spatio-temporal table, or else the mean cycle of
``trunk_forward_lean_deg`` in MODEL/cycles.csv beside the study.json), a posture section
follows: per study the aged-minus-young lean, and per trend, over all (study, aged model)
pairs, the correlation of the aged-minus-young difference of the trend's metric with the
lean difference, and how often the trend is confirmed by the pairs whose aged model leans
further forward than its young one and by the others.

Where the studies hold at least three distinct young models (and the trend values), a last
section scores the trends against their spread (``noise_floor``): the count that one young
model "confirms" against another, and per trend the aged-minus-young change in units of the
young models' SD. Where every model's summary.json beside its study.json gives the metabolic
cost of transport, a table of it and of the aged-to-young ratios closes the report.
"""

from __future__ import annotations

import json
import math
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
    d["_dir"] = str(p.parent)
    return d


def trunk_lean(study: dict, model: str) -> float | None:
    """Mean trunk forward lean [deg] of ``model`` in ``study``: from its spatio-temporal table,
    or the mean of the pooled mean cycle in DIR/MODEL/cycles.csv; None if neither exists."""
    v = study["spatiotemporal"].get(model, {}).get("trunk_lean_mean_deg")
    if v is not None:
        return float(v)
    from runner import mean_cycle

    try:
        _, mean, _ = mean_cycle(Path(study.get("_dir", ".")) / model, "trunk_forward_lean_deg")
    except (OSError, KeyError):
        return None
    return float(mean.mean())


def _pearson(x: list[float], y: list[float]) -> float | None:
    if len(x) < 3 or statistics.pstdev(x) == 0 or statistics.pstdev(y) == 0:
        return None
    return statistics.correlation(x, y)


def posture(studies: list[dict]) -> dict | None:
    """Trend differences against the aged-minus-young trunk lean, pooled over the (study, aged
    model) pairs; None unless every study gives the leans and the trend values."""
    lean = []
    for s in studies:
        vals = {n: trunk_lean(s, n) for n in ("young", *AGED)}
        if any(v is None for v in vals.values()) or any(
                not isinstance(t.get(n), (int, float)) for t in s["trends"]
                for n in ("young", *AGED)):
            return None
        lean.append(vals)
    d_lean = [lean[k][a] - lean[k]["young"] for k in range(len(studies)) for a in AGED]
    forward = [x > 0 for x in d_lean]
    rows = []
    for i, t0 in enumerate(studies[0]["trends"]):
        diffs, conf = [], []
        for s in studies:
            t = s["trends"][i]
            for a in AGED:
                diffs.append(t[a] - t["young"])
                conf.append(bool(t[f"{a}_confirmed"]))
        r = _pearson(d_lean, diffs)
        rows.append({"metric": t0["metric"], "r": r,
                     "confirmed_forward": sum(c for c, f in zip(conf, forward, strict=True) if f),
                     "confirmed_back": sum(c for c, f in zip(conf, forward, strict=True)
                                           if not f)})
    counts = [sum(bool(s["trends"][i][f"{a}_confirmed"]) for i in range(len(s["trends"])))
              for s in studies for a in AGED]
    fwd = [c for c, f in zip(counts, forward, strict=True) if f]
    back = [c for c, f in zip(counts, forward, strict=True) if not f]
    return {"lean_deg": lean, "d_lean_deg": d_lean, "n_forward": sum(forward),
            "n_back": len(forward) - sum(forward), "rows": rows,
            "mean_confirmed_forward": statistics.fmean(fwd) if fwd else None,
            "mean_confirmed_back": statistics.fmean(back) if back else None}


COT_KEY = "cost_of_transport_umberger_J_per_kg_m"


def metabolic_cost(studies: list[dict]) -> dict | None:
    """Per study the models' metabolic cost of transport (Umberger 2003, J/(kg m), from
    DIR/MODEL/summary.json beside the study.json) and the aged-to-young ratios; None unless
    every model of every study has one. Older adults walk at a higher metabolic cost."""
    cot = []
    for s in studies:
        row = {}
        for m in ("young", *AGED):
            f = Path(s.get("_dir", ".")) / m / "summary.json"
            try:
                row[m] = float(json.loads(f.read_text())[COT_KEY])
            except (OSError, KeyError, TypeError, ValueError):
                return None
        cot.append(row)
    ratios = {a: [c[a] / c["young"] for c in cot] for a in AGED}
    return {"cot": cot, "ratio": ratios,
            "higher": {a: sum(r > 1.0 for r in ratios[a]) for a in AGED},
            "median_ratio": {a: statistics.median(ratios[a]) for a in AGED}}


def cost_markdown(mc: dict) -> str:
    n = len(mc["cot"])
    lines = ["| study | cost of transport young / aged-1.0 / aged-1.3 [J/(kg m)] "
             "| aged-1.0 / young | aged-1.3 / young |", "|---|---|---|---|"]
    for k, c in enumerate(mc["cot"]):
        lines.append(f"| {k + 1} | {c['young']:.2f} / {c['aged-1.0']:.2f} / "
                     f"{c['aged-1.3']:.2f} | " + " | ".join(
                         f"{mc['ratio'][a][k]:.2f}" for a in AGED) + " |")
    lines.append("| **higher than young; median ratio** | | " + " | ".join(
        f"{mc['higher'][a]}/{n}; {mc['median_ratio'][a]:.2f}" for a in AGED) + " |")
    return "\n".join(lines)


def _sign(expected: str) -> int:
    return {"increase": 1, "decrease": -1}[expected]


def noise_floor(studies: list[dict]) -> dict | None:
    """The trends against the spread between optimised young gaits; None without trend values
    or with fewer than three distinct young models.

    The young models of the pooled studies are different optima of the same young
    optimisation (other seeds, fitness variants), so their spread per metric, SD_young, is what
    re-optimisation alone changes. Scored by the same sign rule as the aged models, one young
    model against another (every ordered pair of distinct ones) confirms the "null" count: by
    symmetry about half of the trends on average, and its spread says how far a count can move
    without any ageing. Per trend and aged model, each study's aged-minus-young difference in
    SD_young units, signed so that positive is the literature's direction (the effect); a trend
    is confirmed "beyond the noise" by a study whose effect exceeds +1, and by the pooled
    studies if the mean effect is positive (the average aged change against the average young
    model's spread) or exceeds +1 (robustly)."""
    if any(not isinstance(t.get(n), (int, float)) for s in studies for t in s["trends"]
           for n in ("young", *AGED)):
        return None
    young: dict[tuple, list[float]] = {}
    for s in studies:
        v = [float(t["young"]) for t in s["trends"]]
        young.setdefault(tuple(round(x, 9) for x in v), v)
    ys = list(young.values())
    if len(ys) < 3:
        return None
    trends = studies[0]["trends"]
    signs = [_sign(t["expected"]) for t in trends]
    sd = [statistics.stdev(y[i] for y in ys) for i in range(len(trends))]
    null = [sum(1 for i, g in enumerate(signs) if g * (b[i] - a[i]) > 0)
            for a in ys for b in ys if a is not b]
    rows = []
    for i, t in enumerate(trends):
        row = {"metric": t["metric"], "sd_young": sd[i]}
        for a in AGED:
            eff = [signs[i] * (s["trends"][i][a] - s["trends"][i]["young"]) / sd[i]
                   if sd[i] > 0 else math.nan for s in studies]
            row[f"{a}_effect"] = eff
            row[f"{a}_mean_effect"] = statistics.fmean(eff)
            row[f"{a}_beyond"] = sum(e > 1.0 for e in eff)
        rows.append(row)
    beyond = {a: [sum(r[f"{a}_effect"][k] > 1.0 for r in rows) for k in range(len(studies))]
              for a in AGED}
    summary = {a: {"beyond_counts": beyond[a], "beyond_mean": statistics.fmean(beyond[a]),
                   "mean_confirmed": sum(r[f"{a}_mean_effect"] > 0.0 for r in rows),
                   "robust_confirmed": sum(r[f"{a}_mean_effect"] > 1.0 for r in rows),
                   "robust_contradicted": sum(r[f"{a}_mean_effect"] < -1.0 for r in rows)}
               for a in AGED}
    return {"n_young": len(ys), "null_counts": null, "null_mean": statistics.fmean(null),
            "null_sd": statistics.stdev(null), "null_min": min(null), "null_max": max(null),
            "rows": rows, "summary": summary}


def noise_markdown(nf: dict, n: int, total: int) -> str:
    lines = [f"Against the spread of the {nf['n_young']} distinct young models: one young model "
             f"scored against another confirms {nf['null_mean']:.1f} ± {nf['null_sd']:.1f} "
             f"of {total} (range {nf['null_min']}–{nf['null_max']}, "
             f"{len(nf['null_counts'])} ordered pairs). Effect = (aged − young) / SD_young, "
             "positive in the literature's direction.", "",
             "| trend | SD_young | aged-1.0 mean effect | beyond +1 | aged-1.3 mean effect "
             "| beyond +1 |", "|---|---|---|---|---|---|"]
    for r in nf["rows"]:
        lines.append(f"| {r['metric']} | {r['sd_young']:.3g} | "
                     + " | ".join(f"{r[f'{a}_mean_effect']:+.2f} | {r[f'{a}_beyond']}/{n}"
                                  for a in AGED) + " |")
    sm = nf["summary"]
    lines.append("| **confirmed beyond +1 per study, mean** | | | "
                 + " | | ".join(f"{sm[a]['beyond_mean']:.1f}" for a in AGED) + " |")
    lines.append("| **trends with mean effect > 0** | | "
                 + " | | ".join(f"{sm[a]['mean_confirmed']}" for a in AGED) + " | |")
    lines.append("| **trends with mean effect > +1 / < −1** | | "
                 + " | | ".join(f"{sm[a]['robust_confirmed']} / {sm[a]['robust_contradicted']}"
                                for a in AGED) + " | |")
    return "\n".join(lines)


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
    return {"n": n, "total": len(metrics), "rows": rows, "pooled": pooled, "steps": steps,
            "posture": posture(studies), "noise": noise_floor(studies),
            "metabolic_cost": metabolic_cost(studies)}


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
    if res.get("posture"):
        lines += ["", posture_markdown(res["posture"])]
    if res.get("noise"):
        lines += ["", noise_markdown(res["noise"], n, total)]
    if res.get("metabolic_cost"):
        lines += ["", cost_markdown(res["metabolic_cost"])]
    return "\n".join(lines)


def _r(x: float | None) -> str:
    return "–" if x is None or math.isnan(x) else f"{x:+.2f}"


def posture_markdown(p: dict) -> str:
    nf, nb = p["n_forward"], p["n_back"]
    lines = ["| study | trunk lean young [deg] | aged-1.0 − young | aged-1.3 − young |",
             "|---|---|---|---|"]
    for k, v in enumerate(p["lean_deg"]):
        lines.append(f"| {k + 1} | {v['young']:.1f} | {v['aged-1.0'] - v['young']:+.1f} | "
                     f"{v['aged-1.3'] - v['young']:+.1f} |")
    lines += ["", f"| trend | r(Δ metric, Δ lean) | confirmed, aged leaning further forward "
              f"({nf}) | confirmed, aged upright or equal ({nb}) |", "|---|---|---|---|"]
    for r in p["rows"]:
        lines.append(f"| {r['metric']} | {_r(r['r'])} | {r['confirmed_forward']}/{nf} | "
                     f"{r['confirmed_back']}/{nb} |")
    mf, mb = p["mean_confirmed_forward"], p["mean_confirmed_back"]
    lines.append("| **confirmed per pair, mean** | | "
                 f"{'–' if mf is None else f'{mf:.1f}'} | {'–' if mb is None else f'{mb:.1f}'} |")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    from runner import studies_main

    return studies_main(__doc__, "the pooled result",
                        lambda paths: consensus([load(s) for s in paths]), markdown, argv)


if __name__ == "__main__":
    sys.exit(main())
