"""Is the young gait a person's? The issue-17 targets, measured on parameter sets and studies.

Question: how close to adults walking at 1.3 m/s does each young set walk (speed, cadence,
stance and double support, the stance and swing knee, hip range, peak vertical GRF, the mean
curves of hip, knee, ankle and vertical GRF, the knee and hip moments), and how far have the
predictive-objective optimisations converged? Answer: experiments/human_gait.md.

Each set walks ``--walk`` seconds (default 60) and is analysed after its first three strides
(geyer_env.analysis). The human reference is Schreiber & Moissenet 2019's adults (the packaged
reference), their C4 (self-selected) and C5 (fast) conditions' mean curves and SDs
interpolated linearly in speed to 1.3 m/s, as the issue's table does. Human data judge the
gaits here; nothing of them enters an objective.

    python experiments/human_gait.py [--sets young-1.3-thesis default FILE.toml
                                             young-1.3:G_BFSH_knee_v=0.018 ...]
        [--seeds SEED1.toml SEED2.toml SEED3.toml] [--studies young-pad-seed1 ...]
        [--storage-dir runs/studies] [--walk 60]
        [--out experiments] [--name human_gait]

A set is a shipped name or a TOML file, optionally with reflex parameters or options changed
(``young-1.3:G_BFSH_knee_v=0.018,G_RF_knee_v=0``; checked like a parameter file's values).

Writes ``NAME.json`` (default ``human_gait``; per set: the measures, the targets met, the walk's
gait-objective fitness, each curve's mean error (model minus adults), the RMSE about it and both
per gait phase (Perry's, geyer_env.analysis.reference.PHASES); per study: the convergence
curve, trials, wall time, best trial's terms; with ``--seeds``, the repeatability of the seeds'
optima: speeds, cadence spread, pairwise hip and knee curve RMSE against the issue's target;
the settings and package versions), ``NAME_curves.png`` (hip, knee, ankle, vertical GRF against
the human band) and, with studies, ``NAME_convergence.png`` (best fitness against trials).
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parent.parent
if str(REPO) not in sys.path:
    sys.path.insert(0, str(REPO))

import runner  # noqa: E402  (experiments/: the scripts' shared helpers)

from geyer_env.analysis import reference as rf  # noqa: E402
from geyer_env.analysis.cycles import result_run  # noqa: E402
from geyer_env.analysis.report import Analysis  # noqa: E402
from geyer_env.conditions import resolve as resolve_conditions  # noqa: E402
from geyer_env.controllers import params as pr  # noqa: E402
from geyer_env.errors import ConfigError  # noqa: E402
from geyer_env.fitness import Task  # noqa: E402
from geyer_env.simulation import Simulation  # noqa: E402
from geyer_env.summary import package_versions, summarize  # noqa: E402

SPEED = 1.3  # m/s, the target speed and the speed the reference is interpolated to
CURVES = ("hip_flexion_deg", "knee_flexion_deg", "ankle_dorsiflexion_deg", "grf_vertical_BW")
MOMENTS = ("knee_extension_moment_Nm_per_kg", "hip_extension_moment_Nm_per_kg")
#: The issue's targets for young-1.3-thesis: (measure, low, high); None = unbounded.
TARGETS = (
    ("speed_m_s", 1.25, 1.35),
    ("cadence_steps_per_min", 100.0, 122.0),
    ("stance_pct", 58.0, 64.0),
    ("double_support_pct", 18.0, 28.0),
    ("stance_knee_peak_deg", 8.0, 25.0),
    ("stance_knee_min_deg", 2.0, None),
    ("swing_knee_peak_deg", 50.0, 72.0),
    ("hip_range_deg", 35.0, 55.0),
    ("peak_grf_BW", None, 1.5),
    ("hip_flexion_deg_r", 0.95, None), ("hip_flexion_deg_rmse", None, 7.0),
    ("knee_flexion_deg_r", 0.95, None), ("knee_flexion_deg_rmse", None, 7.0),
    ("ankle_dorsiflexion_deg_r", 0.8, None), ("ankle_dorsiflexion_deg_rmse", None, 6.0),
    ("grf_vertical_BW_r", 0.95, None), ("grf_vertical_BW_rmse", None, 0.12),
    ("knee_extension_moment_Nm_per_kg_r", 0.5, None),
    ("hip_extension_moment_Nm_per_kg_r", 0.8, None),
)


def reference_at(speed: float = SPEED) -> rf.Reference:
    """Schreiber 2019 adults' C4 and C5 mean curves and SDs interpolated linearly to ``speed``
    (extrapolated beyond their speeds), with the interpolated spatio-temporal scalars."""
    root = rf.default_root() / "schreiber2019"
    conds = rf.read_conditions(root / "scalars_summary_by_condition.csv")
    a, b = rf.load_tidy(root / "tidy_C4_self_selected.csv"), rf.load_tidy(root / "tidy_C5_fast.csv")
    va, vb = conds["C4"]["speed_m_s"], conds["C5"]["speed_m_s"]
    w = (speed - va) / (vb - va)
    curves = {k: ((1 - w) * a.curves[k][0] + w * b.curves[k][0],
                  (1 - w) * a.curves[k][1] + w * b.curves[k][1])
              for k in a.curves if k in b.curves}
    ref = rf.Reference(name=f"schreiber2019 C4-C5 at {speed:g} m/s", path=root, curves=curves)
    ref.condition = {"condition": f"C4/C5 interpolated, w = {w:.3f}",
                     **{k: (1 - w) * conds["C4"][k] + w * conds["C5"][k]
                        for k in conds["C4"] if k in conds["C5"]}}
    return ref


def load_case(case: str) -> tuple[pr.ReflexParams, str]:
    """A ``--sets`` entry, ``NAME_OR_FILE[:KEY=VALUE,...]``, as (set, label):
    runner.load_case."""
    return runner.load_case(case, "--sets")


def score_with(p: pr.ReflexParams, walk: float, objectives, conditions=None) -> dict:
    """``{"fitness_NAME": return, "terms_NAME": terms}`` of one ``walk``-s walk of ``p`` per
    objective NAME in ``objectives`` (each at 1.3 m/s, the same walk whatever the objective):
    how another objective ranks the same gait."""
    out = {}
    for name in objectives:
        res = Simulation(p, conditions=resolve_conditions(conditions),
                         task=Task(target_speed=SPEED, duration=walk, objective=name)).run(walk)
        out[f"fitness_{name}"] = float(res.episode_return)
        out[f"terms_{name}"] = res.terms
    return out


def hip_speed_swing(res, after_s: float = 5.0) -> dict:
    """How the hip's forward speed rises and falls within the steps, after ``after_s`` s of the
    walk (its recorded samples): ``hip_speed_sd_m_s`` and its 2nd-98th percentile range
    ``hip_speed_range_m_s`` [m/s], what the thesis' instantaneous speed term charges beyond
    the mean's offset."""
    t, v = res.column("time"), res.column("hip_vx_m_s")
    v = v[t > after_s]
    if v.size == 0:
        return {"hip_speed_sd_m_s": None, "hip_speed_range_m_s": None}
    return {"hip_speed_sd_m_s": float(v.std()),
            "hip_speed_range_m_s": [float(np.percentile(v, 2)), float(np.percentile(v, 98))]}


def measure(params: str, walk: float, ref: rf.Reference, conditions=None,
            also_score=()) -> dict:
    """Walk ``params`` (a set, optionally with changes: :func:`load_case`) for ``walk`` s and
    measure it against the issue's targets; the walk is also scored with the predictive
    ``gait`` objective at 1.3 m/s over its whole length (the optimiser's own yardstick, over a
    longer horizon than its trials: ``gait_fitness``), and with each objective of
    ``also_score`` (:func:`score_with`: ``fitness_NAME``, ``terms_NAME``)."""
    p, label = load_case(params)
    sim = Simulation(p, conditions=resolve_conditions(conditions),
                     task=Task(target_speed=SPEED, duration=walk, objective="gait"))
    res = sim.run(walk, record=True, record_every=10)
    summary = summarize(res, sim.biped.body_weight)
    summary["params_name"] = p.name
    a = Analysis(result_run(res, summary, sim.biped.body_mass))
    st = a.spatiotemporal
    toe = float(a.curves.toe_off_pct["both"])
    pct = np.arange(101)
    knee = a.curves.mean("knee_flexion_deg", "both")
    hip = a.curves.mean("hip_flexion_deg", "both")
    grf = a.curves.mean("grf_vertical_BW", "both")
    stance = pct <= toe
    out = {
        "params": params, "name": label, "fell": bool(res.fell),
        "time_alive_s": float(res.time_alive), "fall_reason": res.fall_reason,
        "gait_fitness": float(res.episode_return), "gait_terms": res.terms,
        **score_with(p, walk, also_score, conditions),
        **hip_speed_swing(res),
        "muscle_set": p.options.get("muscle_set", "gh2010"),
        "foot_contact": p.options["foot_contact"],
        "speed_m_s": st["speed_m_s"], "cadence_steps_per_min": st["cadence_steps_per_min"],
        "step_length_m": st["step_length_m"], "stance_pct": st["stance_pct"],
        "double_support_pct": st["double_support_pct"],
        "stance_knee_peak_deg": float(knee[:26].max()),
        "stance_knee_min_deg": float(knee[stance].min()),
        "swing_knee_peak_deg": float(knee[~stance].max()),
        "hip_range_deg": float(hip.max() - hip.min()),
        # the largest vertical GRF of either foot over the analysed strides, every step
        "peak_grf_BW": float(res.load_full[int(round(a.cycles[0][0].t_start / res.dt)):].max()),
        "peak_grf_mean_cycle_BW": float(grf.max()),
        "ankle_at_5pct_deg": float(a.curves.mean("ankle_dorsiflexion_deg", "both")[5]),
        "cost_of_transport_wang_J_per_kg_m": summary.get("cost_of_transport_wang_J_per_kg_m"),
        "n_cycles": st["n_cycles"],
    }
    scores = rf.score_curves(a.curves, ref)
    for var in CURVES + MOMENTS:
        out[f"{var}_r"] = scores[var]["r"]
        out[f"{var}_rmse"] = scores[var]["rms"]
        out[f"{var}_mean_error"] = scores[var]["mean_error"]
        out[f"{var}_rmse_about_mean_error"] = scores[var]["rms_about_mean_error"]
        out[f"{var}_phases"] = scores[var]["phases"]
    out["targets_met"] = {name: met(out[name], lo, hi) for name, lo, hi in TARGETS}
    out["n_targets_met"] = sum(out["targets_met"].values())
    out["curves"] = {var: a.curves.mean(var, "both").round(4).tolist() for var in CURVES}
    return out


#: The issue's repeatability target for the optimiser seeds' optima: speed 1.3 +- 0.05 m/s each,
#: cadences within 6 steps/min of each other, hip and knee mean curves within 5 deg RMSE pairwise.
REPEAT_CADENCE_SPREAD = 6.0  # steps/min
REPEAT_CURVE_RMSE = 5.0  # deg
REPEAT_CURVES = ("hip_flexion_deg", "knee_flexion_deg")


def repeatability(rows: list[dict]) -> dict:
    """How far the seeds' optima (``rows``, measured by :func:`measure`) agree: each one's
    speed, the spread of their cadences (max - min, steps/min), and, for every pair, the RMSE
    between their mean hip and knee curves (deg, over 0-100 % of the gait cycle)."""
    cad = [r["cadence_steps_per_min"] for r in rows]
    pairs = []
    for i in range(len(rows)):
        for j in range(i + 1, len(rows)):
            pair = {"a": rows[i]["name"], "b": rows[j]["name"]}
            for var in REPEAT_CURVES:
                d = np.asarray(rows[i]["curves"][var]) - np.asarray(rows[j]["curves"][var])
                pair[f"{var}_rmse"] = float(np.sqrt(np.mean(d ** 2)))
            pairs.append(pair)
    worst = {var: max((p[f"{var}_rmse"] for p in pairs), default=0.0) for var in REPEAT_CURVES}
    met_ = {"speed_each_1.3_pm_0.05": all(not r["fell"] and met(r["speed_m_s"], 1.25, 1.35)
                                          for r in rows),
            "cadence_spread_le_6": (max(cad) - min(cad)) <= REPEAT_CADENCE_SPREAD,
            **{f"{var}_rmse_le_5": worst[var] <= REPEAT_CURVE_RMSE for var in REPEAT_CURVES}}
    return {"sets": [r["name"] for r in rows], "speeds_m_s": [r["speed_m_s"] for r in rows],
            "cadences_steps_per_min": cad, "cadence_spread_steps_per_min": max(cad) - min(cad),
            "pairs": pairs, "worst_pair_rmse_deg": worst, "targets_met": met_,
            "repeatable": all(met_.values())}


def met(value, lo, hi) -> bool:
    return value is not None and (lo is None or value >= lo) and (hi is None or value <= hi)


def convergence(study_name: str, storage_dir: Path) -> dict:
    """Best-so-far fitness over the complete trials of a study, its size and wall time."""
    import optuna

    storage = f"sqlite:///{storage_dir / (study_name + '.db')}"
    study = optuna.load_study(study_name=study_name, storage=storage)
    done = sorted((t for t in study.trials if t.value is not None), key=lambda t: t.number)
    values = np.array([t.value for t in done])
    best = np.maximum.accumulate(values)
    starts = [t.datetime_start for t in study.trials if t.datetime_start]
    ends = [t.datetime_complete for t in study.trials if t.datetime_complete]
    wall = (max(ends) - min(starts)).total_seconds() if ends else 0.0
    top = max(done, key=lambda t: (t.value, -t.number))
    a = study.user_attrs
    return {"study": study_name, "objective": a.get("objective"), "trials": len(study.trials),
            "complete": len(done), "wall_s": wall,
            "trials_per_s": len(done) / wall if wall else None,
            "best": float(best[-1]), "best_trial": top.number,
            "best_terms": top.user_attrs.get("terms"),
            "start_options": a.get("start_options"), "seed": a.get("seed"),
            "converged": a.get("converged"),
            "best_so_far": [[int(i), float(v)] for i, v in enumerate(best)
                            if i == 0 or best[i] != best[i - 1] or i == len(best) - 1]}


def curves_figure(path: Path, rows: list[dict], ref: rf.Reference) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 4, figsize=(15, 3.6))
    pct = np.arange(101)
    for ax, var in zip(axes, CURVES, strict=True):
        mean, sd = ref.curves[var]
        ax.fill_between(pct, mean - sd, mean + sd, color="0.8", label="adults ±1 SD")
        ax.plot(pct, mean, color="0.4", lw=1)
        for r in rows:
            ax.plot(pct, r["curves"][var], lw=1.4, label=r["name"])
        ax.set_title(var)
        ax.set_xlabel("% gait cycle")
    axes[0].legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def convergence_figure(path: Path, studies: list[dict]) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7, 4))
    for s in studies:
        x, y = zip(*s["best_so_far"], strict=True)
        ax.step(x, y, where="post", label=f"{s['study']} ({s['complete']} trials, "
                f"{s['wall_s'] / 3600:.1f} h)")
    # the start set scores far below the optima: show the climb after the first trials
    late = [v for s in studies for i, v in s["best_so_far"] if i >= 100]
    if late:
        ax.set_ylim(min(late) - 0.1, max(late) + 0.05)
    ax.set_xlabel("complete trials")
    ax.set_ylabel("best fitness so far")
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--sets", nargs="*", default=["young-1.3-thesis", "default"])
    p.add_argument("--seeds", nargs="*", default=[],
                   help="the optimiser seeds' optima (two or more): measured like --sets and "
                        "checked against the repeatability target")
    p.add_argument("--studies", nargs="*", default=[])
    p.add_argument("--storage-dir", default="runs/studies")
    p.add_argument("--walk", type=float, default=60.0)
    p.add_argument("--out", default=str(REPO / "experiments"))
    p.add_argument("--name", default="human_gait",
                   help="stem of the files written: NAME.json, NAME_curves.png, "
                        "NAME_convergence.png")
    p.add_argument("--also-score", nargs="*", default=[], metavar="OBJECTIVE",
                   help="objectives (names or files) to score every walk with as well: "
                        "fitness_OBJECTIVE and terms_OBJECTIVE in NAME.json")
    a = p.parse_args(argv)
    out = Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    ref = reference_at(SPEED)
    try:
        for name in a.also_score:
            Task(objective=name)  # a bad objective is refused before any walk
        rows = [measure(s, a.walk, ref, also_score=a.also_score) for s in a.sets]
        seed_rows = [measure(s, a.walk, ref, also_score=a.also_score) for s in a.seeds]
    except ConfigError as e:
        raise SystemExit(str(e)) from None
    repeat = repeatability(seed_rows) if len(seed_rows) >= 2 else None
    rows += seed_rows
    studies = [convergence(s, Path(a.storage_dir)) for s in a.studies]
    for r in rows:
        print(f"{r['name']:28s} {r['speed_m_s']:.3f} m/s {r['cadence_steps_per_min']:.1f}/min "
              f"stance knee {r['stance_knee_peak_deg']:.1f} (min {r['stance_knee_min_deg']:.1f})"
              f" swing knee {r['swing_knee_peak_deg']:.1f} hip {r['hip_range_deg']:.1f} "
              f"GRF {r['peak_grf_BW']:.2f} BW; targets {r['n_targets_met']}/{len(TARGETS)}; "
              f"gait fitness {r['gait_fitness']:.4f}"
              + "".join(f"; {o} {r['fitness_' + o]:.4f}" for o in a.also_score)
              + (f"; FELL at {r['time_alive_s']:.1f} s ({r['fall_reason']})" if r["fell"] else ""))
    for s in studies:
        print(f"{s['study']}: {s['complete']} trials in {s['wall_s']:.0f} s, best {s['best']:.4f}"
              f" (trial {s['best_trial']}), converged: {bool(s['converged'])}")
    if repeat is not None:
        w = repeat["worst_pair_rmse_deg"]
        print(f"seeds: cadence spread {repeat['cadence_spread_steps_per_min']:.1f} steps/min, "
              f"worst pair RMSE hip {w['hip_flexion_deg']:.1f} deg, knee "
              f"{w['knee_flexion_deg']:.1f} deg; repeatable: {repeat['repeatable']}")
    (out / f"{a.name}.json").write_text(json.dumps({
        "reference": {"name": ref.name, **{k: v for k, v in ref.condition.items()
                                          if not k.endswith("_n")}},
        "walk_s": a.walk, "targets": [list(t) for t in TARGETS], "sets": rows,
        "studies": studies, "repeatability": repeat,
        "versions": package_versions()}, indent=1) + "\n")
    curves_figure(out / f"{a.name}_curves.png", rows, ref)
    if studies:
        convergence_figure(out / f"{a.name}_convergence.png", studies)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
