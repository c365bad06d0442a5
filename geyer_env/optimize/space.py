"""Parameter space of an optimisation study: which reflex parameters, their ranges, linear or log.

A space file is TOML with one table per reflex parameter (names of GH10 Table I, see
:mod:`geyer_env.controllers.params`)::

    [space.G_SOL]
    low = 0.97
    high = 2.17
    log = false          # optional, default false; true samples log-uniformly (needs low > 0)

Parameters that are not listed keep the value of the starting set. A space may also name
numeric fields of the study's conditions (``--condition``), e.g. the device's peak torque::

    [space."exo.peak_torque_Nm"]
    low = 0.0
    high = 80.0

(``TABLE.FIELD``, ``TABLE[i].FIELD`` or ``NAME:TABLE.FIELD``, see
:meth:`geyer_env.conditions.ConditionSet.locate`); their starting value is the condition's.

A space may be written as changes to another: ``base`` names it (a shipped name or a file path,
relative to this file), ``drop`` lists base parameters not searched (they keep the starting
set's value), and the file's own ``[space.NAME]`` tables add ranges or replace the base's::

    base = "table1"
    drop = ["theta_ref"]
    [space.k_p]
    low = 0.5
    high = 22.0
The shipped ``controllers/spaces/table1.toml`` (name ``table1``, the default) holds Table I's
tolerance ranges with finite bounds for its infinite ones (the file says why).

Every range must satisfy low < high and lie inside the parameter's allowed range; a malformed
file, an unknown name or key, or a bad range raises :class:`~geyer_env.errors.ConfigError`
with one line naming the culprit. Widening a range between runs of one study is allowed (past
trials stay valid); changing ``log`` of a parameter that past trials used is not (Optuna
rejects it), and :func:`check_against_study` says so before anything is written.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from optuna.distributions import FloatDistribution

from geyer_env import paths
from geyer_env.controllers.params import TUNABLE, TUNABLE_NAMES, ReflexParams
from geyer_env.errors import ConfigError

KEYS = ("low", "high", "log")


@dataclass(frozen=True)
class Range:
    low: float
    high: float
    log: bool = False

    def distribution(self) -> FloatDistribution:
        return FloatDistribution(self.low, self.high, log=self.log)

    def contains(self, x: float) -> bool:
        return self.low <= x <= self.high


@dataclass(frozen=True)
class Space:
    """Ranges by parameter name, in Table I order; ``source`` is where they were read."""

    ranges: dict[str, Range]
    source: str = ""

    @property
    def names(self) -> list[str]:
        return list(self.ranges)

    def distributions(self) -> dict[str, FloatDistribution]:
        return {n: r.distribution() for n, r in self.ranges.items()}

    def to_attr(self) -> dict[str, list[Any]]:
        """JSON-friendly form stored in the study: name -> [low, high, log]."""
        return {n: [r.low, r.high, r.log] for n, r in self.ranges.items()}

    @classmethod
    def from_attr(cls, data: dict[str, list[Any]], source: str = "study") -> Space:
        return cls({n: Range(float(v[0]), float(v[1]), bool(v[2])) for n, v in data.items()},
                   source=source)

    def start_values(self, start: ReflexParams, conditions: Any = None) -> dict[str, float]:
        """The starting set's values of the space's parameters (the enqueued first trial);
        condition fields take the value declared by ``conditions``."""
        return {n: float(start.value(n)) if n in TUNABLE else float(conditions.value(n))
                for n in self.ranges}

    def check_start(self, start: ReflexParams, conditions: Any = None) -> None:
        """The starting set must lie inside the space (it is the first trial)."""
        values = self.start_values(start, conditions)
        for n, r in self.ranges.items():
            x = values[n]
            if not r.contains(x):
                raise ConfigError(
                    f"starting set '{start.name}': {n} = {x:g} lies outside the space range "
                    f"[{r.low:g}, {r.high:g}] ({self.source}); widen the range or pick another "
                    "--params (the starting set is the study's first trial)")


def spaces_dir() -> Path:
    """Folder of the shipped spaces (``controllers/spaces``)."""
    return paths.data_dir("controllers") / "spaces"


def shipped() -> list[str]:
    return sorted(p.stem for p in spaces_dir().glob("*.toml"))


def load(name_or_path: str | Path = "table1", conditions: Any = None) -> Space:
    """Read and validate a space by shipped name (``table1``) or file path; ``conditions``
    (a ConditionSet) resolves the condition fields a space may name."""
    from geyer_env.tomlfiles import read

    data, path = read(name_or_path, spaces_dir(), "space")
    return from_mapping(data, source=str(path), conditions=conditions, folder=path.parent)


#: how many ``base`` files a space may chain (a loop of bases is an error, not a hang)
MAX_BASES = 8


def _base(data: dict[str, Any], source: str, conditions: Any, folder: Path | None,
          depth: int) -> dict[str, Range]:
    """The ranges of the ``base`` space minus ``drop`` (empty without a base)."""
    base, drop = data.get("base"), data.get("drop", [])
    if not isinstance(drop, list) or not all(isinstance(d, str) for d in drop):
        raise ConfigError(f"{source}: drop must be a list of parameter names, got {drop!r}")
    if base is None:
        if drop:
            raise ConfigError(f"{source}: drop = {drop} needs a base space (base = \"table1\")")
        return {}
    if not isinstance(base, str) or not base:
        raise ConfigError(f"{source}: base must be a space name or file path, got {base!r}")
    if depth >= MAX_BASES:
        raise ConfigError(f"{source}: more than {MAX_BASES} nested base spaces (a loop?)")
    from geyer_env.tomlfiles import read

    rel = folder / base if folder is not None else None
    data_b, path = read(rel if rel is not None and rel.is_file() else base, spaces_dir(),
                        "space")
    ranges = dict(from_mapping(data_b, str(path), conditions, path.parent, depth + 1).ranges)
    unknown = [d for d in drop if d not in ranges]
    if unknown:
        raise ConfigError(f"{source}: drop names {unknown}, which base '{base}' does not search "
                          f"({', '.join(ranges)})")
    for d in drop:
        del ranges[d]
    return ranges


def _number(where: str, key: str, v: Any) -> float:
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
        raise ConfigError(f"{where}: {key} must be a finite number, got {v!r}")
    return float(v)


def from_mapping(data: dict[str, Any], source: str = "space", conditions: Any = None,
                 folder: Path | None = None, depth: int = 0) -> Space:
    """Validate a parsed space file (``{"space": {name: {low, high, log}}}``, optionally with
    ``base`` and ``drop``; ``folder``: where a relative ``base`` path is looked up)."""
    extra = set(data) - {"space", "base", "drop"}
    if extra:
        raise ConfigError(f"{source}: unknown table(s) or key(s) {sorted(extra)}; a space file "
                          "has [space.NAME] tables and optionally base and drop")
    inherited = _base(data, source, conditions, folder, depth)
    table = data.get("space", {})
    if not isinstance(table, dict) or not (table or inherited):
        raise ConfigError(f"{source}: no [space.NAME] tables (e.g. [space.G_SOL] low = 0.97, "
                          "high = 2.17)")
    ranges: dict[str, Range] = {}
    fields = {}
    for name in table:
        if name in TUNABLE:
            continue
        if "." not in name:
            raise ConfigError(f"{source}: unknown reflex parameter '{name}'; known: "
                              f"{', '.join(TUNABLE_NAMES)}, or a condition field such as "
                              "exo.peak_torque_Nm")
        if not conditions:
            raise ConfigError(f"{source}: [space.\"{name}\"] names a condition field, but no "
                              "--condition is given")
        try:
            fields[name] = conditions.spec(name)
        except ConfigError as e:
            raise ConfigError(f"{source}: {e}") from None
    order = [n for n in TUNABLE_NAMES if n in table] + list(fields)  # Table I, then conditions
    for name in order:
        where = f"{source}: [space.{name}]" if name in TUNABLE else f'{source}: [space."{name}"]'

        entry = table[name]
        if not isinstance(entry, dict):
            raise ConfigError(f"{where} must be a table with low, high (and log)")
        bad = set(entry) - set(KEYS)
        if bad:
            raise ConfigError(f"{where}: unknown key(s) {sorted(bad)}; allowed: low, high, log")
        for k in ("low", "high"):
            if k not in entry:
                raise ConfigError(f"{where}: missing '{k}'")
        low = _number(where, "low", entry["low"])
        high = _number(where, "high", entry["high"])
        log = entry.get("log", False)
        if not isinstance(log, bool):
            raise ConfigError(f"{where}: log must be true or false, got {log!r}")
        if low >= high:
            raise ConfigError(f"{where}: low = {low:g} must be below high = {high:g}")
        if name in TUNABLE:
            spec = TUNABLE[name]
            if low < spec.lo or high > spec.hi:
                raise ConfigError(f"{where}: range [{low:g}, {high:g}] lies outside {name}'s "
                                  f"allowed range [{spec.lo:g}, {spec.hi:g}] ({spec.unit})")
        else:
            f = fields[name]
            if (low <= f.lo if f.lo_open else low < f.lo) or high > f.hi:
                raise ConfigError(f"{where}: range [{low:g}, {high:g}] lies outside {name}'s "
                                  f"allowed range {f.range_text()}")
        if log and low <= 0:
            raise ConfigError(f"{where}: log = true needs low > 0, got {low:g}")
        ranges[name] = Range(low, high, log)
    merged = {**inherited, **ranges}
    order = [n for n in TUNABLE_NAMES if n in merged] + [n for n in merged if n not in TUNABLE]
    return Space({n: merged[n] for n in order}, source=source)


def check_against_study(space: Space, past: dict[str, FloatDistribution]) -> None:
    """Refuse a change that Optuna cannot store: the log flag of a parameter already sampled.

    ``past``: the distributions recorded by the study's trials (latest per name).
    """
    for name, r in space.ranges.items():
        d = past.get(name)
        if d is None:
            continue
        if not isinstance(d, FloatDistribution):
            raise ConfigError(f"{space.source}: {name} was sampled as {type(d).__name__} in this "
                              "study, not as a float range")
        if bool(d.log) != r.log:
            raise ConfigError(f"{space.source}: [space.{name}] log = {str(r.log).lower()} but "
                              f"this study sampled {name} with log = {str(d.log).lower()}; "
                              "start a new --study to change the scale")
