"""Reflex parameter sets: the controller's "policy", loaded from TOML and validated.

A parameter file has two tables::

    [reflex]            # the 22 gains and offsets of GH10 Table I (names and units below)
    G_SOL = 1.2         # and, for the rf_bfsh muscle set, the swing-knee gains (KNEE)
    ...
    [options]           # model choices on points the GH10 sources leave open (README)
    hfl_length_rectified = false
    ...

Shipped sets live in ``controllers/params/<name>.toml`` and are selected by name (``gh2010``,
``default``); any other argument is read as a file path. A file may give only some fields:
missing ones take the values of ``gh2010`` (Table I) and the documented option defaults.
Every value is checked against its allowed range; errors name the field and the range.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from geyer_env.errors import ConfigError


@dataclass(frozen=True)
class Spec:
    """One numeric field: Table I value, allowed range (inclusive), unit and meaning."""

    value: float
    lo: float
    hi: float
    unit: str
    doc: str


#: GH10 Table I (as reproduced in the thesis), in the order of the compiled parameter vector.
#: The ranges here are the *allowed* ranges (physically meaningful inputs), not Table I's
#: tolerance ranges; those are the optimiser's search space.
REFLEX: dict[str, Spec] = {
    "G_SOL": Spec(1.2, 0.0, 100.0, "1/F_max", "SOL positive force feedback gain (stance)"),
    "G_TA": Spec(1.1, 0.0, 100.0, "1/l_opt", "TA length feedback gain"),
    "l_off_TA": Spec(0.71, 0.0, 2.0, "l_opt", "TA length offset"),
    "G_SOLTA": Spec(0.3, 0.0, 100.0, "1/F_max", "SOL force inhibition of TA (stance)"),
    "G_GAS": Spec(1.1, 0.0, 100.0, "1/F_max", "GAS positive force feedback gain (stance)"),
    "S0_VAS": Spec(0.09, 0.0, 1.0, "1", "VAS pre-stimulation in stance"),
    "G_VAS": Spec(1.15, 0.0, 100.0, "1/F_max", "VAS positive force feedback gain (stance)"),
    "k_phi": Spec(2.0, 0.0, 100.0, "1/rad", "VAS inhibition by knee over-extension"),
    "phi_k_off": Spec(2.97, 1.5, 3.2, "rad", "knee angle above which VAS is inhibited"),
    "S0_BAL": Spec(0.05, 0.0, 1.0, "1", "stance pre-stimulation of HAM, GLU, HFL"),
    "k_p": Spec(1.91, 0.0, 100.0, "1/rad", "trunk balance proportional gain"),
    "theta_ref": Spec(0.105, -0.5, 0.5, "rad", "reference trunk lean, forward positive"),
    "k_d": Spec(0.25, 0.0, 10.0, "s/rad", "trunk balance derivative gain"),
    "k_bw": Spec(1.2, 0.0, 20.0, "1/BW", "VAS inhibition by contralateral load (trailing leg)"),
    "delta_S": Spec(0.25, 0.0, 1.0, "1", "swing-initiation step: HFL up, GLU down (trailing leg)"),
    "G_HAM": Spec(0.65, 0.0, 100.0, "1/F_max", "HAM positive force feedback gain (swing)"),
    "G_GLU": Spec(0.4, 0.0, 100.0, "1/F_max", "GLU positive force feedback gain (swing)"),
    "G_HFL": Spec(0.35, 0.0, 100.0, "1/l_opt", "HFL length feedback gain (swing)"),
    "l_off_HFL": Spec(0.6, 0.0, 2.0, "l_opt", "HFL length offset"),
    "G_HAMHFL": Spec(4.0, 0.0, 200.0, "1/l_opt", "HAM length inhibition of HFL (swing)"),
    "l_off_HAM": Spec(0.85, 0.0, 2.0, "l_opt", "HAM length offset for HFL inhibition"),
    "k_lean": Spec(1.15, 0.0, 20.0, "1/rad", "swing HFL gain on trunk lean at take-off"),
}
REFLEX_NAMES: tuple[str, ...] = tuple(REFLEX)
#: Index of each reflex parameter in the compiled vector.
R = {name: i for i, name in enumerate(REFLEX_NAMES)}

#: Swing-knee reflexes of the rf_bfsh muscle set (``[options] muscle_set = "rf_bfsh"``), not in
#: GH10; given in the [reflex] table like Table I's. The GH10 set ignores them. Modules after
#: Song & Geyer 2015 (J Physiol 593:3493): RF, a swing length reflex (``rf_swing_law =
#: "length"``, as GH10's HFL) or a brake on knee flexion (``"knee_velocity"``, their knee-holding
#: module); BFSH, excited with HAM in late swing from HAM's force (``bfsh_swing_law =
#: "ham_force"``, their leg-stopping module) or a brake on knee extension
#: (``"knee_velocity"``). Each law's terms are rectified; in stance BFSH takes S0, and so does
#: RF unless G_RF_stance is set. Two ingredients of SCONE's nine-muscle GH2010 controllers
#: (ControllerGH2010M18 v9; H0918RS2v3 for the stance one), off at their default 0: G_HAMRF,
#: HAM's swing length inhibition of RF (either rf_swing_law), and G_RF_stance, RF's share of
#: the stance trunk-balance PD. Defaults: the values of the shipped gh2010-rf-bfsh set (tuned
#: by hand, docs/model.md); for the SCONE gains, 0 (a set that does not name them walks as
#: before they existed).
KNEE: dict[str, Spec] = {
    "G_RF": Spec(2.0, 0.0, 100.0, "1/l_opt",
                 "RF length feedback gain (swing): G_RF [l_RF - l_off_RF]+"),
    "l_off_RF": Spec(0.7, 0.0, 2.0, "l_opt", "RF length offset"),
    "G_RF_knee_v": Spec(0.1, 0.0, 10.0, "s/rad",
                        "RF gain on the knee's flexion rate (swing, knee_velocity law)"),
    "G_BFSH": Spec(1.0, 0.0, 100.0, "1/F_max",
                   "BFSH gain on HAM's force (swing): G_BFSH [F_HAM - F_off_BFSH]+"),
    "F_off_BFSH": Spec(0.0, 0.0, 1.0, "F_max", "HAM force offset of the BFSH law"),
    "G_BFSH_knee_v": Spec(0.1, 0.0, 10.0, "s/rad",
                          "BFSH gain on the knee's extension rate (swing, knee_velocity law)"),
    "G_HAMRF": Spec(0.0, 0.0, 200.0, "1/l_opt",
                    "HAM length inhibition of RF (swing, either rf_swing_law): RF's drive minus "
                    "G_HAMRF [l_HAM - l_off_HAMRF]+, as GH10's G_HAMHFL on HFL; from SCONE's "
                    "ControllerGH2010M18 v9 (its RF length reflex on HAM, KL about -4, L0 0.85); "
                    "0 = off"),
    "l_off_HAMRF": Spec(0.85, 0.0, 2.0, "l_opt",
                        "HAM length offset of the HAM->RF inhibition (SCONE v9: L0 0.85)"),
    "G_RF_stance": Spec(0.0, 0.0, 10.0, "1",
                        "RF stance gain on the trunk-balance PD's hip-flexor share (stance): "
                        "S0 + G_RF_stance pd_HFL gate, pd_HFL = [-k_p e - k_d de]+ with HFL's "
                        "load gate; after the stance pelvis-tilt PD reflex on RF of SCONE's "
                        "ControllerGH2010M18 v9 and H0918RS2v3; 0 = off (RF takes S0)"),
}
KNEE_NAMES: tuple[str, ...] = tuple(KNEE)
#: Index of each swing-knee gain in the controller vector (after the 22 of Table I).
K = {name: len(REFLEX_NAMES) + i for i, name in enumerate(KNEE_NAMES)}
K_G_RF, K_L_OFF_RF, K_G_RF_V, K_G_BFSH, K_F_OFF_BFSH, K_G_BFSH_V, K_G_HAMRF, K_L_OFF_HAMRF, \
    K_G_RF_ST = (K[n] for n in KNEE_NAMES)
#: Every parameter of the [reflex] table (what an optimiser's space may name): Table I's, then
#: the swing-knee gains.
TUNABLE: dict[str, Spec] = REFLEX | KNEE
TUNABLE_NAMES: tuple[str, ...] = REFLEX_NAMES + KNEE_NAMES

#: Pre-stimulation of every muscle outside the stance values S0_VAS and S0_BAL.
S0 = 0.01


@dataclass(frozen=True)
class Choice:
    """One model option on an UNCONFIRMED point: default, allowed values or range, meaning."""

    default: Any
    allowed: tuple[Any, ...] | tuple[float, float]
    doc: str
    numeric: bool = False


OPTIONS: dict[str, Choice] = {
    "hfl_length_rectified": Choice(
        False, (False, True),
        "rectify the two swing HFL length terms ([x]+); GH10 walks only without (spec 5.6, 11)"),
    "ham_hfl_rectified": Choice(
        False, (False, True),
        "rectify only the HAM->HFL term [l_HAM - l_off_HAM]+ of swing HFL (the printed form): "
        "then a short HAM (early swing) no longer excites HFL; true if hfl_length_rectified"),
    "ta_length_rectified": Choice(
        True, (False, True),
        "rectify the TA length feedback [l - l_off]+ (Thatte's wiring); no effect while every "
        "pre-stimulation equals the 0.01 floor, matters once a condition adds tone"),
    "trailing_leg_rule": Choice(
        "ankle_behind", ("ankle_behind", "touchdown_order"),
        "which leg is trailing in double support: the one whose ankle is further back "
        "(robust to contact flicker) or the one that touched down first"),
    "balance_gating": Choice(
        "load_fraction", ("load_fraction", "k_bw_load"),
        "stance balance gate: clip(F_leg/(m_HAT g), 0, 1) or k_bw * F_leg / BW"),
    "s0_bal_in_gate": Choice(
        False, (False, True), "put S0_BAL inside the load-gated balance product"),
    "k_lean_sign": Choice(
        1.0, (-1.0, 1.0), "+1: forward lean at take-off beyond theta_ref raises HFL (SCONE)",
        numeric=True),
    "glu_kp_factor": Choice(
        0.68, (0.0, 2.0), "factor on k_p in the GLU balance term", numeric=True),
    "stance_flag_delay_ms": Choice(
        0.0, (0.0, 50.0), "neural delay of the stance/swing flag [ms]", numeric=True),
    "load_filter_ms": Choice(
        0.0, (0.0, 200.0), "low-pass time constant of the leg-load signal [ms], 0 = none",
        numeric=True),
    "contra_load_delay_ms": Choice(
        5.0, (0.0, 50.0), "delay of the contralateral load seen by VAS [ms]", numeric=True),
    "delay_init": Choice(
        "zero", ("zero", "first_sample"),
        "initial content of the delay lines: 0 (Simulink) or the first sensor sample"),
    "joint_limit_damping_cap": Choice(
        True, (False, True),
        "cap the soft-limit damping torque at I_joint |dphi| / dt so one step cannot reverse "
        "the joint velocity (needed for explicit stepping at 0.5 ms)"),
    "swing_retraction_drive": Choice(
        0.0, (0.0, 1.0),
        "not in GH2010 (0 = off): stimulation added to GLU of a swing leg whose hip extends "
        "(retracting, terminal swing), a feedforward hip extension before touchdown as adults "
        "show", numeric=True),
    "lead_leg_hip_drive": Choice(
        0.0, (0.0, 1.0),
        "not in GH2010 (0 = off): stimulation added to HAM and GLU of the leading leg in double "
        "support (loading response), a feedforward hip extension timed like the trailing leg's "
        "delta_S, against the trunk's forward pitch after touchdown", numeric=True),
    "foot_contact": Choice(
        "point", ("point", "pad"),
        "the feet's MuJoCo contact: 5 mm spheres whose force starts at the contact's full "
        "damping (point, the MJCF's), or heel 3 cm / ball 2 cm spheres whose force rises from "
        "zero with penetration (pad; geyer_env.contact)"),
    "initial_trunk_pitch_deg": Choice(
        0.0, (-30.0, 30.0), "trunk pitch of the initial state [deg], forward positive",
        numeric=True),
    "muscle_set": Choice(
        "gh2010", ("gh2010", "rf_bfsh"),
        "the muscles per leg: GH2010's seven (the thesis' model), or nine with rectus femoris "
        "and biceps femoris short head and their swing-knee reflexes (geyer_env.muscles)"),
    "rf_swing_law": Choice(
        "length", ("length", "knee_velocity"),
        "rf_bfsh set: RF in swing from its own length (G_RF, l_off_RF) or from the knee's "
        "flexion rate (G_RF_knee_v)"),
    "bfsh_swing_law": Choice(
        "ham_force", ("ham_force", "knee_velocity"),
        "rf_bfsh set: BFSH in swing from HAM's force (G_BFSH, F_off_BFSH) or from the knee's "
        "extension rate (G_BFSH_knee_v)"),
}

# Positions of the options in the compiled option vector (enumerations as small integers).
O_HFL_RECT, O_TA_RECT, O_TRAILING, O_GATING, O_S0_IN_GATE, O_KLEAN_SIGN, O_GLU_KP, O_STANCE_DELAY, \
    O_LOAD_FILTER, O_CONTRA_DELAY, O_DELAY_INIT, O_LIMIT_CAP, O_SWING_RET, O_THETA0, \
    O_HAM_RECT, O_LEAD_DRIVE, O_FOOT_CONTACT, O_MUSCLE_SET, O_RF_LAW, O_BFSH_LAW = range(20)
N_OPTIONS = 20


@dataclass(frozen=True)
class ReflexParams:
    """A validated reflex parameter set with its model options."""

    reflex: dict[str, float]
    options: dict[str, Any]
    name: str = "custom"
    source: str = ""
    meta: dict[str, Any] = field(default_factory=dict)
    #: tables the file did not have, whose values are therefore the defaults ("reflex": GH10
    #: Table I; "options": the documented option defaults); said on the command line and kept
    #: in summary.json as ``params_defaulted_tables``
    defaulted: tuple[str, ...] = ()
    #: the swing-knee gains (KNEE) of the rf_bfsh muscle set; defaults where a file has none
    knee: dict[str, float] = field(default_factory=lambda: {k: s.value for k, s in KNEE.items()})

    @property
    def n_muscles(self) -> int:
        """Muscles of both legs in this set's model: 14 (gh2010) or 18 (rf_bfsh)."""
        return 14 if self.options["muscle_set"] == "gh2010" else 18

    def value(self, name: str) -> float:
        """A [reflex] table value by name: Table I's or a swing-knee gain."""
        return self.reflex[name] if name in self.reflex else self.knee[name]

    def controller_vector(self) -> np.ndarray:
        """What the compiled controller reads: the 22 reflex values, and with the rf_bfsh set
        the swing-knee gains after them (KNEE_NAMES order), float64."""
        v = self.reflex_vector()
        if self.n_muscles == 14:
            return v
        return np.concatenate([v, [self.knee[n] for n in KNEE_NAMES]])

    def defaulted_note(self) -> str:
        """One line saying what a file without some tables applies ("" if it had both)."""
        said = {"reflex": "no [reflex] table: every reflex gain is GH10 Table I's",
                "options": "no [options] table: every model option takes its default"}
        return "; ".join(f"{self.source}: {said[t]}" for t in self.defaulted)

    def reflex_vector(self) -> np.ndarray:
        """Reflex values in the compiled order (REFLEX_NAMES), float64."""
        return np.array([self.reflex[n] for n in REFLEX_NAMES], dtype=np.float64)

    def option_vector(self) -> np.ndarray:
        """Options as floats in the compiled order (enumerations by their index)."""
        o = self.options
        v = np.zeros(N_OPTIONS)
        v[O_HFL_RECT] = float(o["hfl_length_rectified"])
        v[O_TA_RECT] = float(o["ta_length_rectified"])
        v[O_TRAILING] = OPTIONS["trailing_leg_rule"].allowed.index(o["trailing_leg_rule"])
        v[O_GATING] = OPTIONS["balance_gating"].allowed.index(o["balance_gating"])
        v[O_S0_IN_GATE] = float(o["s0_bal_in_gate"])
        v[O_KLEAN_SIGN] = float(o["k_lean_sign"])
        v[O_GLU_KP] = float(o["glu_kp_factor"])
        v[O_STANCE_DELAY] = float(o["stance_flag_delay_ms"])
        v[O_LOAD_FILTER] = float(o["load_filter_ms"])
        v[O_CONTRA_DELAY] = float(o["contra_load_delay_ms"])
        v[O_DELAY_INIT] = OPTIONS["delay_init"].allowed.index(o["delay_init"])
        v[O_LIMIT_CAP] = float(o["joint_limit_damping_cap"])
        v[O_SWING_RET] = float(o["swing_retraction_drive"])
        v[O_THETA0] = float(o["initial_trunk_pitch_deg"])
        v[O_HAM_RECT] = float(o["ham_hfl_rectified"])
        v[O_LEAD_DRIVE] = float(o["lead_leg_hip_drive"])
        # read when the model is built (Simulation), kept here so the vector names every option
        v[O_FOOT_CONTACT] = OPTIONS["foot_contact"].allowed.index(o["foot_contact"])
        v[O_MUSCLE_SET] = OPTIONS["muscle_set"].allowed.index(o["muscle_set"])
        v[O_RF_LAW] = OPTIONS["rf_swing_law"].allowed.index(o["rf_swing_law"])
        v[O_BFSH_LAW] = OPTIONS["bfsh_swing_law"].allowed.index(o["bfsh_swing_law"])
        return v

    def with_values(self, **changes: Any) -> ReflexParams:
        """A copy with some reflex values or options replaced (validated)."""
        reflex = dict(self.reflex) | dict(self.knee)
        options = dict(self.options)
        for k, val in changes.items():
            if k in REFLEX or k in KNEE:
                reflex[k] = val
            elif k in OPTIONS:
                options[k] = val
            else:
                raise ConfigError(f"unknown parameter '{k}'")
        return dataclasses.replace(
            from_mapping({"reflex": reflex, "options": options}, name=self.name,
                         source=self.source), defaulted=self.defaulted)

    def knee_written(self) -> bool:
        """Whether the swing-knee gains belong in this set's file and record: with the rf_bfsh
        muscle set, or when a GH10 set was given values other than the defaults."""
        return self.n_muscles == 18 or any(self.knee[k] != s.value for k, s in KNEE.items())

    def to_dict(self) -> dict[str, Any]:
        reflex = dict(self.reflex) | (dict(self.knee) if self.knee_written() else {})
        return {"name": self.name, "reflex": reflex, "options": dict(self.options)}

    def to_toml(self, header: str = "") -> str:
        """TOML text that ``load`` reads back to the same set."""
        lines = [f"# {line}" for line in header.splitlines()] if header else []
        lines.append("[reflex]")
        lines += [f"{k} = {_toml_value(self.reflex[k])}" for k in REFLEX_NAMES]
        if self.knee_written():
            lines += [f"{k} = {_toml_value(self.knee[k])}" for k in KNEE_NAMES]
        lines.append("")
        lines.append("[options]")
        lines += [f"{k} = {_toml_value(self.options[k])}" for k in OPTIONS]
        return "\n".join(lines) + "\n"


def _toml_value(v: Any) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, str):
        return f'"{v}"'
    return repr(float(v))


def params_dir() -> Path:
    """Folder of the shipped parameter sets."""
    return Path(__file__).resolve().parent / "params"


def shipped() -> list[str]:
    """Names of the shipped parameter sets."""
    return sorted(p.stem for p in params_dir().glob("*.toml"))


def _check_number(table: str, key: str, value: Any, lo: float, hi: float) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ConfigError(f"[{table}] {key} must be a number in [{lo:g}, {hi:g}], got {value!r}")
    x = float(value)
    if not math.isfinite(x) or x < lo or x > hi:
        raise ConfigError(f"[{table}] {key} = {value!r} is outside its allowed range "
                          f"[{lo:g}, {hi:g}]")
    return x


def from_mapping(data: dict[str, Any], name: str = "custom", source: str = "") -> ReflexParams:
    """Validate a parsed mapping (as from TOML) into a ReflexParams.

    Missing reflex values default to Table I, missing options to their documented defaults.
    Unknown tables or names, wrong types, NaN and out-of-range values raise ConfigError.
    """
    where = f"{source}: " if source else ""
    unknown_tables = set(data) - {"reflex", "options", "meta"}
    if unknown_tables:
        raise ConfigError(f"{where}unknown table(s) {sorted(unknown_tables)}; "
                          "allowed: [reflex], [options], [meta]")
    reflex_in = data.get("reflex", {})
    options_in = data.get("options", {})
    if not isinstance(reflex_in, dict) or not isinstance(options_in, dict):
        raise ConfigError(f"{where}[reflex] and [options] must be tables")
    reflex: dict[str, float] = {}
    for key in reflex_in:
        if key not in REFLEX and key not in KNEE:
            raise ConfigError(f"{where}unknown reflex parameter '{key}'; known: "
                              f"{', '.join(REFLEX_NAMES + KNEE_NAMES)}")
    for key, spec in REFLEX.items():
        try:
            reflex[key] = _check_number("reflex", key, reflex_in.get(key, spec.value),
                                        spec.lo, spec.hi)
        except ConfigError as e:
            raise ConfigError(f"{where}{e}") from None
    knee: dict[str, float] = {}
    for key, spec in KNEE.items():
        try:
            knee[key] = _check_number("reflex", key, reflex_in.get(key, spec.value),
                                      spec.lo, spec.hi)
        except ConfigError as e:
            raise ConfigError(f"{where}{e}") from None
    options: dict[str, Any] = {}
    for key in options_in:
        if key not in OPTIONS:
            raise ConfigError(f"{where}unknown option '{key}'; known: {', '.join(OPTIONS)}")
    for key, ch in OPTIONS.items():
        val = options_in.get(key, ch.default)
        if key == "k_lean_sign":
            if isinstance(val, bool) or val not in (-1, 1):
                raise ConfigError(f"{where}[options] k_lean_sign must be -1 or 1, got {val!r}")
            options[key] = float(val)
        elif ch.numeric:
            lo, hi = ch.allowed
            try:
                options[key] = _check_number("options", key, val, lo, hi)
            except ConfigError as e:
                raise ConfigError(f"{where}{e}") from None
        else:
            if val not in ch.allowed or type(val) is not type(ch.default):
                allowed = ", ".join(_toml_value(a) for a in ch.allowed)
                raise ConfigError(f"{where}[options] {key} = {val!r} is not one of: {allowed}")
            options[key] = val
    meta = data.get("meta", {})
    return ReflexParams(reflex=reflex, options=options, name=name, source=source,
                        meta=dict(meta) if isinstance(meta, dict) else {}, knee=knee)


def parse_assignment(text: str) -> tuple[str, Any]:
    """``NAME=VALUE`` (the command line's ``--set``) as (name, value) for
    :meth:`ReflexParams.with_values`, which then checks type and range.

    VALUE is read as a TOML value (``1.5``, ``true``, ``"touchdown_order"``); a bare word that
    is not one is taken as a string, so ``trailing_leg_rule=touchdown_order`` works unquoted.
    """
    import tomllib

    name, sep, raw = text.partition("=")
    name, raw = name.strip(), raw.strip()
    if not sep or not name or not raw:
        raise ConfigError(f"--set {text!r}: expected NAME=VALUE, e.g. G_TA=2.0")
    if name not in REFLEX and name not in KNEE and name not in OPTIONS:
        raise ConfigError(f"--set {name}: unknown parameter; reflex: "
                          f"{', '.join(REFLEX_NAMES + KNEE_NAMES)}; options: {', '.join(OPTIONS)}")
    try:
        value: Any = tomllib.loads(f"v = {raw}")["v"]
    except tomllib.TOMLDecodeError:
        value = raw
    if isinstance(value, int) and not isinstance(value, bool):
        value = float(value)
    return name, value


def load(name_or_path: str | Path) -> ReflexParams:
    """Load a shipped set by name (``gh2010``, ``default``, ...) or a TOML file by path."""
    from geyer_env.tomlfiles import read

    data, path = read(name_or_path, params_dir(), "parameter set")
    p = from_mapping(data, name=path.stem, source=str(path))  # unknown tables first
    missing = tuple(t for t in ("reflex", "options") if t not in data)
    if len(missing) == 2:
        raise ConfigError(f"{path}: no [reflex] or [options] table, so nothing to apply; "
                          "allowed: a [reflex] table (gains not named keep Table I's values) "
                          "and/or an [options] table (options not named keep their defaults)")
    return dataclasses.replace(p, defaulted=missing)


def table1() -> ReflexParams:
    """GH10 Table I values with the default options (not read from a file)."""
    return from_mapping({}, name="gh2010")
