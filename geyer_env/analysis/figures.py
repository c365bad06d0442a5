"""PNG figures of time-normalised gait cycles (matplotlib, Agg backend).

Every figure takes ``series``: a list of ``(label, Curves)`` (one run, or two for ``compare``),
draws each run's mean +- 1 SD over the cycle and, where given, the human reference band (grey:
mean +- 1 SD, dashed mean). A dotted vertical line marks each run's mean toe-off.
"""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from geyer_env.analysis import conventions as cv  # noqa: E402
from geyer_env.analysis.cycles import PCT  # noqa: E402
from geyer_env.analysis.reference import (  # noqa: E402
    EMG_ENVELOPE,
    EMG_TABLE,
    Reference,
    curve_muscles,
    stim_on,
    windows_mask,
)

COLORS = ("tab:red", "tab:blue", "tab:green", "tab:purple")
LABELS = {
    "hip_flexion_deg": "hip flexion [deg]",
    "thigh_inclination_deg": "thigh inclination [deg]",
    "knee_flexion_deg": "knee flexion [deg]",
    "ankle_dorsiflexion_deg": "ankle dorsiflexion [deg]",
    "trunk_forward_lean_deg": "trunk forward lean [deg]",
    "hip_extension_moment_Nm_per_kg": "hip extension moment [N m/kg]",
    "knee_extension_moment_Nm_per_kg": "knee extension moment [N m/kg]",
    "ankle_plantarflexion_moment_Nm_per_kg": "ankle plantarflexion moment [N m/kg]",
    "hip_power_W_per_kg": "hip power [W/kg]",
    "knee_power_W_per_kg": "knee power [W/kg]",
    "ankle_power_W_per_kg": "ankle power [W/kg]",
    "grf_vertical_BW": "vertical GRF [BW]",
    "grf_anteroposterior_BW": "antero-posterior GRF [BW]",
}
FIGURES = {
    "angles.png": ("hip_flexion_deg", "thigh_inclination_deg", "knee_flexion_deg",
                   "ankle_dorsiflexion_deg"),
    "moments.png": tuple(cv.MOMENT_NAME[j] for j in cv.JOINTS),
    "powers.png": tuple(cv.POWER_NAME[j] for j in cv.JOINTS),
    "grf.png": cv.GRF,
    "trunk.png": ("trunk_forward_lean_deg",),
}


def _panel(ax, series, var: str, ref: Reference | None, side: str = "both") -> None:
    if ref is not None and ref.has(var):
        mean, sd = ref.curves[var]
        if var == "trunk_forward_lean_deg" and series:
            mean = mean - mean.mean() + series[0][1].mean(var, side).mean()  # changes only
        ax.fill_between(PCT, mean - sd, mean + sd, color="0.8", label=f"human ({ref.name})")
        ax.plot(PCT, mean, "--", color="0.45", lw=1)
    for k, (label, curves) in enumerate(series):
        if var not in curves.data[side]:
            continue
        c = COLORS[k % len(COLORS)]
        m, s = curves.mean(var, side), curves.sd(var, side)
        ax.fill_between(PCT, m - s, m + s, color=c, alpha=0.25, lw=0)
        ax.plot(PCT, m, color=c, lw=1.6, label=f"{label} (n={curves.n_cycles(side)})")
        ax.axvline(curves.toe_off_pct[side], color=c, ls=":", lw=1)
    ax.set_title(LABELS.get(var, var), fontsize=10)
    ax.set_xlim(0, 100)
    ax.axhline(0, color="0.6", lw=0.5)
    ax.set_xlabel("gait cycle [%]")


def curve_figure(path: str | Path, series, variables, ref: Reference | None = None,
                 title: str = "", side: str = "both") -> Path:
    """One panel per variable, side by side."""
    n = len(variables)
    fig, axes = plt.subplots(1, n, figsize=(3.6 * n, 3.2), squeeze=False)
    for ax, var in zip(axes[0], variables, strict=True):
        _panel(ax, series, var, ref, side)
    axes[0][0].legend(fontsize=7, loc="best")
    if title:
        fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)
    return Path(path)


def _muscles(series) -> tuple[str, ...]:
    """The muscles every series has (seven, or nine when all have RF and BFSH)."""
    have = [curve_muscles(curves) for _, curves in series]
    return min(have, key=len) if have else ()


def _muscle_grid(muscles: tuple[str, ...]):
    """Two rows of panels, one per muscle and one for the legend (2 x 4 for 7, 2 x 5 for 9)."""
    cols = (len(muscles) + 2) // 2
    fig, axes = plt.subplots(2, cols, figsize=(3.5 * cols, 6))
    for ax in axes.flat[len(muscles):-1]:
        ax.axis("off")
    return fig, axes


def stimulation_figure(path: str | Path, series, ref: Reference | None = None,
                       windows: dict | None = None, side: str = "both") -> Path:
    """Per muscle: mean stimulation (+- SD), its on threshold, the EMG envelope (right axis,
    scaled to its peak) and bars of the EMG table's on windows (black) and the model's (colour).
    """
    muscles = _muscles(series)
    fig, axes = _muscle_grid(muscles)
    for ax, m in zip(axes.flat, muscles, strict=False):
        var = f"stim_{m}"
        env = EMG_ENVELOPE.get(m)
        if ref is not None and env and ref.has(env):
            e, _ = ref.curves[env]
            ax2 = ax.twinx()
            ax2.fill_between(PCT, 0, e / max(e.max(), 1e-9), color="0.85", lw=0)
            ax2.set_ylim(0, 1.6)
            ax2.set_yticks([])
            ax.set_zorder(ax2.get_zorder() + 1)
            ax.patch.set_visible(False)
        top = 0.0
        for k, (label, curves) in enumerate(series):
            c = COLORS[k % len(COLORS)]
            mean, sd = curves.mean(var, side), curves.sd(var, side)
            ax.fill_between(PCT, mean - sd, mean + sd, color=c, alpha=0.25, lw=0)
            ax.plot(PCT, mean, color=c, lw=1.5, label=label)
            on, thr = stim_on(mean)
            ax.axhline(thr, color=c, ls=":", lw=0.8)
            top = max(top, float((mean + sd).max()))
            ax.fill_between(PCT, -0.06 * (k + 2) * top - 0.02, -0.06 * (k + 1) * top - 0.02,
                            where=on, color=c, lw=0, step="mid")
        if windows and EMG_TABLE.get(m) in windows:
            on = windows_mask(windows[EMG_TABLE[m]])
            ax.fill_between(PCT, -0.06 * top - 0.02, -0.02, where=on, color="k", lw=0,
                            step="mid")
        ax.set_title(f"{m} stimulation" + (f" / EMG {env.split('_norm')[0][4:]}" if env else "")
                     + (f", on: {EMG_TABLE[m]}" if windows and m in EMG_TABLE else ""),
                     fontsize=9)
        ax.set_xlim(0, 100)
        ax.set_xlabel("gait cycle [%]")
    axes.flat[0].legend(fontsize=7)
    ax = axes.flat[-1]
    ax.axis("off")
    ax.text(0, 0.5, "lines: model stimulation (mean +- SD)\ndotted: 'on' threshold\n"
            "grey area: human EMG envelope (scaled)\nbars below 0: on windows\n"
            "(black: EMG table, colour: model)", fontsize=9, va="center")
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)
    return Path(path)


def muscle_force_figure(path: str | Path, series, side: str = "both") -> Path:
    """Per muscle: activation and MTU force / F_max."""
    muscles = _muscles(series)
    fig, axes = _muscle_grid(muscles)
    for ax, m in zip(axes.flat, muscles, strict=False):
        for k, (label, curves) in enumerate(series):
            c = COLORS[k % len(COLORS)]
            ax.plot(PCT, curves.mean(f"act_{m}", side), color=c, ls="--", lw=1,
                    label=f"{label} activation")
            f = curves.mean(f"force_{m}_per_Fmax", side)
            s = curves.sd(f"force_{m}_per_Fmax", side)
            ax.fill_between(PCT, f - s, f + s, color=c, alpha=0.25, lw=0)
            ax.plot(PCT, f, color=c, lw=1.5, label=f"{label} F/F_max")
        ax.set_title(m, fontsize=9)
        ax.set_xlim(0, 100)
    axes.flat[0].legend(fontsize=7)
    axes.flat[-1].axis("off")
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)
    return Path(path)


def write_all(out_dir: str | Path, series, ref: Reference | None = None,
              windows: dict | None = None, prefix: str = "") -> list[Path]:
    """Every figure into ``out_dir``; returns their paths."""
    out_dir = Path(out_dir)
    paths = []
    for name, variables in FIGURES.items():
        paths.append(curve_figure(out_dir / f"{prefix}{name}", series, variables, ref))
    paths.append(stimulation_figure(out_dir / f"{prefix}stimulation.png", series, ref, windows))
    paths.append(muscle_force_figure(out_dir / f"{prefix}muscle_forces.png", series))
    return paths


def has_ink(path: str | Path) -> bool:
    """True if a PNG is readable and not a single colour (used by the tests)."""
    img = plt.imread(str(path))
    return img.ndim == 3 and float(np.ptp(img[..., :3])) > 0
