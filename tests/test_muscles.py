"""Hill-type MTU laws and muscle-skeleton geometry (spec 3.3, 4.1-4.5) of geyer_env.muscles."""

from __future__ import annotations

import math

import numpy as np
import pytest

from geyer_env import muscles as mu
from geyer_env.muscles import (
    A_MIN,
    ANKLE,
    GAS,
    GEOMETRY,
    GLU,
    HAM,
    HFL,
    HIP,
    KNEE,
    L_MTU_REF,
    MUSCLES,
    P_EPS_REF,
    P_FMAX,
    P_K,
    P_LNC,
    P_LOPT,
    P_LSLACK,
    P_N,
    P_VMAX,
    P_W,
    SOL,
    TA,
    VAS,
    ce_velocity,
    default_muscle_params,
    force_velocity,
    force_velocity_inverse,
    mtu_geometry,
)

MUS = default_muscle_params()
N_ECC = float(MUS[P_N, 0])
K = float(MUS[P_K, 0])
W = float(MUS[P_W, 0])
LN_C = float(MUS[P_LNC, 0])
DT = 1e-4  # explicit Euler step of the CE length [s]

# Spec 3.1 / 3.2 values, written out so a changed table is caught.
SPEC_MUSCLES = {
    "SOL": (4000.0, 6.0, 0.04, 0.26),
    "TA": (800.0, 12.0, 0.06, 0.24),
    "GAS": (1500.0, 12.0, 0.05, 0.40),
    "VAS": (6000.0, 12.0, 0.08, 0.23),
    "HAM": (3000.0, 12.0, 0.10, 0.31),
    "GLU": (1500.0, 12.0, 0.11, 0.13),
    "HFL": (2000.0, 12.0, 0.11, 0.10),
}


def geometry_at(phi_deg: tuple[float, float, float]) -> tuple[np.ndarray, np.ndarray]:
    """(l_MTU (7,), moment (7, 3)) of one leg at Geyer angles (ankle, knee, hip) in degrees."""
    l_mtu = np.zeros(7)
    moment = np.zeros((7, 3))
    mtu_geometry(np.radians(np.array(phi_deg, dtype=float)), GEOMETRY, L_MTU_REF, l_mtu, moment)
    return l_mtu, moment


def integrate(activation: float, l_ce: float, l_mtu: float, i: int, duration: float
              ) -> tuple[float, np.ndarray, np.ndarray]:
    """Explicit Euler on l_CE at fixed l_MTU; returns (final l_CE, v_CE(t), F_MTU(t))."""
    n = int(round(duration / DT))
    v_hist = np.empty(n)
    f_hist = np.empty(n)
    for k in range(n):
        v, f = ce_velocity(activation, l_ce, l_mtu, MUS, i)
        v_hist[k] = v
        f_hist[k] = f
        l_ce += DT * v
    return l_ce, v_hist, f_hist


# ---------------------------------------------------------------------------------------------
# Parameters
# ---------------------------------------------------------------------------------------------
def test_default_muscle_params_match_spec_tables_for_both_legs():
    assert MUS.shape == (mu.N_MUSCLE_PARAMS, 14)
    for leg in range(2):
        for m, name in enumerate(MUSCLES):
            i = 7 * leg + m
            f_max, v_max, l_opt, l_slack = SPEC_MUSCLES[name]
            assert MUS[P_FMAX, i] == f_max
            assert MUS[P_VMAX, i] == v_max
            assert MUS[P_LOPT, i] == l_opt
            assert MUS[P_LSLACK, i] == l_slack
            assert MUS[P_EPS_REF, i] == 0.04
            assert MUS[P_W, i] == 0.56
            assert MUS[P_LNC, i] == pytest.approx(math.log(0.05), abs=1e-12)
            assert MUS[P_N, i] == 1.5
            assert MUS[P_K, i] == 5.0
            assert MUS[mu.P_TAU_ACT, i] == 0.01
            assert MUS[mu.P_TAU_DEACT, i] == 0.01
    assert A_MIN == 0.01
    np.testing.assert_allclose(L_MTU_REF, [v[2] + v[3] for v in SPEC_MUSCLES.values()],
                               rtol=0, atol=1e-15)


# ---------------------------------------------------------------------------------------------
# Element laws (spec 4.1)
# ---------------------------------------------------------------------------------------------
def test_element_laws_reference_points():
    # tendon: F_max at eps_ref, quadratic, zero when slack
    assert mu.tendon_force(0.26 * 1.04, 0.26, 0.04) == pytest.approx(1.0, rel=1e-12)
    assert mu.tendon_force(0.26 * 1.02, 0.26, 0.04) == pytest.approx(0.25, rel=1e-12)
    assert mu.tendon_force(0.26, 0.26, 0.04) == 0.0
    assert mu.tendon_force(0.20, 0.26, 0.04) == 0.0
    # force-length: 1 at l_opt, residual c at 1 +- w, symmetric
    assert mu.ce_force_length(1.0, W, LN_C) == 1.0
    assert mu.ce_force_length(1.0 + W, W, LN_C) == pytest.approx(0.05, rel=1e-12)
    assert mu.ce_force_length(1.0 - W, W, LN_C) == pytest.approx(0.05, rel=1e-12)
    assert mu.ce_force_length(1.2, W, LN_C) == pytest.approx(mu.ce_force_length(0.8, W, LN_C),
                                                           rel=1e-12)
    # parallel elasticity: zero up to l_opt, F_max at 1 + w
    assert mu.parallel_force(1.0, W) == 0.0
    assert mu.parallel_force(0.7, W) == 0.0
    assert mu.parallel_force(1.0 + W, W) == pytest.approx(1.0, rel=1e-12)
    # buffer: zero above 1 - w, F_max at 1 - 1.5 w
    assert mu.buffer_force(1.0 - W, W) == 0.0
    assert mu.buffer_force(0.9, W) == 0.0
    assert mu.buffer_force(1.0 - 1.5 * W, W) == pytest.approx(1.0, rel=1e-12)


# ---------------------------------------------------------------------------------------------
# Spec 4.5-1: force-velocity round trip and continuity
# ---------------------------------------------------------------------------------------------
@pytest.mark.parametrize("branch, u_values", [
    ("concentric", np.linspace(-1.0, -1e-6, 41)),
    ("eccentric", np.linspace(1e-6, 1.0, 41)),
])
def test_force_velocity_round_trip(branch, u_values):
    for u in u_values:
        f_v = force_velocity(u, N_ECC, K)
        if branch == "concentric":
            assert 0.0 <= f_v < 1.0
        else:
            assert 1.0 < f_v <= N_ECC + 1e-12
        assert force_velocity_inverse(f_v, N_ECC, K) == pytest.approx(u, abs=1e-12)
    # inverse -> forward over the whole invertible range f_v in [0, N]
    for f_v in np.linspace(0.0, N_ECC, 61):
        u = force_velocity_inverse(f_v, N_ECC, K)
        assert -1.0 <= u <= 1.0
        assert force_velocity(u, N_ECC, K) == pytest.approx(f_v, abs=1e-12)


def test_force_velocity_anchor_points():
    assert force_velocity(-1.0, N_ECC, K) == 0.0            # v = -v_max: no force
    assert force_velocity(0.0, N_ECC, K) == 1.0             # isometric
    assert force_velocity(1.0, N_ECC, K) == pytest.approx(N_ECC, abs=1e-15)
    f_inf = N_ECC + (N_ECC - 1.0) / (7.56 * K)              # ~1.513
    assert force_velocity(1e9, N_ECC, K) == pytest.approx(f_inf, abs=1e-9)
    assert force_velocity_inverse(0.0, N_ECC, K) == -1.0
    assert force_velocity_inverse(1.0, N_ECC, K) == 0.0
    assert force_velocity_inverse(N_ECC, N_ECC, K) == pytest.approx(1.0, abs=1e-15)


# Slopes du/df_v of the inverse on either side of each joint: at f_v = 1, 1/(1 + K) and
# 1/((N - 1)(1 + 7.56 K)); at f_v = N, (1 + 7.56 K)/(N - 1) = 77.6 and 0.01.
@pytest.mark.parametrize("f_join, u_join, max_slope", [(1.0, 0.0, 1.0 / (1.0 + K)),
                                                       (N_ECC, 1.0, (1 + 7.56 * K) / (N_ECC - 1))],
                         ids=["f_v=1", "f_v=N"])
def test_force_velocity_inverse_is_continuous_at_branch_joints(f_join, u_join, max_slope):
    eps = 1e-9
    below = force_velocity_inverse(f_join - eps, N_ECC, K)
    above = force_velocity_inverse(f_join + eps, N_ECC, K)
    at = force_velocity_inverse(f_join, N_ECC, K)
    assert at == pytest.approx(u_join, abs=1e-15)
    # no jump: the one-sided values differ from u_join by at most slope * eps
    assert abs(below - u_join) <= 1.01 * max_slope * eps
    assert abs(above - u_join) <= 1.01 * max_slope * eps
    assert below < at < above  # and monotonic across the joint


def test_force_velocity_is_monotonic_and_continuous_at_zero_velocity():
    u = np.linspace(-1.0, 3.0, 4001)
    f = np.array([force_velocity(x, N_ECC, K) for x in u])
    assert np.all(np.diff(f) > 0.0)
    assert force_velocity(-1e-12, N_ECC, K) == pytest.approx(1.0, abs=1e-10)
    assert force_velocity(1e-12, N_ECC, K) == pytest.approx(1.0, abs=1e-10)
    fv = np.linspace(0.0, 1.6, 1601)
    uu = np.array([force_velocity_inverse(x, N_ECC, K) for x in fv])
    assert np.all(np.diff(uu) > 0.0)


# ---------------------------------------------------------------------------------------------
# Spec 4.5-2: isometric steady state at A = 1, l_CE = l_opt
# ---------------------------------------------------------------------------------------------
@pytest.mark.parametrize("m", range(7), ids=MUSCLES)
def test_isometric_steady_state_gives_f_max_and_reference_strain(m):
    l_opt, l_slack, eps_ref = MUS[P_LOPT, m], MUS[P_LSLACK, m], MUS[P_EPS_REF, m]
    f_max = MUS[P_FMAX, m]
    l_mtu = l_opt + l_slack * (1.0 + eps_ref)
    # At the exact equilibrium the CE does not move and the tendon carries F_max.
    v0, f0 = ce_velocity(1.0, l_opt, l_mtu, MUS, m)
    assert v0 == pytest.approx(0.0, abs=1e-12)
    assert f0 == pytest.approx(f_max, rel=1e-12)
    # From the spec 1.4 start (tendon exactly slack) the CE must settle there: SOL, the slowest
    # (v_max 6 l_opt/s, eigenvalue ~8/s), is converged to ~1e-10 after 3 s.
    l_ce, v_hist, f_hist = integrate(1.0, l_mtu - l_slack, l_mtu, m, 3.0)
    v_end, f_end = ce_velocity(1.0, l_ce, l_mtu, MUS, m)
    strain = (l_mtu - l_ce - l_slack) / l_slack
    assert f_hist[0] == 0.0 and v_hist[0] == pytest.approx(-MUS[P_VMAX, m] * l_opt, rel=1e-12)
    assert f_end == pytest.approx(f_max, rel=1e-8)
    assert strain == pytest.approx(eps_ref, rel=1e-8)
    assert l_ce == pytest.approx(l_opt, rel=1e-8)
    assert abs(v_end) < 1e-9
    # monotone approach from below (no Euler overshoot at dt = 0.1 ms)
    assert np.all(np.diff(f_hist) >= -1e-9 * f_max)
    assert f_hist.max() <= f_max * (1 + 1e-9)


# ---------------------------------------------------------------------------------------------
# Spec 3.3: reference geometry
# ---------------------------------------------------------------------------------------------
STANDING = (90.0, 180.0, 180.0)
SWING0 = (90.0, 175.0, 140.0)
L_MTU_STANDING = [0.2961, 0.2909, 0.4522, 0.2721, 0.3856, 0.2138, 0.2100]
LCE0_STANDING = [0.901, 0.848, 1.044, 0.527, 0.756, 0.762, 1.000]
LCE0_SWING = [0.901, 0.848, 0.995, 0.571, 1.116, 1.079, 0.683]


def test_standing_mtu_lengths_match_spec_table():
    l_mtu, _ = geometry_at(STANDING)
    # table values are given to 4 decimals: half a unit of the last digit (+ float slack)
    np.testing.assert_allclose(l_mtu, L_MTU_STANDING, rtol=0, atol=5e-5 + 1e-12)


@pytest.mark.parametrize("posture, expected", [(STANDING, LCE0_STANDING), (SWING0, LCE0_SWING)],
                         ids=["standing", "initial_swing_leg"])
def test_initial_ce_length_rule_matches_spec_table(posture, expected):
    l_mtu, _ = geometry_at(posture)
    for leg in range(2):
        sl = slice(7 * leg, 7 * leg + 7)
        ratio = (l_mtu - MUS[P_LSLACK, sl]) / MUS[P_LOPT, sl]
        np.testing.assert_allclose(ratio, expected, rtol=0, atol=5e-4 + 1e-12)


# (muscle, joint, |arm| in cm as printed, printed decimals, sign of the torque per unit force)
STANDING_ARMS = [
    (SOL, ANKLE, 4.70, 2, +1),   # plantarflexor
    (TA, ANKLE, 3.94, 2, -1),    # dorsiflexor
    (GAS, ANKLE, 4.70, 2, +1),   # plantarflexor
    (GAS, KNEE, 3.83, 2, -1),    # knee flexor
    (VAS, KNEE, 5.80, 2, +1),    # knee extensor
    (HAM, KNEE, 5.00, 2, -1),    # knee flexor
    (HAM, HIP, 8.00, 2, +1),     # hip extensor
    (GLU, HIP, 10.0, 1, +1),     # hip extensor
    (HFL, HIP, 10.0, 1, -1),     # hip flexor
]


@pytest.mark.parametrize("m, j, arm_cm, decimals, sign", STANDING_ARMS,
                         ids=[f"{MUSCLES[a[0]]}-{mu.JOINTS[a[1]]}" for a in STANDING_ARMS])
def test_standing_moment_arms_magnitude_and_sign(m, j, arm_cm, decimals, sign):
    _, moment = geometry_at(STANDING)
    value_cm = moment[m, j] * 100.0
    assert abs(value_cm) == pytest.approx(arm_cm, abs=0.5 * 10.0 ** -decimals + 1e-12)
    assert np.sign(value_cm) == sign


def test_muscles_do_not_act_on_joints_they_do_not_span():
    spanned = {(a[0], a[1]) for a in STANDING_ARMS}
    for posture in (STANDING, SWING0, (110.0, 120.0, 210.0)):
        _, moment = geometry_at(posture)
        for m in range(7):
            for j in range(3):
                if (m, j) not in spanned:
                    assert moment[m, j] == 0.0, (MUSCLES[m], mu.JOINTS[j])
                else:
                    assert moment[m, j] != 0.0


def test_mtu_length_changes_have_the_anatomical_direction():
    """Spec 3.3 sign check: a muscle lengthens when the joint moves against its action."""
    base, moment = geometry_at(STANDING)
    d = 5.0
    for j in range(3):
        phi = list(STANDING)
        phi[j] += d
        longer, _ = geometry_at(tuple(phi))
        for m in range(7):
            if moment[m, j] == 0.0:
                assert longer[m] == base[m]
            else:
                # increasing the Geyer angle shortens muscles whose torque increases it
                assert np.sign(longer[m] - base[m]) == -np.sign(moment[m, j]), (MUSCLES[m], j)


def test_mtu_length_equals_reference_at_reference_angles():
    # each single-joint muscle at its phi_ref has l_MTU = l_opt + l_slack
    for m, j in ((SOL, ANKLE), (TA, ANKLE), (VAS, KNEE), (GLU, HIP), (HFL, HIP)):
        phi = list(STANDING)
        phi[j] = math.degrees(GEOMETRY[m, j, mu.G_PHIREF])
        l_mtu, _ = geometry_at(tuple(phi))
        assert l_mtu[m] == pytest.approx(L_MTU_REF[m], abs=1e-14)


# ---------------------------------------------------------------------------------------------
# Spec 4.5-4: slack tendon at minimum activation
# ---------------------------------------------------------------------------------------------
@pytest.mark.parametrize("shortening", [0.0, 0.01], ids=["at_rest_length", "1cm_short"])
@pytest.mark.parametrize("m", range(7), ids=MUSCLES)
def test_slack_mtu_at_minimum_activation_carries_almost_no_force(m, shortening):
    """l_MTU <= l_opt + l_slack, A = 0.01, l_CE(0) = l_MTU - l_slack; 0.2 s of integration.

    Unloaded, the CE shortens at v_max (activation scales force, not speed) until the tendon
    takes up the slack; the force then settles at A f_L F_max, so it never exceeds the
    isometric force of the minimum activation, 1 % of F_max.
    """
    l_opt, l_slack, f_max = MUS[P_LOPT, m], MUS[P_LSLACK, m], MUS[P_FMAX, m]
    l_mtu = l_opt + l_slack - shortening
    l_ce, _, f_hist = integrate(A_MIN, l_mtu - l_slack, l_mtu, m, 0.2)
    assert f_hist[0] == 0.0
    assert np.all(f_hist >= 0.0)
    assert f_hist.max() <= A_MIN * f_max * (1.0 + 1e-9), f"max F/F_max = {f_hist.max() / f_max}"
    # the end state is the static balance f_SE = A f_L (no PE below l_opt)
    f_l = mu.ce_force_length(l_ce / l_opt, W, LN_C)
    assert l_ce < l_opt
    assert f_hist[-1] == pytest.approx(A_MIN * f_l * f_max, rel=1e-3)
    # the same protocol at full activation ends far stronger: the low force is due to A
    _, _, f_full = integrate(1.0, l_mtu - l_slack, l_mtu, m, 0.2)
    assert f_full[-1] > 10.0 * f_hist[-1]


# ---------------------------------------------------------------------------------------------
# Spec 4.5-5: quick release
# ---------------------------------------------------------------------------------------------
@pytest.mark.parametrize("m", [SOL, VAS, GAS, HFL], ids=["SOL", "VAS", "GAS", "HFL"])
def test_quick_release_shortens_at_v_max_with_zero_force(m):
    l_opt, l_slack, eps_ref = MUS[P_LOPT, m], MUS[P_LSLACK, m], MUS[P_EPS_REF, m]
    v_max_abs = MUS[P_VMAX, m] * l_opt
    l_mtu_iso = l_opt + l_slack * (1.0 + eps_ref)
    v, f = ce_velocity(1.0, l_opt, l_mtu_iso, MUS, m)
    assert f == pytest.approx(MUS[P_FMAX, m], rel=1e-12) and abs(v) < 1e-12
    # release by twice the tendon stretch: tendon slack by l_slack * eps_ref
    l_mtu = l_mtu_iso - 2.0 * l_slack * eps_ref
    l_ce, v_hist, f_hist = integrate(1.0, l_opt, l_mtu, m, 0.002)
    assert np.all(f_hist == 0.0)
    np.testing.assert_allclose(v_hist, -v_max_abs, rtol=1e-12)
    assert l_ce == pytest.approx(l_opt - 0.002 * v_max_abs, rel=1e-9)


@pytest.mark.parametrize("m", [SOL, VAS], ids=["SOL", "VAS"])
def test_partial_quick_release_follows_the_hill_curve(m):
    """Release by half the tendon stretch: F drops to F_max/4, v_CE = u(1/4) v_max l_opt."""
    l_opt, l_slack, eps_ref = MUS[P_LOPT, m], MUS[P_LSLACK, m], MUS[P_EPS_REF, m]
    l_mtu = l_opt + l_slack * (1.0 + 0.5 * eps_ref)
    v, f = ce_velocity(1.0, l_opt, l_mtu, MUS, m)
    assert f == pytest.approx(0.25 * MUS[P_FMAX, m], rel=1e-12)
    u_expected = (0.25 - 1.0) / (1.0 + K * 0.25)
    assert v == pytest.approx(u_expected * MUS[P_VMAX, m] * l_opt, rel=1e-12)
    assert -MUS[P_VMAX, m] * l_opt < v < 0.0
    # with the MTU held, the CE shortens and re-stretches the tendon until f_SE = A f_L
    l_ce, _, f_hist = integrate(1.0, l_opt, l_mtu, m, 3.0)
    f_l = mu.ce_force_length(l_ce / l_opt, W, LN_C)
    assert l_ce < l_opt
    assert f_hist[-1] == pytest.approx(f_l * MUS[P_FMAX, m], rel=1e-8)
    assert 0.25 * MUS[P_FMAX, m] < f_hist[-1] < MUS[P_FMAX, m]


def test_muscle_index_constants_and_labels():
    assert (SOL, TA, GAS, VAS, HAM, GLU, HFL) == tuple(range(7))
    assert (ANKLE, KNEE, HIP) == (0, 1, 2)
    assert MUSCLES == ("SOL", "TA", "GAS", "VAS", "HAM", "GLU", "HFL")
    labels = mu.muscle_labels()
    assert labels[0] == "SOL_r" and labels[6] == "HFL_r" and labels[7] == "SOL_l"
    assert len(labels) == mu.N_MUSCLES == 14
