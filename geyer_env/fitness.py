"""Gait fitness, first version: the per-step reward whose episode sum is the fitness.

Following the thesis (section 3.2.1), the fitness rewards time alive and penalises the distance
to the target speed and the muscle effort; 100 is the unreachable best (alive for the whole
episode, at exactly the target speed, with no muscle force):

    r_k = 100 * dt / T * (1 - w_speed * min(((v - v_target) / v_target)^2, 1) - w_effort * e
                         - w_limit * lam - w_grf * gam - w_head * eta)

with v the forward velocity of the hip [m/s], T the episode duration [s] and e the effort: by
default the mean normalised muscle force sum_m F_m / F_max,m / 14 (the thesis' "sum of muscle
forces" proxy), a metabolic rate over m g v_target, or the mean squared or cubed muscle
activation sum_m A_m^p / 14, p = 2 or 3 (SCONE's EffortMeasure "SquaredMuscleActivation" /
"CubedMuscleActivation"; the "muscle activity" criterion of Veerkamp et al. 2021) (Task.effort).
The weights keep survival worth more than both penalties together.

Three optional gait measures after SCONE's gait optimisations (its ``DofLimits`` measure on the
knee's limit force, its ``ReactionForceMeasure`` with max 1.5 BW, and the head-stability criterion
of Veerkamp et al. 2021, J Biomech 123:110530, a penalty on the head's acceleration), all off by
default (the thesis' fitness):

* ``lam`` = (|tau_lim,knee,r| + |tau_lim,knee,l|) / 2 / (m g * 1 m): the mean soft-knee-limit
  moment of the two knees in body-weight-metres (15 N m on an 80 kg walker is 0.019);
* ``gam`` = (max(0, F_z,r / (m g) - grf_max) + max(0, F_z,l / (m g) - grf_max)) / 2: the mean
  vertical ground reaction force above ``grf_max`` body weights;
* ``eta`` = |a_head| / g: the magnitude of the linear acceleration of the head point, on the HAT's
  axis ``head_height`` metres above the hip, in units of g (the HAT is one rigid body, so the
  head's acceleration follows from the hip's and the trunk's: :func:`head_acceleration`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from geyer_env.compiled import step_jit

# Layout of the task vector handed to the kernel.
(T_TARGET_SPEED, T_DURATION, T_W_SPEED, T_W_EFFORT, T_EFFORT_KIND, T_POWER_NORM, T_BODY_MASS,
 T_W_LIMIT, T_W_GRF, T_GRF_MAX, T_BODY_WEIGHT, T_W_HEAD, T_HEAD_HEIGHT) = range(13)
#: Effort terms: the thesis' muscle-force proxy, a metabolic model (geyer_env.metabolics), or
#: the mean squared / cubed activation.
EFFORTS = ("force", "umberger", "wang", "activation2", "activation3")
#: The activation exponent of each effort kind that is one (0: not an activation effort).
ACTIVATION_POWER = (0, 0, 0, 2, 3)
#: The gait measures' (record key in summary.json and study attributes, Task field, CLI flag).
GAIT_MEASURE_FIELDS = (("w_limit", "w_limit", "--limit-penalty"),
                       ("w_grf", "w_grf", "--grf-penalty"),
                       ("grf_max_bw", "grf_max", "--grf-max"),
                       ("w_head", "w_head", "--head-penalty"),
                       ("head_height_m", "head_height", "--head-height"))
#: The head point's default height above the hip along the HAT [m]: a 1.80 m walker's head
#: centre at about 1.65 m over a hip at 1.00 m (GH10's HAT is 0.80 m long).
HEAD_HEIGHT = 0.65


@dataclass(frozen=True)
class Task:
    """What the episode is scored against.

    ``effort``: "force" (mean F_MTU/F_max over the 14 muscles, the thesis' proxy), a
    metabolic rate, "umberger" (2003) or "wang" (2012), made dimensionless as
    E_dot / (m g v_target), a cost of transport per step, or "activation2" / "activation3"
    (mean A^2 / A^3 over the 14 muscles).
    ``w_limit``: weight of the knee-limit measure; ``w_grf``: weight of the vertical GRF above
    ``grf_max`` [body weights]; ``w_head``: weight of the head acceleration [g] at
    ``head_height`` [m] above the hip (module docstring); a weight of 0 switches a measure off.
    """

    target_speed: float = 1.3   # m/s
    duration: float = 10.0      # s, the episode length T
    w_speed: float = 0.3
    w_effort: float = 0.2
    effort: str = "force"
    w_limit: float = 0.0
    w_grf: float = 0.0
    grf_max: float = 1.5        # body weights
    w_head: float = 0.0
    head_height: float = HEAD_HEIGHT  # m above the hip, along the HAT

    def __post_init__(self) -> None:
        from geyer_env.errors import ConfigError

        if self.effort not in EFFORTS:
            raise ConfigError(f"effort = {self.effort!r} is not one of: {', '.join(EFFORTS)}")
        for name, lo, hi in (("w_limit", 0.0, 100.0), ("w_grf", 0.0, 100.0),
                             ("grf_max", 0.5, 10.0), ("w_head", 0.0, 100.0),
                             ("head_height", 0.0, 0.8)):
            v = getattr(self, name)
            if not (np.isfinite(v) and lo <= v <= hi):
                raise ConfigError(f"{name} = {v} is outside its allowed range [{lo:g}, {hi:g}]")

    def gait_measure_record(self) -> dict:
        """The gait measures as summary.json and a study store them (GAIT_MEASURE_FIELDS)."""
        return {key: getattr(self, field) for key, field, _ in GAIT_MEASURE_FIELDS}

    def vector(self, body_mass: float = 80.0, g: float = 9.81) -> np.ndarray:
        return np.array([self.target_speed, self.duration, self.w_speed, self.w_effort,
                         float(EFFORTS.index(self.effort)),
                         body_mass * g * self.target_speed, body_mass,
                         self.w_limit, self.w_grf, self.grf_max, body_mass * g,
                         self.w_head, self.head_height])


@step_jit
def gait_measures(tau_limit_knee_r: float, tau_limit_knee_l: float, fz_r: float, fz_l: float,
                  task: np.ndarray) -> tuple:
    """(lam, gam) of one step: knee-limit moment [BW m] and GRF excess [BW] (module docstring).

    ``tau_limit_knee_*`` [N m] either sign; ``fz_*`` the vertical force of the floor on each
    foot [N], upward positive."""
    bw = task[T_BODY_WEIGHT]
    lam = 0.5 * (abs(tau_limit_knee_r) + abs(tau_limit_knee_l)) / bw
    gam = 0.0
    for fz in (fz_r, fz_l):
        x = fz / bw - task[T_GRF_MAX]
        if x > 0.0:
            gam += 0.5 * x
    return lam, gam


@step_jit
def head_acceleration(ax_hip: float, az_hip: float, theta: float, dtheta: float,
                      ddtheta: float, h: float) -> tuple:
    """(a_x, a_z) [m/s^2] of the HAT point ``h`` [m] above the hip along the trunk axis.

    The point sits at hip + h (sin theta, cos theta), theta the trunk pitch [rad] (forward lean
    positive, rates in rad/s, rad/s^2), x forward and z up; ``ax_hip``, ``az_hip`` the hip's
    acceleration [m/s^2]. Rigid-body kinematics: a = a_hip + h theta'' (cos theta, -sin theta)
    - h theta'^2 (sin theta, cos theta)."""
    s = math.sin(theta)
    c = math.cos(theta)
    w2 = dtheta * dtheta
    return ax_hip + h * (ddtheta * c - w2 * s), az_hip - h * (ddtheta * s + w2 * c)


def head_acceleration_series(ax_hip: np.ndarray, az_hip: np.ndarray, theta: np.ndarray,
                             dtheta: np.ndarray, ddtheta: np.ndarray, h: float) -> tuple:
    """:func:`head_acceleration` over recorded arrays (same units), for the analysis: the law's
    Python body, element by element, so that reading a recording needs no compiled code."""
    law = getattr(head_acceleration, "py_func", head_acceleration)
    return np.vectorize(law)(ax_hip, az_hip, theta, dtheta, ddtheta, h)


@step_jit
def step_reward(v_forward: float, effort: float, dt: float, task: np.ndarray,
                lam: float = 0.0, gam: float = 0.0, eta: float = 0.0) -> tuple:
    """Reward of one step and its terms (alive, speed penalty, effort penalty, gait-measure
    penalty); ``lam``, ``gam`` from :func:`gait_measures`, ``eta`` = |a_head| / g."""
    scale = 100.0 * dt / task[T_DURATION]
    err = (v_forward - task[T_TARGET_SPEED]) / task[T_TARGET_SPEED]
    pen = err * err
    if pen > 1.0:
        pen = 1.0
    speed = scale * task[T_W_SPEED] * pen
    eff = scale * task[T_W_EFFORT] * effort
    gait = scale * (task[T_W_LIMIT] * lam + task[T_W_GRF] * gam + task[T_W_HEAD] * eta)
    return scale - speed - eff - gait, scale, speed, eff, gait
