"""Hill-type muscle-tendon units of Geyer & Herr (2010): parameters, geometry and element laws.

This module is the one place where the muscle physics is written. Every law is a small compiled
(numba) function with its equation, units and sign convention in the docstring, and is shared by
the fast simulation kernel, the Gymnasium environment and the tests.

Conventions
-----------
* Muscles per leg, in this order: SOL, TA, GAS, VAS, HAM, GLU, HFL (index ``m`` = 0..6).
  Both legs together: index ``leg * 7 + m`` with leg 0 = right (``_r``), 1 = left (``_l``).
* The ``rf_bfsh`` muscle set (MUSCLE_SETS) adds rectus femoris (RF, m = 7) and biceps femoris
  short head (BFSH, m = 8) to each leg. They come after all fourteen, so that every index of
  the GH10 set keeps its meaning: index ``14 + 2 * leg + (m - 7)`` (:func:`muscle_index`), the
  order SOL_r .. HFL_r, SOL_l .. HFL_l, RF_r, BFSH_r, RF_l, BFSH_l. Every per-muscle array
  (``mus``, muscle states, stimulations, conditions) has 14 or 18 columns in that order.
* Geyer's internal joint angles (rad): ankle 90 deg standing, increasing with plantarflexion;
  knee 180 deg straight, increasing with extension; hip 180 deg with the thigh along the trunk,
  increasing with extension. Joint order in arrays: ankle, knee, hip.
* Torques are positive when they increase the Geyer angle (ankle plantarflexion, knee and hip
  extension).
* CE velocity is positive when the fibre lengthens. Forces in N, lengths in m, velocities in m/s.
"""

from __future__ import annotations

import math

import numpy as np

from geyer_env.compiled import step_jit

MUSCLES: tuple[str, ...] = ("SOL", "TA", "GAS", "VAS", "HAM", "GLU", "HFL")
#: Muscles of the ``rf_bfsh`` set beyond GH10's, per leg, in their order.
EXTRA_MUSCLES: tuple[str, ...] = ("RF", "BFSH")
#: Muscle sets a parameter file selects (``[options] muscle_set``): the per-leg muscles.
MUSCLE_SETS: dict[str, tuple[str, ...]] = {"gh2010": MUSCLES, "rf_bfsh": MUSCLES + EXTRA_MUSCLES}
LEGS: tuple[str, ...] = ("r", "l")
N_PER_LEG = 7
N_MUSCLES = 14
#: Both legs' muscles in the largest set (every index a condition may name).
N_MUSCLES_MAX = 2 * len(MUSCLE_SETS["rf_bfsh"])
JOINTS: tuple[str, ...] = ("ankle", "knee", "hip")

# Index constants (usable inside numba kernels as compile-time constants).
SOL, TA, GAS, VAS, HAM, GLU, HFL, RF, BFSH = range(9)
ANKLE, KNEE, HIP = range(3)

# ---------------------------------------------------------------------------------------------
# Muscle mechanics parameters: rows of the (N_MUSCLE_PARAMS, 14) array ``mus``.
# ---------------------------------------------------------------------------------------------
#: ``P_W`` is the width of the active force-length curve, ``P_W_PE`` the strain (in l_opt) at
#: which the parallel element reaches F_max; GH10 uses the same w for both (so does the default),
#: and an aged muscle's stiffer PE (Thelen 2003) scales only ``P_W_PE``.
(P_FMAX, P_VMAX, P_LOPT, P_LSLACK, P_EPS_REF, P_W, P_LNC, P_N, P_K, P_TAU_ACT,
 P_TAU_DEACT, P_W_PE) = range(12)
N_MUSCLE_PARAMS = 12
MUSCLE_PARAM_NAMES: tuple[str, ...] = (
    "F_max", "v_max", "l_opt", "l_slack", "eps_ref", "w", "ln_c", "N", "K", "tau_act", "tau_deact",
    "w_PE",
)

#: Per-muscle values of GH10 (Geyer's NMS_Model_MechInit): F_max [N], v_max [l_opt/s],
#: l_opt [m], l_slack [m].
GH10_MUSCLES: dict[str, tuple[float, float, float, float]] = {
    "SOL": (4000.0, 6.0, 0.04, 0.26),
    "TA": (800.0, 12.0, 0.06, 0.24),
    "GAS": (1500.0, 12.0, 0.05, 0.40),
    "VAS": (6000.0, 12.0, 0.08, 0.23),
    "HAM": (3000.0, 12.0, 0.10, 0.31),
    "GLU": (1500.0, 12.0, 0.11, 0.13),
    "HFL": (2000.0, 12.0, 0.11, 0.10),
}
#: Per-muscle values of the two muscles GH10 does not have, in GH10's formulation (the same
#: Hill-type laws and shared constants below): F_max [N], v_max [l_opt/s], l_opt [m],
#: l_slack [m] of Song & Geyer 2015 (J Physiol 593:3493, their model's muscle table, read from a
#: Python port of that model, code-search index id 6016036009: RF 1200 N, 12 l_opt/s, 0.08 m,
#: 0.35 m; BFSH 350 N, 12 l_opt/s, 0.12 m, 0.10 m). Cross-check, SCONE's H0918 (OpenSim-style
#: point paths, scenarios/Examples/data/H0918.hfd): rect_fem 1169 N, l_opt 0.114 m, l_slack
#: 0.305 m; bifemsh 804 N, 0.173 m, 0.071 m (its other muscles differ from GH10's too: vasti
#: 4530 N against 6000 N), so Song's values, written for GH10's muscle model, are used.
EXTRA_MUSCLE_PARAMS: dict[str, tuple[float, float, float, float]] = {
    "RF": (1200.0, 12.0, 0.08, 0.35),
    "BFSH": (350.0, 12.0, 0.12, 0.10),
}
#: Shared values: tendon reference strain, CE width w (l_opt), residual force c at +-w,
#: eccentric enhancement N (F_max), force-velocity curvature K, activation time constant [s].
EPS_REF = 0.04
WIDTH = 0.56
C_RESIDUAL = 0.05
N_ECC = 1.5
K_CURV = 5.0
TAU_ACTIVATION = 0.01
A_MIN = 0.01  # pre-activation and lower stimulation bound

# ---------------------------------------------------------------------------------------------
# Geometry: (7 muscles, 3 joints, 7) table: kind, r0 [m], phi_max [rad], phi_ref [rad], rho, s,
# and sin(phi_ref - phi_max) (a constant of the cosine arm's length change, kept with the
# angles it comes from so that no step recomputes it; see set_geometry).
# kind 0 = does not span the joint, 1 = cosine (variable) moment arm, 2 = constant arm.
# ---------------------------------------------------------------------------------------------
G_KIND, G_R0, G_PHIMAX, G_PHIREF, G_RHO, G_SIGN, G_SIN_REF = range(7)
_D = math.pi / 180.0


def set_geometry(g: np.ndarray, m: int, j: int, kind: int, r0: float, phi_max: float,
                 phi_ref: float, rho: float, s: float) -> None:
    """Write the path of muscle ``m`` over joint ``j`` into the table ``g`` (angles in rad)."""
    g[m, j] = (kind, r0, phi_max, phi_ref, rho, s, math.sin(phi_ref - phi_max))


def _geometry_table(n_per_leg: int = N_PER_LEG) -> np.ndarray:
    g = np.zeros((n_per_leg, 3, 7))

    def put(m: int, j: int, kind: int, r0: float, phimax_deg: float, phiref_deg: float,
            rho: float, s: float) -> None:
        set_geometry(g, m, j, kind, r0, phimax_deg * _D, phiref_deg * _D, rho, s)

    put(SOL, ANKLE, 1, 0.05, 110.0, 80.0, 0.5, -1.0)
    put(TA, ANKLE, 1, 0.04, 80.0, 110.0, 0.7, +1.0)
    put(GAS, ANKLE, 1, 0.05, 110.0, 80.0, 0.7, -1.0)
    put(GAS, KNEE, 1, 0.05, 140.0, 165.0, 0.7, +1.0)
    put(VAS, KNEE, 1, 0.06, 165.0, 125.0, 0.7, -1.0)
    put(HAM, KNEE, 1, 0.05, 180.0, 180.0, 0.7, +1.0)
    put(HAM, HIP, 2, 0.08, 0.0, 155.0, 0.7, -1.0)
    put(GLU, HIP, 2, 0.10, 0.0, 150.0, 0.5, -1.0)
    put(HFL, HIP, 2, 0.10, 0.0, 180.0, 0.5, +1.0)
    if n_per_leg > RF:
        # Song & Geyer 2015's paths (same source as EXTRA_MUSCLE_PARAMS). RF: hip flexor with a
        # constant 8 cm arm (phi_ref 170 deg, rho 0.3) and knee extensor with VAS's cosine arm
        # of GH10 (r0 6 cm, phi_max 165 deg, phi_ref 125 deg; Song's r_min 4 cm at 45 deg, a
        # variable-arm refinement GH10's cosine law does not have, is not used) and rho 0.5.
        # BFSH: knee flexor only, constant 4 cm arm, phi_ref 160 deg, rho 0.7.
        put(RF, HIP, 2, 0.08, 0.0, 170.0, 0.3, +1.0)
        put(RF, KNEE, 1, 0.06, 165.0, 125.0, 0.5, -1.0)
        put(BFSH, KNEE, 2, 0.04, 0.0, 160.0, 0.7, +1.0)
    return g


GEOMETRY: np.ndarray = _geometry_table()


def _l_mtu_ref(names: tuple[str, ...]) -> np.ndarray:
    table = GH10_MUSCLES | EXTRA_MUSCLE_PARAMS
    return np.array([table[n][2] + table[n][3] for n in names])


#: Nominal MTU length at the reference posture, l_opt + l_slack of GH10 [m], per muscle of a leg.
#: Kept apart from the (possibly modified) l_opt and l_slack so that a contracture changes the
#: fibre and tendon, not the skeleton's path length.
L_MTU_REF: np.ndarray = _l_mtu_ref(MUSCLES)


def muscle_set_names(muscle_set: str = "gh2010") -> tuple[str, ...]:
    """The per-leg muscles of a set (MUSCLE_SETS); ValueError for an unknown set."""
    if muscle_set not in MUSCLE_SETS:
        raise ValueError(f"muscle_set = {muscle_set!r} is not one of: {', '.join(MUSCLE_SETS)}")
    return MUSCLE_SETS[muscle_set]


def geometry_table(muscle_set: str = "gh2010") -> np.ndarray:
    """(muscles per leg, 3 joints, 7) path table of a muscle set (a fresh copy)."""
    return _geometry_table(len(muscle_set_names(muscle_set)))


def l_mtu_ref(muscle_set: str = "gh2010") -> np.ndarray:
    """Nominal MTU lengths (l_opt + l_slack) [m] of one leg's muscles of a set."""
    return _l_mtu_ref(muscle_set_names(muscle_set))


@step_jit
def muscle_index(leg: int, m: int) -> int:
    """Index in the both-legs arrays of muscle ``m`` (0..8) of leg ``leg`` (0 = right)."""
    if m < N_PER_LEG:
        return N_PER_LEG * leg + m
    return N_MUSCLES + 2 * leg + (m - N_PER_LEG)


@step_jit
def slot(base: int, extra_base: int, i: int) -> int:
    """Position of muscle ``i``'s entry in a flat vector whose GH10 muscles take
    ``base .. base + 13`` and whose RF/BFSH entries take ``extra_base .. extra_base + 3``."""
    if i < N_MUSCLES:
        return base + i
    return extra_base + (i - N_MUSCLES)


def name_of(i: int) -> tuple[str, str]:
    """(muscle, leg) of both-legs index ``i``, e.g. ("RF", "l") for 16."""
    if i < N_MUSCLES:
        return MUSCLES[i % N_PER_LEG], LEGS[i // N_PER_LEG]
    k = i - N_MUSCLES
    return EXTRA_MUSCLES[k % len(EXTRA_MUSCLES)], LEGS[k // len(EXTRA_MUSCLES)]


def index_of(muscle: str, leg: int) -> int:
    """Both-legs index of ``muscle`` (any set's name) on leg ``leg``."""
    return muscle_index(leg, (MUSCLES + EXTRA_MUSCLES).index(muscle))


def default_muscle_params(muscle_set: str = "gh2010") -> np.ndarray:
    """Muscle parameters for both legs as a (N_MUSCLE_PARAMS, 14 or 18) float array: GH10's,
    and Song & Geyer 2015's for RF and BFSH (EXTRA_MUSCLE_PARAMS)."""
    names = muscle_set_names(muscle_set)
    table = GH10_MUSCLES | EXTRA_MUSCLE_PARAMS
    mus = np.zeros((N_MUSCLE_PARAMS, 2 * len(names)))
    for leg in range(2):
        for m, name in enumerate(names):
            f_max, v_max, l_opt, l_slack = table[name]
            i = muscle_index(leg, m)
            mus[:, i] = (f_max, v_max, l_opt, l_slack, EPS_REF, WIDTH, math.log(C_RESIDUAL),
                         N_ECC, K_CURV, TAU_ACTIVATION, TAU_ACTIVATION, WIDTH)
    return mus


def muscle_labels(n_muscles: int = N_MUSCLES) -> list[str]:
    """Names such as ``SOL_r`` in the order of the 14 (or 18: RF_r, BFSH_r, RF_l, BFSH_l
    after the fourteen) both-legs arrays."""
    return ["_".join(name_of(i)) for i in range(n_muscles)]


# ---------------------------------------------------------------------------------------------
# Element laws (normalised: lengths in l_opt, forces in F_max).
# ---------------------------------------------------------------------------------------------
@step_jit
def tendon_force(l_se: float, l_slack: float, eps_ref: float) -> float:
    """Series elasticity f_SE = (eps / eps_ref)^2 for strain eps = (l_SE - l_slack)/l_slack > 0.

    Returns the tendon force in units of F_max (0 when slack).
    """
    eps = (l_se - l_slack) / l_slack
    if eps <= 0.0:
        return 0.0
    x = eps / eps_ref
    return x * x


@step_jit
def ce_force_length(l_ce_norm: float, w: float, ln_c: float) -> float:
    """Active force-length f_L = exp(ln(c) * |(l - 1)/w|^3), l = l_CE / l_opt; f_L(1) = 1."""
    x = abs((l_ce_norm - 1.0) / w)
    return math.exp(ln_c * x * x * x)


@step_jit
def parallel_force(l_ce_norm: float, w: float) -> float:
    """Parallel elasticity f_PE = ((l - 1)/w)^2 for l = l_CE/l_opt > 1, else 0 (units F_max).

    ``w`` is the PE width (``mus[P_W_PE]``): the strain at which f_PE = 1.
    """
    if l_ce_norm <= 1.0:
        return 0.0
    x = (l_ce_norm - 1.0) / w
    return x * x


@step_jit
def buffer_force(l_ce_norm: float, w: float) -> float:
    """Buffer elasticity f_BE = ((l - (1 - w))/(w/2))^2 for l < 1 - w, else 0 (units F_max).

    Keeps the CE from collapsing when the tendon is slack.
    """
    if l_ce_norm >= 1.0 - w:
        return 0.0
    x = (l_ce_norm - (1.0 - w)) / (0.5 * w)
    return x * x


@step_jit
def force_velocity(u: float, n_ecc: float, k: float) -> float:
    """Force-velocity factor f_v(u), u = v_CE / (v_max * l_opt), lengthening positive.

    Concentric (u < 0): (1 + u)/(1 - K u), so f_v(-1) = 0. Eccentric (u >= 0):
    N + (N - 1)(u - 1)/(7.56 K u + 1), so f_v(0) = 1 and f_v -> N + (N-1)/(7.56 K).
    """
    if u < 0.0:
        return (1.0 + u) / (1.0 - k * u)
    return n_ecc + (n_ecc - 1.0) * (u - 1.0) / (7.56 * k * u + 1.0)


@step_jit
def force_velocity_inverse(f_v: float, n_ecc: float, k: float) -> float:
    """Normalised CE velocity u = v_CE/(v_max l_opt) that produces the factor f_v.

    Concentric f_v <= 1: (f_v - 1)/(1 + K f_v). Eccentric 1 < f_v <= N:
    (f_v - 1)/((N - 1) - 7.56 K (f_v - N)). Beyond N the CE is nearly rigid:
    u = 1 + 0.01 (f_v - N). Continuous at f_v = 1 (u = 0) and f_v = N (u = 1).
    """
    if f_v <= 1.0:
        return (f_v - 1.0) / (1.0 + k * f_v)
    if f_v <= n_ecc:
        return (f_v - 1.0) / ((n_ecc - 1.0) - 7.56 * k * (f_v - n_ecc))
    return 1.0 + 0.01 * (f_v - n_ecc)


@step_jit
def ce_velocity(activation: float, l_ce: float, l_mtu: float, mus: np.ndarray, i: int):
    """Instantaneous CE velocity and MTU force of muscle ``i``.

    Force balance of Geyer's lineage: f_v = (f_SE + f_BE)/(A f_L + f_PE) with the parallel
    element inside the force-velocity scaling, then v_CE from the inverse force-velocity law.

    Returns (v_CE [m/s], F_MTU [N]).
    """
    l_opt = mus[P_LOPT, i]
    w = mus[P_W, i]
    l_norm = l_ce / l_opt
    f_se = tendon_force(l_mtu - l_ce, mus[P_LSLACK, i], mus[P_EPS_REF, i])
    f_l = ce_force_length(l_norm, w, mus[P_LNC, i])
    denom = activation * f_l + parallel_force(l_norm, mus[P_W_PE, i])
    if denom < 1e-6:
        denom = 1e-6
    f_v = (f_se + buffer_force(l_norm, w)) / denom
    u = force_velocity_inverse(f_v, mus[P_N, i], mus[P_K, i])
    return u * mus[P_VMAX, i] * l_opt, f_se * mus[P_FMAX, i]


@step_jit
def mtu_geometry(phi: np.ndarray, geometry: np.ndarray, l_mtu_ref: np.ndarray,
                 l_mtu: np.ndarray, moment: np.ndarray) -> None:
    """MTU lengths and joint moment arms of one leg's muscles (7, or 9 with RF and BFSH: the
    rows of ``geometry``).

    ``phi``: Geyer angles (ankle, knee, hip) [rad]. Writes ``l_mtu[m]`` [m] and
    ``moment[m, j]`` [m] such that the torque of muscle m on joint j is moment[m, j] * F_MTU
    (positive = increases the Geyer angle).

    Cosine arm: r = r0 cos(phi - phi_max), Delta = r0 (sin(phi - phi_max) - sin(phi_ref - phi_max))
    (the last sine from the table's G_SIN_REF).
    Constant arm: r = r0, Delta = r0 (phi - phi_ref). l_MTU = l_ref + sum_j s rho Delta and the
    torque is -s r F: rho scales only the length change, not the arm (as in Geyer's model).
    """
    for m in range(geometry.shape[0]):
        length = l_mtu_ref[m]
        for j in range(3):
            kind = geometry[m, j, G_KIND]
            if kind == 0.0:
                moment[m, j] = 0.0
                continue
            r0 = geometry[m, j, G_R0]
            s = geometry[m, j, G_SIGN]
            rho = geometry[m, j, G_RHO]
            phi_ref = geometry[m, j, G_PHIREF]
            if kind == 1.0:
                phi_max = geometry[m, j, G_PHIMAX]
                r = r0 * math.cos(phi[j] - phi_max)
                delta = r0 * (math.sin(phi[j] - phi_max) - geometry[m, j, G_SIN_REF])
            else:
                r = r0
                delta = r0 * (phi[j] - phi_ref)
            length += s * rho * delta
            moment[m, j] = -s * r
        l_mtu[m] = length
