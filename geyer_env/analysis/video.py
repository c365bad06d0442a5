"""``geyer-gait render``: a video of a recorded walk from its ``qpos_*`` columns.

Two renderers: offscreen MuJoCo (``geyer_env.render.write_video``: the side camera follows the
COM, the checkered floor shows the progress) and a lightweight matplotlib stick figure whose
points come from ``conventions.segment_points`` (thigh 0.5 m, shank 0.5 m, foot 0.16 m ankle to
ball and 0.04 m heel, HAT 0.8 m); its view follows the hip and the ground carries a tick every
0.25 m. Both show the frames at ``times[0], times[0] + 1/fps, ...`` up to the last sample, each
the first recorded state at or after that instant, so a time series from t_0 to t_last has
``floor((t_last - t_0) * fps) + 1`` frames.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from geyer_env.analysis import conventions as cv
from geyer_env.analysis.cycles import Run, load_run
from geyer_env.errors import ConfigError

QPOS = tuple(f"qpos_{n}" for n in ("root_x", "root_z", "root_pitch", "hip_r", "knee_r",
                                    "ankle_r", "hip_l", "knee_l", "ankle_l"))
FORMATS = ("mp4", "gif")


def frame_times(times: np.ndarray, fps: float) -> np.ndarray:
    """Instants of the frames (the rule of ``geyer_env.render.frames_from_qpos``)."""
    return np.arange(times[0], times[-1] + 1e-9, 1.0 / fps)


def frame_indices(times: np.ndarray, fps: float) -> np.ndarray:
    idx = np.searchsorted(times, frame_times(times, fps))
    return np.minimum(idx, len(times) - 1)


def _write(path: Path, frames: np.ndarray, fps: float) -> None:
    import imageio.v3 as iio

    if path.suffix.lower() == ".gif":
        iio.imwrite(path, frames, duration=1000.0 / fps, loop=0)
    else:
        iio.imwrite(path, frames, fps=fps, codec="libx264")


def stick_frames(run: Run, fps: float, width: int = 640, height: int = 480) -> np.ndarray:
    """(n_frames, height, width, 3) uint8 stick-figure frames."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    idx = frame_indices(run.time, fps)
    pts = {s: cv.run_points(run.column, s) for s in ("r", "l")}
    dpi = 100
    fig = plt.figure(figsize=(width / dpi, height / dpi), dpi=dpi)
    ax = fig.add_axes((0.02, 0.05, 0.96, 0.9))
    ax.set_aspect("equal")
    ax.set_ylim(-0.15, 1.95)
    ax.set_yticks([])
    ax.axhline(0.0, color="0.3", lw=1.5)
    x_all = pts["r"]["hip"][:, 0]
    marks = np.arange(np.floor(x_all.min()) - 2, np.ceil(x_all.max()) + 2, 0.25)
    ax.vlines(marks, -0.05, 0.0, color="0.3", lw=1)
    ax.set_xticks([])
    colors = {"r": "tab:red", "l": "tab:blue"}
    legs = {s: ax.plot([], [], "-o", color=colors[s], lw=3, ms=4)[0] for s in ("r", "l")}
    hat = ax.plot([], [], "-", color="0.35", lw=6, solid_capstyle="round")[0]
    label = ax.text(0.01, 0.97, "", transform=ax.transAxes, va="top", fontsize=9)
    half = 0.5 * 2.1 * width / height
    frames = []
    try:
        for i in idx:
            for s in ("r", "l"):
                p = pts[s]
                chain = np.stack([p["hip"][i], p["knee"][i], p["ankle"][i], p["heel"][i],
                                  p["ball"][i], p["ankle"][i]])
                legs[s].set_data(chain[:, 0], chain[:, 1])
            hp = pts["r"]
            hat.set_data([hp["hip"][i, 0], hp["head"][i, 0]], [hp["hip"][i, 1], hp["head"][i, 1]])
            xc = hp["hip"][i, 0]
            ax.set_xlim(xc - half, xc + half)
            label.set_text(f"t = {run.time[i]:.2f} s")
            fig.canvas.draw()
            frames.append(np.asarray(fig.canvas.buffer_rgba())[..., :3].copy())
    finally:
        plt.close(fig)
    return np.stack(frames)


def render(run_dir: str | Path, fmt: str = "mp4", fps: float = 30.0, stick: bool = False,
           out: str | Path | None = None) -> tuple[Path, int]:
    """Write the video; returns (path, number of frames)."""
    if fmt not in FORMATS:
        raise ConfigError(f"--format must be one of {', '.join(FORMATS)}, got {fmt!r}")
    if not np.isfinite(fps) or fps <= 0:
        raise ConfigError(f"--fps must be > 0, got {fps}")
    run = load_run(run_dir, required=("time", *QPOS))
    path = Path(out) if out else run.path / f"{'stick' if stick else 'walk'}.{fmt}"
    if stick:
        frames = stick_frames(run, fps)
        _write(path, frames, fps)
        return path, len(frames)
    os.environ.setdefault("MUJOCO_GL", "egl")
    import mujoco

    from geyer_env.model import load_biped
    from geyer_env.render import write_video

    model = load_biped(visual=True).model
    qpos = np.zeros((len(run.time), model.nq))
    for j in range(model.njnt):
        name = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_JOINT, j)
        qpos[:, model.jnt_qposadr[j]] = run.column(f"qpos_{name}")
    try:
        n = write_video(path, model, qpos, run.time, fps=fps)
    except mujoco.FatalError as e:
        raise ConfigError(f"offscreen MuJoCo rendering failed ({e}); try --stick, or another "
                          f"MUJOCO_GL (egl, osmesa)") from None
    return path, n
