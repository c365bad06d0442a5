"""The per-step simulation kernel: sensors -> muscles -> torques -> reflexes -> state update.

Compiled with numba. Two entry points share every line of physics:

* :func:`sense` turns the MuJoCo state and the muscle states into the observation vector and the
  auxiliary outputs (forces, GRF, COM, ...) and checks for a fall;
* :func:`act` applies muscle and joint-limit torques (exactly once per step, overwriting
  ``qfrc_applied``), computes the stimulations (reflex controller, or given ones) and advances
  activation and CE length by one explicit Euler step.

:func:`run_steps` loops ``mj_step1 -> sense -> act -> mj_step2`` entirely in compiled code,
calling MuJoCo's C functions through their addresses; the Gymnasium environment calls the same
``sense``/``act`` between MuJoCo's Python bindings.
"""

from __future__ import annotations

import ctypes
import math

import numba.experimental.function_type  # noqa: F401  (registers WrapperAddressProtocol typing)
import numpy as np
from numba import types

from geyer_env import conditions as cn
from geyer_env import cutoffs as co
from geyer_env import observation as ob
from geyer_env.compiled import step_jit
from geyer_env.contact import C_MODEL, point_force, update_mode
from geyer_env.controllers.reflex import (
    G_STANCE,
    G_THETA_TO,
    G_TRAILING,
    reflex_step,
)
from geyer_env.fitness import (
    ACC_PREV_TOTAL,
    ACTIVATION_POWER,
    T_BODY_MASS,
    T_BODY_WEIGHT,
    T_EFFORT_KIND,
    T_HEAD_HEIGHT,
    T_POWER_NORM,
    T_SPEED_MODE,
    T_W_ACTIVATION,
    T_W_ANKLE_LIMIT,
    T_W_GRF,
    T_W_HEAD,
    T_W_LIMIT,
    gait_measures,
    head_acceleration,
    step_reward,
)
from geyer_env.joint_limits import soft_limit_torque
from geyer_env.metabolics import (
    BASAL_UMBERGER,
    BASAL_WANG,
    MET_BOTH,
    MET_NONE,
    MET_UMBERGER,
    MET_WANG,
    muscle_rates,
)
from geyer_env.model import I_DOF, I_FOOT, I_GRF, I_HAT, I_QPOS, I_SITE
from geyer_env.muscles import (
    P_FMAX,
    P_LOPT,
    P_TAU_ACT,
    P_TAU_DEACT,
    ce_velocity,
    mtu_geometry,
    muscle_index,
    slot,
)
from geyer_env.pipeline import LIBMUJOCO

# ---- auxiliary output vector -------------------------------------------------------------------
A_STIM = 0        # 14 stimulation S
A_ACT = 14        # 14 activation A
A_FMTU = 28       # 14 F_MTU [N]
A_LCE = 42        # 14 l_CE [m]
A_VCE = 56        # 14 v_CE [m/s], lengthening positive
A_LMTU = 70       # 14 l_MTU [m]
A_TAU_M = 84      # 6 muscle torque per joint (ankle, knee, hip; right then left) [N m], Geyer sign
A_TAU_LIM = 90    # 6 soft-limit torque per joint [N m], Geyer sign
A_GRF = 96        # 8 (x, z) force of the floor on heel_r, ball_r, heel_l, ball_l [N]
A_COM = 104       # 4 COM x, z [m], vx, vz [m/s]
A_HIP = 108       # 4 hip (HAT origin) x, z [m], vx, vz [m/s]
A_CONTACT = 112   # 2 foot on the ground (vertical load > 1 N), right, left
A_STANCE = 114    # 2 stance flag used by the reflexes (after its delay)
A_TRAILING = 116  # 2 trailing leg in double support (DS_i)
A_THETA_TO = 118  # 2 trunk pitch latched at take-off [rad]
A_REWARD = 120    # reward of this step
A_R_ALIVE = 121
A_R_SPEED = 122
A_R_EFFORT = 123
A_EFFORT = 124    # mean F_MTU/F_max over the 14 muscles
A_DONE = 125      # 0 = running, else a FALL_REASONS index
A_MET_UMB = 126   # whole-body metabolic rate, Umberger 2003 (incl. basal) [W]; NaN on a step
A_MET_WANG = 127  # Wang 2012 (incl. basal) [W]   that neither records nor scores it (act)
# conditions (geyer_env.conditions); left at their reset values when no condition uses them
A_SPAS = 128      # 14 spasticity random factor r applied to the stimulation (1 = none)
A_TAU_EXO = 142   # 6 device torque per joint (ankle, knee, hip; right then left) [N m], Geyer sign
A_P_EXO = 148     # 2 device power tau * dphi per leg [W]
A_W_EXO = 150     # 2 device work per leg since the start [J]
A_W_EXO_POS = 152  # 2 positive device work per leg since the start [J]
A_PHASE = 154     # 2 gait phase per leg [% stride] as the device sees it (-1: none yet)
A_PUSH = 156      # horizontal external force on the HAT [N]
A_R_GAIT = 157    # penalty of the optional gait measures (fitness.gait_measures) this step
A_HAT_ACC = 158   # 3 hip (HAT origin) acceleration x, z [m/s^2] and trunk pitch acceleration
#                   [rad/s^2], MuJoCo's qacc of the step before (its last mj_step2)
A_HEAD_ACC = 161  # |a| of the head point (fitness.head_acceleration, Task.head_height) [m/s^2]
N_AUX = 162
# the rf_bfsh muscle set: the per-muscle blocks of RF_r, BFSH_r, RF_l, BFSH_l, after all others
# (muscles.slot(A_STIM, A_X_STIM, i) is muscle i's stimulation in either set)
A_X_STIM = 162    # 4 stimulation S
A_X_ACT = 166     # 4 activation A
A_X_FMTU = 170    # 4 F_MTU [N]
A_X_LCE = 174     # 4 l_CE [m]
A_X_VCE = 178     # 4 v_CE [m/s]
A_X_LMTU = 182    # 4 l_MTU [m]
A_X_SPAS = 186    # 4 spasticity random factor
N_AUX_RF_BFSH = 190


def n_aux(n_muscles: int = 14) -> int:
    """Length of the auxiliary vector of a model with ``n_muscles`` muscles (14 or 18)."""
    return N_AUX if n_muscles == 14 else N_AUX_RF_BFSH

FALL_REASONS = ("", "hip_too_low", "trunk_tilt", "non_finite_state", "deep_penetration",
                "cutoff_posture", "cutoff_hip_window", "cutoff_touchdown_angle",
                "cutoff_liftoff_angle", "cutoff_behind_best")
#: Codes from here on are early cut-offs (geyer_env.cutoffs), not falls.
FIRST_CUTOFF = 5
# termination vector layout
TERM_MIN_HIP_Z, TERM_MAX_THETA, TERM_MIN_POINT_Z = range(3)
DEFAULT_TERMINATION = np.array([0.6, 1.0, -0.1])

CONTACT_N = 1.0


@step_jit
def sense(qpos, qvel, qacc, sensordata, xpos, site_xpos, xipos, cvel, subtree_com, body_mass,
          idx, mus, geometry, l_mtu_ref, mstate, bw, term, obs, aux, moment, lm, cp, cstate,
          cwork) -> None:
    """Fill ``obs`` and the sensing part of ``aux`` from the current state; set aux[A_DONE].

    ``lm`` is a scratch array of one leg's MTU lengths (7, or 9 floats with RF and BFSH;
    ``geometry`` has that many rows, ``mstate`` 14 or 18 columns). Ground forces come from
    MuJoCo's contact sensors (previous step) or, with Geyer's contact (cp[C_MODEL] == 1), from
    :func:`geyer_env.contact.point_force` at the current state; ``cstate`` (4, 2) holds each
    point's stick/slip mode and anchor, ``cwork`` (4, 4) receives x, vx, Fx, Fz per point.
    """
    for leg in range(2):
        for j in range(3):
            q = qpos[idx[I_QPOS + 3 + 3 * leg + j]]
            v = qvel[idx[I_DOF + 3 + 3 * leg + j]]
            if j == 0:
                obs[ob.PHI + 3 * leg] = 0.5 * math.pi + q
                obs[ob.DPHI + 3 * leg] = v
            elif j == 1:
                obs[ob.PHI + 3 * leg + 1] = math.pi - q
                obs[ob.DPHI + 3 * leg + 1] = -v
            else:
                obs[ob.PHI + 3 * leg + 2] = math.pi + q
                obs[ob.DPHI + 3 * leg + 2] = v
    obs[ob.THETA] = qpos[idx[I_QPOS + 2]]
    obs[ob.DTHETA] = qvel[idx[I_DOF + 2]]

    effort = 0.0
    n = mstate.shape[1]
    for leg in range(2):
        mtu_geometry(obs[ob.PHI + 3 * leg:ob.PHI + 3 * leg + 3], geometry, l_mtu_ref, lm,
                     moment[leg])
        for m in range(geometry.shape[0]):
            i = muscle_index(leg, m)
            l_ce = mstate[1, i]
            v_ce, f_mtu = ce_velocity(mstate[0, i], l_ce, lm[m], mus, i)
            l_opt = mus[P_LOPT, i]
            f_norm = f_mtu / mus[P_FMAX, i]
            obs[slot(ob.F, ob.F_X, i)] = f_norm
            obs[slot(ob.L, ob.L_X, i)] = l_ce / l_opt
            obs[slot(ob.V, ob.V_X, i)] = v_ce / l_opt
            aux[slot(A_ACT, A_X_ACT, i)] = mstate[0, i]
            aux[slot(A_FMTU, A_X_FMTU, i)] = f_mtu
            aux[slot(A_LCE, A_X_LCE, i)] = l_ce
            aux[slot(A_VCE, A_X_VCE, i)] = v_ce
            aux[slot(A_LMTU, A_X_LMTU, i)] = lm[m]
            effort += f_norm
    aux[A_EFFORT] = effort / n

    # whole-body COM: position from MuJoCo's subtree COM of the HAT (the root of the tree),
    # velocity as the mass-weighted velocity of the body COMs (cvel is given at that point)
    hat = idx[I_HAT]
    cx = subtree_com[hat, 0]
    cz = subtree_com[hat, 2]
    px = 0.0
    pz = 0.0
    mass = 0.0
    for b in range(hat, body_mass.shape[0]):
        wy = cvel[b, 1]
        rx = xipos[b, 0] - cx
        rz = xipos[b, 2] - cz
        # v = v_ref + w x r, planar: w = (0, wy, 0)
        px += body_mass[b] * (cvel[b, 3] + wy * rz)
        pz += body_mass[b] * (cvel[b, 5] - wy * rx)
        mass += body_mass[b]
    aux[A_COM] = cx
    aux[A_COM + 1] = cz
    aux[A_COM + 2] = px / mass
    aux[A_COM + 3] = pz / mass
    for leg in range(2):
        fx = 0.0
        fz = 0.0
        for p in range(2):
            pt = 2 * leg + p
            if cp[C_MODEL] == 1.0:
                site = idx[I_SITE + pt]
                foot = idx[I_FOOT + leg]
                x = site_xpos[site, 0]
                z = site_xpos[site, 2]
                wy = cvel[foot, 1]
                vx = cvel[foot, 3] + wy * (z - cz)
                vz = cvel[foot, 5] - wy * (x - cx)
                f_x, f_z = point_force(z, vz, x, vx, cstate[pt, 0], cstate[pt, 1], cp)
                cwork[pt, 0] = x
                cwork[pt, 1] = vx
                cwork[pt, 2] = f_x
                cwork[pt, 3] = f_z
            else:
                a = idx[I_GRF + pt]
                f_x = sensordata[a]
                f_z = sensordata[a + 2]
            aux[A_GRF + 2 * pt] = f_x
            aux[A_GRF + 2 * pt + 1] = f_z
            fx += f_x
            fz += f_z
        obs[ob.LOAD + leg] = fz / bw
        obs[ob.GRF + leg] = math.sqrt(fx * fx + fz * fz) / bw
        aux[A_CONTACT + leg] = 1.0 if fz > CONTACT_N else 0.0
        obs[ob.ANKLE_X + leg] = xpos[idx[I_FOOT + leg], 0] - xpos[idx[I_HAT], 0]

    aux[A_HIP] = qpos[idx[I_QPOS]]
    aux[A_HIP + 1] = qpos[idx[I_QPOS + 1]]
    aux[A_HIP + 2] = qvel[idx[I_DOF]]
    aux[A_HIP + 3] = qvel[idx[I_DOF + 1]]
    for k in range(3):
        aux[A_HAT_ACC + k] = qacc[idx[I_DOF + k]]

    # termination
    code = 0
    finite = True
    for k in range(qpos.shape[0]):
        if not (math.isfinite(qpos[k]) and math.isfinite(qvel[k])):
            finite = False
    for i in range(n):
        if not (math.isfinite(mstate[0, i]) and math.isfinite(mstate[1, i])):
            finite = False
    if not finite:
        code = 3
    elif aux[A_HIP + 1] < term[0]:
        code = 1
    elif abs(obs[ob.THETA]) > term[1]:
        code = 2
    else:
        for p in range(4):
            if site_xpos[idx[I_SITE + p], 2] < term[2]:
                code = 4
    aux[A_DONE] = code


@step_jit
def condition_stim(obs, aux, stim, cmus, cdev, cst, hbuf) -> None:
    """Spasticity (thesis 5.3.2) and hyper-reflexes on this step's stimulations, in place:
    S <- clip(S r + tone + hyper, 0.01, 1), r = 1 + (k - 1) U, U = conditions.uniform(seed,
    muscle, step // hold_steps); hyper = K_V [v/l_opt - v0]+ + K_L [l/l_opt - l0]+ + K_F F/F_max
    of the signals ``delay`` steps ago (ring ``hbuf``, zeros before the start)."""
    if cdev[cn.CD_SPAS] == 0.0:
        return
    k = int(cst[cn.CS_STEP])
    hyper = cdev[cn.CD_HYPER] != 0.0
    L = hbuf.shape[2]
    head = int(cst[cn.CS_HEAD])
    n = stim.shape[0]
    if hyper:
        for i in range(n):
            hbuf[0, i, head] = obs[slot(ob.V, ob.V_X, i)]
            hbuf[1, i, head] = obs[slot(ob.L, ob.L_X, i)]
            hbuf[2, i, head] = obs[slot(ob.F, ob.F_X, i)]
    for i in range(n):
        r = 1.0
        kmax = cmus[cn.CM_K, i]
        if kmax > 1.0:
            r = 1.0 + (kmax - 1.0) * cn.uniform(cdev[cn.CD_SEED], i, k // int(cmus[cn.CM_HOLD, i]))
        s = stim[i] * r + cmus[cn.CM_TONE, i]
        if hyper:
            j = (head - int(cmus[cn.CM_DELAY, i])) % L
            v = hbuf[0, i, j] - cmus[cn.CM_V0, i]
            if v > 0.0:
                s += cmus[cn.CM_KV, i] * v
            x = hbuf[1, i, j] - cmus[cn.CM_L0, i]
            if x > 0.0:
                s += cmus[cn.CM_KL, i] * x
            s += cmus[cn.CM_KF, i] * hbuf[2, i, j]
        stim[i] = 0.01 if s < 0.01 else (1.0 if s > 1.0 else s)
        aux[slot(A_SPAS, A_X_SPAS, i)] = r
    if hyper:
        cst[cn.CS_HEAD] = (head + 1) % L


@step_jit
def condition_forces(obs, aux, cdev, cst, dt, qfrc, xfrc, idx) -> None:
    """Device torque (added to ``qfrc``) and pushes (``xfrc`` of the HAT) of this step.

    The device tracks each leg's heel strikes (load above 1 N after >= 50 ms without, from this
    step's contact flag) and stride times; see geyer_env.conditions for the profile. With
    ``cst[CS_EXO_CMD_ON]`` set it applies ``cst[CS_EXO_CMD + leg]`` instead of the profile."""
    k = int(cst[cn.CS_STEP])
    if cdev[cn.CD_EXO] != 0.0:
        j = int(cdev[cn.CD_EXO_JOINT])
        commanded = cst[cn.CS_EXO_CMD_ON] != 0.0
        navg = cn.N_STRIDE_AVG
        for leg in range(2):
            c = aux[A_CONTACT + leg]
            prev = cst[cn.CS_PREV + leg]
            if prev < 0.0 and c < 0.5:  # a leg that starts in the air is off since the start
                cst[cn.CS_OFF + leg] = k
            elif prev >= 0.0:
                if prev > 0.5 and c < 0.5:
                    cst[cn.CS_OFF + leg] = k
                elif prev < 0.5 and c > 0.5 and cst[cn.CS_OFF + leg] >= 0.0 \
                        and k - cst[cn.CS_OFF + leg] >= cdev[cn.CD_MIN_SWING]:
                    hs = cst[cn.CS_HS + leg]
                    if hs >= 0.0:
                        n = int(cst[cn.CS_NSTR + leg])
                        cst[cn.CS_STRIDES + navg * leg + n % navg] = (k - hs) * dt
                        cst[cn.CS_NSTR + leg] = n + 1
                    cst[cn.CS_HS + leg] = k
            cst[cn.CS_PREV + leg] = c
            tau = 0.0
            worn = cdev[cn.CD_EXO_R + leg] != 0.0
            phase = -1.0
            hs = cst[cn.CS_HS + leg]
            if hs >= 0.0:
                n = min(int(cst[cn.CS_NSTR + leg]), navg)
                if n == 0:
                    stride = cdev[cn.CD_EXO_STRIDE0]
                else:
                    stride = 0.0
                    for q in range(n):
                        stride += cst[cn.CS_STRIDES + navg * leg + q]
                    stride /= n
                phase = 100.0 * (k - hs) * dt / stride
                if worn and not commanded:
                    tau = cdev[cn.CD_EXO_PEAK] * cn.exo_shape(
                        phase, cdev[cn.CD_EXO_TPEAK], cdev[cn.CD_EXO_RISE], cdev[cn.CD_EXO_FALL])
            if worn and commanded:
                tau = cst[cn.CS_EXO_CMD + leg]  # the env's "exo" mode, from the start
            aux[A_PHASE + leg] = phase
            aux[A_TAU_EXO + 3 * leg + j] = tau
            sign = -1.0 if j == 1 else 1.0
            qfrc[idx[I_DOF + 3 + 3 * leg + j]] += sign * tau
            p = tau * obs[ob.DPHI + 3 * leg + j]
            aux[A_P_EXO + leg] = p
            cst[cn.CS_WORK + leg] += p * dt
            if p > 0.0:
                cst[cn.CS_WORK_POS + leg] += p * dt
            aux[A_W_EXO + leg] = cst[cn.CS_WORK + leg]
            aux[A_W_EXO_POS + leg] = cst[cn.CS_WORK_POS + leg]
    npush = int(cdev[cn.CD_NPUSH])
    if npush > 0:
        f = 0.0
        for e in range(npush):
            s0 = cdev[cn.CD_PUSH + 3 * e]
            if s0 <= k < s0 + cdev[cn.CD_PUSH + 3 * e + 1]:
                f += cdev[cn.CD_PUSH + 3 * e + 2]
        hat = idx[I_HAT]
        xfrc[hat, 0] = f
        aux[A_PUSH] = f


@step_jit
def act(obs, aux, moment, mus, mstate, stim_in, use_reflex, t, dt, rp, ro, bw_over_hat, bw,
        dsteps, buf, gait, joint_inertia, limits, limit_cap, qfrc, idx, task, met, cmus, cdev,
        cst, hbuf, xfrc, recorded, residual=False, terms=None, stim_buf=None) -> None:
    """Apply torques, compute stimulations, metabolic rates (``met``: metabolics.muscle_table),
    advance muscle states, score the step.

    The metabolic rates cost about as much as the rest of the step's kernel work: both are
    computed when ``recorded`` (a recorded row, the env), otherwise only the one that the
    effort term scores (none for a force or activation effort; the other is left NaN).

    Stimulation: ``use_reflex`` False takes ``stim_in`` (clipped to [0.01, 1]); True runs the
    reflexes and, with ``residual``, adds ``stim_in`` to their stimulation (clipped again).
    ``cmus``, ``cdev``, ``cst``, ``hbuf``: the conditions' arrays and state
    (geyer_env.conditions); ``xfrc``: MuJoCo's xfrc_applied (a push writes the HAT's row).
    ``terms``: when given, the episode sums of the fitness' terms (fitness.TERMS) grow by this
    step's. ``stim_buf``: None with 14 muscles (the stimulations are computed in place in
    aux[A_STIM:A_STIM + 14]); with 18 (``mstate`` has 18 columns) a work array of 18 floats
    for them, copied into the aux vector's two blocks at the end."""
    n = mstate.shape[1]
    for k in range(qfrc.shape[0]):
        qfrc[k] = 0.0
    for leg in range(2):
        for j in range(3):
            tau_m = 0.0
            for m in range(7):
                tau_m += moment[leg, m, j] * aux[A_FMTU + 7 * leg + m]
            for m in range(7, moment.shape[1]):  # RF, BFSH (rf_bfsh set)
                tau_m += moment[leg, m, j] * aux[A_X_FMTU + 2 * leg + m - 7]
            tau_l = soft_limit_torque(obs[ob.PHI + 3 * leg + j], obs[ob.DPHI + 3 * leg + j],
                                      limits[j, 0], limits[j, 1], joint_inertia[j], dt,
                                      limit_cap)
            aux[A_TAU_M + 3 * leg + j] = tau_m
            aux[A_TAU_LIM + 3 * leg + j] = tau_l
            sign = -1.0 if j == 1 else 1.0
            qfrc[idx[I_DOF + 3 + 3 * leg + j]] = sign * (tau_m + tau_l)
    condition_forces(obs, aux, cdev, cst, dt, qfrc, xfrc, idx)

    if stim_buf is None:  # 14 muscles (compiled apart: the branch is pruned)
        stim = aux[A_STIM:A_STIM + 14]
    else:
        stim = stim_buf
    if use_reflex:  # the reflexes, plus ``stim_in`` as a residual (zeros: exactly the reflexes)
        reflex_step(obs, t, dt, rp, ro, bw_over_hat, bw, dsteps, buf, gait, stim)
        if residual:
            for i in range(n):
                s = stim[i] + stim_in[i]
                stim[i] = 0.01 if s < 0.01 else (1.0 if s > 1.0 else s)
        for leg in range(2):
            aux[A_STANCE + leg] = gait[G_STANCE + leg]
            aux[A_TRAILING + leg] = gait[G_TRAILING + leg]
            aux[A_THETA_TO + leg] = gait[G_THETA_TO + leg]
    else:
        for i in range(n):
            s = stim_in[i]
            stim[i] = 0.01 if s < 0.01 else (1.0 if s > 1.0 else s)
    condition_stim(obs, aux, stim, cmus, cdev, cst, hbuf)

    kind = int(task[T_EFFORT_KIND])
    if recorded:
        which = MET_BOTH
    elif kind == 1:
        which = MET_UMBERGER
    elif kind == 2:
        which = MET_WANG
    else:
        which = MET_NONE
    e_umb = BASAL_UMBERGER * task[T_BODY_MASS]
    e_wang = BASAL_WANG * task[T_BODY_MASS]
    if which != MET_NONE:
        for i in range(n):
            u, w = muscle_rates(stim[i], mstate[0, i], mstate[1, i],
                                aux[slot(A_VCE, A_X_VCE, i)], aux[slot(A_FMTU, A_X_FMTU, i)],
                                mus, met, i, which)
            e_umb += u
            e_wang += w
    aux[A_MET_UMB] = e_umb if which & MET_UMBERGER else math.nan
    aux[A_MET_WANG] = e_wang if which & MET_WANG else math.nan

    for i in range(n):
        a = mstate[0, i]
        tau = mus[P_TAU_ACT, i] if stim[i] > a else mus[P_TAU_DEACT, i]
        mstate[0, i] = a + dt * (stim[i] - a) / tau
        mstate[1, i] = mstate[1, i] + dt * aux[slot(A_VCE, A_X_VCE, i)]
    if stim_buf is not None:  # the stimulations into the aux vector's two blocks
        for i in range(n):
            aux[slot(A_STIM, A_X_STIM, i)] = stim[i]

    if kind == 0:
        effort = aux[A_EFFORT]
    elif kind == 1:
        effort = e_umb / task[T_POWER_NORM]
    elif kind == 2:
        effort = e_wang / task[T_POWER_NORM]
    else:  # mean A^p over the muscles, this step's activations (before the update)
        p = ACTIVATION_POWER[kind]
        effort = 0.0
        for i in range(n):
            effort += aux[slot(A_ACT, A_X_ACT, i)] ** p
        effort /= n
    eta = 0.0  # |a_head| / g, computed where it is recorded or scored (else aux holds NaN)
    if recorded or task[T_W_HEAD] > 0.0:
        ahx, ahz = head_acceleration(aux[A_HAT_ACC], aux[A_HAT_ACC + 1], obs[ob.THETA],
                                     obs[ob.DTHETA], aux[A_HAT_ACC + 2], task[T_HEAD_HEIGHT])
        aux[A_HEAD_ACC] = math.sqrt(ahx * ahx + ahz * ahz)
        eta = aux[A_HEAD_ACC] * task[T_BODY_MASS] / task[T_BODY_WEIGHT]
    else:
        aux[A_HEAD_ACC] = math.nan
    fz_r = aux[A_GRF + 1] + aux[A_GRF + 3]  # each foot's vertical force, heel + ball [N]
    fz_l = aux[A_GRF + 5] + aux[A_GRF + 7]
    lam = gam = lam_a = 0.0
    if task[T_W_LIMIT] > 0.0 or task[T_W_GRF] > 0.0 or task[T_W_ANKLE_LIMIT] > 0.0:
        lam, gam, lam_a = gait_measures(aux[A_TAU_LIM + 1], aux[A_TAU_LIM + 4], fz_r, fz_l,
                                        task, aux[A_TAU_LIM], aux[A_TAU_LIM + 3])
    alpha = 0.0
    if task[T_W_ACTIVATION] > 0.0:
        for i in range(n):
            alpha += aux[slot(A_ACT, A_X_ACT, i)] ** 3
        alpha /= n
    r, alive, speed, effort, gpen = step_reward(aux[A_HIP + 2], effort, dt, task, lam, gam, eta,
                                                lam_a, alpha, terms, fz_r, fz_l)
    aux[A_R_GAIT] = gpen
    aux[A_REWARD] = r
    aux[A_R_ALIVE] = alive
    aux[A_R_SPEED] = speed
    aux[A_R_EFFORT] = effort
    cst[cn.CS_STEP] += 1.0


@step_jit
def apply_contact(cp, cstate, cwork, site_xpos, xipos, xfrc, idx) -> None:
    """Geyer contact: put this step's point forces on the feet, then update stick/slip modes.

    Each foot gets the summed force and its moment about the foot's COM in ``xfrc_applied``
    (overwritten every step). Does nothing with MuJoCo's contact.
    """
    if cp[C_MODEL] != 1.0:
        return
    for leg in range(2):
        foot = idx[I_FOOT + leg]
        fx = 0.0
        fz = 0.0
        ty = 0.0
        for p in range(2):
            pt = 2 * leg + p
            site = idx[I_SITE + pt]
            rx = site_xpos[site, 0] - xipos[foot, 0]
            rz = site_xpos[site, 2] - xipos[foot, 2]
            fx += cwork[pt, 2]
            fz += cwork[pt, 3]
            ty += rz * cwork[pt, 2] - rx * cwork[pt, 3]
            update_mode(cwork[pt, 2], cwork[pt, 3], cwork[pt, 0], cwork[pt, 1], cstate, pt, cp)
        for k in range(6):
            xfrc[foot, k] = 0.0
        xfrc[foot, 0] = fx
        xfrc[foot, 2] = fz
        xfrc[foot, 4] = ty


@step_jit
def check_cutoffs(obs, qpos, aux, t, kp, kstate, idx) -> int:
    """The early cut-off rules (geyer_env.cutoffs) on the sensed state; 0 or a rule index+1."""
    return co.check(obs, qpos, aux[A_HIP], aux[A_HIP + 1], aux[A_CONTACT:A_CONTACT + 2], t, kp,
                    kstate, idx[I_QPOS + 3:I_QPOS + 9])


# ---- MuJoCo C functions called from compiled code -----------------------------------------------
_LIB = LIBMUJOCO


class _MjFunction(types.WrapperAddressProtocol):
    """A MuJoCo C function ``void f(const mjModel*, mjData*)`` as a numba first-class function.

    Passing the address at run time (rather than as a compiled-in constant) keeps the compiled
    loop cacheable across processes.
    """

    def __init__(self, name: str) -> None:
        self._addr = ctypes.cast(getattr(_LIB, name), ctypes.c_void_p).value

    def __wrapper_address__(self) -> int:
        return self._addr

    def signature(self):
        return types.void(types.intp, types.intp)


MJ_STEP1 = _MjFunction("mj_step1")
MJ_STEP2 = _MjFunction("mj_step2")
MJ_STEP = _MjFunction("mj_step")


def new_scratch(n_muscles: int = 14) -> tuple:
    """Work arrays of :func:`run_steps` (compiled code allocates nothing): no stimulation
    input (14 or 18), one leg's MTU lengths (7 or 9), Geyer contact point x, vx, Fx, Fz (4, 4),
    the stimulations of an 18-muscle model (act's ``stim_buf``; None with 14)."""
    return (np.zeros(n_muscles), np.empty(n_muscles // 2), np.zeros((4, 4)),
            None if n_muscles == 14 else np.zeros(n_muscles))


@step_jit
def run_steps(step1, step2, m_ptr, d_ptr, n_steps, k0, dt, qpos, qvel, qacc, sensordata, xpos,
              site_xpos, xipos, cvel, subtree_com, body_mass, qfrc, idx, mus, geometry,
              l_mtu_ref, mstate, bw, bw_over_hat, rp, ro, dsteps, buf, gait, joint_inertia,
              limits, limit_cap, task, term, obs, aux, moment, rec, rec_every, grf_full, cp,
              cstate, xfrc, kp, kstate, total, met, cmus, cdev, cst, hbuf, applied, scratch,
              terms):
    """Advance up to ``n_steps`` steps from global step ``k0`` with the reflex controller.

    Records a row ``[t, obs, aux, qpos, qvel]`` every ``rec_every`` steps into ``rec`` (row
    ``(k - k0) // rec_every``), the vertical GRF per foot of every step into ``grf_full`` and
    the forces handed to MuJoCo each step, ``[qfrc_applied, xfrc_applied.ravel()]``, into
    ``applied`` (what :func:`replay_steps` needs to repeat the walk), when those arrays are
    non-empty. ``total`` is the return so far (summed on step by step, in
    the same order as the Gymnasium env does). ``scratch`` is :func:`new_scratch`'s
    (no_stim, lm, cwork, stim_buf); ``terms`` the episode sums of the fitness' terms
    (fitness.TERMS and, in the self-selected speed mode, its accumulators, fitness.N_ACC long),
    added to step by step; that mode also keeps the return before each step's reward in
    ``terms[ACC_PREV_TOTAL]`` (for the terminal effort, fitness.end_episode). Returns (steps
    done, stop code, return).
    """
    no_stim, lm, cwork, stim_buf = scratch
    for s in range(n_steps):
        k = k0 + s
        t = k * dt
        step1(m_ptr, d_ptr)
        sense(qpos, qvel, qacc, sensordata, xpos, site_xpos, xipos, cvel, subtree_com, body_mass,
              idx, mus, geometry, l_mtu_ref, mstate, bw, term, obs, aux, moment, lm, cp, cstate,
              cwork)
        if aux[A_DONE] == 0.0:
            cut = check_cutoffs(obs, qpos, aux, t, kp, kstate, idx)
            if cut:
                aux[A_DONE] = FIRST_CUTOFF - 1 + cut
        if aux[A_DONE] != 0.0:
            return s, int(aux[A_DONE]), total
        recorded = rec.shape[0] > 0 and s % rec_every == 0
        act(obs, aux, moment, mus, mstate, no_stim, True, t, dt, rp, ro, bw_over_hat, bw,
            dsteps, buf, gait, joint_inertia, limits, limit_cap, qfrc, idx, task, met, cmus,
            cdev, cst, hbuf, xfrc, recorded, False, terms, stim_buf)
        apply_contact(cp, cstate, cwork, site_xpos, xipos, xfrc, idx)
        if task[T_SPEED_MODE] != 0.0:
            terms[ACC_PREV_TOTAL] = total
        total += aux[A_REWARD]
        if grf_full.shape[0] > 0:
            grf_full[s, 0] = obs[ob.LOAD]
            grf_full[s, 1] = obs[ob.LOAD + 1]
        if rec.shape[0] > 0 and s % rec_every == 0:
            row = rec[s // rec_every]
            row[0] = t
            c = 1
            for src in (obs, aux, qpos, qvel):  # element by element: no temporary array
                for i in range(src.shape[0]):
                    row[c + i] = src[i]
                c += src.shape[0]
        if applied.shape[0] > 0:
            log_applied(applied[s], qfrc, xfrc)
        step2(m_ptr, d_ptr)
    return n_steps, 0, total


@step_jit
def log_applied(row, qfrc, xfrc) -> None:
    """``row`` <- [qfrc_applied, xfrc_applied row by row]."""
    nv = qfrc.shape[0]
    for i in range(nv):
        row[i] = qfrc[i]
    for b in range(xfrc.shape[0]):
        for c in range(6):
            row[nv + 6 * b + c] = xfrc[b, c]


@step_jit
def replay_steps(step, m_ptr, d_ptr, applied, qfrc, xfrc, call_step) -> None:
    """``step(m, d)`` once per row of ``applied`` (logged by :func:`run_steps`), with that
    row's forces copied into ``qfrc_applied``/``xfrc_applied`` first: from the walk's initial
    state this repeats the walk bit for bit, with nothing but MuJoCo in the loop.
    ``call_step=False`` does only the copies (their cost, for the bench)."""
    nv = qfrc.shape[0]
    nb = xfrc.shape[0]
    for k in range(applied.shape[0]):
        row = applied[k]
        for i in range(nv):
            qfrc[i] = row[i]
        for b in range(nb):
            for c in range(6):
                xfrc[b, c] = row[nv + 6 * b + c]
        if call_step:
            step(m_ptr, d_ptr)
