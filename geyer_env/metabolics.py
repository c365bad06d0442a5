"""Metabolic energy rate of the muscles: Umberger et al. 2003 and Wang et al. 2012 (spec 6).

Both models give a rate in W for each muscle from its stimulation u, activation a, fibre
length and velocity and force; the whole-body rate adds a basal rate. The kernel computes them
on the steps that need them (every step for an effort term that uses one, each recorded row);
they are reported in the time series (``metabolic_umberger_W``, ``metabolic_wang_W``) and in
``summary.json`` as cost of transport, and either can be the effort term of the fitness
(``Task(effort="umberger" | "wang")``).

Muscle mass m = rho * (F_max / sigma) * l_opt with rho = 1059.7 kg/m^3 and sigma = 0.25 MPa.
Fibre composition (fast-twitch fractions) from Thatte & Geyer's BodyMechParams (approximate):
SOL 0.11, TA 0.266, GAS 0.49, VAS 0.563, HAM 0.656, GLU 0.476, HFL 0.508. RF and BFSH (the
rf_bfsh muscle set) are not in that table: 1 minus the slow-twitch fractions of rect_fem 0.3865
and bifemsh 0.529 that Uchida et al. 2016 (PLoS ONE 11:e0150378) compiled from Johnson et al.
1973 (as listed in KULeuvenNeuromechanics/MuscleRedundancySolver,
MuscleModel/MetabolicEnergy/getSlowTwitchRatios_lr.m): RF 0.6135, BFSH 0.471.

Umberger 2003 with Uchida et al. 2016's recruitment (as SCONE implements it), per kg muscle:
activation-maintenance h_AM = 1.5 * A_e^0.6 * (25 + 128 f_FT'), shortening h_SL =
1.5 * A_e^2 * (alpha_ST f_ST' + alpha_FT f_FT') * (-v~) with alpha_ST = 100 / v~max_ST (at most
100 W/kg), alpha_FT = 153 / v~max, v~max_ST = v~max / 2.5, lengthening h_SL = 1.5 * A_e *
4 alpha_ST v~, both scaled by f_L when l~ > 1 (h_AM by 0.4 + 0.6 f_L); mechanical work
w = -F_CE v_CE / m; h_SL is raised so the total is >= 0 and h_AM + h_SL >= 1 W/kg;
A_e = u if u > a else (u + a)/2; basal 1.2 W/kg x body mass.

Wang 2012 (Bhargava-type), per muscle, lambda = slow-twitch fraction: activation
m (40 lambda sin(pi u/2) + 133 (1 - lambda)(1 - cos(pi u/2))), maintenance
m g(l~) (74 lambda sin(pi a/2) + 111 (1 - lambda)(1 - cos(pi a/2))) with g = 0.5, l~, 3 - 2 l~, 0
for l~ < 0.5, < 1, < 1.5, >= 1.5, shortening max(0, 0.25 F_MTU (-v_CE)), work
max(0, F_CE (-v_CE)); basal 1.51 W/kg x body mass.

F_CE is the active contractile force of Geyer's model, F_max A f_L f_v with
f_v = (f_SE + f_BE)/(A f_L + f_PE). Velocities: v~ = v_CE / l_opt [1/s], lengthening positive.
"""

from __future__ import annotations

import math

import numpy as np

from geyer_env.compiled import step_jit
from geyer_env.muscles import (
    P_FMAX,
    P_LNC,
    P_LOPT,
    P_VMAX,
    P_W,
    P_W_PE,
    buffer_force,
    ce_force_length,
    name_of,
    parallel_force,
)

DENSITY = 1059.7          # kg/m^3
SPECIFIC_TENSION = 0.25e6  # Pa
FAST_TWITCH = {"SOL": 0.11, "TA": 0.266, "GAS": 0.49, "VAS": 0.563, "HAM": 0.656,
               "GLU": 0.476, "HFL": 0.508, "RF": 1.0 - 0.3865, "BFSH": 1.0 - 0.529}
BASAL_UMBERGER = 1.2   # W/kg body mass
BASAL_WANG = 1.51      # W/kg body mass
AEROBIC = 1.5

M_MASS, M_FT = 0, 1


def muscle_table(mus: np.ndarray) -> np.ndarray:
    """(2, 14 or 18): muscle mass [kg] and fast-twitch fraction, from the muscle parameters."""
    out = np.zeros((2, mus.shape[1]))
    for i in range(mus.shape[1]):
        out[M_MASS, i] = DENSITY * mus[P_FMAX, i] / SPECIFIC_TENSION * mus[P_LOPT, i]
        out[M_FT, i] = FAST_TWITCH[name_of(i)[0]]
    return out


#: Which of the two rates :func:`muscle_rates` computes (a bit mask); a rate not asked for is NaN.
MET_NONE, MET_UMBERGER, MET_WANG, MET_BOTH = 0, 1, 2, 3


@step_jit
def muscle_rates(u: float, a: float, l_ce: float, v_ce: float, f_mtu: float, mus: np.ndarray,
                 table: np.ndarray, i: int, which: int = MET_BOTH) -> tuple:
    """(Umberger 2003, Wang 2012) metabolic rate of muscle ``i`` [W].

    ``which`` (MET_UMBERGER, MET_WANG or MET_BOTH) selects the rates computed; the other is
    returned as NaN. The kernel asks only for what the effort term or the record needs.
    """
    umberger = math.nan
    wang = math.nan
    if which == MET_NONE:
        return umberger, wang
    l_opt = mus[P_LOPT, i]
    l_norm = l_ce / l_opt
    v_norm = v_ce / l_opt
    mass = table[M_MASS, i]
    f_ft = table[M_FT, i]
    f_st = 1.0 - f_ft
    # active contractile force F_max A f_L f_v, f_v from the force balance (module docstring)
    w_ce = mus[P_W, i]
    f_l = ce_force_length(l_norm, w_ce, mus[P_LNC, i])
    denom = a * f_l + parallel_force(l_norm, mus[P_W_PE, i])
    if denom < 1e-6:
        f_ce = 0.0
    else:
        f_v = (f_mtu / mus[P_FMAX, i] + buffer_force(l_norm, w_ce)) / denom
        f_ce = mus[P_FMAX, i] * a * f_l * f_v
    s = math.sin(0.5 * math.pi * u)
    c = 1.0 - math.cos(0.5 * math.pi * u)

    if which & MET_UMBERGER:  # Umberger 2003 / Uchida 2016 (W/kg muscle)
        a_e = u if u > a else 0.5 * (u + a)
        if u <= 0.0:
            st = 1.0
        else:
            st = f_st * s / (f_st * s + f_ft * c)
        ft = 1.0 - st
        h_am = AEROBIC * a_e ** 0.6 * (25.0 + 128.0 * ft)
        v_max = mus[P_VMAX, i]
        alpha_st = 100.0 / (v_max / 2.5)
        alpha_ft = 153.0 / v_max
        if v_norm <= 0.0:
            h_st = alpha_st * -v_norm
            if h_st > 100.0:
                h_st = 100.0
            h_sl = AEROBIC * a_e * a_e * (h_st * st + alpha_ft * -v_norm * ft)
        else:
            h_sl = AEROBIC * a_e * 4.0 * alpha_st * v_norm
        if l_norm > 1.0:
            h_am *= 0.4 + 0.6 * f_l
            h_sl *= f_l
        w_mech = -f_ce * v_ce / mass
        if h_am + h_sl + w_mech < 0.0:
            h_sl = -h_am - w_mech
        if h_am + h_sl < 1.0:
            h_sl = 1.0 - h_am
        umberger = mass * (h_am + h_sl + w_mech)

    if which & MET_WANG:  # Wang 2012 (W)
        lam = f_st
        e_a = mass * (40.0 * lam * s + 133.0 * (1.0 - lam) * c)
        if l_norm < 0.5:
            g = 0.5
        elif l_norm < 1.0:
            g = l_norm
        elif l_norm < 1.5:
            g = 3.0 - 2.0 * l_norm
        else:
            g = 0.0
        e_m = mass * g * (74.0 * lam * math.sin(0.5 * math.pi * a)
                          + 111.0 * (1.0 - lam) * (1.0 - math.cos(0.5 * math.pi * a)))
        e_s = 0.25 * f_mtu * -v_ce
        if e_s < 0.0:
            e_s = 0.0
        e_w = f_ce * -v_ce
        if e_w < 0.0:
            e_w = 0.0
        wang = e_a + e_m + e_s + e_w
    return umberger, wang
