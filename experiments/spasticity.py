"""Example: plantarflexor spasticity against healthy gait (thesis section 5.3.2, SCONE-style).

    python experiments/spasticity.py [--params SET] [--duration 30] [--out runs/spasticity]
                                     [--figure experiments/spasticity.png] [--short]

Walks ``--params`` (default ``experiments/params/young-1.3-seed3.toml``, the predictive young
gait the ageing study's representative pair starts from; ``young-1.3`` is the shipped
predictive set, ``young-1.3-thesis`` the thesis' set) healthy, with the shipped
``spastic-plantarflexors`` condition (three seeds of its random stimulation factor), with the
unilateral ``hemiparetic-r`` condition, and over a severity sweep of the stretch-velocity
hyper-reflex gain (condition files written into OUT/conditions/, the shipped condition with
only ``velocity_gain`` changed). Each run is
simulated and analysed with the command line; the script prints and writes (OUT/spasticity.md,
OUT/spasticity.json) a table of speed, cadence, step length, ankle and SOL/GAS quantities, and
draws one figure: mean gait cycles healthy vs spastic (ankle angle, SOL and GAS stimulation,
ankle moment), the hemiparetic ankle per leg, and the severity sweep.
The reflex parameters are not re-adapted to the condition: this is the gait of a controller
tuned for healthy muscles, facing spastic ones.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

import aged_vs_young  # noqa: E402
from runner import (  # noqa: E402
    GAIT_COLUMNS,
    REPO,
    example_arguments,
    markdown_table,
    mean_cycle,
    read_json,
    run,
    save_figure,
    set_label,
    simulate_cmd,
)

#: the default set: the predictive young gait of the ageing study's representative pair;
#: experiments/spasticity.md has its results and young-1.3's
PARAMS = str(REPO / aged_vs_young.GAIT_YOUNG)
SPASTIC = "spastic-plantarflexors"
SEEDS = (0, 1, 2)
VELOCITY_GAINS = (0.0, 0.1, 0.2, 0.4, 0.8)  # per l_opt/s; the shipped condition has 0.1
SHORT_DURATION = 10.0
SHORT_GAINS = (0.0, 0.4)
SHORT_SEEDS = (0, 1)

#: (column, label, format) of the result table
COLUMNS = [*GAIT_COLUMNS,
           ("ankle_peak_dorsiflexion_stance_deg", "peak stance dorsiflexion [deg]", ".1f"),
           ("ankle_heel_strike_angle_deg", "ankle at heel strike [deg]", ".1f"),
           ("sol_mean_stim", "SOL mean stimulation", ".3f"),
           ("gas_mean_stim", "GAS mean stimulation", ".3f"),
           ("cot_umberger", "CoT Umberger [J/(kg m)]", ".2f")]


def spastic_condition(gain: float) -> str:
    """The shipped spastic-plantarflexors condition with ``velocity_gain`` = gain, as TOML."""
    return (f'description = "SOL and GAS spastic as {SPASTIC}, stretch-velocity gain {gain:g}"\n'
            "\n[[spasticity]]\ntarget = \"plantarflexors\"\nside = \"both\"\nk = 1.3\n"
            f"hold_ms = 20.0\ntone = 0.02\nvelocity_gain = {gain!r}\n"
            "velocity_threshold = 0.1\ndelay_ms = 20.0\n")


def runs(duration: float, gains: tuple[float, ...], seeds: tuple[int, ...], out: Path,
         params: str = PARAMS) -> list[dict]:
    """The runs of the example, all of ``params``: name, folder, conditions, seed and group."""
    cond_dir = out / "conditions"
    cond_dir.mkdir(parents=True, exist_ok=True)
    rows = [{"name": "healthy", "conditions": [], "seed": 0, "group": "main"}]
    rows += [{"name": f"spastic-seed{s}", "conditions": [SPASTIC], "seed": s, "group": "main"}
             for s in seeds]
    rows.append({"name": "hemiparetic-r", "conditions": ["hemiparetic-r"], "seed": 0,
                 "group": "main"})
    for g in gains:
        path = cond_dir / f"spastic-gain-{g:g}.toml"
        path.write_text(spastic_condition(g))
        rows.append({"name": f"gain-{g:g}", "conditions": [str(path)], "seed": 0,
                     "group": "sweep", "velocity_gain": g})
    for r in rows:
        r["command"] = simulate_cmd(r["name"], params, r["conditions"], duration, seed=r["seed"])
    return rows


def measure(run_dir: Path) -> dict:
    """The table's quantities of one run (analysed when it walked enough strides)."""
    s = read_json(run_dir / "summary.json")
    row = {"fell": bool(s["fell"]), "time_alive_s": s["time_alive_s"],
           "fall_reason": s.get("fall_reason"), "seed": s.get("seed"),
           "cot_umberger": s.get("cost_of_transport_umberger_J_per_kg_m")}
    if s["fell"]:  # the summary's figures of a few steps before a fall are not a gait
        row["cot_umberger"] = None
        row["distance_m"] = s.get("distance_m")
        return row
    try:
        run(["geyer-gait", "analyze", run_dir.name, "--no-figures"], run_dir.parent)
    except RuntimeError as e:  # too few strides after a fall: reported, not hidden
        row["analysis_error"] = str(e).splitlines()[-1]
        row["speed_m_s"] = s.get("mean_speed_m_s")
        return row
    m = read_json(run_dir / "metrics.json")
    for k in ("speed_m_s", "cadence_steps_per_min", "step_length_m", "stance_pct"):
        row[k] = m[k]
    pct, ankle, _ = mean_cycle(run_dir, "ankle_dorsiflexion_deg")
    stance = pct <= m["stance_pct"]
    row["ankle_peak_dorsiflexion_stance_deg"] = float(ankle[stance].max())
    row["ankle_heel_strike_angle_deg"] = float(ankle[0])
    row["sol_mean_stim"] = float(mean_cycle(run_dir, "stim_SOL")[1].mean())
    row["gas_mean_stim"] = float(mean_cycle(run_dir, "stim_GAS")[1].mean())
    return row


def figure(rows: list[dict], out: Path, path: Path, params: str = PARAMS) -> Path:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    by = {r["name"]: r for r in rows}

    def analysed(name: str) -> bool:  # walked and analysed: it has mean cycles to draw
        return not by[name]["fell"] and "analysis_error" not in by[name]
    fig, axes = plt.subplots(2, 3, figsize=(13, 7), constrained_layout=True)
    panels = [("ankle_dorsiflexion_deg", "ankle dorsiflexion [deg]"),
              ("stim_SOL", "SOL stimulation"), ("stim_GAS", "GAS stimulation"),
              ("ankle_plantarflexion_moment_Nm_per_kg", "ankle plantarflexion moment [N m/kg]")]
    styles = [("healthy", "healthy", "k"), ("spastic-seed0", f"{SPASTIC} (seed 0)", "C3")]
    for ax, (var, label) in zip(axes.flat[:4], panels, strict=True):
        for name, lab, c in styles:
            if not analysed(name):
                continue
            pct, m, sd = mean_cycle(out / name, var)
            ax.plot(pct, m, color=c, label=lab)
            ax.fill_between(pct, m - sd, m + sd, color=c, alpha=0.2, lw=0)
        ax.axvline(by["healthy"].get("stance_pct") or 60, color="0.6", ls=":", lw=1)
        ax.set_xlabel("gait cycle [%]")
        ax.set_ylabel(label)
    axes.flat[0].legend(frameon=False, fontsize=8)
    ax = axes.flat[4]
    hemi = out / "hemiparetic-r"
    if analysed("hemiparetic-r") and analysed("healthy"):
        for side, c, lab in (("r", "C3", "right (affected)"), ("l", "C0", "left")):
            pct, m, _ = mean_cycle(hemi, "ankle_dorsiflexion_deg", side)
            ax.plot(pct, m, color=c, label=f"hemiparetic-r, {lab}")
        pct, m, _ = mean_cycle(out / "healthy", "ankle_dorsiflexion_deg")
        ax.plot(pct, m, color="k", ls="--", lw=1, label="healthy")
        ax.legend(frameon=False, fontsize=8)
    elif by["hemiparetic-r"]["fell"]:
        ax.text(0.5, 0.5, f"hemiparetic-r fell at {by['hemiparetic-r']['time_alive_s']:.1f} s",
                transform=ax.transAxes, ha="center", color="C3")
    ax.set_xlabel("gait cycle [%]")
    ax.set_ylabel("ankle dorsiflexion [deg]")
    ax = axes.flat[5]
    sweep = [r for r in rows if r["group"] == "sweep"]
    walked = [r for r in sweep if not r["fell"] and "analysis_error" not in r]
    g = [r["velocity_gain"] for r in walked]
    ax.plot(g, [r["speed_m_s"] for r in walked], "o-", color="C0")
    for r in sweep:
        if r["fell"]:
            ax.plot([r["velocity_gain"]], [0.05], "x", color="C3", ms=9,
                    transform=ax.get_xaxis_transform())
            ax.annotate(f"fell at {r['time_alive_s']:.1f} s", (r["velocity_gain"], 0.09),
                        xycoords=ax.get_xaxis_transform(), fontsize=8, color="C3",
                        ha="center")
    ax.set_xlabel("hyper-reflex gain [per l_opt/s]")
    ax.set_ylabel("speed [m/s]", color="C0")
    ax2 = ax.twinx()
    ax2.plot(g, [r["ankle_peak_dorsiflexion_stance_deg"] for r in walked], "s--", color="C3")
    ax2.set_ylabel("peak stance dorsiflexion [deg]", color="C3")
    fig.suptitle(f"{set_label(params)}: plantarflexor spasticity vs healthy "
                 "(reflexes not re-adapted)")
    return save_figure(fig, path)


def main(argv: list[str] | None = None) -> int:
    p = example_arguments(__doc__, "spasticity",
                          f"{SHORT_DURATION:g} s walks, two seeds, two sweep points (CI)")
    p.add_argument("--params", default=PARAMS,
                   help=f"the parameter set (name or TOML file; default {PARAMS})")
    a = p.parse_args(argv)
    if a.duration <= 0:
        p.error("--duration must be > 0")
    duration = min(a.duration, SHORT_DURATION) if a.short else a.duration
    if Path(a.params).is_file():  # the runs are simulated inside OUT
        a.params = str(Path(a.params).resolve())
    out = Path(a.out).resolve()
    if a.replot:  # the figure again from OUT/spasticity.json and the runs in OUT
        res = read_json(out / "spasticity.json")
        path = Path(a.figure) if a.figure else out / "spasticity.png"
        print(f"figure: {figure(res['runs'], out, path, res['params'])}")
        return 0
    rows = runs(duration, SHORT_GAINS if a.short else VELOCITY_GAINS,
                SHORT_SEEDS if a.short else SEEDS, out, a.params)
    for r in rows:
        run(r["command"], out)
        r.update(measure(out / r["name"]))
    fig = figure(rows, out, Path(a.figure) if a.figure else out / "spasticity.png", a.params)
    md = markdown_table(rows, COLUMNS)
    (out / "spasticity.md").write_text(md + "\n")
    res = {"params": a.params, "duration_s": duration, "short": a.short, "figure": str(fig),
           "runs": [{**r, "command": " ".join(r["command"])} for r in rows]}
    (out / "spasticity.json").write_text(json.dumps(res, indent=2) + "\n")
    print(md)
    print(f"figure: {fig}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
