"""Conditions: pathologies, assistive devices and perturbations declared as data.

A condition is a TOML file (shipped ones in ``controllers/conditions/``, selected by name, or
any file by path) whose tables change the model's data; nothing else of the model changes.
Several conditions compose (``--condition aged --condition weak-plantarflexors``): factors
multiply, tone, reflex gains and pushes add, and a value that is set explicitly (a spasticity
``k``, a threshold, a delay, the device, the slope) must not be set to two different values.
Composition order never changes the result: every combined quantity is reduced over its
contributions in a canonical (sorted) order. ::

    name = "aged"                    # optional, default: the file name
    description = "..."              # optional
    [neural]
    delay_factor = 1.0               # x every neural delay of the reflexes (and hyper-reflexes)
    [[muscles]]                      # one or more; a single [muscles] table works too
    target = "all"                   # a muscle (SOL TA GAS VAS HAM GLU HFL), a group, or a list
    side = "both"                    # "r", "l" or "both"
    F_max_factor = 0.7               # factors on the per-muscle parameters (geyer_env.muscles)
    [[spasticity]]                   # thesis 5.3.2 and a SCONE-like hyper-reflex
    target = "plantarflexors"
    k = 1.5                          # S -> S * r + tone + hyper, r ~ U[1, k] per muscle
    tone = 0.05
    velocity_gain = 1.0              # + gain * [v_CE/l_opt - velocity_threshold]+ (delayed)
    [exo]                            # one joint-torque device, a function of gait phase
    joint = "ankle"
    peak_torque_Nm = 40.0
    [[push]]                         # horizontal force on the HAT during a window
    force_N = 150.0
    start_s = 5.0
    duration_s = 0.1
    [ground]
    slope_deg = 5.0                  # gravity rotated in the model's frame, + uphill

Every field, its unit and allowed range are listed in the ``*_FIELDS`` tables below; an
unknown name, table, field, muscle, group or side, a value outside its range (factors must be
> 0), a NaN or two conflicting settings raise :class:`~geyer_env.errors.ConfigError` with one
line naming the field and its allowed range.

Random numbers (spasticity): the factor of muscle i in draw d is a pure function of the run's
seed, i and d: SplitMix64 of those three integers (:func:`uniform`), d = step // hold_steps with
the step counter kept in the condition state array. No generator state is shared, so the
Gymnasium env and the compiled fast path draw exactly the same numbers, and a run replays from
its seed.

Exoskeleton profile (:func:`exo_shape`): gait phase p [% stride] = 100 (t - t_HS) / T of each
leg, t_HS its last heel strike (vertical load above 1 N after >= 50 ms without, as in
``geyer_env.summary``, except that a leg starting in the air counts as off the ground from t =
0, so its first touchdown is a heel strike too) and T the mean of its last (up to) 3 stride
times, ``initial_stride_s`` before it has completed one. Torque = peak x shape(p): 0 before
``peak - rise``, a half-cosine rise to the peak at ``peak_time_pct``, a half-cosine fall to 0
at ``peak + fall``, 0 after; 0 before the leg's first heel strike. It is added to the joint
torque in the kernel (Geyer sign: positive increases the Geyer angle: plantarflexion, knee or
hip extension) and recorded with the device power tau x dphi and its work.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from geyer_env import paths
from geyer_env.compiled import step_jit
from geyer_env.errors import ConfigError
from geyer_env.muscles import (
    EXTRA_MUSCLES,
    MUSCLES,
    N_MUSCLES,
    P_EPS_REF,
    P_FMAX,
    P_LOPT,
    P_LSLACK,
    P_N,
    P_TAU_ACT,
    P_TAU_DEACT,
    P_VMAX,
    P_W_PE,
    index_of,
    name_of,
)

#: Muscle groups a ``target`` may name (both legs' muscles are picked by ``side``).
GROUPS: dict[str, tuple[str, ...]] = {
    "all": MUSCLES,
    "plantarflexors": ("SOL", "GAS"),
    "dorsiflexors": ("TA",),
    "knee_extensors": ("VAS",),
    "knee_flexors": ("HAM", "GAS"),
    "hip_extensors": ("GLU", "HAM"),
    "hip_flexors": ("HFL",),
}
#: What a group also takes in a model with the rf_bfsh muscle set (muscle_set = "rf_bfsh"):
#: RF extends the knee and flexes the hip, BFSH flexes the knee.
GROUP_EXTRAS: dict[str, tuple[str, ...]] = {
    "all": EXTRA_MUSCLES,
    "knee_extensors": ("RF",),
    "knee_flexors": ("BFSH",),
    "hip_flexors": ("RF",),
}
#: Every muscle name a target may give (RF and BFSH only act in the rf_bfsh set).
TARGET_MUSCLES: tuple[str, ...] = MUSCLES + EXTRA_MUSCLES
SIDES: dict[str, tuple[int, ...]] = {"r": (0,), "l": (1,), "both": (0, 1)}
JOINT_NAMES = ("ankle", "knee", "hip")
MAX_PUSH = 8
#: Strides averaged for the exoskeleton's stride-time estimate.
N_STRIDE_AVG = 3


@dataclass(frozen=True)
class Field:
    """One declared field: default (None = required), allowed range, unit, meaning, and how
    values from several conditions combine (``factor``: multiply, ``add``: sum, ``explicit``:
    must agree, ``event``: pushes, each one applied)."""

    default: Any
    lo: float = -math.inf
    hi: float = math.inf
    unit: str = "1"
    doc: str = ""
    combine: str = "explicit"
    lo_open: bool = False
    choices: tuple[str, ...] | None = None

    def range_text(self) -> str:
        if self.choices is not None:
            return "one of " + ", ".join(f'"{c}"' for c in self.choices)
        unit = "" if self.unit == "1" else f" ({self.unit})"
        return f"{'(' if self.lo_open else '['}{self.lo:g}, {self.hi:g}]{unit}"

    def check(self, where: str, v: Any) -> Any:
        if self.choices is not None:
            if v not in self.choices:
                raise ConfigError(f"{where} = {v!r} is not {self.range_text()}")
            return v
        if isinstance(v, bool) or not isinstance(v, (int, float)):
            raise ConfigError(f"{where} must be a number in its allowed range "
                              f"{self.range_text()}, got {v!r}")
        x = float(v)
        low_bad = x <= self.lo if self.lo_open else x < self.lo
        if not math.isfinite(x) or low_bad or x > self.hi:
            raise ConfigError(f"{where} = {v!r} is outside its allowed range {self.range_text()}")
        return x


def _factor(doc: str, lo: float = 0.0, hi: float = 10.0, lo_open: bool = True) -> Field:
    return Field(1.0, lo, hi, "1", doc, "factor", lo_open)


#: ``[[muscles]]`` fields: factor -> row of the muscle parameter array ``mus``.
MUSCLE_FIELDS: dict[str, tuple[int, Field]] = {
    "F_max_factor": (P_FMAX, _factor("maximum isometric force F_max (weakness)")),
    "v_max_factor": (P_VMAX, _factor("maximum contraction velocity v_max")),
    "l_opt_factor": (P_LOPT, _factor("optimal fibre length l_opt (contracture: < 1); the MTU "
                                     "path length stays GH10's", 0.5, 2.0, False)),
    "l_slack_factor": (P_LSLACK, _factor("tendon slack length l_slack (contracture)", 0.5, 2.0,
                                         False)),
    "eps_ref_factor": (P_EPS_REF, _factor("tendon reference strain eps_ref (compliance)")),
    "pe_strain_factor": (P_W_PE, _factor("strain at which the parallel element reaches F_max, "
                                         "w_PE (< 1: stiffer passive muscle)")),
    "N_factor": (P_N, _factor("eccentric force enhancement N (the result must stay > 1)",
                              1.0 / 1.5, 5.0)),
    "tau_act_factor": (P_TAU_ACT, _factor("activation time constant", 0.1, 10.0, False)),
    "tau_deact_factor": (P_TAU_DEACT, _factor("deactivation time constant", 0.1, 10.0, False)),
}
NEURAL_FIELDS: dict[str, Field] = {
    "delay_factor": _factor("every neural delay: the reflexes' 20/10/5 ms, the contralateral "
                            "load and stance-flag delays, the hyper-reflex delay", 0.0, 5.0),
}
SPASTICITY_FIELDS: dict[str, Field] = {
    "k": Field(1.0, 1.0, 10.0, "1", "stimulation x a random factor drawn uniformly in [1, k]"),
    "tone": Field(0.0, 0.0, 1.0, "stimulation", "constant added to the stimulation", "add"),
    "hold_ms": Field(0.0, 0.0, 1000.0, "ms", "how long each random factor is held (0: a new "
                     "one every time step)"),
    "velocity_gain": Field(0.0, 0.0, 100.0, "1/(l_opt/s)", "hyper-reflex: + gain x "
                           "[v_CE/l_opt - velocity_threshold]+ (stretch velocity)", "add"),
    "velocity_threshold": Field(0.0, -10.0, 10.0, "l_opt/s", "hyper-reflex velocity threshold"),
    "length_gain": Field(0.0, 0.0, 100.0, "1/l_opt", "hyper-reflex: + gain x "
                         "[l_CE/l_opt - length_threshold]+ (stretch)", "add"),
    "length_threshold": Field(1.0, 0.0, 3.0, "l_opt", "hyper-reflex length threshold"),
    "force_gain": Field(0.0, 0.0, 100.0, "1/F_max", "hyper-reflex: + gain x F_MTU/F_max",
                        "add"),
    "delay_ms": Field(20.0, 0.0, 200.0, "ms", "delay of the hyper-reflex signals"),
}
EXO_FIELDS: dict[str, Field] = {
    "joint": Field("ankle", choices=JOINT_NAMES, doc="the joint the device acts on"),
    "side": Field("both", choices=tuple(SIDES), doc="the leg(s) wearing it"),
    "peak_torque_Nm": Field(None, -300.0, 300.0, "N m", "peak torque, Geyer sign (+ = "
                            "plantarflexion, knee or hip extension)"),
    "peak_time_pct": Field(53.0, 0.0, 100.0, "% stride", "time of the peak after heel strike"),
    "rise_pct": Field(26.0, 0.0, 100.0, "% stride", "rise time from onset to peak",
                      lo_open=True),
    "fall_pct": Field(10.0, 0.0, 100.0, "% stride", "fall time from peak to zero",
                      lo_open=True),
    "initial_stride_s": Field(1.1, 0.3, 3.0, "s", "stride time assumed until the leg has "
                              "completed a stride"),
}
PUSH_FIELDS: dict[str, Field] = {
    "force_N": Field(None, -5000.0, 5000.0, "N", "horizontal force on the HAT, + forward",
                     "event"),
    "start_s": Field(None, 0.0, 3600.0, "s", "start time", "event"),
    "duration_s": Field(None, 0.0, 60.0, "s", "duration", "event", lo_open=True),
}
GROUND_FIELDS: dict[str, Field] = {
    "slope_deg": Field(0.0, -30.0, 30.0, "deg", "ground slope, + uphill (gravity rotated in "
                       "the model's frame)"),
}
#: table name -> (fields, is an array of tables, has target/side)
TABLES: dict[str, tuple[dict[str, Field], bool, bool]] = {
    "neural": (NEURAL_FIELDS, False, False),
    "muscles": ({k: f for k, (_r, f) in MUSCLE_FIELDS.items()}, True, True),
    "spasticity": (SPASTICITY_FIELDS, True, True),
    "exo": (EXO_FIELDS, False, False),
    "push": (PUSH_FIELDS, True, False),
    "ground": (GROUND_FIELDS, False, False),
}
TOP_KEYS = ("name", "description")

# ---- kernel arrays ----------------------------------------------------------------------------
# cmus (N_CM, 14): per-muscle neural condition values
CM_K, CM_TONE, CM_HOLD, CM_KV, CM_V0, CM_KL, CM_L0, CM_KF, CM_DELAY = range(9)
N_CM = 9
# cdev: flags, device and push parameters
(CD_SEED, CD_SPAS, CD_HYPER, CD_EXO, CD_EXO_JOINT, CD_EXO_R, CD_EXO_L, CD_EXO_PEAK,
 CD_EXO_TPEAK, CD_EXO_RISE, CD_EXO_FALL, CD_EXO_STRIDE0, CD_MIN_SWING, CD_NPUSH) = range(14)
CD_PUSH = 14  # MAX_PUSH x (start step, number of steps, force N)
N_CD = CD_PUSH + 3 * MAX_PUSH
# cst: state, per leg where two
CS_STEP = 0        # steps done (the random draws and the push window count them)
CS_PREV = 1        # 2: contact flag of the previous step (-1 before the first)
CS_OFF = 3         # 2: step at which the foot last left the ground (-1: never)
CS_HS = 5          # 2: step of the last heel strike (-1: none yet)
CS_NSTR = 7        # 2: strides completed
CS_STRIDES = 9     # 2 x N_STRIDE_AVG: last stride times [s], ring
CS_WORK = 15       # 2: device work since the start [J]
CS_WORK_POS = 17   # 2: positive device work [J]
CS_HEAD = 19       # hyper-reflex ring-buffer head
CS_EXO_CMD_ON = 20  # 1: the device applies the commanded torques below, not its profile
CS_EXO_CMD = 21    # 2: commanded device torque per leg [N m], Geyer sign (the env's "exo" mode)
N_CS = 23
MAX_SEED = 2**53 - 1


# ---- random numbers and the device profile (compiled) -----------------------------------------
@step_jit
def _mix(z):
    z = (z ^ (z >> np.uint64(30))) * np.uint64(0xBF58476D1CE4E5B9)
    z = (z ^ (z >> np.uint64(27))) * np.uint64(0x94D049BB133111EB)
    return z ^ (z >> np.uint64(31))


@step_jit
def uniform(seed: float, stream: int, counter: int) -> float:
    """U[0, 1) number ``counter`` of stream ``stream`` for ``seed``: SplitMix64 finaliser of the
    three integers (counter-based, no state)."""
    golden = np.uint64(0x9E3779B97F4A7C15)
    h = _mix(np.uint64(int(seed)) + golden)
    h = _mix(h ^ (np.uint64(stream) * golden + golden))
    h = _mix(h + np.uint64(counter) * golden)
    return float(h >> np.uint64(11)) * (1.0 / 9007199254740992.0)


@step_jit
def exo_shape(phase: float, peak: float, rise: float, fall: float) -> float:
    """Device profile in [0, 1] at gait phase ``phase`` [% stride]: half-cosine rise over
    [peak - rise, peak], half-cosine fall over [peak, peak + fall], 0 elsewhere."""
    if phase < peak - rise or phase >= peak + fall:
        return 0.0
    if phase < peak:
        return 0.5 - 0.5 * math.cos(math.pi * (phase - (peak - rise)) / rise)
    return 0.5 + 0.5 * math.cos(math.pi * (phase - peak) / fall)


# ---- declared conditions ----------------------------------------------------------------------
def conditions_dir() -> Path:
    """Folder of the shipped conditions (``controllers/conditions``)."""
    return paths.data_dir("controllers") / "conditions"


def shipped() -> list[str]:
    return sorted(p.stem for p in conditions_dir().glob("*.toml"))


def _muscle_indices(where: str, target: Any, side: str, n_muscles: int = N_MUSCLES) -> list[int]:
    """Both-legs indices (muscles.muscle_index) a target picks in a model of ``n_muscles``:
    a group takes GROUP_EXTRAS too with 18; a muscle named is picked whatever the model
    (ConditionSet.check_muscles refuses RF/BFSH on a 14-muscle model)."""
    names = [target] if isinstance(target, str) else target
    if not isinstance(names, list) or not names or not all(isinstance(n, str) for n in names):
        raise ConfigError(f"{where}.target must be a muscle or group name or a list of them, "
                          f"got {target!r}")
    picked: list[int] = []
    for n in names:
        if n in GROUPS:
            ms = GROUPS[n] + (GROUP_EXTRAS.get(n, ()) if n_muscles > N_MUSCLES else ())
        elif n in TARGET_MUSCLES:
            ms = (n,)
        else:
            raise ConfigError(f"{where}.target: unknown muscle or group '{n}'; allowed: "
                              f"{', '.join(TARGET_MUSCLES)}, {', '.join(GROUPS)}")
        for leg in SIDES[side]:
            for m in ms:
                i = index_of(m, leg)
                if i not in picked:
                    picked.append(i)
    return sorted(picked)


def _label(i: int) -> str:
    return "_".join(name_of(i))


@dataclass(frozen=True)
class Condition:
    """One validated condition. ``data``: the tables as declared (only given fields);
    ``fields``: every field of the declared tables, defaults filled in (what is applied)."""

    name: str
    source: str
    description: str
    data: dict[str, Any]
    fields: dict[str, Any]

    def record(self) -> dict[str, Any]:
        """What ``summary.json`` and the study attributes store."""
        return {"name": self.name, "source": self.source, "description": self.description,
                "fields": self.fields, "declared": self.data}

    def to_toml(self) -> str:
        """TOML text that :func:`from_mapping` reads back to the same condition."""
        lines = [f"name = {_toml(self.name)}"]
        if self.description:
            lines.append(f"description = {_toml(self.description)}")
        for table in TABLES:
            if table not in self.data:
                continue
            entries = self.data[table]
            for e in entries if isinstance(entries, list) else [entries]:
                lines.append("")
                lines.append(f"[[{table}]]" if isinstance(entries, list) else f"[{table}]")
                lines += [f"{k} = {_toml(v)}" for k, v in e.items()]
        return "\n".join(lines) + "\n"


def _toml(v: Any) -> str:
    if isinstance(v, str):
        return '"' + v.replace("\\", "\\\\").replace('"', '\\"') + '"'
    if isinstance(v, list):
        return "[" + ", ".join(_toml(x) for x in v) + "]"
    return repr(float(v))


def from_mapping(data: dict[str, Any], name: str = "condition", source: str = "") -> Condition:
    """Validate a parsed condition file into a :class:`Condition`."""
    name = data.get("name", name)
    if not isinstance(name, str) or not name:
        raise ConfigError(f"condition {source or name}: name must be a non-empty string")
    where0 = f"condition '{name}'" + (f" ({source})" if source and source != name else "")
    desc = data.get("description", "")
    if not isinstance(desc, str):
        raise ConfigError(f"{where0}: description must be a string")
    unknown = set(data) - set(TABLES) - set(TOP_KEYS)
    if unknown:
        raise ConfigError(f"{where0}: unknown table or key(s) {sorted(unknown)}; allowed: "
                          f"{', '.join(TOP_KEYS + tuple(TABLES))}")
    if not any(t in data for t in TABLES):
        raise ConfigError(f"{where0}: declares nothing; give at least one of the tables "
                          f"{', '.join('[' + t + ']' for t in TABLES)}")
    given: dict[str, Any] = {}
    resolved: dict[str, Any] = {}
    for table, (specs, is_list, targeted) in TABLES.items():
        if table not in data:
            continue
        raw = data[table]
        entries = raw if isinstance(raw, list) else [raw]
        if not is_list and isinstance(raw, list):
            raise ConfigError(f"{where0}: [{table}] is a single table, not an array of tables")
        if is_list and len(entries) == 0:
            raise ConfigError(f"{where0}: [[{table}]] is empty")
        g_list, r_list = [], []
        for n, e in enumerate(entries):
            where = f"{where0}: {table}" + (f"[{n}]" if is_list else "")
            if not isinstance(e, dict):
                raise ConfigError(f"{where} must be a table of fields")
            keys = set(specs) | ({"target", "side"} if targeted else set())
            bad = set(e) - keys
            if bad:
                raise ConfigError(f"{where}: unknown field(s) {sorted(bad)}; allowed: "
                                  f"{', '.join(sorted(keys))}")
            g: dict[str, Any] = {}
            r: dict[str, Any] = {}
            if targeted:
                if "target" not in e:
                    raise ConfigError(f"{where}: missing 'target' (a muscle "
                                      f"{'/'.join(MUSCLES)} or a group {', '.join(GROUPS)})")
                side = e.get("side", "both")
                if side not in SIDES:
                    raise ConfigError(f"{where}.side = {side!r} is not one of \"r\", \"l\", "
                                      "\"both\"")
                idx = _muscle_indices(where, e["target"], side)
                target = [e["target"]] if isinstance(e["target"], str) else list(e["target"])
                g.update(target=target, side=side)
                r.update(target=target, side=side, muscles=[_label(i) for i in idx])
            for k, spec in specs.items():
                if k in e:
                    g[k] = spec.check(f"{where}.{k}", e[k])
                    r[k] = g[k]
                elif spec.default is None:
                    raise ConfigError(f"{where}: missing '{k}' ({spec.doc}; "
                                      f"{spec.range_text()})")
                else:
                    r[k] = spec.default
            if table == "exo":
                if r["peak_time_pct"] - r["rise_pct"] < 0.0 or \
                        r["peak_time_pct"] + r["fall_pct"] > 100.0:
                    raise ConfigError(
                        f"{where}: peak_time_pct - rise_pct = "
                        f"{r['peak_time_pct'] - r['rise_pct']:g} and peak_time_pct + fall_pct = "
                        f"{r['peak_time_pct'] + r['fall_pct']:g} must lie in [0, 100] (% stride)")
            g_list.append(g)
            r_list.append(r)
        given[table] = g_list if is_list else g_list[0]
        resolved[table] = r_list if is_list else r_list[0]
    return Condition(name=name, source=source or name, description=desc, data=given,
                     fields=resolved)


def load(name_or_path: str | Path) -> Condition:
    """A shipped condition by name (``aged``) or a TOML file by path."""
    from geyer_env.tomlfiles import read

    data, path = read(name_or_path, conditions_dir(), "condition")
    return from_mapping(data, name=path.stem, source=str(path))


@dataclass
class KernelConditions:
    """The arrays the compiled kernel reads (layouts CM_*, CD_*, CS_* above)."""

    cmus: np.ndarray
    cdev: np.ndarray
    ring: int  # length of the hyper-reflex ring buffer

    def new_state(self) -> tuple[np.ndarray, np.ndarray]:
        """Fresh (state vector, hyper-reflex ring buffer (3, 14 or 18 muscles, ring))."""
        cst = np.zeros(N_CS)
        cst[CS_PREV:CS_PREV + 2] = -1.0
        cst[CS_OFF:CS_OFF + 2] = -1.0
        cst[CS_HS:CS_HS + 2] = -1.0
        return cst, np.zeros((3, self.cmus.shape[1], self.ring))


def _canonical_product(values: list[float]) -> float:
    p = 1.0
    for v in sorted(values):
        p *= v
    return p


def _canonical_sum(values: list[float]) -> float:
    s = 0.0
    for v in sorted(values):
        s += v
    return s


@dataclass(frozen=True)
class ConditionSet:
    """Conditions applied together; the combined effect does not depend on their order."""

    conditions: tuple[Condition, ...] = ()
    _cache: dict[str, Any] = field(default_factory=dict, compare=False, repr=False)

    def __post_init__(self) -> None:
        seen: dict[str, str] = {}
        for c in self.conditions:
            if c.name in seen:
                raise ConfigError(f"condition '{c.name}' is given twice ({seen[c.name]}, "
                                  f"{c.source}); each condition applies once")
            seen[c.name] = c.source
        self._combine()  # validate the combination now (conflicts, resulting values)

    def __bool__(self) -> bool:
        return bool(self.conditions)

    def __len__(self) -> int:
        return len(self.conditions)

    @property
    def names(self) -> list[str]:
        return [c.name for c in self.conditions]

    def records(self) -> list[dict[str, Any]]:
        return [c.record() for c in self.conditions]

    # -- combination -------------------------------------------------------------------------
    def _explicit(self, what: str, contributions: list[tuple[Any, str]]) -> Any:
        values = sorted({repr(v): (v, who) for v, who in contributions}.values(),
                        key=lambda x: repr(x[0]))
        if len(values) > 1:
            (a, wa), (b, wb) = values[0], values[1]
            raise ConfigError(f"conflicting settings of {what}: {a!r} (condition '{wa}') and "
                              f"{b!r} (condition '{wb}'); an explicit value may be given once")
        return values[0][0] if values else None

    def check_muscles(self, n_muscles: int) -> None:
        """Refuse (ConfigError) a condition that names RF or BFSH for a 14-muscle model."""
        if n_muscles > N_MUSCLES:
            return
        for c in self.conditions:
            for table in ("muscles", "spasticity"):
                for e in c.fields.get(table, []):
                    names = [e["target"]] if isinstance(e["target"], str) else e["target"]
                    extra = [n for n in names if n in EXTRA_MUSCLES]
                    if extra:
                        raise ConfigError(
                            f"condition '{c.name}': [{table}] targets {', '.join(extra)}, which "
                            "the gh2010 muscle set does not have; allowed: a set with "
                            "[options] muscle_set = \"rf_bfsh\", or a target among "
                            f"{', '.join(MUSCLES)}, {', '.join(GROUPS)}")

    def _combine(self, n_muscles: int = N_MUSCLES) -> dict[str, Any]:
        key = "combined" if n_muscles == N_MUSCLES else f"combined{n_muscles}"
        if key in self._cache:
            return self._cache[key]
        factors: dict[tuple[int, int], list[float]] = {}
        spas: dict[tuple[str, int], list[tuple[Any, str]]] = {}
        delay: list[float] = []
        exo: list[tuple[Any, str]] = []
        slope: list[tuple[Any, str]] = []
        pushes: list[tuple[float, float, float]] = []
        for c in self.conditions:
            f = c.fields
            if "neural" in f:
                delay.append(f["neural"]["delay_factor"])
            for n, e in enumerate(f.get("muscles", [])):
                idx = _muscle_indices(f"condition '{c.name}': muscles[{n}]", e["target"],
                                      e["side"], n_muscles)
                for k, (row, _spec) in MUSCLE_FIELDS.items():
                    if k in c.data["muscles"][n]:
                        for i in idx:
                            factors.setdefault((row, i), []).append(e[k])
            for n, e in enumerate(f.get("spasticity", [])):
                idx = _muscle_indices(f"condition '{c.name}': spasticity[{n}]", e["target"],
                                      e["side"], n_muscles)
                for k in SPASTICITY_FIELDS:
                    if k in c.data["spasticity"][n]:
                        for i in idx:
                            spas.setdefault((k, i), []).append((e[k], c.name))
            if "exo" in f:
                exo.append((tuple(sorted(f["exo"].items())), c.name))
            if "ground" in f:
                slope.append((f["ground"]["slope_deg"], c.name))
            for e in f.get("push", []):
                pushes.append((e["start_s"], e["duration_s"], e["force_N"]))
        mus_factor = {key: _canonical_product(v) for key, v in factors.items()}
        n_ecc = mus_factor.get
        for i in range(n_muscles):
            fn = n_ecc((P_N, i), 1.0)
            if 1.5 * fn <= 1.0:
                raise ConfigError(f"conditions {', '.join(self.names)}: the combined N_factor "
                                  f"{fn:g} of {_label(i)} gives N = {1.5 * fn:g}; N must stay "
                                  "> 1 (N_factor > 0.667)")
        spas_val: dict[tuple[str, int], float] = {}
        for (k, i), contrib in spas.items():
            spec = SPASTICITY_FIELDS[k]
            if spec.combine == "add":
                spas_val[(k, i)] = _canonical_sum([v for v, _ in contrib])
            else:
                spas_val[(k, i)] = self._explicit(f"spasticity.{k} of {_label(i)}", contrib)
        tone = [spas_val.get(("tone", i), 0.0) for i in range(n_muscles)]
        if max(tone) > 1.0:
            raise ConfigError(f"conditions {', '.join(self.names)}: the combined spasticity "
                              f"tone {max(tone):g} exceeds its allowed range [0, 1]")
        exo_t = self._explicit("the [exo] device (one device; all its fields must agree)", exo)
        if len(pushes) > MAX_PUSH:
            raise ConfigError(f"{len(pushes)} [[push]] events; at most {MAX_PUSH} are allowed")
        out = {
            "mus_factor": mus_factor,
            "delay_factor": _canonical_product(delay),
            "spasticity": spas_val,
            "exo": dict(exo_t) if exo_t is not None else None,
            "slope_deg": self._explicit("ground.slope_deg", slope) if slope else 0.0,
            "pushes": sorted(pushes),
        }
        self._cache[key] = out
        return out

    # -- what the simulation applies ---------------------------------------------------------
    @property
    def delay_factor(self) -> float:
        return self._combine()["delay_factor"]

    @property
    def slope_deg(self) -> float:
        return self._combine()["slope_deg"]

    @property
    def exo(self) -> dict[str, Any] | None:
        return self._combine()["exo"]

    def apply_muscles(self, mus: np.ndarray) -> np.ndarray:
        """A copy of ``mus`` (N_MUSCLE_PARAMS, 14 or 18) with the combined factors applied."""
        out = mus.copy()
        for (row, i), f in self._combine(mus.shape[1])["mus_factor"].items():
            out[row, i] = mus[row, i] * f
        return out

    def gravity(self, g: float) -> np.ndarray | None:
        """Gravity in the model frame for the slope (None: flat, leave the model's)."""
        a = math.radians(self.slope_deg)
        if a == 0.0:
            return None
        return np.array([-g * math.sin(a), 0.0, -g * math.cos(a)])

    def kernel(self, dt: float, seed: int = 0, n_muscles: int = N_MUSCLES) -> KernelConditions:
        """The kernel arrays for time step ``dt``, the run's ``seed`` and a model of
        ``n_muscles`` (14, or 18 with RF and BFSH)."""
        if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)):
            raise ConfigError(f"seed = {seed!r} must be an integer")
        c = self._combine(n_muscles)
        df = c["delay_factor"]
        cmus = np.zeros((N_CM, n_muscles))
        defaults = {"k": CM_K, "tone": CM_TONE, "velocity_gain": CM_KV,
                    "velocity_threshold": CM_V0, "length_gain": CM_KL,
                    "length_threshold": CM_L0, "force_gain": CM_KF}
        sp = c["spasticity"]
        for k, row in defaults.items():
            for i in range(n_muscles):
                cmus[row, i] = sp.get((k, i), SPASTICITY_FIELDS[k].default)
        for i in range(n_muscles):
            hold = sp.get(("hold_ms", i), 0.0)
            cmus[CM_HOLD, i] = max(1, round(hold * 1e-3 / dt))
            d = sp.get(("delay_ms", i), SPASTICITY_FIELDS["delay_ms"].default)
            cmus[CM_DELAY, i] = round(d * 1e-3 * df / dt)
        cdev = np.zeros(N_CD)
        cdev[CD_SEED] = float(int(seed) % (MAX_SEED + 1))  # exact in a float64
        hyper = bool(np.any(cmus[[CM_KV, CM_KL, CM_KF]] > 0.0))
        cdev[CD_HYPER] = 1.0 if hyper else 0.0
        cdev[CD_SPAS] = 1.0 if (hyper or np.any(cmus[CM_K] > 1.0)
                                or np.any(cmus[CM_TONE] > 0.0)) else 0.0
        exo = c["exo"]
        if exo is not None:
            cdev[CD_EXO] = 1.0
            cdev[CD_EXO_JOINT] = JOINT_NAMES.index(exo["joint"])
            for leg in SIDES[exo["side"]]:
                cdev[CD_EXO_R + leg] = 1.0
            cdev[CD_EXO_PEAK] = exo["peak_torque_Nm"]
            cdev[CD_EXO_TPEAK] = exo["peak_time_pct"]
            cdev[CD_EXO_RISE] = exo["rise_pct"]
            cdev[CD_EXO_FALL] = exo["fall_pct"]
            cdev[CD_EXO_STRIDE0] = exo["initial_stride_s"]
        from geyer_env.controllers.reflex import MIN_SWING_FOR_STEP_S

        cdev[CD_MIN_SWING] = round(MIN_SWING_FOR_STEP_S / dt)
        cdev[CD_NPUSH] = len(c["pushes"])
        for n, (start, dur, force) in enumerate(c["pushes"]):
            cdev[CD_PUSH + 3 * n] = round(start / dt)
            cdev[CD_PUSH + 3 * n + 1] = max(1, round(dur / dt))
            cdev[CD_PUSH + 3 * n + 2] = force
        ring = int(cmus[CM_DELAY].max()) + 1 if hyper else 1
        return KernelConditions(cmus=cmus, cdev=cdev, ring=ring)

    # -- condition fields as optimisation parameters -----------------------------------------
    def locate(self, path: str) -> tuple[int, str, int | None, str, Field]:
        """(condition index, table, entry index, field, spec) of ``[NAME:]TABLE[.|[i].]FIELD``
        such as ``exo.peak_torque_Nm``, ``push[0].force_N`` or ``aged:muscles[0].N_factor``."""
        import re

        m = re.fullmatch(r"(?:([^:]+):)?([a-z_]+)(?:\[(\d+)\])?\.([A-Za-z_]+)", path)
        if not m:
            raise ConfigError(f"'{path}' is not a condition field (TABLE.FIELD, TABLE[i].FIELD "
                              "or NAME:TABLE.FIELD, e.g. exo.peak_torque_Nm)")
        cname, table, index, key = m.groups()
        if table not in TABLES:
            raise ConfigError(f"'{path}': unknown condition table '{table}'; known: "
                              f"{', '.join(TABLES)}")
        specs, is_list, _t = TABLES[table]
        if key not in specs:
            raise ConfigError(f"'{path}': unknown field '{key}' of [{table}]; known: "
                              f"{', '.join(specs)}")
        spec = specs[key]
        if spec.choices is not None:
            raise ConfigError(f"'{path}' is a choice ({spec.range_text()}), not a number that "
                              "can be optimised")
        holders = [n for n, c in enumerate(self.conditions) if table in c.data
                   and (cname is None or c.name == cname)]
        if not holders:
            raise ConfigError(f"'{path}': no condition of this run declares [{table}]"
                              + (f" (conditions: {', '.join(self.names) or 'none'})"))
        if len(holders) > 1:
            raise ConfigError(f"'{path}': several conditions declare [{table}] "
                              f"({', '.join(self.conditions[n].name for n in holders)}); "
                              "prefix the condition name, e.g. NAME:" + path)
        ci = holders[0]
        entry: int | None = None
        if is_list:
            n_entries = len(self.conditions[ci].data[table])
            entry = int(index) if index is not None else 0
            if index is None and n_entries > 1:
                raise ConfigError(f"'{path}': condition '{self.conditions[ci].name}' has "
                                  f"{n_entries} [[{table}]] entries; say which, e.g. "
                                  f"{table}[0].{key}")
            if entry >= n_entries:
                raise ConfigError(f"'{path}': condition '{self.conditions[ci].name}' has only "
                                  f"{n_entries} [[{table}]] entries")
        elif index is not None:
            raise ConfigError(f"'{path}': [{table}] is a single table; write {table}.{key}")
        return ci, table, entry, key, spec

    def value(self, path: str) -> float:
        """The current (resolved) value of a condition field."""
        ci, table, entry, key, _spec = self.locate(path)
        t = self.conditions[ci].fields[table]
        return float((t[entry] if entry is not None else t)[key])

    def spec(self, path: str) -> Field:
        return self.locate(path)[4]

    def with_values(self, values: dict[str, float]) -> ConditionSet:
        """A copy with some condition fields replaced (validated again)."""
        if not values:
            return self
        import copy

        datas = [copy.deepcopy(c.data) for c in self.conditions]
        for path, v in values.items():
            ci, table, entry, key, _spec = self.locate(path)
            t = datas[ci][table]
            (t[entry] if entry is not None else t)[key] = v
        conds = []
        for c, d in zip(self.conditions, datas, strict=True):
            d = {"name": c.name, "description": c.description, **d} if d != c.data else None
            conds.append(c if d is None else from_mapping(d, name=c.name, source=c.source))
        return ConditionSet(tuple(conds))


def resolve(items: Any = None) -> ConditionSet:
    """A :class:`ConditionSet` from None, a name or path, a Condition, or a list of those."""
    if items is None:
        return ConditionSet()
    if isinstance(items, ConditionSet):
        return items
    if isinstance(items, (str, Path, Condition)):
        items = [items]
    out = []
    for it in items:
        if isinstance(it, Condition):
            out.append(it)
        elif isinstance(it, (str, Path)):
            out.append(load(it))
        elif isinstance(it, dict):
            out.append(from_mapping(it, name=str(it.get("name", "condition")), source="mapping"))
        else:
            raise ConfigError(f"a condition must be a name, a file path or a Condition, got "
                              f"{type(it).__name__}")
    return ConditionSet(tuple(out))


def from_records(records: list[dict[str, Any]]) -> ConditionSet:
    """Rebuild a set from :meth:`ConditionSet.records` (e.g. in a worker process)."""
    out = []
    for r in records:
        data = {"name": r["name"], "description": r.get("description", ""), **r["declared"]}
        out.append(from_mapping(data, name=r["name"], source=r.get("source", r["name"])))
    return ConditionSet(tuple(out))


def no_conditions(dt: float) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The kernel's condition arguments (cmus, cdev, cst, hbuf) when no condition applies."""
    k = ConditionSet().kernel(dt)
    cst, hbuf = k.new_state()
    return k.cmus, k.cdev, cst, hbuf
