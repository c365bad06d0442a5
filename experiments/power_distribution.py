"""Where does each model's positive joint work come from? Phase-resolved peaks of joint power
generation (W/kg) of the young and aged models of one or more aged-versus-young studies,
against healthy adults.

    python experiments/power_distribution.py STUDY [STUDY ...] [--out FILE] [--json FILE]

Each STUDY is a folder that ``aged_vs_young.py`` (or ``aged_fitness.py``) wrote, with
MODEL/cycles.csv for the models young, aged-1.0 and aged-1.3. From the pooled mean cycle
(both legs, 0 % = heel strike) of ``{joint}_power_W_per_kg`` it reads the peaks named after
Winter's bursts: H1, hip extensor power in loading response and mid-stance (0-30 % of the
cycle); H3, hip flexor pull-off in pre- and initial swing (40-75 %); A2, ankle push-off
(40-70 %); and the largest knee power generation anywhere in the cycle. The same peaks of the
human reference (``the packaged reference data, schreiber2019/``: all 18 adults, self-selected speed
1.10 m/s and fast 1.54 m/s) head the table. Below it, for each aged model, the number of studies
in which the aged model's peak is larger than its young model's, next to the direction older
adults show: at the same speed (1.48 m/s) 279 % more positive hip work, 39 % less at the knee
and 29 % less at the ankle (DeVita & Hortobagyi 2000, J Appl Physiol 88:1804-11); lower ankle
push-off power (2.9 vs 3.5 W/kg) and, for the same step length, 16 % more hip flexor power in
late stance (Judge et al. 1996, J Gerontol A 51:M303-12).

The 23-trend table scores the largest power generation of the whole cycle, which in the model
is H1 in some models and H3 in others; this script separates them.
"""

from __future__ import annotations

import statistics
import sys
from pathlib import Path

MODELS = ("young", "aged-1.0", "aged-1.3")
AGED = MODELS[1:]
#: peak name -> (variable, first %, last % of the gait cycle, inclusive)
PEAKS = {"H1": ("hip_power_W_per_kg", 0, 30), "H3": ("hip_power_W_per_kg", 40, 75),
         "K_gen": ("knee_power_W_per_kg", 0, 100), "A2": ("ankle_power_W_per_kg", 40, 70)}
#: human reference files (the packaged reference data, schreiber2019/) and their mean speeds [m/s]
HUMAN = {"humans, self-selected (1.10 m/s)": "tidy_C4_self_selected.csv",
         "humans, fast (1.54 m/s)": "tidy_C5_fast.csv"}


def read_curves(path: Path) -> dict[str, list[float]]:
    """Mean curves (101 values, by % of the cycle) of the power variables of a tidy CSV: a
    ``cycles.csv`` (both legs pooled) or a reference file (``analysis.reference.load_tidy``)."""
    from geyer_env.analysis.reference import load_tidy
    from geyer_env.errors import ConfigError

    try:
        curves = load_tidy(path).curves
    except ConfigError as e:
        raise SystemExit(f"power_distribution: {e}") from None
    wanted = {v for v, _, _ in PEAKS.values()}
    missing = wanted - set(curves)
    if missing:
        raise SystemExit(f"power_distribution: {path} lacks {', '.join(sorted(missing))}")
    return {v: [float(x) for x in curves[v][0]] for v in wanted}


def peaks(curves: dict[str, list[float]]) -> dict[str, dict[str, float]]:
    """Each peak of PEAKS: its value [W/kg] (the largest generation in its window, 0 if the
    joint only absorbs there) and where it is [% of the cycle]."""
    out = {}
    for name, (var, lo, hi) in PEAKS.items():
        window = list(enumerate(curves[var]))[lo:hi + 1]
        pct, value = max(window, key=lambda pv: pv[1])
        out[name] = {"W_per_kg": max(value, 0.0), "at_pct": float(pct)}
    return out


def reference_files(files: dict[str, str], root: Path | None = None) -> dict[str, Path]:
    """The files of ``files`` (label: name in the reference data's schreiber2019/) that exist
    (none if the reference folder is absent)."""
    if root is None:
        from geyer_env.analysis.reference import default_root

        root = default_root()
    if root is None:
        return {}
    return {label: root / "schreiber2019" / name for label, name in files.items()
            if (root / "schreiber2019" / name).is_file()}


def human_peaks(root: Path | None = None) -> dict[str, dict]:
    """PEAKS of the human references found (none if the reference folder is absent)."""
    return {label: peaks(read_curves(path))
            for label, path in reference_files(HUMAN, root).items()}


def analyse(studies: list[Path]) -> dict:
    rows = []
    for s in studies:
        models = {}
        for m in MODELS:
            path = s / m / "cycles.csv"
            if not path.is_file():
                raise SystemExit(f"power_distribution: {path} does not exist (not a study folder)")
            models[m] = peaks(read_curves(path))
        rows.append({"study": str(s), "peaks": models})
    larger = {a: {p: sum(r["peaks"][a][p]["W_per_kg"] > r["peaks"]["young"][p]["W_per_kg"]
                         for r in rows) for p in PEAKS} for a in AGED}
    mean = {m: {p: statistics.fmean(r["peaks"][m][p]["W_per_kg"] for r in rows)
                for p in PEAKS} for m in MODELS}
    return {"n": len(rows), "rows": rows, "aged_larger_than_young": larger,
            "mean_W_per_kg": mean, "human": human_peaks()}


def _cell(pk: dict) -> str:
    return f"{pk['W_per_kg']:.2f} ({pk['at_pct']:.0f} %)"


def markdown(res: dict, labels: list[str]) -> str:
    head = ("| | model | H1 hip, 0–30 % | H3 hip, 40–75 % | knee, max | A2 ankle, 40–70 % "
            "| hip / ankle |")
    lines = ["Peak power generation [W/kg] (where, % of the cycle)", "", head,
             "|---|---|---|---|---|---|---|"]

    def line(label: str, model: str, pk: dict) -> str:
        hip = max(pk["H1"]["W_per_kg"], pk["H3"]["W_per_kg"])
        ratio = hip / pk["A2"]["W_per_kg"] if pk["A2"]["W_per_kg"] > 0 else float("inf")
        return (f"| {label} | {model} | " + " | ".join(_cell(pk[p]) for p in PEAKS)
                + f" | {ratio:.2f} |")

    for label, pk in res["human"].items():
        lines.append(line(label, "–", pk))
    for k, r in enumerate(res["rows"]):
        for m in MODELS:
            lines.append(line(labels[k] if m == "young" else "", m, r["peaks"][m]))
    n = res["n"]
    lines += ["", f"| aged peak larger than young's (of {n}) | " + " | ".join(PEAKS) + " |",
              "|---" * (len(PEAKS) + 1) + "|"]
    for a in AGED:
        lines.append(f"| {a} | " + " | ".join(str(res["aged_larger_than_young"][a][p])
                                             for p in PEAKS) + " |")
    lines.append("| older adults (DeVita & Hortobagyi 2000; Judge et al. 1996) | larger "
                 "(hip work) | larger | smaller | smaller |")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    from runner import studies_arguments, study_labels, write_report

    p = studies_arguments(__doc__)
    a = p.parse_args(argv)
    labels = study_labels(p, a, [str(k + 1) for k in range(len(a.studies))])
    res = analyse([Path(s) for s in a.studies])
    write_report(markdown(res, labels), {"labels": labels, **res}, a)
    return 0


if __name__ == "__main__":
    sys.exit(main())
