"""Gait fitness, first version: the per-step reward whose episode sum is the fitness.

Following the thesis (section 3.2.1), the fitness rewards time alive and penalises the distance
to the target speed and the muscle effort; 100 is the unreachable best (alive for the whole
episode, at exactly the target speed, with no muscle force):

    r_k = 100 * dt / T * (1 - w_speed * min(((v - v_target) / v_target)^2, 1) - w_effort * e)

with v the forward velocity of the hip [m/s], T the episode duration [s] and e the mean
normalised muscle force sum_m F_m / F_max,m / 14 (the thesis' "sum of muscle forces" proxy).
The weights keep survival worth more than both penalties together.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import njit

# Layout of the task vector handed to the kernel.
T_TARGET_SPEED, T_DURATION, T_W_SPEED, T_W_EFFORT = range(4)


@dataclass(frozen=True)
class Task:
    """What the episode is scored against."""

    target_speed: float = 1.3   # m/s
    duration: float = 10.0      # s, the episode length T
    w_speed: float = 0.3
    w_effort: float = 0.2

    def vector(self) -> np.ndarray:
        return np.array([self.target_speed, self.duration, self.w_speed, self.w_effort])


@njit(cache=True)
def step_reward(v_forward: float, effort: float, dt: float, task: np.ndarray) -> tuple:
    """Reward of one step and its terms (alive, speed penalty, effort penalty)."""
    scale = 100.0 * dt / task[T_DURATION]
    err = (v_forward - task[T_TARGET_SPEED]) / task[T_TARGET_SPEED]
    pen = err * err
    if pen > 1.0:
        pen = 1.0
    speed = scale * task[T_W_SPEED] * pen
    eff = scale * task[T_W_EFFORT] * effort
    return scale - speed - eff, scale, speed, eff
