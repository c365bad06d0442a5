"""MuJoCo's pipeline as this model uses it: no stage it has nothing for, no profiling timers.

Two costs of a stock ``mj_step`` buy nothing for this model (measured in ``geyer-gait bench``):

* **Stages without elements.** ``assets/biped.xml`` disables, through ``<option><flag>``,
  island discovery (a planar biped is one island), the collision midphase (the four
  foot-floor contacts are explicit ``<pair>``s and no geom collides by contype/conaffinity),
  equality constraints, friction loss, joint limits (the soft limits are generalized forces
  computed by the kernel), springs, dampers and actuators (muscles are generalized forces
  too). A disabled stage would silently ignore an element added to the MJCF later, so
  :func:`check_model` refuses every such combination when the model is loaded.
* **Stage timers.** The ``mujoco`` Python package installs a timer callback (the C global
  ``mjcb_time``) at import; every stage of every step then reads a clock for
  ``MjData.timer``. ``mujoco.set_mjcb_time(None)`` does not reach that default callback
  (``get_mjcb_time()`` already answers ``None``), so :func:`no_stage_timers` clears the
  library's symbol itself, for as long as this model is stepped, and puts it back after.

Neither changes a floating-point result: the shipped gaits are bit for bit what they were
(``tests/test_pipeline.py``).
"""

from __future__ import annotations

import ctypes
import os
import threading

import mujoco
import numpy as np

from geyer_env.errors import ConfigError

LIBMUJOCO = ctypes.CDLL(os.path.join(os.path.dirname(mujoco.__file__),
                                     f"libmujoco.so.{mujoco.__version__}"))

_D = mujoco.mjtDisableBit
#: The stages ``assets/biped.xml`` disables, by its ``<flag>`` attribute name.
DISABLED_STAGES = {
    "island": _D.mjDSBL_ISLAND,
    "midphase": _D.mjDSBL_MIDPHASE,
    "equality": _D.mjDSBL_EQUALITY,
    "frictionloss": _D.mjDSBL_FRICTIONLOSS,
    "limit": _D.mjDSBL_LIMIT,
    "spring": _D.mjDSBL_SPRING,
    "damper": _D.mjDSBL_DAMPER,
    "actuation": _D.mjDSBL_ACTUATION,
}


def disabled(m: mujoco.MjModel, flag: str) -> bool:
    """True if the stage named ``flag`` (a key of DISABLED_STAGES, or ``"contact"``) is off."""
    bit = DISABLED_STAGES.get(flag, getattr(_D, f"mjDSBL_{flag.upper()}", None))
    if bit is None:
        raise ConfigError(f"pipeline stage {flag!r} is not one of: contact, "
                          + ", ".join(DISABLED_STAGES))
    return bool(m.opt.disableflags & int(bit))


def enable(m: mujoco.MjModel, *flags: str) -> None:
    """Switch the named disabled stages back on, e.g. before giving joints springs at run time
    (a test rig does); ``check_model`` then accepts those elements."""
    for flag in flags:
        if flag not in DISABLED_STAGES:
            raise ConfigError(f"pipeline stage {flag!r} is not one of: "
                              + ", ".join(DISABLED_STAGES))
        m.opt.disableflags &= ~int(DISABLED_STAGES[flag])


def swallowed(m: mujoco.MjModel) -> list[str]:
    """What in ``m`` a disabled stage would ignore, one description per element kind."""
    found: list[str] = []

    def names(kind: mujoco.mjtObj, ids: np.ndarray) -> str:
        return ", ".join(mujoco.mj_id2name(m, kind, int(i)) or f"#{int(i)}" for i in ids)

    colliding = np.flatnonzero((m.geom_contype != 0) | (m.geom_conaffinity != 0))
    if colliding.size:
        found.append(f"geom contype/conaffinity: geoms {names(mujoco.mjtObj.mjOBJ_GEOM, colliding)}"
                     " would collide outside the explicit <pair>s (declare a <pair> instead)")
    if disabled(m, "equality") and m.neq:
        found.append(f"equality: {m.neq} <equality> constraint(s) (flag equality is disabled)")
    if disabled(m, "frictionloss") and (np.any(m.dof_frictionloss)
                                        or np.any(m.tendon_frictionloss)):
        found.append("frictionloss: joint or tendon frictionloss (flag frictionloss is disabled)")
    if disabled(m, "limit") and (np.any(m.jnt_limited) or np.any(m.tendon_limited)):
        jl = np.flatnonzero(m.jnt_limited)
        found.append(f"limit: limited joints {names(mujoco.mjtObj.mjOBJ_JOINT, jl)} or tendons "
                     "(flag limit is disabled; the soft limits live in geyer_env.joint_limits)")
    if disabled(m, "spring") and (np.any(m.jnt_stiffness) or np.any(m.tendon_stiffness)):
        found.append("spring: joint or tendon stiffness (flag spring is disabled)")
    if disabled(m, "damper") and (np.any(m.dof_damping) or np.any(m.tendon_damping)):
        found.append("damper: joint or tendon damping (flag damper is disabled)")
    if disabled(m, "actuation") and m.nu:
        found.append(f"actuation: {m.nu} actuator(s) (flag actuation is disabled)")
    return found


def check_model(m: mujoco.MjModel, source: str = "assets/biped.xml") -> None:
    """Refuse a model in which a disabled pipeline stage would silently drop an element."""
    found = swallowed(m)
    if found:
        raise ConfigError(f"{source}: {found[0]}; allowed: none, or enable the stage in "
                          "<option><flag>" + (f" (and {len(found) - 1} more)" if len(found) > 1
                                               else ""))


# ---- stage timers ------------------------------------------------------------------------------
_TIMER = ctypes.c_void_p.in_dll(LIBMUJOCO, "mjcb_time")
#: The ``mjcb_time`` pointer as a one-element int64 array (an alias, not a copy): the bench
#: sets it per path (the stock model's replay runs with the timers, as MuJoCo does by default).
TIMER_CELL = np.frombuffer((ctypes.c_int64 * 1).from_address(ctypes.addressof(_TIMER)),
                           dtype=np.int64)


class _NoStageTimers:
    """Context manager behind :data:`no_stage_timers` (a class: it is entered every env step)."""

    def __init__(self) -> None:
        self._lock = threading.Lock()
        self._users = 0
        self._saved: int | None = None

    def __call__(self) -> _NoStageTimers:
        return self

    def __enter__(self) -> None:
        with self._lock:
            if self._users == 0:
                self._saved = _TIMER.value
                _TIMER.value = None
            self._users += 1

    def __exit__(self, *exc: object) -> None:
        with self._lock:
            self._users -= 1
            if self._users == 0:
                _TIMER.value = self._saved


#: ``with no_stage_timers():`` steps without MuJoCo's stage timers; the callback that was
#: installed comes back after. Re-entrant and thread-safe (counted): the first user clears the
#: library's ``mjcb_time``, the last one restores it; ``MjData.timer`` is not updated inside.
no_stage_timers = _NoStageTimers()


def stage_timer_installed() -> bool:
    """True while MuJoCo's ``mjcb_time`` callback is set (outside :data:`no_stage_timers`)."""
    return _TIMER.value is not None
