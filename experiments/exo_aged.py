"""Example: how an ankle exoskeleton changes the aged models' speed and metabolic cost of transport.

    python experiments/exo_aged.py [--trio gait|force|metabolic] [--duration 30]
                                   [--out runs/exo_aged] [--figure experiments/exo_aged.png]
                                   [--adapt-trials N] [--adapt-effort force|umberger|wang]
                                   [--adapt-sampler tpe|cmaes] [--adapt-converge]
                                   [--adapt-sigma0 S]
                                   [--short] [--replot]

Walks the trio's two aged sets (``--trio``, aged_vs_young.py's: ``gait``, the default, is
``aged-1.0`` / ``aged-1.3`` on the predictive gait; ``force`` the thesis' ``aged-*-thesis``)
under the ``aged`` condition with the shipped bilateral ``exo-ankle`` profile scaled to peak
torques 0-30 N m (condition files written into OUT/conditions/; 0 N m is the model without the
device), and the trio's young set healthy as the reference. The reflexes are those adapted
without the device (a first-time user, no re-adaptation). With ``--adapt-trials N`` each aged
set is also re-adapted with the optimiser (``geyer-gait optimize --condition aged --condition
<30 N m exo>``, its own target speed, objective, space and sampler) and, as the control that
separates the device from the extra optimisation, re-adapted the same way without the device.
With ``--adapt-converge`` each re-adaptation runs until the project's stop rule stops it (best
fitness up by less than 0.01 over the last 1300 complete trials; ``--adapt-trials`` is then the
cap), as the aged sets themselves were found; ``--adapt-sigma0 S`` sets CMA-ES' initial step (a
fraction of each parameter's range, as ``optimize --sigma0``): a re-adaptation that starts at a
converged optimum needs a small one (0.05, as the young continuations) before the stop rule can
stop it; ``--short`` re-adapts the last aged run only,
with 1-s trials (CI).
Prints and writes (OUT/exo_aged.md, OUT/exo_aged.json) speed, cadence, step length, metabolic
cost of transport (Umberger 2003, Wang 2012), device mean power and work per stride; draws one
figure: speed, CoT and device power against peak torque, and the mean ankle torque of human and
device over the gait cycle.
"""

from __future__ import annotations

import csv
import json
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

import aged_vs_young  # noqa: E402
from runner import (  # noqa: E402
    GAIT_COLUMNS,
    example_arguments,
    markdown_table,
    mean_cycle,
    optimize_cmd,
    read_json,
    run,
    save_figure,
    set_label,
    simulate_cmd,
)

AGED_RUNS = aged_vs_young.AGED  # the trio's aged runs, each walked at its own target speed
PEAK_TORQUES = (0.0, 5.0, 10.0, 15.0, 20.0, 25.0, 30.0)  # N m; the shipped profile has 30
SHORT_DURATION = 10.0
SHORT_TORQUES = (0.0, 10.0)
ADAPT_TORQUE = 30.0  # N m: the exo the reflexes are re-adapted to with --adapt-trials
ADAPT_TRIAL_S = 20.0  # s: the re-adaptation's trials, as the aged sets' own studies
SHORT_ADAPT_TRIAL_S = 1.0
CONVERGE = (1300, 0.01)  # the stop rule of --adapt-converge: (window, tol), the aged studies'
TARGET_SPEED = {"aged-1.0": "1.0", "aged-1.3": "1.3"}  # m/s, the aged runs' own targets
#: the shipped exo-ankle profile's timing (percent of the stride from heel strike)
PROFILE = {"peak_time_pct": 48.0, "rise_pct": 20.0, "fall_pct": 7.0, "initial_stride_s": 1.15}

COLUMNS = [*GAIT_COLUMNS,
           ("cot_umberger", "CoT Umberger [J/(kg m)]", ".2f"),
           ("cot_wang", "CoT Wang [J/(kg m)]", ".2f"),
           ("device_mean_power_W", "device mean power [W]", ".1f"),
           ("device_work_per_stride_J", "device net work per stride, one leg [J]", ".1f")]


def exo_condition(peak: float) -> str:
    """The shipped exo-ankle condition with ``peak_torque_Nm`` = peak, as TOML."""
    body = "".join(f"{k} = {v!r}\n" for k, v in PROFILE.items())
    return (f'description = "ankle exo, both legs, {peak:g} N m peak (exo-ankle timing)"\n\n'
            f'[exo]\njoint = "ankle"\nside = "both"\npeak_torque_Nm = {peak!r}\n{body}')


def runs(duration: float, torques: tuple[float, ...], out: Path, trio: dict[str, str]
         ) -> list[dict]:
    """The young run and every aged run of ``trio`` (run name -> set) at every peak torque."""
    cond_dir = out / "conditions"
    cond_dir.mkdir(parents=True, exist_ok=True)
    rows = [{"name": "young", "params": trio["young"], "conditions": [],
             "peak_torque_Nm": None}]
    for model in (trio[n] for n in AGED_RUNS):
        for peak in torques:
            conds = ["aged"]
            if peak > 0:
                path = cond_dir / f"exo-ankle-{peak:g}Nm.toml"
                path.write_text(exo_condition(peak))
                conds.append(str(path))
            rows.append({"name": f"{set_label(model)}-exo{peak:g}", "params": model,
                         "conditions": conds, "peak_torque_Nm": peak})
    for r in rows:
        r["command"] = simulate_cmd(r["name"], r["params"], r["conditions"], duration)
    return rows


def adapt(aged_run: str, model: str, peak: float, trials: int, out: Path, how: dict,
          converge: bool = False, trial_s: float = ADAPT_TRIAL_S,
          sigma0: float | None = None) -> dict:
    """Re-adapt ``model``'s reflexes (the trio's aged run ``aged_run``) under ``aged`` (+ the exo at
    ``peak`` N m if > 0) with the fitness it was found with (its target speed, seed 1,
    ``trial_s``-second trials) and ``how``: the ``geyer-gait optimize`` objective, effort, space
    and sampler (aged_vs_young.ADAPTATION, as the set was found, or changed on the command
    line); ``converge``: until the stop rule (CONVERGE) stops it, at most ``trials``;
    ``sigma0``: CMA-ES' initial step (None: the sampler's default); the
    0 N m run is the control: the same extra optimisation without the device."""
    conds = ["aged"] + ([str(out / "conditions" / f"exo-ankle-{peak:g}Nm.toml")] if peak else [])
    name = f"{set_label(model)}-exo{peak:g}-adapted"
    toml = out / f"{name}.toml"
    cmd = optimize_cmd(name, out / "studies" / f"{name}.db", sampler=how["sampler"],
                       trials=trials, target_speed=TARGET_SPEED[aged_run],
                       trial_duration=trial_s, seed=1, params=model, conditions=conds,
                       effort=how["effort"], export=toml, space=how["space"],
                       objective=how["objective"], converge=CONVERGE if converge else None,
                       sigma0=sigma0)
    (out / "studies").mkdir(parents=True, exist_ok=True)
    run(cmd, out)
    return {"name": name, "params": str(toml), "conditions": conds, "peak_torque_Nm": peak,
            "adapted_from": model, "optimize_command": cmd,
            **study_state(name, out / "studies" / f"{name}.db")}


def study_state(name: str, db: Path) -> dict:
    """Where a re-adaptation study stopped: its trials, complete trials, best fitness, the
    CMA-ES step its last run used (None: the sampler's default) and whether the stop rule
    stopped it (``converged``: the record optimize leaves, else None)."""
    import optuna

    from geyer_env.optimize.study import load_existing

    optuna.logging.set_verbosity(optuna.logging.WARNING)
    study = load_existing(name, f"sqlite:///{db}")
    done = [t for t in study.trials if t.state == optuna.trial.TrialState.COMPLETE]
    return {"study_trials": len(study.trials), "study_complete_trials": len(done),
            "study_best": study.best_value if done else None,
            "study_sigma0": study.user_attrs["runs"][-1].get("sigma0"),
            "study_converged": study.user_attrs.get("converged")}


def measure(run_dir: Path) -> dict:
    s = read_json(run_dir / "summary.json")
    row = {"fell": bool(s["fell"]), "time_alive_s": s["time_alive_s"],
           "fall_reason": s.get("fall_reason"), "speed_m_s": s.get("mean_speed_m_s"),
           "cadence_steps_per_min": s.get("cadence_steps_per_min"),
           "step_length_m": s.get("step_length_m"),
           "cot_umberger": s.get("cost_of_transport_umberger_J_per_kg_m"),
           "cot_wang": s.get("cost_of_transport_wang_J_per_kg_m")}
    dev = s.get("device")
    if dev:
        row["device_mean_power_W"] = dev["both"]["mean_power_W"]
        per_leg = [dev[leg]["net_work_per_stride_J"] for leg in ("r", "l")]
        row["device_work_per_stride_J"] = (None if None in per_leg else 0.5 * sum(per_leg))
    if s["fell"]:  # the summary's steady-state figures of a fall are not a gait: keep them out
        for k in ("speed_m_s", "cadence_steps_per_min", "step_length_m", "cot_umberger",
                  "cot_wang"):
            row[k] = None
        row["distance_m"] = s.get("distance_m")
        return row
    run(["geyer-gait", "analyze", run_dir.name, "--no-figures"], run_dir.parent)
    m = read_json(run_dir / "metrics.json")
    row["stance_pct"] = m["stance_pct"]
    return row


def exo_torque_by_phase(run_dir: Path, side: str = "r", skip_s: float = 5.0
                        ) -> tuple[np.ndarray, np.ndarray]:
    """Mean device ankle torque [N m, plantarflexion > 0] in 1 % bins of the device's own gait
    phase (``gait_phase_<side>_pct``, from heel strike), after the first ``skip_s`` seconds."""
    with (run_dir / "timeseries.csv").open() as f:
        rows = list(csv.DictReader(f))
    t = np.array([float(r["time"]) for r in rows])
    tau = np.array([float(r[f"tau_exo_ankle_{side}_Nm"]) for r in rows])
    phase = np.array([float(r[f"gait_phase_{side}_pct"]) for r in rows])
    keep = t >= skip_s
    bins = np.clip(np.floor(phase[keep]).astype(int), 0, 99)
    total = np.bincount(bins, weights=tau[keep], minlength=100)
    count = np.bincount(bins, minlength=100)
    return np.arange(100) + 0.5, np.where(count > 0, total / np.maximum(count, 1), np.nan)


def _value(row: dict, key: str) -> float:
    """A plotted value: NaN where missing (a fall), device quantities 0 without a device."""
    if row["fell"]:  # the steady-state figures of a fall are no gait's
        return float("nan")
    if row.get(key) is not None:
        return row[key]
    return 0.0 if key.startswith("device") and row["peak_torque_Nm"] == 0 else float("nan")


def figure(rows: list[dict], out: Path, path: Path) -> Path:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    young = rows[0]
    models = list(dict.fromkeys(r["params"] for r in rows[1:] if not r.get("adapted_from")))
    label = {m: set_label(m) for m in models}
    fig, axes = plt.subplots(1, 4, figsize=(16, 4), constrained_layout=True)
    for model, c in zip(models, ("C0", "C1"), strict=True):
        rs = [r for r in rows if r["params"] == model and not r.get("adapted_from")]
        t = [r["peak_torque_Nm"] for r in rs]
        for ax, key in zip(axes[:3], ("speed_m_s", "cot_umberger", "device_mean_power_W"),
                           strict=True):
            y = [_value(r, key) for r in rs]
            ax.plot(t, y, "o-", color=c, label=label[model])
            fell = [r["peak_torque_Nm"] for r in rs if r["fell"]]
            ax.plot(fell, [0.03] * len(fell), "x", color=c, ms=9,
                    transform=ax.get_xaxis_transform())
            for r in (r for r in rows if r.get("adapted_from") == model and not r["fell"]):
                ax.plot([r["peak_torque_Nm"]], [_value(r, key)], "*", color=c, ms=13,
                        mec="k",
                        label=f"{label[model]} re-adapted" if r["peak_torque_Nm"] else None)
    ylab = f"{set_label(young['params'])} (healthy)"
    axes[0].axhline(young["speed_m_s"], color="k", ls="--", lw=1, label=ylab)
    axes[1].axhline(young["cot_umberger"], color="k", ls="--", lw=1, label=ylab)
    for ax, lab in zip(axes[:3], ("speed [m/s]", "metabolic CoT, Umberger [J/(kg m)]",
                                  "device mean power, both legs [W]"), strict=True):
        ax.set_xlabel("exo peak torque [N m]")
        ax.set_ylabel(lab)
    axes[0].legend(frameon=False, fontsize=8, title="x: fell; *: reflexes re-adapted",
                   title_fontsize=8)
    ax = axes[3]
    peak = max(r["peak_torque_Nm"] for r in rows[1:])
    device_drawn = False
    for model, c in zip(models, ("C0", "C1"), strict=True):
        for r in rows:
            if (r["params"] == model and r["peak_torque_Nm"] in (0.0, peak) and not r["fell"]
                    and not r.get("adapted_from")):
                pct, m, _ = mean_cycle(out / r["name"], "ankle_plantarflexion_moment_Nm")
                ls = "-" if r["peak_torque_Nm"] == 0 else "--"
                ax.plot(pct, m, color=c, ls=ls,
                        label=f"{label[model]}, muscles, exo {r['peak_torque_Nm']:g} N m")
                if r["peak_torque_Nm"] > 0 and not device_drawn:
                    ph, tau = exo_torque_by_phase(out / r["name"])
                    ax.plot(ph, tau, color="k", ls=":",
                            label=f"device torque ({label[model]}, right)")
                    device_drawn = True
    ax.set_xlabel("gait cycle [%]")
    ax.set_ylabel("ankle plantarflexion moment [N m]")
    ax.legend(frameon=False, fontsize=7)
    fig.suptitle("aged models under `aged` with an ankle exoskeleton (lines: reflexes adapted "
                 "without the device; stars: re-adapted with it)")
    return save_figure(fig, path)


def main(argv: list[str] | None = None) -> int:
    p = example_arguments(__doc__, "exo_aged", f"{SHORT_DURATION:g} s walks, two torques (CI)")
    p.add_argument("--trio", choices=tuple(aged_vs_young.VARIANTS),
                   default=aged_vs_young.DEFAULT_VARIANT,
                   help="whose young and aged sets (aged_vs_young.py's trios; default "
                        f"{aged_vs_young.DEFAULT_VARIANT}: the predictive gait's pair)")
    p.add_argument("--adapt-trials", type=int, default=0,
                   help="also re-adapt each aged set's reflexes to the exo (30 N m) and, as the "
                        "control, without it, with this many optimiser trials (default 0: no)")
    p.add_argument("--adapt-effort", choices=("force", "umberger", "wang"), default=None,
                   help="effort term of the re-adaptation (default: the trio's own)")
    p.add_argument("--adapt-sampler", choices=("tpe", "cmaes"), default=None,
                   help="sampler of the re-adaptation (default: the one the trio's aged sets "
                        "were found with; cmaes searches around the set)")
    p.add_argument("--adapt-converge", action="store_true",
                   help="run each re-adaptation until the stop rule stops it (best up by < "
                        f"{CONVERGE[1]:g} over the last {CONVERGE[0]} complete trials), at "
                        "most --adapt-trials trials")
    p.add_argument("--adapt-sigma0", type=float, default=None,
                   help="CMA-ES' initial step of the re-adaptation, a fraction of each "
                        "parameter's range (optimize --sigma0; default: the sampler's own); "
                        "0.05 lets a re-adaptation started at a converged optimum settle")
    a = p.parse_args(argv)
    if a.duration <= 0:
        p.error("--duration must be > 0")
    if a.adapt_trials < 0:
        p.error("--adapt-trials must be >= 0")
    if a.adapt_converge and not a.adapt_trials:
        p.error("--adapt-converge needs --adapt-trials N (the cap)")
    if a.adapt_sigma0 is not None and not a.adapt_trials:
        p.error("--adapt-sigma0 needs --adapt-trials N")
    if a.adapt_sigma0 is not None:
        from geyer_env.errors import ConfigError
        from geyer_env.optimize.study import check_sigma0

        try:
            check_sigma0(a.adapt_sigma0, "--adapt-sigma0")
        except ConfigError as e:
            p.error(str(e))
    duration = min(a.duration, SHORT_DURATION) if a.short else a.duration
    out = Path(a.out).resolve()
    if a.replot:  # the figure again from OUT/exo_aged.json and the runs in OUT
        rows = read_json(out / "exo_aged.json")["runs"]
        print(f"figure: {figure(rows, out, Path(a.figure) if a.figure else out / 'exo_aged.png')}")
        return 0
    trio = aged_vs_young.trio(a.trio)
    how = dict(aged_vs_young.ADAPTATION[a.trio])
    if a.adapt_effort:
        how["effort"] = a.adapt_effort
    if a.adapt_sampler:
        how["sampler"] = a.adapt_sampler
    if a.adapt_sigma0 is not None and how["sampler"] != "cmaes":
        p.error(f"--adapt-sigma0 is CMA-ES' step: the re-adaptation's sampler is {how['sampler']} "
                "(add --adapt-sampler cmaes)")
    rows = runs(duration, SHORT_TORQUES if a.short else PEAK_TORQUES, out, trio)
    if a.adapt_trials:
        peak = max(SHORT_TORQUES) if a.short else ADAPT_TORQUE
        for aged_run in AGED_RUNS[-1:] if a.short else AGED_RUNS:
            for p_ in (0.0, peak):
                r = adapt(aged_run, trio[aged_run], p_, a.adapt_trials, out, how,
                          converge=a.adapt_converge, sigma0=a.adapt_sigma0,
                          trial_s=SHORT_ADAPT_TRIAL_S if a.short else ADAPT_TRIAL_S)
                r["command"] = simulate_cmd(r["name"], r["params"], r["conditions"], duration)
                rows.append(r)
    for r in rows:
        run(r["command"], out)
        r.update(measure(out / r["name"]))
    fig = figure(rows, out, Path(a.figure) if a.figure else out / "exo_aged.png")
    md = markdown_table(rows, COLUMNS)
    (out / "exo_aged.md").write_text(md + "\n")
    res = {"trio": a.trio, "sets": trio, "duration_s": duration, "short": a.short,
           "figure": str(fig), "profile": PROFILE, "adapt_trials": a.adapt_trials,
           "adaptation": how, "adapt_effort": how["effort"], "adapt_sampler": how["sampler"],
           "adapt_converge": ({"window": CONVERGE[0], "tol": CONVERGE[1]}
                              if a.adapt_converge else None),
           "adapt_sigma0": a.adapt_sigma0,
           "runs": [{**r, "command": " ".join(r["command"]),
                     **({"optimize_command": " ".join(r["optimize_command"])}
                        if "optimize_command" in r else {})} for r in rows]}
    (out / "exo_aged.json").write_text(json.dumps(res, indent=2) + "\n")
    print(md)
    print(f"figure: {fig}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
