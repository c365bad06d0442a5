"""Geyer & Herr (2010) reflex laws with neural delays, as a compiled step function.

The controller reads only the observation vector (``geyer_env.observation``) and its own state:
ring buffers of past sensor samples (one per delayed signal and leg) and the gait state
(stance flags, take-off trunk angle, touchdown times, filtered loads). The same function runs
inside the fast simulation kernel and behind :class:`ReflexPolicy`, the Gymnasium policy.

Delays (GH10 round-trip values): 20 ms for the ankle muscles' signals (F_SOL, F_GAS, l_TA),
10 ms for the knee (F_VAS, knee angle and rate), 5 ms for the hip and trunk (F_HAM, F_GLU,
l_HFL, l_HAM, theta, dtheta, leg load, and the hip rate of the ``swing_retraction_drive`` option).
With the rf_bfsh muscle set, RF's length is a hip-level signal (5 ms, as HAM's and HFL's, the
other thigh muscles that span the hip), BFSH reads HAM's force (5 ms) and both read the knee
rate on its 10 ms line. The SCONE ingredients of that set (``G_HAMRF``, ``G_RF_stance``; off at 0)
read HAM's length on its 5 ms line and the stance balance PD's own delayed trunk signals.
A delay of n = round(delay/dt) steps returns at step k the sample written at step k - n.
Ground-force signals already arrive one step late (the contact solve of a step is known after
it), so their buffers hold one step less and their total delay is exactly the nominal one.
"""

from __future__ import annotations

import math

import numpy as np

from geyer_env import observation as ob
from geyer_env.compiled import step_jit
from geyer_env.controllers import params as pr
from geyer_env.muscles import GAS, GLU, HAM, HFL, N_MUSCLES, SOL, TA, VAS

# Delayed signals per leg (rows of the ring buffer).
D_F_SOL, D_F_GAS, D_L_TA, D_F_VAS, D_PHI_K, D_DPHI_K, D_F_HAM, D_F_GLU, D_L_HFL, D_L_HAM, \
    D_THETA, D_DTHETA, D_LOAD, D_GRF, D_STANCE, D_DPHI_H, D_L_RF = range(17)
N_SIGNALS = 17

# Gait state vector (float64).
G_STANCE = 0        # 2: delayed stance flags used by the reflexes (right, left)
G_TRAILING = 2      # 2: 1 for the trailing leg in double support (the DS_i of the laws)
G_THETA_TO = 4      # 2: trunk pitch latched at the leg's last take-off [rad]
G_TD_TIME = 6       # 2: time of the leg's last touchdown [s]
G_LOAD_FILT = 8     # 2: low-pass filtered vertical load [BW]
G_HEAD = 10         # ring-buffer write position
G_STARTED = 11      # 0 before the first step
G_TIME = 12         # controller time [s]
G_TOUCHDOWNS = 13   # 2: number of touchdowns per leg (debounced: after >= 50 ms of swing)
G_SWING_START = 15  # 2: time the leg last left the ground [s]
N_GAIT = 17

#: Vertical load (N) above which a foot counts as on the ground.
CONTACT_THRESHOLD_N = 1.0
#: Minimum swing time for a touchdown to count as a new step (ignores contact flicker) [s].
MIN_SWING_FOR_STEP_S = 0.05


def delay_steps(dt: float, options: np.ndarray, grf_lag: int = 1,
                delay_factor: float = 1.0) -> np.ndarray:
    """Ring-buffer lag (in steps) of each delayed signal for time step ``dt`` [s].

    ``grf_lag``: steps by which ground-force samples already arrive late (1 with MuJoCo's
    contact, whose forces are known after the step; 0 with Geyer's contact law).
    ``delay_factor``: scales every nominal neural delay (20/10/5 ms, the contralateral-load and
    stance-flag delays) before rounding to steps, e.g. a condition's ``neural.delay_factor``.
    """
    f = float(delay_factor)
    long_n = round(0.020 * f / dt)
    mid_n = round(0.010 * f / dt)
    short_n = round(0.005 * f / dt)
    n = np.zeros(N_SIGNALS, dtype=np.int64)
    n[[D_F_SOL, D_F_GAS, D_L_TA]] = long_n
    n[[D_F_VAS, D_PHI_K, D_DPHI_K]] = mid_n
    n[[D_F_HAM, D_F_GLU, D_L_HFL, D_L_HAM, D_THETA, D_DTHETA, D_DPHI_H, D_L_RF]] = short_n
    # Ground-force signals may arrive late already.
    n[D_LOAD] = max(short_n - grf_lag, 0)
    n[D_GRF] = max(round(options[pr.O_CONTRA_DELAY] * 1e-3 * f / dt) - grf_lag, 0)
    n[D_STANCE] = max(round(options[pr.O_STANCE_DELAY] * 1e-3 * f / dt) - grf_lag, 0)
    return n


def new_state(dt: float, options: np.ndarray, grf_lag: int = 1,
              delay_factor: float = 1.0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Fresh controller state: (delay steps, ring buffer (2, N_SIGNALS, L), gait state)."""
    n = delay_steps(dt, options, grf_lag, delay_factor)
    buf = np.zeros((2, N_SIGNALS, int(n.max()) + 1))
    gait = np.zeros(N_GAIT)
    return n, buf, gait


@step_jit
def _pos(x: float) -> float:
    return x if x > 0.0 else 0.0


@step_jit
def _balance_pd(err: float, rate: float, k_p: float, k_d: float, glu_kp: float) -> tuple:
    """Trunk-balance PD drives [HAM, GLU, HFL] of GH2010's stance hip, before gating:
    [k_p e + k_d de]+ for HAM, [glu_kp k_p e + k_d de]+ for GLU, [-k_p e - k_d de]+ for HFL,
    e = theta - theta_ref [rad] (forward lean positive), de = dtheta/dt [rad/s]."""
    return (_pos(k_p * err + k_d * rate), _pos(glu_kp * k_p * err + k_d * rate),
            _pos(-k_p * err - k_d * rate))


@step_jit
def _clip_stim(x: float) -> float:
    if x < 0.01:
        return 0.01
    if x > 1.0:
        return 1.0
    return x


@step_jit
def reflex_step(obs: np.ndarray, t: float, dt: float, rp: np.ndarray, ro: np.ndarray,
                bw_over_hat_weight: float, bw: float, n: np.ndarray, buf: np.ndarray,
                gait: np.ndarray, stim: np.ndarray) -> None:
    """One controller step: push sensors, update the gait state, write 14 (or 18)
    stimulations.

    ``obs``: observation vector (see geyer_env.observation); ``t``: time [s]; ``rp``: reflex
    parameters in REFLEX_NAMES order (ReflexParams.controller_vector: with 18 muscles the
    swing-knee gains KNEE_NAMES follow); ``ro``: option vector; ``bw_over_hat_weight``: body
    weight / HAT weight; ``bw``: body weight [N]. ``stim`` receives S in [0.01, 1]; its length
    says the muscle set (18: RF and BFSH at 14 + 2 leg + 0, 1, their swing laws in
    :func:`_knee`; with G_HAMRF > 0 RF's swing drive loses G_HAMRF [l_HAM - l_off_HAMRF]+, and
    with G_RF_stance > 0 RF in stance is S0 + G_RF_stance pd_hfl gate, HFL's gated balance term).
    """
    extra = stim.shape[0] > N_MUSCLES
    L = buf.shape[2]
    head = int(gait[G_HEAD])
    s0 = 0.01
    contact_bw = CONTACT_THRESHOLD_N / bw

    # -- 1. sensor samples of this step, per leg --------------------------------------------
    for leg in range(2):
        o = leg * 7
        load = obs[ob.LOAD + leg]
        if ro[pr.O_LOAD_FILTER] > 0.0:
            if gait[G_STARTED] == 0.0:
                gait[G_LOAD_FILT + leg] = load
            else:  # exact first-order hold: stable for any dt / tau
                alpha = 1.0 - math.exp(-dt / (ro[pr.O_LOAD_FILTER] * 1e-3))
                gait[G_LOAD_FILT + leg] += alpha * (load - gait[G_LOAD_FILT + leg])
            load = gait[G_LOAD_FILT + leg]
        b = buf[leg]
        b[D_F_SOL, head] = obs[ob.F + o + SOL]
        b[D_F_GAS, head] = obs[ob.F + o + GAS]
        b[D_L_TA, head] = obs[ob.L + o + TA]
        b[D_F_VAS, head] = obs[ob.F + o + VAS]
        b[D_PHI_K, head] = obs[ob.PHI + 3 * leg + 1]
        b[D_DPHI_K, head] = obs[ob.DPHI + 3 * leg + 1]
        b[D_F_HAM, head] = obs[ob.F + o + HAM]
        b[D_F_GLU, head] = obs[ob.F + o + GLU]
        b[D_L_HFL, head] = obs[ob.L + o + HFL]
        b[D_L_HAM, head] = obs[ob.L + o + HAM]
        b[D_THETA, head] = obs[ob.THETA]
        b[D_DTHETA, head] = obs[ob.DTHETA]
        b[D_LOAD, head] = load
        b[D_GRF, head] = obs[ob.GRF + leg]
        b[D_STANCE, head] = 1.0 if obs[ob.LOAD + leg] > contact_bw else 0.0
        b[D_DPHI_H, head] = obs[ob.DPHI + 3 * leg + 2]
        if extra:
            b[D_L_RF, head] = obs[ob.L_X + 2 * leg]
        if gait[G_STARTED] == 0.0 and ro[pr.O_DELAY_INIT] == 1.0:
            for k in range(N_SIGNALS):
                for j in range(L):
                    b[k, j] = b[k, head]

    # delayed value of signal k of a leg
    def delayed(leg: int, k: int) -> float:
        return buf[leg, k, (head - n[k]) % L]

    # -- 2. gait state: stance, take-off latch, touchdowns, trailing leg ----------------------
    for leg in range(2):
        now = delayed(leg, D_STANCE)
        if gait[G_STARTED] == 0.0:
            gait[G_STANCE + leg] = now
            gait[G_THETA_TO + leg] = obs[ob.THETA]
            gait[G_TD_TIME + leg] = -1.0 if now > 0.5 else -2.0
            gait[G_SWING_START + leg] = -1.0
        before = gait[G_STANCE + leg]
        if before > 0.5 and now < 0.5:  # take-off
            gait[G_THETA_TO + leg] = delayed(leg, D_THETA)
            gait[G_SWING_START + leg] = t
        elif before < 0.5 and now > 0.5:  # touchdown
            gait[G_TD_TIME + leg] = t
            if t - gait[G_SWING_START + leg] >= MIN_SWING_FOR_STEP_S:
                gait[G_TOUCHDOWNS + leg] += 1.0
        gait[G_STANCE + leg] = now
    ds = gait[G_STANCE] > 0.5 and gait[G_STANCE + 1] > 0.5
    gait[G_TRAILING] = 0.0
    gait[G_TRAILING + 1] = 0.0
    if ds:
        if ro[pr.O_TRAILING] == 0.0:  # ankle_behind
            trailing = 0 if obs[ob.ANKLE_X] < obs[ob.ANKLE_X + 1] else 1
        else:  # touchdown_order: the leg that touched down first
            trailing = 0 if gait[G_TD_TIME] < gait[G_TD_TIME + 1] else 1
        gait[G_TRAILING + trailing] = 1.0

    # -- 3. reflex laws ---------------------------------------------------------------------
    G_SOL = rp[0]
    G_TA = rp[1]
    l_off_TA = rp[2]
    G_SOLTA = rp[3]
    G_GAS = rp[4]
    S0_VAS = rp[5]
    G_VAS = rp[6]
    k_phi = rp[7]
    phi_k_off = rp[8]
    S0_BAL = rp[9]
    k_p = rp[10]
    theta_ref = rp[11]
    k_d = rp[12]
    k_bw = rp[13]
    delta_S = rp[14]
    G_HAM = rp[15]
    G_GLU = rp[16]
    G_HFL = rp[17]
    l_off_HFL = rp[18]
    G_HAMHFL = rp[19]
    l_off_HAM = rp[20]
    k_lean = rp[21]

    for leg in range(2):
        o = leg * 7
        rf_stance = s0  # RF in stance (rf_bfsh set): S0, or with G_RF_stance its balance share
        ta_len = delayed(leg, D_L_TA) - l_off_TA
        if ro[pr.O_TA_RECT] == 1.0:
            ta_len = _pos(ta_len)
        ta_lfb = G_TA * ta_len
        if gait[G_STANCE + leg] > 0.5:
            dsi = gait[G_TRAILING + leg]
            f_sol = delayed(leg, D_F_SOL)
            stim[o + SOL] = s0 + G_SOL * f_sol
            stim[o + TA] = s0 + ta_lfb - G_SOLTA * f_sol
            stim[o + GAS] = s0 + G_GAS * delayed(leg, D_F_GAS)
            phi_k = delayed(leg, D_PHI_K)
            dphi = 0.0
            if phi_k > phi_k_off and delayed(leg, D_DPHI_K) > 0.0:
                dphi = phi_k - phi_k_off
            f_contra = delayed(1 - leg, D_GRF)
            stim[o + VAS] = (S0_VAS + G_VAS * delayed(leg, D_F_VAS) - k_phi * dphi
                             - k_bw * f_contra * dsi)
            # trunk balance, gated by this leg's load
            load = delayed(leg, D_LOAD)
            if ro[pr.O_GATING] == 0.0:
                gate = load * bw_over_hat_weight
                gate = 0.0 if gate < 0.0 else (1.0 if gate > 1.0 else gate)
            else:
                gate = k_bw * load
            pd_ham, pd_glu, pd_hfl = _balance_pd(delayed(leg, D_THETA) - theta_ref,
                                                 delayed(leg, D_DTHETA), k_p, k_d,
                                                 ro[pr.O_GLU_KP])
            if ro[pr.O_S0_IN_GATE] == 1.0:
                ham = (S0_BAL + pd_ham) * gate
                glu = (S0_BAL + pd_glu) * gate
                hfl = (S0_BAL + pd_hfl) * gate
            else:
                ham = S0_BAL + pd_ham * gate
                glu = S0_BAL + pd_glu * gate
                hfl = S0_BAL + pd_hfl * gate
            # rf_bfsh, SCONE's stance RF: S0 + G_RF_stance pd_hfl gate (the gated PD term only,
            # whatever s0_bal_in_gate says); skipped at 0 so that the stimulation stays S0
            if extra and rp[pr.K_G_RF_ST] != 0.0:
                rf_stance = _clip_stim(s0 + rp[pr.K_G_RF_ST] * pd_hfl * gate)
            # leading leg in double support: the other leg is the trailing one
            lead = ro[pr.O_LEAD_DRIVE] * gait[G_TRAILING + 1 - leg]
            stim[o + HAM] = ham + lead
            stim[o + GLU] = glu - delta_S * dsi + lead
            stim[o + HFL] = hfl + delta_S * dsi
        else:
            stim[o + SOL] = s0
            stim[o + GAS] = s0
            stim[o + VAS] = s0
            stim[o + TA] = s0 + ta_lfb
            hfl_len = delayed(leg, D_L_HFL) - l_off_HFL
            ham_len = delayed(leg, D_L_HAM) - l_off_HAM
            if ro[pr.O_HFL_RECT] == 1.0:
                hfl_len = _pos(hfl_len)
            if ro[pr.O_HFL_RECT] == 1.0 or ro[pr.O_HAM_RECT] == 1.0:
                ham_len = _pos(ham_len)
            lean = ro[pr.O_KLEAN_SIGN] * k_lean * (gait[G_THETA_TO + leg] - theta_ref)
            stim[o + HFL] = s0 + lean + G_HFL * hfl_len - G_HAMHFL * ham_len
            stim[o + GLU] = s0 + G_GLU * delayed(leg, D_F_GLU)
            stim[o + HAM] = s0 + G_HAM * delayed(leg, D_F_HAM)
            if ro[pr.O_SWING_RET] > 0.0 and delayed(leg, D_DPHI_H) > 0.0:  # retracting
                stim[o + GLU] += ro[pr.O_SWING_RET]
        for m in range(7):
            stim[o + m] = _clip_stim(stim[o + m])
        if extra:
            x = N_MUSCLES + 2 * leg
            if gait[G_STANCE + leg] > 0.5:
                stim[x] = rf_stance
                stim[x + 1] = s0
            else:
                rf, bfsh = _knee(delayed(leg, D_L_RF), delayed(leg, D_F_HAM),
                                 delayed(leg, D_DPHI_K), rp, ro)
                # SCONE's HAM->RF inhibition, as G_HAMHFL on HFL: - G_HAMRF [l_HAM - l_off]+
                if rp[pr.K_G_HAMRF] != 0.0:
                    rf -= rp[pr.K_G_HAMRF] * _pos(delayed(leg, D_L_HAM) - rp[pr.K_L_OFF_HAMRF])
                stim[x] = _clip_stim(s0 + rf)
                stim[x + 1] = _clip_stim(s0 + bfsh)

    gait[G_HEAD] = (head + 1) % L
    gait[G_STARTED] = 1.0
    gait[G_TIME] = t + dt


@step_jit
def _knee(l_rf: float, f_ham: float, dphi_k: float, rp: np.ndarray, ro: np.ndarray) -> tuple:
    """Swing drives of (RF, BFSH) above S0 from delayed signals: RF's length l_RF [l_opt],
    HAM's force F_HAM [F_max], the knee rate dphi_k [rad/s] (Geyer sign: > 0 extending).

    RF: ``rf_swing_law`` "length": G_RF [l_RF - l_off_RF]+; "knee_velocity":
    G_RF_knee_v [-dphi_k]+ (brakes knee flexion). BFSH: ``bfsh_swing_law`` "ham_force":
    G_BFSH [F_HAM - F_off_BFSH]+ (with HAM, stops the leg in late swing); "knee_velocity":
    G_BFSH_knee_v [dphi_k]+ (brakes knee extension). The caller subtracts the HAM->RF
    inhibition (G_HAMRF) from RF's drive."""
    if ro[pr.O_RF_LAW] == 0.0:
        rf = rp[pr.K_G_RF] * _pos(l_rf - rp[pr.K_L_OFF_RF])
    else:
        rf = rp[pr.K_G_RF_V] * _pos(-dphi_k)
    if ro[pr.O_BFSH_LAW] == 0.0:
        bfsh = rp[pr.K_G_BFSH] * _pos(f_ham - rp[pr.K_F_OFF_BFSH])
    else:
        bfsh = rp[pr.K_G_BFSH_V] * _pos(dphi_k)
    return rf, bfsh


class ReflexPolicy:
    """The GH10 reflex controller as a policy on the Gymnasium observation.

    ``policy(obs)`` returns the 14 (18 with the rf_bfsh set) stimulations for the current
    step and advances the controller's delay lines by one time step, so call it exactly once
    per environment step (frame_skip 1). Driving ``geyer_env/Walker-v0`` with it reproduces
    the fast simulation path exactly.
    """

    def __init__(self, params: pr.ReflexParams, dt: float, body_weight: float,
                 hat_weight: float, grf_lag: int = 1, delay_factor: float = 1.0) -> None:
        self.params = params
        self.dt = float(dt)
        self.delay_factor = float(delay_factor)
        self.rp = params.controller_vector()
        self.ro = params.option_vector()
        self.n_muscles = params.n_muscles
        self.bw = float(body_weight)
        self.bw_over_hat = float(body_weight / hat_weight)
        self.grf_lag = grf_lag
        self.reset()

    def reset(self) -> None:
        """Empty the delay lines and forget the gait state (start of an episode)."""
        self.n, self.buf, self.gait = new_state(self.dt, self.ro, self.grf_lag,
                                                self.delay_factor)
        self.t = 0.0
        self.step_index = 0

    def __call__(self, obs: np.ndarray) -> np.ndarray:
        stim = np.empty(self.n_muscles)
        t = self.step_index * self.dt
        reflex_step(np.ascontiguousarray(obs, dtype=np.float64), t, self.dt, self.rp, self.ro,
                    self.bw_over_hat, self.bw, self.n, self.buf, self.gait, stim)
        self.step_index += 1
        return stim


__all__ = ["ReflexPolicy", "reflex_step", "new_state", "delay_steps"]
