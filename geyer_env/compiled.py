"""How the per-step code is compiled: numba, cached on disk, without reference counting.

Every function on the per-step path (the muscle, contact, limit and reflex laws, the conditions,
the fitness terms and the kernel around MuJoCo) works in arrays it is handed and allocates
nothing. numba's runtime (NRT) would still count references to every array argument and view:
an atomic increment and decrement each, out of line. Measured on the walking step (callgrind,
young-1.3-thesis): 2.1k of the compiled code's 9.9k instructions per step, and in a wall-clock
profile about half of the compiled code's time (atomic operations are slow on this VM). ``step_jit``
compiles without the runtime (numba's ``_nrt=False``, the flag of its no-runtime mode), which
changes no floating-point result; a step function that allocates is refused when it is
compiled ("NRT required but not enabled"), so allocate in Python and pass the array in.
"""

from __future__ import annotations

from numba import njit

#: Decorator of every per-step function (see the module docstring).
step_jit = njit(cache=True, _nrt=False)
