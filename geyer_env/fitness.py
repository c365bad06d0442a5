"""Gait fitness: the per-step reward whose episode sum is the fitness, and its named objectives.

Following the thesis (section 3.2.1), the fitness rewards time alive and penalises the distance
to the target speed and the muscle effort; 100 is the unreachable best (alive for the whole
episode, at exactly the target speed, with no penalty):

    r_k = 100 * dt / T * (1 - w_speed * min(((v - v_target) / v_target)^2, 1) - w_effort * e
                         - w_limit * lam - w_ankle_limit * lam_a - w_grf * gam - w_head * eta
                         - w_activation * alpha)

with v the forward velocity of the hip [m/s], T the episode duration [s] and e the effort: the
mean normalised muscle force sum_m F_m / F_max,m / n (the thesis' "sum of muscle forces"
proxy), a metabolic rate over m g v_target (a cost of transport), or the mean squared or cubed
muscle activation sum_m A_m^p / n, p = 2 or 3 (Task.effort); n = 14 muscles, 18 with the
rf_bfsh muscle set (the means take every muscle the model has).

The gait measures, after SCONE's gait optimisations and the criteria of Veerkamp et al. 2021
(J Biomech 123:110530), each off at weight 0:

* ``lam`` = (|tau_lim,knee,r| + |tau_lim,knee,l|) / 2 / (m g * 1 m): the mean soft-knee-limit
  moment of the two knees in body-weight-metres (15 N m on an 80 kg walker is 0.019; SCONE's
  ``DofLimits`` on the knee's limit force); ``lam_a`` the same at the ankles;
* ``gam`` = (max(0, F_z,r / (m g) - grf_max) + max(0, F_z,l / (m g) - grf_max)) / 2: the mean
  vertical ground reaction force above ``grf_max`` body weights (SCONE's
  ``ReactionForceMeasure``);
* ``eta`` = |a_head| / g: the magnitude of the linear acceleration of the head point, on the HAT's
  axis ``head_height`` metres above the hip, in units of g (the HAT is one rigid body, so the
  head's acceleration follows from the hip's and the trunk's: :func:`head_acceleration`);
* ``alpha`` = sum_m A_m^3 / n: the mean cubed activation ("muscle activity"), a term of its own
  beside the effort, so that a metabolic cost and the activity can be scored together.

An *objective* is a named set of these weights (``controllers/objectives/<name>.toml``, with the
source of each weight): ``thesis`` (the default; the thesis' fitness) and ``gait`` (the
predictive gait objective). A :class:`Task` takes its weights from its objective unless a field
is given explicitly. The episode's sum of each term is kept apart (``TERMS``) for the study and
summary.json.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass, fields

import numpy as np

from geyer_env.compiled import step_jit

# Layout of the task vector handed to the kernel.
(T_TARGET_SPEED, T_DURATION, T_W_SPEED, T_W_EFFORT, T_EFFORT_KIND, T_POWER_NORM, T_BODY_MASS,
 T_W_LIMIT, T_W_GRF, T_GRF_MAX, T_BODY_WEIGHT, T_W_HEAD, T_HEAD_HEIGHT, T_W_ANKLE_LIMIT,
 T_W_ACTIVATION) = range(15)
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
                       ("head_height_m", "head_height", "--head-height"),
                       ("w_ankle_limit", "w_ankle_limit", "--ankle-limit-penalty"),
                       ("w_activation", "w_activation", "--activation-penalty"))
#: The fitness' terms whose episode sums are kept apart (fitness points, alive positive, the
#: penalties positive too: fitness = alive - the others).
TERMS = ("alive", "speed", "effort", "limit_knee", "limit_ankle", "grf", "head", "activation")
#: The head point's default height above the hip along the HAT [m]: a 1.80 m walker's head
#: centre at about 1.65 m over a hip at 1.00 m (GH10's HAT is 0.80 m long).
HEAD_HEIGHT = 0.65
#: The named objectives shipped in controllers/objectives.
OBJECTIVES = ("thesis", "gait")
#: The Task fields an objective file sets, with their allowed ranges (None: a name).
WEIGHT_RANGES = {"w_speed": (0.0, 100.0), "effort": None, "w_effort": (0.0, 100.0),
                 "w_limit": (0.0, 100.0), "w_ankle_limit": (0.0, 100.0),
                 "w_grf": (0.0, 100.0), "grf_max": (0.5, 10.0), "w_head": (0.0, 100.0),
                 "head_height": (0.0, 0.8), "w_activation": (0.0, 100.0)}


def load_objective(name: str) -> tuple[dict, dict]:
    """(weights, sources) of the objective ``name``: a shipped name or a TOML file path.

    The file has an ``[objective]`` table with every field of ``WEIGHT_RANGES`` and an optional
    ``[sources]`` table of strings; anything else is refused with a one-line ConfigError."""
    weights, sources = _load_objective(str(name))
    return dict(weights), dict(sources)


@functools.lru_cache(maxsize=32)
def _load_objective(name: str) -> tuple[dict, dict]:
    from geyer_env import tomlfiles
    from geyer_env.errors import ConfigError
    from geyer_env.paths import data_dir

    data, path = tomlfiles.read(name, data_dir("controllers") / "objectives", "objective")
    unknown = set(data) - {"objective", "sources"}
    if unknown:
        raise ConfigError(f"{path}: unknown table(s) {', '.join(sorted(unknown))}; allowed: "
                          "[objective], [sources]")
    table = data.get("objective")
    if not isinstance(table, dict):
        raise ConfigError(f"{path}: no [objective] table")
    extra = set(table) - set(WEIGHT_RANGES)
    if extra:
        raise ConfigError(f"{path}: unknown objective field(s) {', '.join(sorted(extra))}; "
                          f"allowed: {', '.join(WEIGHT_RANGES)}")
    missing = [k for k in WEIGHT_RANGES if k not in table]
    if missing:
        raise ConfigError(f"{path}: [objective] lacks {', '.join(missing)}")
    weights = {}
    for key, value in table.items():
        if WEIGHT_RANGES[key] is None:
            weights[key] = value
        elif isinstance(value, bool) or not isinstance(value, int | float):
            raise ConfigError(f"{path}: objective.{key} = {value!r} is not a number")
        else:
            weights[key] = float(value)
    sources = data.get("sources", {})
    if not isinstance(sources, dict) or not all(isinstance(v, str) for v in sources.values()):
        raise ConfigError(f"{path}: [sources] must map field names to strings")
    return weights, dict(sources)


@dataclass(frozen=True)
class Task:
    """What the episode is scored against.

    ``objective``: a named objective (``OBJECTIVES``) or an objective TOML file; every weight
    left at None comes from it. ``effort``: "force" (mean F_MTU/F_max over the 14 or 18 muscles, the
    thesis' proxy), a metabolic rate, "umberger" (2003) or "wang" (2012), made dimensionless as
    E_dot / (m g v_target), a cost of transport per step, or "activation2" / "activation3"
    (mean A^2 / A^3 over the muscles).
    ``w_limit`` / ``w_ankle_limit``: weights of the knee / ankle limit measures; ``w_grf``:
    weight of the vertical GRF above ``grf_max`` [body weights]; ``w_head``: weight of the head
    acceleration [g] at ``head_height`` [m] above the hip; ``w_activation``: weight of the mean
    cubed activation (module docstring); a weight of 0 switches a measure off.
    """

    target_speed: float = 1.3   # m/s
    duration: float = 10.0      # s, the episode length T
    w_speed: float | None = None
    w_effort: float | None = None
    effort: str | None = None
    w_limit: float | None = None
    w_grf: float | None = None
    grf_max: float | None = None        # body weights
    w_head: float | None = None
    head_height: float | None = None    # m above the hip, along the HAT
    objective: str = "thesis"
    w_ankle_limit: float | None = None
    w_activation: float | None = None

    def __post_init__(self) -> None:
        from geyer_env.errors import ConfigError

        weights, _ = load_objective(self.objective)
        for f in fields(self):
            if f.name in WEIGHT_RANGES and getattr(self, f.name) is None:
                object.__setattr__(self, f.name, weights[f.name])
        if self.effort not in EFFORTS:
            raise ConfigError(f"effort = {self.effort!r} is not one of: {', '.join(EFFORTS)}")
        for name, rng in WEIGHT_RANGES.items():
            if rng is None:
                continue
            v = getattr(self, name)
            lo, hi = rng
            if not (np.isfinite(v) and lo <= v <= hi):
                raise ConfigError(f"{name} = {v} is outside its allowed range [{lo:g}, {hi:g}]")

    def weights(self) -> dict:
        """Every weight of the fitness (the objective's fields, resolved)."""
        return {k: getattr(self, k) for k in WEIGHT_RANGES}

    def differs_from_objective(self) -> dict:
        """The weights given explicitly that differ from the objective's."""
        weights, _ = load_objective(self.objective)
        return {k: v for k, v in self.weights().items() if v != weights[k]}

    def gait_measure_record(self) -> dict:
        """The gait measures as summary.json and a study store them (GAIT_MEASURE_FIELDS)."""
        return {key: getattr(self, field) for key, field, _ in GAIT_MEASURE_FIELDS}

    def vector(self, body_mass: float = 80.0, g: float = 9.81) -> np.ndarray:
        return np.array([self.target_speed, self.duration, self.w_speed, self.w_effort,
                         float(EFFORTS.index(self.effort)),
                         body_mass * g * self.target_speed, body_mass,
                         self.w_limit, self.w_grf, self.grf_max, body_mass * g,
                         self.w_head, self.head_height, self.w_ankle_limit, self.w_activation])


def terms_record(sums: np.ndarray) -> dict:
    """The episode's fitness terms (``TERMS``, fitness points) as a JSON-ready dict."""
    return {name: float(sums[i]) for i, name in enumerate(TERMS)}


@step_jit
def gait_measures(tau_limit_knee_r: float, tau_limit_knee_l: float, fz_r: float, fz_l: float,
                  task: np.ndarray, tau_limit_ankle_r: float = 0.0,
                  tau_limit_ankle_l: float = 0.0) -> tuple:
    """(lam, gam, lam_a) of one step: knee-limit moment [BW m], GRF excess [BW] and ankle-limit
    moment [BW m] (module docstring).

    ``tau_limit_*`` [N m] either sign; ``fz_*`` the vertical force of the floor on each
    foot [N], upward positive."""
    bw = task[T_BODY_WEIGHT]
    lam = 0.5 * (abs(tau_limit_knee_r) + abs(tau_limit_knee_l)) / bw
    lam_a = 0.5 * (abs(tau_limit_ankle_r) + abs(tau_limit_ankle_l)) / bw
    gam = 0.0
    for fz in (fz_r, fz_l):
        x = fz / bw - task[T_GRF_MAX]
        if x > 0.0:
            gam += 0.5 * x
    return lam, gam, lam_a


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
                lam: float = 0.0, gam: float = 0.0, eta: float = 0.0, lam_a: float = 0.0,
                alpha: float = 0.0, terms: np.ndarray = None) -> tuple:
    """Reward of one step and its terms (alive, speed penalty, effort penalty, gait-measure
    penalty); ``lam``, ``gam``, ``lam_a`` from :func:`gait_measures`, ``eta`` = |a_head| / g,
    ``alpha`` the mean cubed activation. ``terms`` (len(TERMS)), when given, accumulates each
    term of the step (fitness points)."""
    scale = 100.0 * dt / task[T_DURATION]
    err = (v_forward - task[T_TARGET_SPEED]) / task[T_TARGET_SPEED]
    pen = err * err
    if pen > 1.0:
        pen = 1.0
    speed = scale * task[T_W_SPEED] * pen
    eff = scale * task[T_W_EFFORT] * effort
    gait = scale * (task[T_W_LIMIT] * lam + task[T_W_GRF] * gam + task[T_W_HEAD] * eta
                    + task[T_W_ANKLE_LIMIT] * lam_a + task[T_W_ACTIVATION] * alpha)
    if terms is not None:
        terms[0] += scale
        terms[1] += speed
        terms[2] += eff
        terms[3] += scale * task[T_W_LIMIT] * lam
        terms[4] += scale * task[T_W_ANKLE_LIMIT] * lam_a
        terms[5] += scale * task[T_W_GRF] * gam
        terms[6] += scale * task[T_W_HEAD] * eta
        terms[7] += scale * task[T_W_ACTIVATION] * alpha
    return scale - speed - eff - gait, scale, speed, eff, gait
