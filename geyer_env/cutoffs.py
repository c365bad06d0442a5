"""Early cut-offs of an optimisation trial (thesis section 3.2.2).

A trial is stopped as soon as one rule predicts that it will not be interesting; the trial's
fitness is then the reward collected so far, and the rule and time are recorded.

* ``posture``: trunk pitch outside [trunk_min_deg, trunk_max_deg] or hip below
  min_hip_height_m (a collapse is coming);
* ``hip_window``: the hip more than hip_window_m ahead of or behind a point moving at the target
  speed from the hip's start position (the thesis: target speed x time +- 0.3 m);
* ``touchdown_angle`` / ``liftoff_angle``: the foot's pitch (toe-down positive, against the
  ground) outside its window at a touchdown (after >= 50 ms of swing) or at the lift-off that
  starts a swing (checked once the swing has lasted 50 ms, so toe-off contact flicker does not
  count);
* ``behind_best``: the cumulative fitness more than behind_best_margin below the best trial's at
  the same time (checked every simulated second, see Simulation.run).

In the self-selected speed mode (geyer_env.fitness) no rule assumes a target speed:
``hip_window`` is one-sided, the hip more than hip_window_m behind a point moving at v_min
(``Cutoffs.vector(v_min, lower_only=True)``; no upper bound, the walker may go as fast as it
likes); ``behind_best`` compares the return had the episode ended at that second, i.e. with the
cost per distance of the walk so far (fitness.distance_effort) taken off, in both traces; the
other rules do not depend on speed and are unchanged.

The windows were chosen around the gait of Table I with wide margins (measured: trunk 0-16 deg,
hip >= 0.93 m, foot -19 to -21 deg at heel strike and 58-66 deg at toe-off) and are stored with
every study. All angles in degrees, lengths in m.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np

from geyer_env import observation as ob
from geyer_env.compiled import step_jit

RULES = ("posture", "hip_window", "touchdown_angle", "liftoff_angle", "behind_best")

# parameter vector layout
(K_ON, K_TRUNK_MIN, K_TRUNK_MAX, K_HIP_MIN, K_WINDOW, K_TD_MIN, K_TD_MAX, K_LO_MIN, K_LO_MAX,
 K_SPEED, K_LOWER_ONLY) = range(11)
# state vector layout (per leg where two)
S_STARTED, S_X0, S_CONTACT, S_SWING_T0, S_LO_ANGLE, S_LO_PENDING = 0, 1, 2, 4, 6, 8
N_STATE = 10
MIN_SWING_S = 0.05
_EPS = 1e-9  # time comparisons of k * dt sums


@dataclass(frozen=True)
class Cutoffs:
    """Windows of the early cut-off rules; ``enabled=False`` turns all of them off."""

    enabled: bool = True
    trunk_min_deg: float = -15.0
    trunk_max_deg: float = 35.0
    min_hip_height_m: float = 0.8
    hip_window_m: float = 0.3
    touchdown_min_deg: float = -45.0
    touchdown_max_deg: float = 15.0
    liftoff_min_deg: float = 10.0
    liftoff_max_deg: float = 85.0
    behind_best_margin: float = 5.0

    def vector(self, target_speed: float, lower_only: bool = False) -> np.ndarray:
        """The rules as the kernel reads them; the hip window moves at ``target_speed``
        [m/s], and with ``lower_only`` bounds the hip from behind only (the self-selected
        mode, ``target_speed`` = v_min)."""
        r = math.radians
        return np.array([float(self.enabled), r(self.trunk_min_deg), r(self.trunk_max_deg),
                         self.min_hip_height_m, self.hip_window_m, r(self.touchdown_min_deg),
                         r(self.touchdown_max_deg), r(self.liftoff_min_deg),
                         r(self.liftoff_max_deg), target_speed, float(lower_only)])

    def to_dict(self) -> dict:
        return asdict(self)


OFF = Cutoffs(enabled=False)


def new_state() -> np.ndarray:
    return np.zeros(N_STATE)


@step_jit
def check(obs: np.ndarray, qpos: np.ndarray, hip_x: float, hip_z: float, contact: np.ndarray,
          t: float, kp: np.ndarray, state: np.ndarray, qadr: np.ndarray) -> int:
    """Index+1 in RULES of the first rule that fires at time ``t`` [s], 0 if none.

    ``contact``: foot-on-ground flags (right, left); ``qadr``: qpos addresses of the three
    hinges of each leg (6: right then left) whose sum with theta is the foot pitch.
    """
    if kp[K_ON] == 0.0:
        return 0
    if state[S_STARTED] == 0.0:
        state[S_STARTED] = 1.0
        state[S_X0] = hip_x
        for leg in range(2):
            state[S_CONTACT + leg] = contact[leg]
            state[S_SWING_T0 + leg] = -1.0
            state[S_LO_PENDING + leg] = 0.0
    theta = obs[ob.THETA]
    if theta < kp[K_TRUNK_MIN] or theta > kp[K_TRUNK_MAX] or hip_z < kp[K_HIP_MIN]:
        return 1
    if kp[K_LOWER_ONLY] != 0.0:
        if hip_x < state[S_X0] + kp[K_SPEED] * t - kp[K_WINDOW]:
            return 2
    elif abs(hip_x - (state[S_X0] + kp[K_SPEED] * t)) > kp[K_WINDOW]:
        return 2
    for leg in range(2):
        foot = theta + qpos[qadr[3 * leg]] + qpos[qadr[3 * leg + 1]] + qpos[qadr[3 * leg + 2]]
        before = state[S_CONTACT + leg]
        now = contact[leg]
        if before < 0.5 and now > 0.5:  # touchdown
            swing = t - state[S_SWING_T0 + leg]
            if state[S_SWING_T0 + leg] >= 0.0 and swing >= MIN_SWING_S - _EPS:
                if foot < kp[K_TD_MIN] or foot > kp[K_TD_MAX]:
                    return 3
            state[S_LO_PENDING + leg] = 0.0
        elif before > 0.5 and now < 0.5:  # lift-off: judged once the swing is real
            state[S_SWING_T0 + leg] = t
            state[S_LO_ANGLE + leg] = foot
            state[S_LO_PENDING + leg] = 1.0
        if (state[S_LO_PENDING + leg] == 1.0 and now < 0.5
                and t - state[S_SWING_T0 + leg] >= MIN_SWING_S - _EPS):
            state[S_LO_PENDING + leg] = 0.0
            lo = state[S_LO_ANGLE + leg]
            if lo < kp[K_LO_MIN] or lo > kp[K_LO_MAX]:
                return 4
        state[S_CONTACT + leg] = now
    return 0
