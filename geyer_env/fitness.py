"""Gait fitness, first version: the per-step reward whose episode sum is the fitness.

Following the thesis (section 3.2.1), the fitness rewards time alive and penalises the distance
to the target speed and the muscle effort; 100 is the unreachable best (alive for the whole
episode, at exactly the target speed, with no muscle force):

    r_k = 100 * dt / T * (1 - w_speed * min(((v - v_target) / v_target)^2, 1) - w_effort * e)

with v the forward velocity of the hip [m/s], T the episode duration [s] and e the effort: by
default the mean normalised muscle force sum_m F_m / F_max,m / 14 (the thesis' "sum of muscle
forces" proxy), or a metabolic rate over m g v_target (Task.effort).
The weights keep survival worth more than both penalties together.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import njit

# Layout of the task vector handed to the kernel.
T_TARGET_SPEED, T_DURATION, T_W_SPEED, T_W_EFFORT, T_EFFORT_KIND, T_POWER_NORM, T_BODY_MASS = \
    range(7)
#: Effort terms: the thesis' muscle-force proxy, or a metabolic model (geyer_env.metabolics).
EFFORTS = ("force", "umberger", "wang")


@dataclass(frozen=True)
class Task:
    """What the episode is scored against.

    ``effort``: "force" (mean F_MTU/F_max over the 14 muscles, the thesis' proxy) or a
    metabolic rate, "umberger" (2003) or "wang" (2012), made dimensionless as
    E_dot / (m g v_target), a cost of transport per step.
    """

    target_speed: float = 1.3   # m/s
    duration: float = 10.0      # s, the episode length T
    w_speed: float = 0.3
    w_effort: float = 0.2
    effort: str = "force"

    def __post_init__(self) -> None:
        if self.effort not in EFFORTS:
            from geyer_env.errors import ConfigError

            raise ConfigError(f"effort = {self.effort!r} is not one of: {', '.join(EFFORTS)}")

    def vector(self, body_mass: float = 80.0, g: float = 9.81) -> np.ndarray:
        return np.array([self.target_speed, self.duration, self.w_speed, self.w_effort,
                         float(EFFORTS.index(self.effort)),
                         body_mass * g * self.target_speed, body_mass])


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
