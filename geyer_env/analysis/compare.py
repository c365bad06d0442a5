"""``geyer-gait compare RUN_A RUN_B``: overlay figures and the 23-metric ageing trend table.

RUN_A plays the young (or unchanged) walker, RUN_B the older (or changed) one. For each of the
23 metrics of the thesis tables 4.2-4.4 (``aging/boyer2017_trends.csv``) the expected direction
of B against A is read from the column ``expected_older_vs_young`` and translated into
"increase" / "decrease" of the metric as ``metrics.PEAK_DEFS`` defines it (e.g. "older more
plantarflexed at heel strike" is a decrease of the heel-strike ankle dorsiflexion). A trend is
confirmed when b - a has the expected sign.

Source of each direction: Boyer et al. 2017 as worded in the thesis, except the rows whose
``consistency_note`` starts with ``SUSPECT`` (ankle plantarflexion moment peak and ankle power
generation peak): the thesis wording ("older larger") runs against the ageing literature (the
2021 foot and ankle meta-analysis, Gait & Posture 89:14-24: both lower in older adults), and
those two are scored against the literature's direction (flipped). Rows noted ``CHECK`` (knee
range of motion) keep the thesis direction and are flagged ``doubtful``.
"""

from __future__ import annotations

import json
from pathlib import Path

from geyer_env.analysis import metrics as me
from geyer_env.analysis import reference as rf
from geyer_env.analysis.report import Analysis
from geyer_env.errors import ConfigError

_UP = ("more", "larger", "greater", "higher")
_DOWN = ("less", "smaller", "lower", "reduced")
_OPPOSITE = {"flexion": "extension", "extension": "flexion",
             "dorsiflexion": "plantarflexion", "plantarflexion": "dorsiflexion"}
LITERATURE = ("ageing literature (2021 foot/ankle meta-analysis, Gait Posture 89:14-24; "
              "thesis wording flipped)")
THESIS = "Boyer et al. 2017 as worded in the thesis (tables 4.2-4.4)"


def _quality(text: str) -> str | None:
    for word, q in (("plantarflex", "plantarflexion"), ("plantar flex", "plantarflexion"),
                    ("dorsiflex", "dorsiflexion"), ("flex", "flexion"), ("exten", "extension")):
        if word in text:
            return q
    return None


def expected_direction(row: dict, measures: str) -> dict:
    """Expected sign of (older - young) of a metric whose larger value means ``measures``."""
    text = row["expected_older_vs_young"].lower()
    words = text.replace("(", " ").replace(")", " ").split()
    up, down = any(w in _UP for w in words), any(w in _DOWN for w in words)
    if up == down:
        raise ConfigError(f"trend {row['joint']} {row['metric']}: cannot read a direction from "
                          f"{row['expected_older_vs_young']!r}")
    sign = 1 if up else -1
    q = _quality(text)
    if q is not None and _OPPOSITE.get(q) == measures:
        sign = -sign
    note = (row.get("consistency_note") or "").strip()
    source = THESIS
    if note.upper().startswith("SUSPECT"):
        sign, source = -sign, LITERATURE
    return {"sign": sign, "expected": "increase" if sign > 0 else "decrease",
            "source": source, "doubtful": note.upper().startswith("CHECK"),
            "wording": row["expected_older_vs_young"], "note": note}


def trend_table(a: Analysis, b: Analysis, rows: list[dict]) -> list[dict]:
    """One entry per metric of ``PEAK_DEFS``: expected direction, a, b, confirmed."""
    by_key = {f"{r['joint']}_{r['metric']}": r for r in rows}
    missing = [d.key for d in me.PEAK_DEFS if d.key not in by_key]
    if missing:
        raise ConfigError(f"trend table lacks the metrics {', '.join(missing)}")
    out = []
    for d in me.PEAK_DEFS:
        e = expected_direction(by_key[d.key], d.measures)
        va, vb = a.peaks[d.key]["value"], b.peaks[d.key]["value"]
        diff = vb - va
        row = {"metric": d.key, "expected": e["expected"], "a": va, "b": vb,
               "confirmed": bool(diff * e["sign"] > 0), "unit": a.peaks[d.key]["unit"]}
        if "value_per_kg" in a.peaks[d.key]:
            row["a_per_kg"] = a.peaks[d.key]["value_per_kg"]
            row["b_per_kg"] = b.peaks[d.key]["value_per_kg"]
        row.update({"expected_wording": e["wording"], "direction_source": e["source"],
                    "doubtful": e["doubtful"], "definition": d.definition})
        out.append(row)
    return out


def compare(run_a: str | Path, run_b: str | Path, reference: str | Path | None = None,
            skip_strides: int = 3, out: str | Path | None = None,
            figures_on: bool = True) -> dict:
    """Compare two runs; writes ``trends.json`` and overlay figures into ``out``."""
    a, b = Analysis(run_a, skip_strides), Analysis(run_b, skip_strides)
    root = Path(reference) if reference else rf.default_root()
    if root is not None and root.is_file():
        root = root.parent
    if root is not None and not (root / "aging").is_dir():
        for cand in (root.parent, root.parent.parent):
            if (cand / "aging").is_dir():
                root = cand
                break
    if root is None:
        raise ConfigError("no reference folder with aging/boyer2017_trends.csv found; give "
                          "--reference (or set GEYER_REFERENCE_DIR)")
    trends_path = root / "aging" / "boyer2017_trends.csv"
    trends = trend_table(a, b, rf.load_trends(trends_path))
    res = {"trends": trends, "confirmed": sum(t["confirmed"] for t in trends),
           "total": len(trends), "a": str(a.run.path), "b": str(b.run.path),
           "trend_source": str(trends_path),
           "spatiotemporal": {k: {"a": a.spatiotemporal.get(k), "b": b.spatiotemporal.get(k)}
                              for k in ("speed_m_s", "cadence_steps_per_min", "stride_length_m",
                                        "step_length_m", "stance_pct", "double_support_pct")}}
    out_dir = Path(out) if out else b.run.path / f"compare_{a.run.name}"
    res["out"] = str(out_dir)
    if figures_on:
        out_dir.mkdir(parents=True, exist_ok=True)
        la, lb = f"A: {a.label}", f"B: {b.label}"
        if la == lb:
            la, lb = f"A: {a.run.name}", f"B: {b.run.name}"
        try:  # the human band of the condition nearest to A's speed, if there is one
            ref = rf.resolve(root, a.spatiotemporal["speed_m_s"])
        except ConfigError:
            ref = None
        from geyer_env.analysis import figures  # matplotlib only when drawing

        res["figures"] = [str(p) for p in figures.write_all(
            out_dir, [(la, a.curves), (lb, b.curves)], ref)]
        (out_dir / "trends.json").write_text(json.dumps(res, indent=2) + "\n")
    return res


def format_table(res: dict) -> str:
    """The trend table as text."""
    lines = [f"A = {res['a']}", f"B = {res['b']}",
             f"{'metric':38s} {'expected B vs A':16s} {'a':>10s} {'b':>10s}  confirmed"]
    for t in res["trends"]:
        flag = "yes" if t["confirmed"] else "no"
        extra = " (literature direction)" if "literature" in t["direction_source"] else ""
        extra += " (doubtful)" if t["doubtful"] else ""
        lines.append(f"{t['metric']:38s} {t['expected']:16s} {t['a']:10.3f} {t['b']:10.3f}  "
                     f"{flag}{extra}")
    lines.append(f"confirmed {res['confirmed']} of {res['total']}; directions from "
                 f"{res['trend_source']}")
    return "\n".join(lines)
