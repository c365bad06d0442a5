"""Speed of the model: a bare mj_step against the full step, measured side by side.

* bare: ``mujoco.mj_step(model, data, nstep=N)`` in MuJoCo's own C loop, with no muscles (the
  passive biped, restarted from the GH10 initial state every 0.5 s so that it stays on its feet
  with the same number of contacts as in walking);
* full: :meth:`Simulation.run` without recording: muscles, reflexes, delays, joint limits and
  mj_step, all in compiled code, walking.

Both are timed in alternation, ``repeats`` times each, and the median is reported.
"""

from __future__ import annotations

import os
import statistics
import time

import mujoco
import numpy as np

from geyer_env.model import initial_state
from geyer_env.simulation import Simulation


def _rss_mb() -> float:
    try:
        with open("/proc/self/statm") as f:
            pages = int(f.read().split()[1])
        return pages * os.sysconf("SC_PAGE_SIZE") / 2**20
    except OSError:
        return float("nan")


def measure(duration: float = 5.0, repeats: int = 5, params: str = "default",
            timestep: float | None = None, memory_check_s: float = 30.0,
            contact: str = "mujoco", conditions: object = None) -> dict:
    """Median microseconds per step of the bare and the full step, and derived ratios.

    With ``contact="geyer"`` the bare step has no contact at all (the law lives in the kernel).
    """
    sim = Simulation(params, timestep=timestep, contact=contact, conditions=conditions)
    dt = sim.dt
    sim.run(0.2)  # compile / load the kernel
    model = sim.model
    bare_data = mujoco.MjData(model)
    n = int(round(duration / dt))
    chunk = int(round(0.5 / dt))

    def bare() -> float:
        t0 = time.perf_counter()
        done = 0
        while done < n:
            initial_state(sim.biped, bare_data)
            k = min(chunk, n - done)
            mujoco.mj_step(model, bare_data, nstep=k)
            done += k
        return (time.perf_counter() - t0) / n * 1e6

    def full() -> tuple[float, int]:
        t0 = time.perf_counter()
        res = sim.run(duration)
        return (time.perf_counter() - t0) / res.steps * 1e6, res.steps

    bare_us, full_us = [], []
    full_steps = n
    for _ in range(repeats):
        bare_us.append(bare())
        us, full_steps = full()
        full_us.append(us)
    b = statistics.median(bare_us)
    f = statistics.median(full_us)
    rss0 = _rss_mb()
    if memory_check_s > 0:
        sim.run(memory_check_s)
    rss1 = _rss_mb()
    return {
        "timestep_s": dt,
        "contact": contact,
        "conditions": sim.conditions.names,
        "bare_us_per_step": b,
        "full_us_per_step": f,
        "full_over_bare": f / b,
        "realtime_factor": dt / (f * 1e-6),
        "bare_realtime_factor": dt / (b * 1e-6),
        "full_steps_per_run": int(full_steps),
        "full_run_walked": bool(full_steps == n),
        "repeats": repeats,
        "simulated_s_per_repeat": duration,
        "rss_mb_before_long_run": rss0,
        "rss_mb_after_long_run": rss1,
        "long_run_s": memory_check_s,
        "all_bare_us": bare_us,
        "all_full_us": full_us,
        "numpy": np.__version__,
        "mujoco": mujoco.__version__,
    }


def format_table(r: dict) -> str:
    lines = [
        f"timestep {r['timestep_s'] * 1e3:g} ms, {r['repeats']} repeats of "
        f"{r['simulated_s_per_repeat']:g} s simulated (median)",
        f"  bare mj_step             {r['bare_us_per_step']:7.2f} us/step  "
        f"{r['bare_realtime_factor']:6.1f}x real time",
        f"  full step (muscles+reflexes+delays+mj_step)"
        f" {r['full_us_per_step']:7.2f} us/step  {r['realtime_factor']:6.1f}x real time",
        f"  full / bare              {r['full_over_bare']:7.3f}",
        f"  memory (RSS) before/after {r['long_run_s']:g} s without recording: "
        f"{r['rss_mb_before_long_run']:.1f} / {r['rss_mb_after_long_run']:.1f} MB",
    ]
    if not r["full_run_walked"]:
        lines.append("  WARNING: the full run fell before the end; timing covers fewer steps")
    return "\n".join(lines)
