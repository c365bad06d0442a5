"""Where does the young model's early-stance hip burst (H1) come from? Moment against speed.

    python experiments/early_stance_hip.py SURVEY_DIR|RUN_DIR ... [--json FILE]

Each SURVEY_DIR is an output folder of ``young_power_survey.py`` (its ``NNN-STUDY-tTRIAL/walk``
folders, each with the ``cycles.csv`` that ``analyze`` wrote); a RUN_DIR is one analysed
``simulate`` folder. Joint power is moment times
angular velocity, so at the H1 peak (the largest hip generation in 0-30 % of the cycle, as in
``power_distribution.PEAKS``) the burst splits exactly into the hip extension moment M [N m/kg]
and the hip extension velocity omega = P / M [rad/s]. Per walk, and for the adults of the
reference (Schreiber & Moissenet 2019, self-selected and fast, age <= 35), the script reads:

* ``H1`` [W/kg] and where it is [% cycle], ``moment_at_H1`` and ``omega_at_H1``;
* ``moment_peak_0_30``, ``moment_mean_0_30``: the extension moment over loading response and
  mid-stance [N m/kg];
* ``braking_peak_bw``: the largest backward (braking) ground force in 0-30 % [BW, positive];
* ``vertical_peak_bw``: the largest vertical ground force in 0-30 % [BW];
* ``trunk_pitch_rise_deg``: how far the trunk pitches forward in 0-30 % beyond its lean at
  touchdown [deg];
* ``hip_flexion_touchdown_deg`` (0 %), ``hip_flexion_swing_max_deg``,
  ``knee_flexion_touchdown_deg`` [deg];
* ``moment_before_touchdown``: the mean extension moment over 90-100 % (terminal swing) [N m/kg];
* ``knee_flexion_loading_max_deg``: the largest knee flexion in 0-30 % (adults yield ~15 deg);
* ``ankle_plantarflexion_drop_deg``: how far the ankle plantarflexes after touchdown, in 0-15 %
  (the foot lowering onto the ground) [deg].

It prints a markdown table (range and median over the walks that did not fall, the adults'
values), each quantity's rank correlation with H1 over the walks and, for a survey's trials (their
``params.toml``), the rank correlation of the trunk's pitch with each reflex parameter.
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

from power_distribution import PEAKS, reference_files  # noqa: E402
from young_power_survey import spearman  # noqa: E402

#: Adults' reference files (packaged reference data, schreiber2019/), the young participants.
ADULTS = {"adults, self-selected": "tidy_C4_self_selected_age_le35.csv",
          "adults, fast": "tidy_C5_fast_age_le35.csv"}
#: (key, label, format) of the quantities, in table order.
QUANTITIES = [("H1", "H1 [W/kg]", ".2f"), ("H1_at_pct", "at [% cycle]", ".0f"),
              ("moment_at_H1", "M at H1 [N m/kg]", ".2f"),
              ("omega_at_H1", "ω at H1 [rad/s]", ".2f"),
              ("moment_peak_0_30", "M peak 0–30 % [N m/kg]", ".2f"),
              ("moment_mean_0_30", "M mean 0–30 % [N m/kg]", ".2f"),
              ("braking_peak_bw", "braking peak [BW]", ".2f"),
              ("vertical_peak_bw", "vertical peak 0–30 % [BW]", ".2f"),
              ("trunk_pitch_rise_deg", "trunk pitch rise 0–30 % [deg]", ".1f"),
              ("moment_before_touchdown", "M mean 90–100 % [N m/kg]", ".2f"),
              ("hip_flexion_touchdown_deg", "hip flexion at 0 % [deg]", ".1f"),
              ("hip_flexion_swing_max_deg", "hip flexion max [deg]", ".1f"),
              ("knee_flexion_touchdown_deg", "knee flexion at 0 % [deg]", ".1f"),
              ("knee_flexion_loading_max_deg", "knee flexion max 0–30 % [deg]", ".1f"),
              ("ankle_plantarflexion_drop_deg", "ankle plantarflexion 0–15 % [deg]", ".1f")]
_VARIABLES = ("hip_power_W_per_kg", "hip_extension_moment_Nm_per_kg", "hip_flexion_deg",
              "knee_flexion_deg", "grf_vertical_BW", "grf_anteroposterior_BW",
              "trunk_forward_lean_deg", "ankle_dorsiflexion_deg")


def early_stance(path: Path) -> dict[str, float]:
    """The QUANTITIES of one tidy CSV (a walk's ``cycles.csv``, both legs, or a reference).

    Sign conventions of the tidy files: hip power positive when generated, extension moment
    positive, flexion angles positive, anteroposterior force positive forward (braking < 0)."""
    from geyer_env.analysis.reference import load_tidy
    from geyer_env.errors import ConfigError

    try:
        curves = load_tidy(path).curves
    except ConfigError as e:
        raise SystemExit(f"early_stance_hip: {e}") from None
    missing = [v for v in _VARIABLES if v not in curves]
    if missing:
        raise SystemExit(f"early_stance_hip: {path} lacks {', '.join(missing)}")
    c = {v: [float(x) for x in curves[v][0]] for v in _VARIABLES}
    _, lo, hi = PEAKS["H1"]
    window = range(lo, hi + 1)
    at = max(window, key=lambda p: c["hip_power_W_per_kg"][p])
    power = c["hip_power_W_per_kg"][at]
    moment = c["hip_extension_moment_Nm_per_kg"][at]
    early_m = [c["hip_extension_moment_Nm_per_kg"][p] for p in window]
    return {
        "H1": max(power, 0.0), "H1_at_pct": float(at), "moment_at_H1": moment,
        # P = M omega exactly; omega is undefined where the moment vanishes
        "omega_at_H1": power / moment if abs(moment) > 0.02 else float("nan"),
        "moment_peak_0_30": max(early_m), "moment_mean_0_30": statistics.fmean(early_m),
        "braking_peak_bw": max(0.0, -min(c["grf_anteroposterior_BW"][p] for p in window)),
        "vertical_peak_bw": max(c["grf_vertical_BW"][p] for p in window),
        "trunk_pitch_rise_deg": max(c["trunk_forward_lean_deg"][p] for p in window)
        - c["trunk_forward_lean_deg"][0],
        "moment_before_touchdown": statistics.fmean(
            c["hip_extension_moment_Nm_per_kg"][p] for p in range(90, 101)),
        "hip_flexion_touchdown_deg": c["hip_flexion_deg"][0],
        "hip_flexion_swing_max_deg": max(c["hip_flexion_deg"]),
        "knee_flexion_touchdown_deg": c["knee_flexion_deg"][0],
        "knee_flexion_loading_max_deg": max(c["knee_flexion_deg"][p] for p in window),
        "ankle_plantarflexion_drop_deg": c["ankle_dorsiflexion_deg"][0]
        - min(c["ankle_dorsiflexion_deg"][p] for p in range(0, 16)),
    }


def walks(survey_dirs: list[Path]) -> list[dict]:
    """One row per walk (of a survey, or a run folder itself) that did not fall: its folder and
    QUANTITIES."""
    from geyer_env.controllers import params as pr

    rows = []
    for d in survey_dirs:
        d = Path(d)
        if (d / "summary.json").is_file() and not (d / "cycles.csv").is_file():
            raise SystemExit(f"early_stance_hip: {d} has no cycles.csv: run "
                             f"`geyer-gait analyze {d}` first")
        folders = [d] if (d / "summary.json").is_file() else sorted(
            p for p in d.glob("*/walk") if p.is_dir())
        if not folders:
            raise SystemExit(f"early_stance_hip: {d} is neither a run folder nor holds */walk "
                             "folders (not a young_power_survey output)")
        for w in folders:
            summary = json.loads((w / "summary.json").read_text())
            if summary.get("fell") or not (w / "cycles.csv").is_file():
                continue
            row = {"walk": str(w), **early_stance(w / "cycles.csv")}
            if (w.parent / "params.toml").is_file():  # a survey's trial: its reflex values
                row["reflex"] = dict(pr.load(w.parent / "params.toml").reflex)
            rows.append(row)
    return rows


def adults(root: Path | None = None) -> dict[str, dict]:
    """QUANTITIES of the adults' references found (none if the folder is absent)."""
    return {label: early_stance(path) for label, path in reference_files(ADULTS, root).items()}


def summarise(rows: list[dict]) -> dict:
    """Per quantity: min, median, max over the walks and the rank correlation with H1."""
    out = {}
    for key, _, _ in QUANTITIES:
        x = [r[key] for r in rows if r[key] == r[key]]  # NaN-free
        if not x:
            continue
        pairs = [(r[key], r["H1"]) for r in rows if r[key] == r[key]]
        out[key] = {"min": min(x), "median": statistics.median(x), "max": max(x),
                    "rho_H1": spearman([a for a, _ in pairs], [b for _, b in pairs])}
    with_reflex = [r for r in rows if "reflex" in r]
    if len(with_reflex) >= 3:  # what sets the trunk's pitch: rank correlation per parameter
        pitch = [r["trunk_pitch_rise_deg"] for r in with_reflex]
        out["rho_pitch_reflex"] = {n: spearman(pitch, [r["reflex"][n] for r in with_reflex])
                                   for n in with_reflex[0]["reflex"]}
    return out


def markdown(summary: dict, human: dict[str, dict], n: int) -> str:
    labels = list(human)
    lines = [f"| quantity | model ({n} walks): range (median) | ρ with H1 | "
             + " | ".join(labels) + " |", "|---" * (3 + len(labels)) + "|"]
    for key, label, fmt in QUANTITIES:
        s = summary.get(key)
        if s is None:
            continue
        rho = "–" if s["rho_H1"] is None or key == "H1" else f"{s['rho_H1']:+.2f}"
        cells = [format(human[h][key], fmt) for h in labels]
        lines.append(f"| {label} | {s['min']:{fmt}}–{s['max']:{fmt}} ({s['median']:{fmt}}) "
                     f"| {rho} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("surveys", nargs="+", type=Path,
                    help="young_power_survey output folders or analysed run folders")
    ap.add_argument("--json", type=Path, help="also write rows, summary and adults' values here")
    a = ap.parse_args(argv)
    rows = walks(a.surveys)
    if not rows:
        raise SystemExit("early_stance_hip: no walk that did not fall")
    summary = summarise(rows)
    human = adults()
    print(markdown(summary, human, len(rows)))
    rho = {n: r for n, r in summary.get("rho_pitch_reflex", {}).items()
           if r is not None and abs(r) >= 0.3}
    if rho:
        print("\nTrunk pitch rise against the reflex parameters (rank correlation, |rho| >= 0.3): "
              + ", ".join(f"{n} {r:+.2f}" for n, r in sorted(rho.items(), key=lambda x: x[1])))
    if a.json:
        a.json.parent.mkdir(parents=True, exist_ok=True)
        a.json.write_text(json.dumps({"rows": rows, "summary": summary, "adults": human},
                                     indent=1, allow_nan=True))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
