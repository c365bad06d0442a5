"""Does the GH2010 walker admit a young gait with adults' ankle-dominant push-off? Re-walk the
best trials of young-model studies and read their joint power by phase.

    python experiments/young_power_survey.py STUDY_DB ... [--top 30] [--duration 20]
                                             [--target 1.3] [--out runs/young_power_survey]

Each STUDY_DB is an Optuna SQLite file of a ``geyer-gait optimize`` study (one study per file,
e.g. ``runs/af_gait/seed-1/studies/young.db``). Of each study the ``--top`` completed trials by
fitness are rebuilt (starting set + the trial's values, as ``export`` does), walked for
``--duration`` s healthy (``simulate``, 500 Hz) and analysed (``analyze``), and their power
bursts read as in ``power_distribution.py`` (H1, H3, knee, A2; W/kg). Writes OUT/survey.json and
OUT/survey.md: per trial its fitness, speed, the bursts and the ratio of the larger hip burst to
the ankle push-off (adults: 0.40 at 1.10 m/s, 0.54 at 1.54 m/s), and a summary of the walkers
within 0.05 m/s of ``--target``: the range of the ratio, its rank correlation with the fitness
and with every reflex parameter.
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

import power_distribution as pdist  # noqa: E402
from aged_fitness import SPEED_TOL  # noqa: E402  (the +-0.05 m/s of a valid gait)
from runner import mean_cycle, run, simulate_cmd  # noqa: E402


def candidates(db: Path, top: int) -> list[dict]:
    """The ``top`` best completed trials of the one study in ``db``, each with its full set."""
    import optuna

    from geyer_env.optimize.study import trial_params

    optuna.logging.set_verbosity(optuna.logging.WARNING)
    url = f"sqlite:///{db.resolve()}"
    names = optuna.get_all_study_names(url)
    if len(names) != 1:
        raise SystemExit(f"young_power_survey: {db} holds {len(names)} studies, not one")
    study = optuna.load_study(study_name=names[0], storage=url)
    done = [t for t in study.get_trials(deepcopy=False,
                                        states=(optuna.trial.TrialState.COMPLETE,))
            if t.value is not None]
    done.sort(key=lambda t: (-t.value, t.number))
    out = []
    for t in done[:top]:
        out.append({"study": names[0], "db": str(db), "trial": t.number, "fitness": t.value,
                    "params": trial_params(study, t)})
    return out


def walk(k: int, c: dict, duration: float, out: Path) -> dict:
    """Simulate and analyse candidate number ``k`` in OUT/kkk-STUDY-tTRIAL (studies of two
    files may share a name); its speed, fall and power bursts."""
    folder = out / f"{k:03d}-{c['study']}-t{c['trial']}"
    folder.mkdir(parents=True, exist_ok=True)
    toml = folder / "params.toml"
    toml.write_text(c["params"].to_toml(f"trial {c['trial']} of study {c['study']} ({c['db']})"))
    run(simulate_cmd(str(folder / "walk"), str(toml), [], duration), out)
    summary = json.loads((folder / "walk" / "summary.json").read_text())
    row = {k: c[k] for k in ("study", "db", "trial", "fitness")}
    row.update(fell=bool(summary.get("fell")), reflex=dict(c["params"].reflex))
    if row["fell"]:
        return row
    run(["geyer-gait", "analyze", str(folder / "walk"), "--no-figures"], out)
    metrics = json.loads((folder / "walk" / "metrics.json").read_text())
    pk = pdist.peaks(pdist.read_curves(folder / "walk" / "cycles.csv"))
    hip = max(pk["H1"]["W_per_kg"], pk["H3"]["W_per_kg"])
    row.update(speed_m_s=metrics["speed_m_s"], peaks=pk,
               hip_to_ankle=hip / pk["A2"]["W_per_kg"] if pk["A2"]["W_per_kg"] > 0 else None,
               grf_vertical_peak_bw=float(mean_cycle(folder / "walk", "grf_vertical_BW")[1].max()),
               **{k: metrics.get(k) for k in GAIT_KEYS},
               **{k: metrics["peaks"][m]["value"] for k, m in PEAK_KEYS.items()})
    return row


#: What else of a walk's metrics.json the survey keeps: how it looks next to adults' gait.
GAIT_KEYS = ("trunk_lean_mean_deg", "cadence_steps_per_min", "step_length_m",
             "head_acc_rms_ap_m_s2", "head_acc_rms_vertical_m_s2")
#: ... and of its 23 peak metrics (key in the survey: metric name).
PEAK_KEYS = {"hip_rom_deg": "hip_range_of_motion",
             "knee_swing_flexion_deg": "knee_peak_flexion_swing"}


def _ranks(x: list[float]) -> list[float]:
    order = sorted(range(len(x)), key=lambda i: x[i])
    r = [0.0] * len(x)
    for k, i in enumerate(order):
        r[i] = float(k)
    return r


def spearman(x: list[float], y: list[float]) -> float | None:
    if len(x) < 3 or len(set(x)) < 2 or len(set(y)) < 2:
        return None
    return statistics.correlation(_ranks(x), _ranks(y))


def summarise(rows: list[dict], target: float) -> dict:
    ok = [r for r in rows if not r["fell"] and r.get("hip_to_ankle") is not None
          and abs(r["speed_m_s"] - target) <= SPEED_TOL + 1e-9]
    res: dict = {"n_walked": len(rows), "n_fell": sum(r["fell"] for r in rows),
                 "n_on_target": len(ok)}
    if not ok:
        return res
    ratio = [r["hip_to_ankle"] for r in ok]
    res["median"] = {k: statistics.median(r[k] for r in ok)
                     for k in ("grf_vertical_peak_bw", *GAIT_KEYS, *PEAK_KEYS)
                     if all(r.get(k) is not None for r in ok)}
    res.update(ratio_min=min(ratio), ratio_median=statistics.median(ratio), ratio_max=max(ratio),
               n_ratio_below_1=sum(x < 1.0 for x in ratio),
               rho_fitness=spearman(ratio, [r["fitness"] for r in ok]),
               rho_reflex={n: spearman(ratio, [r["reflex"][n] for r in ok])
                           for n in ok[0]["reflex"]},
               lowest=sorted(ok, key=lambda r: r["hip_to_ankle"])[:5])
    return res


def markdown(rows: list[dict], summary: dict, target: float) -> str:
    lines = ["| study file | trial | fitness | speed [m/s] | H1 | H3 | knee | A2 | hip / ankle "
             "| hip ROM [deg] | cadence [1/min] | GRF peak [BW] | head AP / V [m/s^2] |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        if r["fell"]:
            lines.append(f"| {r['db']} | {r['trial']} | {r['fitness']:.2f} | fell "
                         "| | | | | | | | | |")
            continue
        pk = r["peaks"]
        lines.append(f"| {r['db']} | {r['trial']} | {r['fitness']:.2f} | "
                     f"{r['speed_m_s']:.3f} | " + " | ".join(
                         f"{pk[p]['W_per_kg']:.2f}" for p in pdist.PEAKS)
                     + f" | {r['hip_to_ankle']:.2f} | {r['hip_rom_deg']:.1f} | "
                     f"{r['cadence_steps_per_min']:.1f} | "
                     f"{r['grf_vertical_peak_bw']:.2f} | {_opt(r['head_acc_rms_ap_m_s2'])} / "
                     f"{_opt(r['head_acc_rms_vertical_m_s2'])} |")
    s = summary
    lines += ["", f"Walked {s['n_walked']}, fell {s['n_fell']}, within {SPEED_TOL} m/s of "
              f"{target} m/s: {s['n_on_target']}."]
    if s["n_on_target"]:
        rho = sorted(((v, n) for n, v in s["rho_reflex"].items() if v is not None),
                     key=lambda vn: -abs(vn[0]))[:6]
        lines += [f"Hip-to-ankle ratio of those: {s['ratio_min']:.2f} – {s['ratio_max']:.2f} "
                  f"(median {s['ratio_median']:.2f}); below 1: {s['n_ratio_below_1']}; "
                  "rank correlation with the fitness: "
                  + ("–" if s["rho_fitness"] is None else f"{s['rho_fitness']:+.2f}") + ".",
                  "Largest rank correlations with reflex parameters: "
                  + ", ".join(f"{n} {v:+.2f}" for v, n in rho) + ".",
                  "Medians: " + ", ".join(f"{k} {v:.2f}" for k, v in s["median"].items()) + "."]
    return "\n".join(lines)


def _opt(x: float | None) -> str:
    return "–" if x is None else f"{x:.2f}"


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("dbs", nargs="+", help="Optuna SQLite files, one study each")
    p.add_argument("--top", type=int, default=30, help="best trials per study (default 30)")
    p.add_argument("--duration", type=float, default=20.0, help="walk [s] (default 20)")
    p.add_argument("--target", type=float, default=1.3, help="target speed [m/s] (default 1.3)")
    p.add_argument("--parallel", type=int, default=1, help="walks at a time (default 1)")
    p.add_argument("--out", default="runs/young_power_survey", help="output folder")
    a = p.parse_args(argv)
    if a.top < 1 or a.duration <= 0 or a.parallel < 1:
        p.error("--top and --parallel must be >= 1, --duration > 0")
    out = Path(a.out).resolve()
    out.mkdir(parents=True, exist_ok=True)
    cands = [c for db in a.dbs for c in candidates(Path(db), a.top)]
    with ThreadPoolExecutor(max_workers=a.parallel) as pool:
        rows = list(pool.map(lambda kc: walk(*kc, a.duration, out), enumerate(cands)))
    summary = summarise(rows, a.target)
    md = markdown(rows, summary, a.target)
    (out / "survey.md").write_text(md + "\n")
    (out / "survey.json").write_text(json.dumps(
        {"dbs": a.dbs, "top": a.top, "duration_s": a.duration, "target_m_s": a.target,
         "rows": rows, "summary": summary}, indent=2) + "\n")
    print(md)
    return 0


if __name__ == "__main__":
    sys.exit(main())
