"""``geyer-gait analyze``: cycles, metrics, reference comparison, figures and an HTML report.

Writes into the run directory:

* ``cycles.csv``: tidy like the human reference, ``gait_cycle_pct, variable, mean, sd,
  n_cycles, side``; ``side`` is ``both`` (the cycles of both legs pooled, what the reference's
  per-subject mean of both legs compares with), ``r`` or ``l``. Variables and signs: see
  ``conventions`` (the reference's names, plus ``*_Nm``/``*_W`` in SI, ``*_limit_moment_*``
  the soft-limit share of the net moment, and per muscle ``stim_*``, ``act_*``, ``force_*_N``,
  ``force_*_per_Fmax``).
* ``metrics.json``: spatio-temporal metrics (``metrics.spatiotemporal``), the 23 peak metrics
  (``peaks``, pooled legs, and ``peaks_per_leg``) and the ``reference`` comparison.
* ``comparison.csv``: per scored variable RMS error, correlation, % within +-1 SD.
* ``figures/*.png`` and ``report.html``.
"""

from __future__ import annotations

import csv
import html
import json
from pathlib import Path

from geyer_env.analysis import metrics as me
from geyer_env.analysis import reference as rf
from geyer_env.analysis.cycles import (
    PCT,
    SKIP_STRIDES,
    Run,
    gait_cycles,
    load_run,
    require_cycles,
    run_events,
)

CONVENTIONS = (
    "clinical signs of the reference data: hip flexion = 180 deg - phi_hip (thigh vs HAT), thigh "
    "inclination = hip flexion - trunk pitch, knee flexion = 180 deg - phi_knee, ankle "
    "dorsiflexion = 90 deg - phi_ankle; moments = applied joint torque (muscles + soft limits, "
    "no inverse dynamics needed), hip/knee extension and ankle plantarflexion positive; power = "
    "moment x Geyer angle rate, generated positive; GRF of the floor on the foot in BW, up and "
    "forward positive")
STIM_ON_DEFINITION = (f"a muscle is on where its mean stimulation exceeds max({rf.STIM_ON_ABS}, "
                      f"{rf.STIM_ON_REL} x its peak)")
SCALARS = ("speed_m_s", "cadence_steps_per_min", "stride_time_s", "stride_length_m",
           "step_length_m", "stance_pct", "double_support_pct")


class Analysis:
    """Everything ``analyze`` computes for one run (no files written): a run directory, or a
    :class:`Run` already in memory (``cycles.result_run``)."""

    def __init__(self, run_dir: str | Path | Run, skip_strides: int = SKIP_STRIDES):
        if skip_strides < 0:
            from geyer_env.errors import ConfigError

            raise ConfigError(f"--skip-strides must be >= 0, got {skip_strides}")
        self.run = run_dir if isinstance(run_dir, Run) else load_run(run_dir)
        self.skip = skip_strides
        self.events = run_events(self.run)
        self.cycles = gait_cycles(self.events, skip_strides)
        require_cycles(self.cycles, self.events, skip_strides, str(self.run.path))
        self.curves = me.cycle_curves(self.run, self.cycles)
        self.spatiotemporal = me.spatiotemporal(self.run, self.events, self.cycles)
        self.posture = me.posture(self.curves)
        self.head = me.head_stability(self.run, self.cycles)
        self.peaks = me.peak_metrics(self.curves, self.run.body_mass)
        self.peaks_per_leg = {s: {k: v["value"] for k, v in
                                  me.peak_metrics(self.curves, self.run.body_mass, s).items()}
                              for s in me.SIDES}

    @property
    def label(self) -> str:
        return self.run.summary.get("params_name") or self.run.name


def compare_reference(a: Analysis, ref: rf.Reference) -> dict:
    """Scores of the pooled mean cycle against a reference, and the EMG on/off timing."""
    out: dict = {"name": ref.name, "path": str(ref.path), "condition": ref.condition,
                 "curves": rf.score_curves(a.curves, ref)}
    if ref.condition:
        st = {}
        for k in SCALARS:
            model, mean, sd = a.spatiotemporal.get(k), ref.condition.get(k), \
                ref.condition.get(f"{k}_sd")
            if model is None or mean is None:
                continue
            st[k] = {"model": model, "human_mean": mean, "human_sd": sd,
                     "z": (model - mean) / sd if sd else None}
        out["spatiotemporal"] = st
    root = rf.root_of(ref)
    emg = root / "emg_timing" / "emg_normalActivation.json" if root else None
    if emg is not None and emg.is_file():
        out["emg_table"] = str(emg)
        out["stim_on_definition"] = STIM_ON_DEFINITION
        out["stim_timing"] = rf.stim_timing(a.curves, rf.load_emg_windows(emg), ref)
    return out


def write_cycles_csv(path: Path, curves: me.Curves) -> None:
    with path.open("w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["gait_cycle_pct", "variable", "mean", "sd", "n_cycles", "side"])
        for side in ("both", *me.SIDES):
            n = curves.n_cycles(side)
            for var in curves.variables():
                m, s = curves.mean(var, side), curves.sd(var, side)
                for i, p in enumerate(PCT):
                    w.writerow([int(p), var, f"{m[i]:.6g}", f"{s[i]:.6g}", n, side])


def analyze(run_dir: str | Path, reference: str | Path | None = None,
            skip_strides: int = SKIP_STRIDES, figures_on: bool = True) -> dict:
    """Analyse a run directory and write its outputs; returns the metrics dictionary."""
    a = Analysis(run_dir, skip_strides)
    out_dir = a.run.path
    ref = rf.resolve(reference, a.spatiotemporal["speed_m_s"])
    metrics = {
        "run": str(out_dir),
        "params_name": a.run.summary.get("params_name"),
        "fell": a.run.summary.get("fell"),
        "skip_strides": skip_strides,
        "body_mass_kg": a.run.body_mass,
        "body_weight_N": a.run.body_weight,
        "conventions": CONVENTIONS,
        **a.spatiotemporal,
        **a.posture,
        **a.head,
        "toe_off_pct": a.curves.toe_off_pct,
        "peaks": a.peaks,
        "peaks_per_leg": a.peaks_per_leg,
        "reference": compare_reference(a, ref) if ref is not None else None,
    }
    write_cycles_csv(out_dir / "cycles.csv", a.curves)
    (out_dir / "metrics.json").write_text(json.dumps(metrics, indent=2) + "\n")
    if ref is not None:
        with (out_dir / "comparison.csv").open("w", newline="") as f:
            w = csv.writer(f)
            w.writerow(["variable", "rms", "r", "pct_within_1sd", "mean_error", "offset_removed"])
            for var, s in metrics["reference"]["curves"].items():
                w.writerow([var, f"{s['rms']:.6g}", "" if s["r"] is None else f"{s['r']:.4f}",
                            f"{s['pct_within_1sd']:.1f}", f"{s['mean_error']:.6g}",
                            s["offset_removed"]])
    figs: list[Path] = []
    if figures_on:
        fig_dir = out_dir / "figures"
        fig_dir.mkdir(exist_ok=True)
        windows = None
        if metrics["reference"] and metrics["reference"].get("emg_table"):
            windows = rf.load_emg_windows(metrics["reference"]["emg_table"])
        from geyer_env.analysis import figures  # matplotlib only when drawing

        figs = figures.write_all(fig_dir, [(a.label, a.curves)], ref, windows)
        (out_dir / "report.html").write_text(render_html(metrics, figs, out_dir))
    metrics["figures"] = [str(p) for p in figs]
    return metrics


# ---- HTML ------------------------------------------------------------------------------------

def _f(x, nd: int = 3) -> str:
    if x is None:
        return "–"
    if isinstance(x, float):
        return f"{x:.{nd}g}" if abs(x) < 1e-3 and x != 0 else f"{x:.{nd}f}"
    return html.escape(str(x))


def _table(head: list[str], rows: list[list]) -> str:
    h = "".join(f"<th>{html.escape(c)}</th>" for c in head)
    body = "".join("<tr>" + "".join(f"<td>{_f(c) if not isinstance(c, str) else html.escape(c)}"
                                    f"</td>" for c in r) + "</tr>" for r in rows)
    return f"<table><tr>{h}</tr>{body}</table>"


def render_html(m: dict, figs: list[Path], out_dir: Path) -> str:
    ref = m.get("reference") or {}
    st_ref = ref.get("spatiotemporal", {})
    rows = []
    for k in ("speed_m_s", "cadence_steps_per_min", "stride_time_s", "stride_length_m",
              "step_length_m", "step_time_s", "stance_pct", "swing_pct", "double_support_pct",
              "initial_double_support_pct", "terminal_double_support_pct"):
        r, l = m["per_leg"]["r"].get(k), m["per_leg"]["l"].get(k)
        h = st_ref.get(k, {})
        human = (f"{h['human_mean']:.3f} ± {h['human_sd']:.3f}" if h.get("human_sd") is not None
                 else "–")
        rows.append([k, m.get(k), r, l, m["asymmetry_pct"].get(k), human])
    parts = [
        "<!doctype html><html><head><meta charset='utf-8'><title>gait analysis</title><style>"
        "body{font-family:sans-serif;max-width:1400px;margin:auto}table{border-collapse:collapse;"
        "margin:8px 0}td,th{border:1px solid #bbb;padding:2px 6px;font-size:13px;text-align:right}"
        "td:first-child{text-align:left}img{max-width:100%}</style></head><body>",
        f"<h1>Gait analysis of {html.escape(str(m.get('params_name') or m['run']))}</h1>",
        f"<p>Run <code>{html.escape(m['run'])}</code>; fell: {m.get('fell')}; "
        f"{m['n_cycles']} cycles after skipping {m['skip_strides']} strides per leg; analysis "
        f"window {m['analysis_window_s'][0]:.2f}–{m['analysis_window_s'][1]:.2f} s.</p>",
        f"<p><small>Conventions: {html.escape(m['conventions'])}.</small></p>",
        "<h2>Spatio-temporal</h2>",
        _table(["metric", "both legs", "right", "left", "asymmetry %",
                f"human {html.escape(str((ref.get('condition') or {}).get('condition', '')))}"],
               rows),
        "<h2>Peak metrics (thesis tables 4.2–4.4), mean cycle of both legs</h2>",
        _table(["metric", "value", "unit", "per kg / rad", "at %", "right", "left",
                "definition"],
               [[k, v["value"], v["unit"], v.get("value_per_kg", v.get("value_rad")), v["at_pct"],
                 m["peaks_per_leg"]["r"][k], m["peaks_per_leg"]["l"][k], v["definition"]]
                for k, v in m["peaks"].items()]),
    ]
    if ref:
        parts += [f"<h2>Against the human reference {html.escape(ref['name'])}</h2>",
                  _table(["variable", "RMS error", "correlation r", "% within ±1 SD",
                          "mean error", "offset removed"],
                         [[k, s["rms"], s["r"], s["pct_within_1sd"], s["mean_error"],
                           str(s["offset_removed"])] for k, s in ref["curves"].items()])]
        if ref.get("stim_timing"):
            parts += [f"<h3>Stimulation on/off against EMG timing</h3><p>"
                      f"{html.escape(ref['stim_on_definition'])}.</p>",
                      _table(["muscle", "model on [%]", "EMG table", "EMG on [%]",
                              "agreement %", "model on in EMG-on %", "envelope r"],
                             [[mu, "; ".join(f"{a:.0f}–{b:.0f}" for a, b in s["model_on"]),
                               s.get("emg_muscle", "–"),
                               "; ".join(f"{a:.0f}–{b:.0f}" for a, b in s.get("emg_on", [])),
                               s.get("agreement_pct"), s.get("model_on_during_emg_on_pct"),
                               s.get("envelope_r")] for mu, s in ref["stim_timing"].items()])]
    else:
        parts.append("<p>No human reference found (give --reference).</p>")
    parts.append("<h2>Figures</h2>")
    for p in figs:
        rel = p.relative_to(out_dir)
        parts.append(f"<h3>{html.escape(p.stem)}</h3><img src='{html.escape(str(rel))}'>")
    parts.append("</body></html>")
    return "\n".join(parts)

