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
source of each weight): ``thesis`` (the default; the thesis' fitness), ``gait`` (the
predictive gait objective), ``gait-step-speed`` (``gait`` with the speed charged per step) and
``gait-self-selected`` (the same weights with no target speed).

Speed measures (``speed_measure``, target mode). ``"instantaneous"`` (the default, the thesis'
term above) charges the hip's forward velocity v at every time step, and with it the rise and
fall of the speed within each step. ``"step_mean"`` (SCONE's GaitMeasure) charges each step's
mean speed instead: when a foot takes a new contact (its vertical force rising to
``STEP_LOAD_THRESHOLD`` body weights, at least ``MIN_STEP_DURATION`` after the last new
contact), the step just ended pays 100 (t_step / T) w_speed min(((v_step - v_target) /
v_target)^2, 1), v_step = (sum of v dt over the step) / t_step. The first step runs from the
episode's start; the step under way at its end is not charged.
A :class:`Task` takes its weights from its objective unless a field is given explicitly. The
episode's sum of each term is kept apart (``TERMS``) for the study and summary.json.

Speed modes (``speed_mode``; the bracket above is ``"target"``, the default). In
``"self_selected"`` no target speed enters the fitness, and the walker chooses its own speed:

* the speed term penalises only a walk slower than ``v_min``: ``min(((v - v_min) / v_min)^2, 1)``
  when v < v_min, else 0, per step as above; v_min only excludes standing still;
* the effort is a cost per distance travelled, applied once when the episode ends (a fall, a
  cut-off or the time limit): ``100 * (t_alive / T) * w_effort * E / (m g d)``, E = sum E_dot dt
  the metabolic energy of the episode [J] (basal included), d = sum v dt the distance the hip
  travelled forward [m] (the integral of the speed term's velocity), floored at
  ``v_min * t_alive`` so that it cannot vanish or turn negative. Walking the whole episode
  (t_alive = T) this is ``100 w_effort`` times the cost of transport (SCONE's
  ``use_cost_of_transport``). Only a metabolic effort (``umberger``, ``wang``) has a cost per
  distance: a force or activation effort in this mode is refused (ConfigError);
* every other term (limits, GRF, head, activation, alive) is unchanged, per unit time, unless
  ``activation_per = "distance"``: then the mean cubed activation is charged per distance too,
  once at the end like the effort: ``100 * (t_alive / T) * w_activation * v_ref * A / d``,
  A = sum alpha dt [s] over the episode and d floored as above. At a mean speed of ``v_ref``
  this equals the per-time charge; walking at v it is that charge times v_ref / v (SCONE's
  gait measures charge their cubed activation per distance: ``use_cost_of_transport``).
  ``v_ref`` [m/s] is the speed on which w_activation was calibrated (Table I's gait, 1.37 m/s;
  controllers/objectives/gait.toml), a figure of the model, not a human one.

The kernel accumulates E / (m g), d, the steps alive and (activation per distance) A in the
episode's term array (slots ``ACC_*`` after the ``TERMS``); :func:`end_episode` adds the
terminal charges once, where the episode ends (Simulation.run, the env's last step), so both
give the same return.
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
 T_W_ACTIVATION, T_SPEED_MODE, T_V_MIN, T_ACTIVATION_PER, T_V_REF, T_SPEED_MEASURE) = range(20)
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
#: Slots after the TERMS in the episode's term array, used in the self-selected speed mode only:
#: sum of E_dot / (m g) dt [m], sum of v dt [m], steps alive, the return before the last step
#: (Simulation.run, so that its return equals the env's summed rewards exactly), terminal applied,
#: sum of the mean cubed activation alpha dt [s] (activation per distance only).
#: Then, for the step-mean speed measure only: the hip's forward distance [m] and the time [s]
#: since the last new foot contact, and whether each foot (right, left) was loaded last step.
(ACC_ENERGY, ACC_DISTANCE, ACC_STEPS, ACC_PREV_TOTAL, ACC_ENDED,
 ACC_ACTIVATION, ACC_STEP_DIST, ACC_STEP_TIME, ACC_LOADED_R,
 ACC_LOADED_L) = range(len(TERMS), len(TERMS) + 10)
#: Length of the episode's term array (Simulation.terms).
N_ACC = len(TERMS) + 10
#: Speed modes of the fitness (module docstring): the thesis' target speed, or none.
SPEED_MODES = ("target", "self_selected")
#: What the target-speed term charges (module docstring): the hip's velocity at every time step
#: (the thesis' term) or the mean speed of each step, foot contact to foot contact (SCONE's
#: GaitMeasure), which leaves the speed's rise and fall within a step free.
SPEED_MEASURES = ("instantaneous", "step_mean")
#: A foot takes a new contact when its vertical force rises to this share of body weight (SCONE
#: GaitMeasure's load_threshold), and a step counts only after this many seconds
#: (its min_step_duration).
STEP_LOAD_THRESHOLD = 0.1
MIN_STEP_DURATION = 0.1
#: The default minimum speed of the self-selected mode [m/s] (not used in target mode).
V_MIN = 0.5
#: How the mean cubed activation is charged: per unit time (every objective's default) or, in
#: the self-selected mode only, per distance travelled (module docstring).
ACTIVATION_PER = ("time", "distance")
#: The default speed [m/s] at which a per-distance activation charge equals the per-time one:
#: Table I's (``default``) gait over 60 s, on which w_activation was calibrated (gait.toml).
V_REF = 1.37
#: The head point's default height above the hip along the HAT [m]: a 1.80 m walker's head
#: centre at about 1.65 m over a hip at 1.00 m (GH10's HAT is 0.80 m long).
HEAD_HEIGHT = 0.65
#: The named objectives shipped in controllers/objectives.
OBJECTIVES = ("thesis", "gait", "gait-step-speed", "gait-self-selected",
              "gait-self-selected-per-distance")
#: The Task fields an objective file sets, with their allowed ranges (None: a name).
WEIGHT_RANGES = {"w_speed": (0.0, 100.0), "effort": None, "w_effort": (0.0, 100.0),
                 "w_limit": (0.0, 100.0), "w_ankle_limit": (0.0, 100.0),
                 "w_grf": (0.0, 100.0), "grf_max": (0.5, 10.0), "w_head": (0.0, 100.0),
                 "head_height": (0.0, 0.8), "w_activation": (0.0, 100.0),
                 "speed_mode": None, "v_min": (0.1, 2.0), "activation_per": None,
                 "v_ref": (0.1, 3.0), "speed_measure": None}
#: The fields an objective file may leave out, with their defaults (every other one it sets).
OPTIONAL_FIELDS = {"speed_mode": "target", "v_min": V_MIN, "activation_per": "time",
                   "v_ref": V_REF, "speed_measure": "instantaneous"}
#: The efforts that have a cost per distance (the self-selected mode's effort).
METABOLIC_EFFORTS = ("umberger", "wang")


def load_objective(name: str) -> tuple[dict, dict]:
    """(weights, sources) of the objective ``name``: a shipped name or a TOML file path.

    The file has an ``[objective]`` table with every field of ``WEIGHT_RANGES`` (those of
    ``OPTIONAL_FIELDS`` may be left out: their defaults) and an optional ``[sources]`` table of
    strings; anything else is refused with a one-line ConfigError."""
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
    missing = [k for k in WEIGHT_RANGES if k not in table and k not in OPTIONAL_FIELDS]
    if missing:
        raise ConfigError(f"{path}: [objective] lacks {', '.join(missing)}")
    weights = {}
    for key in WEIGHT_RANGES:
        value = table.get(key, OPTIONAL_FIELDS.get(key))
        if WEIGHT_RANGES[key] is None:
            weights[key] = value
        elif isinstance(value, bool) or not isinstance(value, int | float):
            raise ConfigError(f"{path}: objective.{key} = {value!r} is not a number")
        else:
            weights[key] = float(value)
    if weights["speed_mode"] not in SPEED_MODES:
        raise ConfigError(f"{path}: objective.speed_mode = {weights['speed_mode']!r} is not one "
                          f"of: {', '.join(SPEED_MODES)}")
    if weights["activation_per"] not in ACTIVATION_PER:
        raise ConfigError(f"{path}: objective.activation_per = {weights['activation_per']!r} is "
                          f"not one of: {', '.join(ACTIVATION_PER)}")
    if weights["speed_measure"] not in SPEED_MEASURES:
        raise ConfigError(f"{path}: objective.speed_measure = {weights['speed_measure']!r} is "
                          f"not one of: {', '.join(SPEED_MEASURES)}")
    for key in ("v_min", "v_ref"):
        lo, hi = WEIGHT_RANGES[key]
        if not (math.isfinite(weights[key]) and lo <= weights[key] <= hi):
            raise ConfigError(f"{path}: objective.{key} = {weights[key]:g} m/s is outside its "
                              f"allowed range [{lo:g}, {hi:g}] m/s")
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
    ``speed_mode``: "target" (the thesis' speed term and the effort at ``target_speed``) or
    "self_selected" (no target speed: ``target_speed`` is not used, the speed term penalises a
    walk below ``v_min`` [m/s] only, and the effort, which must be metabolic, is a cost per
    distance; module docstring). ``activation_per``: "time" or, self-selected only,
    "distance" (the mean cubed activation charged per distance, equal to the per-time charge at
    ``v_ref`` [m/s]).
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
    speed_mode: str | None = None
    v_min: float | None = None          # m/s, the self-selected mode's minimum speed
    activation_per: str | None = None   # "time" or "distance" (self-selected only)
    v_ref: float | None = None          # m/s, activation per distance: equal to per time at it
    speed_measure: str | None = None    # "instantaneous" (the thesis') or "step_mean" (SCONE's)

    def __post_init__(self) -> None:
        from geyer_env.errors import ConfigError

        weights, _ = load_objective(self.objective)
        for f in fields(self):
            if f.name in WEIGHT_RANGES and getattr(self, f.name) is None:
                object.__setattr__(self, f.name, weights[f.name])
        if self.effort not in EFFORTS:
            raise ConfigError(f"effort = {self.effort!r} is not one of: {', '.join(EFFORTS)}")
        if self.speed_mode not in SPEED_MODES:
            raise ConfigError(f"speed_mode = {self.speed_mode!r} is not one of: "
                              f"{', '.join(SPEED_MODES)}")
        if self.self_selected and self.effort not in METABOLIC_EFFORTS:
            raise ConfigError(f"effort = {self.effort!r} has no cost per distance: speed_mode = "
                              "'self_selected' takes a metabolic effort, one of: "
                              f"{', '.join(METABOLIC_EFFORTS)}")
        if self.activation_per not in ACTIVATION_PER:
            raise ConfigError(f"activation_per = {self.activation_per!r} is not one of: "
                              f"{', '.join(ACTIVATION_PER)}")
        if self.speed_measure not in SPEED_MEASURES:
            raise ConfigError(f"speed_measure = {self.speed_measure!r} is not one of: "
                              f"{', '.join(SPEED_MEASURES)}")
        if self.speed_measure == "step_mean" and self.self_selected:
            raise ConfigError("speed_measure = 'step_mean' needs speed_mode = 'target' (the "
                              "self-selected mode charges only a walk below v_min)")
        if self.activation_per == "distance" and not self.self_selected:
            raise ConfigError("activation_per = 'distance' needs speed_mode = 'self_selected' "
                              "(a target-speed objective charges activation per unit time)")
        for name, rng in WEIGHT_RANGES.items():
            if rng is None:
                continue
            v = getattr(self, name)
            lo, hi = rng
            if not (np.isfinite(v) and lo <= v <= hi):
                raise ConfigError(f"{name} = {v} is outside its allowed range [{lo:g}, {hi:g}]")

    @property
    def self_selected(self) -> bool:
        """No target speed: the walker chooses its own (speed_mode "self_selected")."""
        return self.speed_mode == "self_selected"

    def speed_record(self) -> dict:
        """The speed mode as summary.json and a study store it: ``speed_mode``, ``v_min_m_s``
        (None in target mode, where no minimum speed acts) and ``target_speed_m_s`` (None in
        the self-selected mode: no target speed); with activation per distance also
        ``activation_per`` and ``v_ref_m_s`` (absent otherwise: records from before the field
        read as "time"); with the step-mean speed measure also ``speed_measure`` (absent
        otherwise: records from before the field read as "instantaneous")."""
        ss = self.self_selected
        rec = {"speed_mode": self.speed_mode, "v_min_m_s": self.v_min if ss else None,
               "target_speed_m_s": None if ss else self.target_speed}
        if self.activation_per != "time":
            rec.update(activation_per=self.activation_per, v_ref_m_s=self.v_ref)
        if self.speed_measure != "instantaneous":
            rec.update(speed_measure=self.speed_measure)
        return rec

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
        """The task as the kernel reads it (``T_*``). The metabolic effort is divided by
        ``T_POWER_NORM``: m g v_target (a cost of transport per step) in target mode, m g in
        the self-selected mode (E_dot / (m g) [m/s], summed to E / (m g) for the cost per
        distance)."""
        ss = self.self_selected
        return np.array([self.target_speed, self.duration, self.w_speed, self.w_effort,
                         float(EFFORTS.index(self.effort)),
                         body_mass * g if ss else body_mass * g * self.target_speed, body_mass,
                         self.w_limit, self.w_grf, self.grf_max, body_mass * g,
                         self.w_head, self.head_height, self.w_ankle_limit, self.w_activation,
                         float(SPEED_MODES.index(self.speed_mode)), self.v_min,
                         float(ACTIVATION_PER.index(self.activation_per)), self.v_ref,
                         float(SPEED_MEASURES.index(self.speed_measure))])


def target_speed_for(objective: str, target_speed: float | None, flag: str = "--target-speed",
                     default: float | None = None) -> float:
    """The Task's target speed for a command's ``flag`` (None: not given) under ``objective``.

    A target-speed objective takes the flag's value (or ``default``; with none, the flag is
    required); a self-selected one refuses the flag, which could not influence its fitness,
    and returns Task's default (unused). One-line ConfigError otherwise."""
    from geyer_env.errors import ConfigError

    weights, _ = load_objective(objective)
    if weights["speed_mode"] == "self_selected":
        if target_speed is not None:
            raise ConfigError(f"{flag} {target_speed:g} m/s contradicts --objective {objective} "
                              "(speed_mode = 'self_selected': no target speed, the walker "
                              f"chooses its own above v_min = {weights['v_min']:g} m/s); leave "
                              f"{flag} out")
        return Task.target_speed
    if target_speed is None:
        if default is None:
            raise ConfigError(f"{flag} is required with --objective {objective} (speed_mode = "
                              "'target')")
        return default
    return target_speed


def terms_record(sums: np.ndarray) -> dict:
    """The episode's fitness terms (``TERMS``, fitness points) as a JSON-ready dict."""
    return {name: float(sums[i]) for i, name in enumerate(TERMS)}


def self_selected_record(sums: np.ndarray, task: Task, dt: float, body_mass: float,
                         g: float) -> dict:
    """What the self-selected mode's effort was computed from (``sums``: the episode's term
    array, N_ACC long): metabolic energy [J], hip distance sum v dt [m], time alive [s], the
    cost of transport E / (m g max(d, v_min t)) [-] and the mean speed d / t [m/s]; {} in
    target mode."""
    if not task.self_selected:
        return {}
    t = float(sums[ACC_STEPS]) * dt
    d = float(sums[ACC_DISTANCE])
    floor = task.v_min * t
    rec = {"metabolic_energy_J": float(sums[ACC_ENERGY]) * body_mass * g,
           "hip_distance_m": d, "time_alive_s": t,
           "cost_of_transport": float(sums[ACC_ENERGY]) / max(d, floor) if t > 0 else 0.0,
           "mean_speed_m_s": d / t if t > 0 else 0.0,
           "distance_floored": bool(d < floor)}
    if task.activation_per == "distance":
        rec.update(activation_integral_s=float(sums[ACC_ACTIVATION]),
                   activation_per_distance_s_per_m=(float(sums[ACC_ACTIVATION]) / max(d, floor)
                                                    if t > 0 else 0.0))
    return rec


@step_jit
def alive_share_and_distance(task: np.ndarray, sums: np.ndarray, dt: float) -> tuple:
    """(100 t_alive / T [fitness points], max(d, v_min t_alive) [m]) of the episode so far, from
    the accumulators of ``sums`` (the episode's term array, ``ACC_*``): the factors every
    per-distance charge shares; (0, 1) before the first step."""
    t_alive = sums[ACC_STEPS] * dt
    if t_alive <= 0.0:
        return 0.0, 1.0
    d = sums[ACC_DISTANCE]
    floor = task[T_V_MIN] * t_alive
    if d < floor:
        d = floor
    return 100.0 * t_alive / task[T_DURATION], d


@step_jit
def distance_effort(task: np.ndarray, sums: np.ndarray, dt: float) -> float:
    """The self-selected mode's effort term [fitness points] of the episode so far (0 in target
    mode): 100 (t_alive / T) w_effort E / (m g max(d, v_min t_alive))."""
    if task[T_SPEED_MODE] == 0.0:
        return 0.0
    share, d = alive_share_and_distance(task, sums, dt)
    return share * task[T_W_EFFORT] * sums[ACC_ENERGY] / d


@step_jit
def distance_activation(task: np.ndarray, sums: np.ndarray, dt: float) -> float:
    """The activation term charged per distance [fitness points] of the episode so far (0
    unless the self-selected mode with activation_per "distance"):
    100 (t_alive / T) w_activation v_ref A / max(d, v_min t_alive), A = sum alpha dt [s]."""
    if task[T_SPEED_MODE] == 0.0 or task[T_ACTIVATION_PER] == 0.0:
        return 0.0
    share, d = alive_share_and_distance(task, sums, dt)
    return share * task[T_W_ACTIVATION] * task[T_V_REF] * sums[ACC_ACTIVATION] / d


@step_jit
def terminal_charge(task: np.ndarray, sums: np.ndarray, dt: float) -> float:
    """What the episode would pay at its end, were it to end now [fitness points]: the cost per
    distance (:func:`distance_effort`) plus the activation per distance
    (:func:`distance_activation`); 0 in target mode."""
    return distance_effort(task, sums, dt) + distance_activation(task, sums, dt)


@step_jit
def end_episode(task: np.ndarray, sums: np.ndarray, dt: float) -> float:
    """Apply the self-selected mode's terminal charges once (``sums[ACC_ENDED]`` marks it):
    adds :func:`distance_effort` to the effort term and :func:`distance_activation` to the
    activation term, and returns their sum (the points to take off the return); 0 in target
    mode or when already applied."""
    if task[T_SPEED_MODE] == 0.0 or sums[ACC_ENDED] != 0.0:
        return 0.0
    eff = distance_effort(task, sums, dt)
    act = distance_activation(task, sums, dt)
    sums[2] += eff
    sums[7] += act
    sums[ACC_ENDED] = 1.0
    return eff + act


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
def step_mean_speed_penalty(v_forward: float, dt: float, task: np.ndarray, terms: np.ndarray,
                            fz_r: float, fz_l: float) -> float:
    """The step-mean speed measure's charge this time step [fitness points, >= 0].

    Sums the hip's forward distance v dt [m] and the time [s] into ``terms``' accumulators; when
    either foot takes a new contact (its vertical force ``fz_*`` [N] rising to
    STEP_LOAD_THRESHOLD body weights) at least MIN_STEP_DURATION after the last one, charges
    the step just ended: 100 (t_step / T) w_speed min(((v_step - v_target) / v_target)^2, 1),
    v_step = distance / t_step its mean speed, and starts the next. The first step runs from
    the episode's start; the step under way when the episode ends is not charged. A foot on
    the ground at the start counts as a new contact on the first time step, which is shorter
    than MIN_STEP_DURATION and so charges nothing."""
    terms[ACC_STEP_DIST] += v_forward * dt
    terms[ACC_STEP_TIME] += dt
    bw = task[T_BODY_WEIGHT]
    loaded_r = 1.0 if fz_r >= STEP_LOAD_THRESHOLD * bw else 0.0
    loaded_l = 1.0 if fz_l >= STEP_LOAD_THRESHOLD * bw else 0.0
    new = ((loaded_r == 1.0 and terms[ACC_LOADED_R] == 0.0)
           or (loaded_l == 1.0 and terms[ACC_LOADED_L] == 0.0))
    terms[ACC_LOADED_R] = loaded_r
    terms[ACC_LOADED_L] = loaded_l
    if not new or terms[ACC_STEP_TIME] < MIN_STEP_DURATION:
        return 0.0
    t_step = terms[ACC_STEP_TIME]
    err = (terms[ACC_STEP_DIST] / t_step - task[T_TARGET_SPEED]) / task[T_TARGET_SPEED]
    pen = err * err
    if pen > 1.0:
        pen = 1.0
    terms[ACC_STEP_DIST] = 0.0
    terms[ACC_STEP_TIME] = 0.0
    return 100.0 * t_step / task[T_DURATION] * task[T_W_SPEED] * pen


@step_jit
def step_reward(v_forward: float, effort: float, dt: float, task: np.ndarray,
                lam: float = 0.0, gam: float = 0.0, eta: float = 0.0, lam_a: float = 0.0,
                alpha: float = 0.0, terms: np.ndarray = None, fz_r: float = 0.0,
                fz_l: float = 0.0) -> tuple:
    """Reward of one step and its terms (alive, speed penalty, effort penalty, gait-measure
    penalty); ``lam``, ``gam``, ``lam_a`` from :func:`gait_measures`, ``eta`` = |a_head| / g,
    ``alpha`` the mean cubed activation. ``terms`` (N_ACC long), when given, accumulates each
    term of the step (fitness points).

    In the self-selected speed mode the speed penalty is the shortfall below v_min only and the
    step pays no effort: ``effort`` (E_dot / (m g)) and ``v_forward`` are summed, times dt, into
    ``terms``' accumulators for :func:`end_episode` (nothing is summed without ``terms``); with
    activation per distance the step pays no activation either, and ``alpha`` dt is summed.

    With the step-mean speed measure (target mode) the speed is charged per step, where a foot
    takes a new contact (:func:`step_mean_speed_penalty`, from ``fz_r``, ``fz_l``, the feet's
    vertical forces [N]), not at every time step; without ``terms`` it charges no speed."""
    scale = 100.0 * dt / task[T_DURATION]
    step_mean = task[T_SPEED_MEASURE] != 0.0 and task[T_SPEED_MODE] == 0.0
    if task[T_SPEED_MODE] == 0.0:
        if step_mean:
            pen = 0.0
        else:
            err = (v_forward - task[T_TARGET_SPEED]) / task[T_TARGET_SPEED]
            pen = err * err
            if pen > 1.0:
                pen = 1.0
        eff = scale * task[T_W_EFFORT] * effort
    else:
        pen = 0.0
        if v_forward < task[T_V_MIN]:
            err = (v_forward - task[T_V_MIN]) / task[T_V_MIN]
            pen = err * err
            if pen > 1.0:
                pen = 1.0
        eff = 0.0
        per_distance = task[T_ACTIVATION_PER] != 0.0
        if terms is not None:
            terms[ACC_ENERGY] += effort * dt
            terms[ACC_DISTANCE] += v_forward * dt
            terms[ACC_STEPS] += 1.0
            if per_distance:
                terms[ACC_ACTIVATION] += alpha * dt
        if per_distance:
            alpha = 0.0  # charged per distance at the episode's end
    speed = scale * task[T_W_SPEED] * pen
    if terms is not None:  # (a literal None check, so that the compiler drops it without terms)
        if step_mean:
            speed = step_mean_speed_penalty(v_forward, dt, task, terms, fz_r, fz_l)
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
