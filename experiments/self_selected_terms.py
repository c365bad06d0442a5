"""Why the self-selected walker chooses its speed: each fitness term against the speed walked.

Question: under ``gait-self-selected`` (cost per distance, every other term per unit time) the
young model walks 0.92-0.95 m/s, below the 1.15-1.55 m/s of young adults. Which terms pull it
there?

Answer (the committed study archives, every trial that walked its whole 20-s evaluation, binned
by its mean speed): from 0.9 to 1.3 m/s the cost-of-transport term falls (0.46 -> 0.39 points
in young-self-selected: the model's cost of transport keeps falling up to 1.4 m/s), while the
per-time terms (knee-limit moment, GRF above 1.5 BW, head acceleration, cubed activation) rise by
0.53 points together. The walker slows down for the terms charged per second, not for its
metabolic cost; in the aged studies the activation rises most. Re-scored with those terms
charged per distance, the sampled trials' best moves to 1.08-1.14 m/s (young) and 0.90-1.03 m/s
(aged); with the cost of transport alone to 1.29-1.44 m/s for both. The ablation study
``young-ss-cot-only`` (the young command with those weights set to 0: a labelled experiment, not
a model set; experiments/self_selected/young-ss-cot-only.toml) walks 1.40 m/s over 60 s.

Nothing here enters an objective: the figures describe searches that have already run.

    python experiments/self_selected_terms.py            # every committed self-selected archive
    python experiments/self_selected_terms.py --studies young-self-selected --out runs/sst
"""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path

# V_REF: the speed [m/s] at which a per-distance charge equals the per-time one in the
# re-scoring (Table I's gait, on which the head and activation weights were calibrated), the
# same figure as the objective gait-self-selected-per-distance's v_ref
from geyer_env.fitness import V_REF

REPO = Path(__file__).resolve().parent.parent
ARCHIVES = REPO / "experiments" / "studies"
#: the self-selected studies with committed archives (experiments/studies/NAME.jsonl)
STUDIES = ("young-self-selected", "young-self-selected-seed2", "aged-self-selected",
           "aged-self-selected-seed2", "aged-self-selected-v2")
#: the fitness terms that are penalties [fitness points], as the study records them
PENALTIES = ("speed", "effort", "limit_knee", "limit_ankle", "grf", "head", "activation")
#: the terms charged per unit time in the self-selected mode (the effort is per distance)
PER_TIME = ("limit_knee", "limit_ankle", "grf", "head", "activation")
#: speed bins [m/s]: [lo, lo + BIN) from BIN_LO up
BIN, BIN_LO, BIN_HI = 0.1, 0.5, 1.7
#: fewest trials for a bin's means to be reported
MIN_BIN = 5
#: re-scorings of the sampled trials: name -> the per-time terms charged per distance instead
#: (x v_ref / v), or None: the cost of transport and the speed term alone
RESCORINGS = {"as run": (), "activation per distance": ("activation",),
              "activation and head per distance": ("activation", "head"),
              "every per-time term per distance": PER_TIME,
              "cost of transport alone": None}


def walking_trials(archive: Path) -> tuple[dict, list[dict]]:
    """(the study's header, its complete trials that walked the whole evaluation without a
    fall or cut-off): each trial as {number, value, speed [m/s], terms {name: points}}."""
    from geyer_env.optimize.archive import read_archive

    header, rows = read_archive(archive)  # checked: a malformed archive is a one-line error
    duration = float(header["user_attrs"]["duration_s"])
    out = []
    for t in rows:
        a = t.get("user_attrs", {})
        if t.get("state") != "COMPLETE" or "self_selected" not in a or "terms" not in a:
            continue
        if a.get("fell") or a.get("cut_off") or a["time_alive_s"] < duration - 1e-6:
            continue
        out.append({"number": t["number"], "value": t["value"],
                    "speed": a["self_selected"]["mean_speed_m_s"], "terms": a["terms"]})
    return header, out


def bins_of(trials: list[dict]) -> list[dict]:
    """Per speed bin: the number of trials, each penalty's mean [points], their per-time sum
    and the bin's best fitness (bins with fewer than MIN_BIN trials are left out)."""
    rows = []
    n_bins = round((BIN_HI - BIN_LO) / BIN)
    for i in range(n_bins):
        lo = BIN_LO + i * BIN
        inside = [t for t in trials if lo <= t["speed"] < lo + BIN]
        if len(inside) < MIN_BIN:
            continue
        mean = {k: sum(t["terms"][k] for t in inside) / len(inside) for k in PENALTIES}
        rows.append({"speed_lo_m_s": round(lo, 2), "speed_hi_m_s": round(lo + BIN, 2),
                     "n": len(inside), "mean_points": mean,
                     "per_time_points": sum(mean[k] for k in PER_TIME),
                     "best_fitness": max(t["value"] for t in inside)})
    return rows


def rescore(trial: dict, per_distance: tuple[str, ...] | None) -> float:
    """The trial's fitness had the ``per_distance`` terms been charged per distance travelled
    (each times V_REF / its mean speed), or (None) had only the cost of transport and the speed
    term been charged. The walk itself is not re-run: this asks which of the gaits the search
    sampled another charge would have preferred, not which gait it would have found."""
    t = trial["terms"]
    if per_distance is None:
        return t["alive"] - t["effort"] - t["speed"]
    return t["alive"] - sum(t[k] * (V_REF / trial["speed"] if k in per_distance else 1.0)
                            for k in PENALTIES)


def rescorings(trials: list[dict], top: int = 20) -> dict:
    """Per re-scoring: the speed of its best trial and the speed range of its ``top`` best."""
    out = {}
    for name, per_distance in RESCORINGS.items():
        ranked = sorted(trials, key=lambda t: (rescore(t, per_distance), -t["number"]))
        best = ranked[-1]
        out[name] = {"best_trial": best["number"], "best_speed_m_s": best["speed"],
                     f"top{top}_speed_m_s": [min(t["speed"] for t in ranked[-top:]),
                                             max(t["speed"] for t in ranked[-top:])]}
    return out


def analyse(name: str, archive: Path) -> dict:
    """One study's record: its objective weights, best walking trial and speed bins."""
    header, trials = walking_trials(archive)
    if not trials:
        raise SystemExit(f"{archive}: no complete trial walked the whole evaluation")
    a = header["user_attrs"]
    best = max(trials, key=lambda t: (t["value"], -t["number"]))
    return {"study": name, "archive": str(archive.relative_to(REPO)) if archive.is_relative_to(
                REPO) else str(archive),
            "conditions": [c["name"] for c in a.get("conditions", [])],
            "weights": {k: a.get(k) for k in ("w_effort", "w_limit", "w_ankle_limit", "w_grf",
                                              "w_head", "w_activation")},
            "walking_trials": len(trials),
            "best": {"number": best["number"], "value": best["value"],
                     "speed_m_s": best["speed"]},
            "bins": bins_of(trials), "rescored": rescorings(trials)}


def table(rec: dict) -> str:
    """The bins as a Markdown table."""
    head = "| speed [m/s] | trials | " + " | ".join(PENALTIES) + " | per-time sum | best |"
    lines = [head, "|" + "---|" * (len(PENALTIES) + 4)]
    for b in rec["bins"]:
        lines.append(f"| {b['speed_lo_m_s']:.1f}–{b['speed_hi_m_s']:.1f} | {b['n']} | "
                     + " | ".join(f"{b['mean_points'][k]:.3f}" for k in PENALTIES)
                     + f" | {b['per_time_points']:.3f} | {b['best_fitness']:.2f} |")
    return "\n".join(lines)


def figure(recs: list[dict], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, len(recs), figsize=(4.2 * len(recs), 3.6), squeeze=False,
                             sharey=True)
    for ax, rec in zip(axes[0], recs, strict=True):
        v = [(b["speed_lo_m_s"] + b["speed_hi_m_s"]) / 2 for b in rec["bins"]]
        ax.plot(v, [b["mean_points"]["effort"] for b in rec["bins"]], "o-",
                label="cost of transport (per distance)")
        ax.plot(v, [b["per_time_points"] for b in rec["bins"]], "s-",
                label="limits + GRF + head + activation (per time)")
        ax.axvline(rec["best"]["speed_m_s"], color="k", ls=":", lw=1, label="best trial")
        ax.set_title(rec["study"] + (" (aged)" if "aged" in rec["conditions"] else ""),
                     fontsize=9)
        ax.set_xlabel("mean speed of the 20-s trial [m/s]")
    axes[0][0].set_ylabel("mean penalty [fitness points]")
    axes[0][0].legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--studies", nargs="+", default=None,
                    help="study names with an archive experiments/studies/NAME.jsonl "
                         "(default: every committed self-selected archive)")
    ap.add_argument("--archives", type=Path, default=ARCHIVES, help="folder of the archives")
    ap.add_argument("--out", type=Path, default=REPO / "experiments" / "self_selected",
                    help="folder for terms_by_speed.json and terms_by_speed.png")
    args = ap.parse_args(argv)
    names = args.studies or [n for n in STUDIES if (args.archives / f"{n}.jsonl").exists()]
    missing = [n for n in names if not (args.archives / f"{n}.jsonl").exists()]
    if missing:
        raise SystemExit(f"--studies: no archive {args.archives / (missing[0] + '.jsonl')}")
    recs = [analyse(n, args.archives / f"{n}.jsonl") for n in names]
    for rec in recs:
        print(f"## {rec['study']} (conditions {rec['conditions']}; {rec['walking_trials']} "
              f"trials walked 20 s; best {rec['best']['value']:.3f} at "
              f"{rec['best']['speed_m_s']:.3f} m/s)\n\n{table(rec)}\n")
        print("re-scored (the sampled trials, not re-run): "
              + "; ".join(f"{k} {v['best_speed_m_s']:.2f} m/s" for k, v in rec["rescored"].items())
              + "\n")
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "terms_by_speed.json").write_text(json.dumps(
        {"bin_m_s": BIN, "min_trials_per_bin": MIN_BIN, "per_time_terms": list(PER_TIME),
         "v_ref_m_s": V_REF,
         "studies": recs}, indent=1) + "\n")
    figure(recs, args.out / "terms_by_speed.png")
    print(f"written: {args.out / 'terms_by_speed.json'}, {args.out / 'terms_by_speed.png'}")
    return 0 if all(math.isfinite(r["best"]["value"]) for r in recs) else 1


if __name__ == "__main__":
    raise SystemExit(main())
