"""Offscreen video of a recorded walk (MuJoCo renderer, side camera following the COM)."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np


def frames_from_qpos(model, qpos: np.ndarray, times: np.ndarray, fps: float,
                     width: int = 640, height: int = 480, camera: str = "side"):
    """Yield RGB frames (height, width, 3) at ``fps`` from recorded joint positions.

    ``model``: the biped as drawn, ``geyer_env.model.load_biped(visual=True).model``."""
    os.environ.setdefault("MUJOCO_GL", "egl")
    import mujoco

    data = mujoco.MjData(model)
    renderer = mujoco.Renderer(model, height, width)
    try:
        for tf in np.arange(times[0], times[-1] + 1e-9, 1.0 / fps):
            i = min(int(np.searchsorted(times, tf)), len(times) - 1)
            data.qpos[:] = qpos[i]
            mujoco.mj_forward(model, data)
            renderer.update_scene(data, camera=camera)
            yield renderer.render()
    finally:
        renderer.close()


def write_video(path: str | Path, model, qpos: np.ndarray, times: np.ndarray, fps: float = 30.0,
                width: int = 640, height: int = 480) -> int:
    """Write an MP4 (or GIF, by suffix) of the recorded walk; returns the number of frames."""
    import imageio.v3 as iio

    frames = list(frames_from_qpos(model, qpos, times, fps, width, height))
    path = Path(path)
    if path.suffix.lower() == ".gif":
        iio.imwrite(path, np.stack(frames), duration=1000.0 / fps, loop=0)
    else:
        iio.imwrite(path, np.stack(frames), fps=fps, codec="libx264")
    return len(frames)
