"""Speed of the model: MuJoCo's bare step on walking states against the full step, side by side.

Every figure is a median over ``repeats`` rounds, each round timing every path once in
alternation, all in one process (the VM this was developed on switches between a quiet and a
~1.8x slower state for seconds to minutes). Ratios are the medians of the ratios within a
round, so a change of state between rounds cancels; ``fastest_us`` holds each path's fastest
round (the quietest the machine was during the run).

* **full**: :meth:`Simulation.run` without recording: muscles, reflexes, delays, joint limits
  and MuJoCo's step, all in compiled code, walking.
* **bare** (``bare_us_per_step``): MuJoCo's ``mj_step`` alone on the *same walking states*. The
  walk is first run once with its forces logged (``Result.applied``); :func:`kernel.replay_steps`
  then repeats it from the same initial state, copying each step's logged ``qfrc_applied`` and
  ``xfrc_applied`` before an ``mj_step`` called from compiled code. This reproduces the walk bit
  for bit (``replay_reproduces_walk``), so the bare step sees exactly the contacts and solver
  work of walking; the copies alone cost ``replay_copy_us_per_step``.
* **stock bare** (``stock_bare_us_per_step``): the same replay on today's model as MuJoCo runs it
  out of the box (the model before geyer_env.pipeline: contacts found by the broad- and
  midphase from contype/conaffinity, every stage on, the stage timers of the ``mujoco``
  package running). It walks the same states bit for bit too.
* **passive** (``passive_bare_us_per_step``): the figure this bench reported before: the passive
  biped (no muscles) restarted from the GH10 initial state every 0.5 s, ``mj_step(nstep=N)`` in
  MuJoCo's own C loop, on the stock model. It collapses between restarts (a quarter of its steps
  have no contact), so it is not a walking state; kept for comparison.
* **controller** (``controller_us_per_step``): full minus bare, what the walking model adds to
  MuJoCo's own step (sensing, 14 muscles, reflexes and delays, limits, the split
  ``mj_step1``/``mj_step2``).
"""

from __future__ import annotations

import os
import statistics
import time
from collections.abc import Callable

import mujoco
import numpy as np

from geyer_env import kernel as kn
from geyer_env import paths
from geyer_env.model import initial_state
from geyer_env.pipeline import DISABLED_STAGES, TIMER_CELL, no_stage_timers
from geyer_env.simulation import Simulation

#: contype/conaffinity the spheres and the floor had before the explicit pairs
_STOCK_COLLISION = {"sphere": (2, 1), "floor": (1, 2)}


def _rss_mb() -> float:
    try:
        with open("/proc/self/statm") as f:
            pages = int(f.read().split()[1])
        return pages * os.sysconf("SC_PAGE_SIZE") / 2**20
    except OSError:
        return float("nan")


def stock_model(sim: Simulation) -> mujoco.MjModel:
    """This model as MuJoCo runs it out of the box: no ``<pair>``s but contype/conaffinity
    (each pair's parameters on both of its geoms, so the mixed values are the pair's), every
    stage in DISABLED_STAGES on; same time step, gravity and contact switch as ``sim``."""
    spec = mujoco.MjSpec.from_file(str(paths.model_path()))
    for bit in DISABLED_STAGES.values():
        spec.option.disableflags &= ~int(bit)
    geoms = {g.name: g for g in spec.geoms if g.name}
    for pair in list(spec.pairs):
        for name in (pair.geomname1, pair.geomname2):
            g = geoms[name]
            g.contype, g.conaffinity = _STOCK_COLLISION["floor" if name == "floor" else "sphere"]
            g.condim = pair.condim
            g.solref = pair.solref
            g.solimp = pair.solimp
            g.friction = [pair.friction[0], pair.friction[2], pair.friction[3]]
        spec.delete(pair)
    m = spec.compile()
    m.opt.timestep = sim.model.opt.timestep
    m.opt.gravity[:] = sim.model.opt.gravity
    m.opt.disableflags |= sim.model.opt.disableflags & int(mujoco.mjtDisableBit.mjDSBL_CONTACT)
    return m


def _state(m: mujoco.MjModel, d: mujoco.MjData) -> np.ndarray:
    spec = int(mujoco.mjtState.mjSTATE_INTEGRATION)
    s = np.empty(mujoco.mj_stateSize(m, spec))
    mujoco.mj_getState(m, d, s, spec)
    return s


def _set_state(m: mujoco.MjModel, d: mujoco.MjData, s: np.ndarray) -> None:
    mujoco.mj_setState(m, d, s, int(mujoco.mjtState.mjSTATE_INTEGRATION))


def step_statistics(m: mujoco.MjModel, n: int,
                    before_step: Callable[[int, mujoco.MjData], None]) -> dict:
    """Mean contacts and solver iterations over ``n`` steps of ``m`` (not timed);
    ``before_step(k, d)`` sets up step ``k`` (the replayed forces, or a restart)."""
    d = mujoco.MjData(m)
    ncon = np.empty(n)
    niter = np.empty(n)
    for k in range(n):
        before_step(k, d)
        mujoco.mj_step(m, d)
        ncon[k] = d.ncon
        niter[k] = d.solver_niter[0]
    return {"mean_contacts": float(ncon.mean()), "steps_without_contact": float(np.mean(ncon == 0)),
            "mean_solver_iterations": float(niter.mean())}


def walking_statistics(m: mujoco.MjModel, start: np.ndarray, applied: np.ndarray) -> dict:
    """:func:`step_statistics` of the replayed walk."""
    nv = m.nv

    def replayed(k: int, d: mujoco.MjData) -> None:
        if k == 0:
            _set_state(m, d, start)
        d.qfrc_applied[:] = applied[k, :nv]
        d.xfrc_applied[:] = applied[k, nv:].reshape(-1, 6)

    return step_statistics(m, len(applied), replayed)


def measure(duration: float = 5.0, repeats: int = 5, params: str = "default",
            timestep: float | None = None, memory_check_s: float = 30.0,
            contact: str = "mujoco", conditions: object = None) -> dict:
    """Median microseconds per step of every path (module docstring) and their ratios."""
    sim = Simulation(params, timestep=timestep, contact=contact, conditions=conditions)
    dt = sim.dt
    sim.run(0.2)  # compile / load the kernel
    walk = sim.run(duration, log_applied=True)
    applied = walk.applied
    end_qpos, end_qvel = sim.data.qpos.copy(), sim.data.qvel.copy()
    with no_stage_timers():
        sim.reset()
    start = _state(sim.model, sim.data)
    n = walk.steps

    model = sim.model
    stock = stock_model(sim)
    d_trim, d_stock = mujoco.MjData(model), mujoco.MjData(stock)
    saved_timer = int(TIMER_CELL[0])

    def replay(m: mujoco.MjModel, d: mujoco.MjData, timed: bool, call_step: bool = True) -> float:
        _set_state(m, d, start)
        TIMER_CELL[0] = saved_timer if timed else 0
        try:
            t0 = time.perf_counter()
            kn.replay_steps(kn.MJ_STEP, m._address, d._address, applied, d.qfrc_applied,
                            d.xfrc_applied, call_step)
            return (time.perf_counter() - t0) / n * 1e6
        finally:
            TIMER_CELL[0] = saved_timer

    reproduced = {}
    for name, m, d in (("trimmed", model, d_trim), ("stock", stock, d_stock)):
        replay(m, d, timed=False)
        reproduced[name] = bool(np.array_equal(d.qpos, end_qpos)
                                and np.array_equal(d.qvel, end_qvel))

    passive_data = mujoco.MjData(stock)
    chunk = int(round(0.5 / dt))

    def passive() -> float:  # the stock model, timers on, as before
        t0 = time.perf_counter()
        done = 0
        while done < n:
            initial_state(sim.biped, passive_data)
            k = min(chunk, n - done)
            mujoco.mj_step(stock, passive_data, nstep=k)
            done += k
        return (time.perf_counter() - t0) / n * 1e6

    def full() -> float:
        t0 = time.perf_counter()
        res = sim.run(duration)
        return (time.perf_counter() - t0) / res.steps * 1e6

    paths_: dict[str, Callable[[], float]] = {
        "full": full,
        "bare": lambda: replay(model, d_trim, timed=False),
        "stock_bare": lambda: replay(stock, d_stock, timed=True),
        "passive_bare": passive,
        "replay_copy": lambda: replay(model, d_trim, timed=False, call_step=False),
    }
    times: dict[str, list[float]] = {k: [] for k in paths_}
    for _ in range(repeats):
        for k, f in paths_.items():
            times[k].append(f())
    med = {k: statistics.median(v) for k, v in times.items()}

    def paired(a: str, b: str) -> float:  # median over rounds of a / b within the round
        return statistics.median(x / y for x, y in zip(times[a], times[b], strict=True))

    # the controller's cost, per round (bare and full of the same round), then the median
    controller = statistics.median(f - b for f, b in zip(times["full"], times["bare"],
                                                          strict=True))
    rss0 = _rss_mb()
    if memory_check_s > 0:
        sim.run(memory_check_s)
    rss1 = _rss_mb()
    return {
        "timestep_s": dt,
        "params": params,
        "contact": contact,
        "conditions": sim.conditions.names,
        "bare_us_per_step": med["bare"],
        "full_us_per_step": med["full"],
        "controller_us_per_step": controller,
        "stock_bare_us_per_step": med["stock_bare"],
        "passive_bare_us_per_step": med["passive_bare"],
        "replay_copy_us_per_step": med["replay_copy"],
        "full_over_bare": paired("full", "bare"),
        "full_over_stock_bare": paired("full", "stock_bare"),
        "bare_over_stock_bare": paired("bare", "stock_bare"),
        "full_over_passive_bare": paired("full", "passive_bare"),
        "realtime_factor": dt / (med["full"] * 1e-6),
        "bare_realtime_factor": dt / (med["bare"] * 1e-6),
        "replay_reproduces_walk": reproduced["trimmed"],
        "stock_replay_reproduces_walk": reproduced["stock"],
        "walking": walking_statistics(model, start, applied),
        "passive": _passive_statistics(sim, stock, n, chunk),
        "full_steps_per_run": int(n),
        "full_run_walked": bool(n == int(round(duration / dt))),
        "repeats": repeats,
        "simulated_s_per_repeat": duration,
        "rss_mb_before_long_run": rss0,
        "rss_mb_after_long_run": rss1,
        "long_run_s": memory_check_s,
        "fastest_us": {k: min(v) for k, v in times.items()},
        "fastest_realtime_factor": dt / (min(times["full"]) * 1e-6),
        "all_us": times,
        "numpy": np.__version__,
        "mujoco": mujoco.__version__,
    }


def _passive_statistics(sim: Simulation, m: mujoco.MjModel, n: int, chunk: int) -> dict:
    """:func:`step_statistics` of the passive biped restarted every ``chunk`` steps."""

    def restarted(k: int, d: mujoco.MjData) -> None:
        if k % chunk == 0:
            initial_state(sim.biped, d)

    return step_statistics(m, n, restarted)


def format_table(r: dict) -> str:
    w, p = r["walking"], r["passive"]
    lines = [
        f"timestep {r['timestep_s'] * 1e3:g} ms, params {r['params']}, {r['repeats']} repeats of "
        f"{r['simulated_s_per_repeat']:g} s simulated (median, all paths alternated)",
        f"  full step (muscles+reflexes+delays+mj_step) {r['full_us_per_step']:7.2f} us/step  "
        f"{r['realtime_factor']:6.1f}x real time",
        f"  bare mj_step, walking states             {r['bare_us_per_step']:7.2f} us/step  "
        f"{r['bare_realtime_factor']:6.1f}x real time",
        f"  controller (full - bare)                 {r['controller_us_per_step']:7.2f} us/step",
        f"  stock model's bare mj_step, same states  {r['stock_bare_us_per_step']:7.2f} us/step",
        f"  passive biped, stock model (old figure)  {r['passive_bare_us_per_step']:7.2f} us/step",
        f"  replay copies alone                      {r['replay_copy_us_per_step']:7.2f} us/step",
        f"  full / bare {r['full_over_bare']:.3f}   full / stock bare "
        f"{r['full_over_stock_bare']:.3f}   bare / stock bare {r['bare_over_stock_bare']:.3f}"
        "   (medians of the ratios within a round)",
        f"  fastest round: full {r['fastest_us']['full']:.2f} us/step "
        f"({r['fastest_realtime_factor']:.1f}x real time), bare {r['fastest_us']['bare']:.2f}, "
        f"stock bare {r['fastest_us']['stock_bare']:.2f}",
        f"  walking: {w['mean_contacts']:.2f} contacts, {w['mean_solver_iterations']:.2f} solver "
        f"iterations per step, {100 * w['steps_without_contact']:.0f} % without contact; "
        f"passive: {p['mean_contacts']:.2f}, {p['mean_solver_iterations']:.2f}, "
        f"{100 * p['steps_without_contact']:.0f} %",
        f"  memory (RSS) before/after {r['long_run_s']:g} s without recording: "
        f"{r['rss_mb_before_long_run']:.1f} / {r['rss_mb_after_long_run']:.1f} MB",
    ]
    if not (r["replay_reproduces_walk"] and r["stock_replay_reproduces_walk"]):
        lines.append("  WARNING: a replay did not reproduce the walk bit for bit")
    if not r["full_run_walked"]:
        lines.append("  WARNING: the walk fell before the end; timings cover fewer steps")
    return "\n".join(lines)
