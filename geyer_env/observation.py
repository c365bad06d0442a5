"""Layout of the observation vector: what a reflex controller senses, in one flat float array.

The same vector is the Gymnasium observation and the input of the reflex controller inside the
fast simulation kernel, so both paths see bit-identical sensor values.

=========  ==========  ==========================================================  ========
slice      size        meaning                                                     unit
=========  ==========  ==========================================================  ========
F          14          F_MTU / F_max per muscle (Golgi tendon organ)               1
L          14          l_CE / l_opt per muscle (spindle length)                    1
V          14          v_CE / l_opt per muscle, lengthening positive               1/s
PHI        6           Geyer joint angles ankle, knee, hip (right, then left)      rad
DPHI       6           their rates                                                 rad/s
THETA      1           trunk pitch from vertical, forward lean positive            rad
DTHETA     1           trunk pitch rate                                            rad/s
LOAD       2           vertical ground reaction force per foot (right, left)       BW
GRF        2           magnitude of the ground reaction force per foot             BW
ANKLE_X    2           ankle position ahead of the hip (right, left)               m
=========  ==========  ==========================================================  ========

Muscle order: SOL, TA, GAS, VAS, HAM, GLU, HFL of the right leg, then of the left leg.

With the ``rf_bfsh`` muscle set the vector has 12 more entries after these 62, so that every
entry above keeps its place: F, L, V of RF_r, BFSH_r, RF_l, BFSH_l (F_X, L_X, V_X, 4 each;
74 in all, :func:`size`).
The ground forces are those of the previous time step (the contact solve of step k is known only
after step k); see docs/model.md on sensor timing.
"""

from __future__ import annotations

F = 0
L = 14
V = 28
PHI = 42
DPHI = 48
THETA = 54
DTHETA = 55
LOAD = 56
GRF = 58
ANKLE_X = 60
SIZE = 62
# RF and BFSH of the rf_bfsh muscle set (geyer_env.muscles.slot gives a muscle's entry)
F_X = 62
L_X = 66
V_X = 70
SIZE_RF_BFSH = 74


def size(n_muscles: int = 14) -> int:
    """Length of the observation vector of a model with ``n_muscles`` muscles (14 or 18)."""
    return SIZE if n_muscles == 14 else SIZE_RF_BFSH


def names(n_muscles: int = 14) -> list[str]:
    """One label per observation entry, e.g. ``F_SOL_r`` or ``phi_knee_l``."""
    from geyer_env.muscles import JOINTS, LEGS, muscle_labels

    labels = muscle_labels(n_muscles)
    out: list[str] = []
    for prefix in ("F", "L", "V"):
        out += [f"{prefix}_{m}" for m in labels[:14]]
    for prefix in ("phi", "dphi"):
        out += [f"{prefix}_{j}_{leg}" for leg in LEGS for j in JOINTS]
    out += ["theta", "dtheta"]
    out += [f"load_{leg}" for leg in LEGS]
    out += [f"grf_{leg}" for leg in LEGS]
    out += [f"ankle_x_{leg}" for leg in LEGS]
    for prefix in ("F", "L", "V"):
        out += [f"{prefix}_{m}" for m in labels[14:]]
    assert len(out) == size(n_muscles)
    return out
