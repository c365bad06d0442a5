"""Reading a run, gait events and gait cycles: segmentation at heel strike, time normalisation.

Events come from the vertical ground reaction force of each foot (heel + ball columns), with the
rule of :func:`geyer_env.summary.heel_strikes` applied at the CSV's rate: a heel strike is an
onset of load above 1 N after at least 50 ms without load. Shorter losses of contact (the
contact flicker after heel strike) are filled in, so each foot's stance is one interval; its
toe-off is the last loss of contact before the next heel strike.

A gait cycle of a leg runs from one of its heel strikes to the next (0 % and 100 %). The first
``skip_strides`` cycles of each leg (default 3: the start transient, thesis 4.2.4) are dropped.
Each remaining cycle is resampled at 101 points (0, 1, ..., 100 %) by linear interpolation in
time between its two heel strikes.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from geyer_env.controllers.reflex import CONTACT_THRESHOLD_N, MIN_SWING_FOR_STEP_S
from geyer_env.errors import ConfigError
from geyer_env.summary import heel_strikes

N_POINTS = 101
PCT = np.linspace(0.0, 100.0, N_POINTS)
SKIP_STRIDES = 3
#: Columns an analysis needs besides the per-muscle ones.
REQUIRED = ("time", "obs_theta", "com_x_m",
            *(f"grf_{p}_{s}_{a}_N" for s in ("r", "l") for p in ("heel", "ball") for a in "xz"),
            *(f"obs_{k}_{j}_{s}" for k in ("phi", "dphi") for s in ("r", "l")
              for j in ("ankle", "knee", "hip")),
            *(f"tau_{k}_{j}_{s}_Nm" for k in ("muscle", "limit") for s in ("r", "l")
              for j in ("ankle", "knee", "hip")))


@dataclass
class Run:
    """A run directory read into memory: every column of ``timeseries.csv`` and the summary."""

    path: Path
    columns: list[str]
    data: np.ndarray
    summary: dict
    body_mass: float
    body_weight: float

    def has(self, name: str) -> bool:
        return name in self._index

    def column(self, name: str) -> np.ndarray:
        try:
            return self.data[:, self._index[name]]
        except KeyError:
            raise ConfigError(f"{self.path / 'timeseries.csv'} has no column {name!r}") from None

    def __post_init__(self) -> None:
        self._index = {c: i for i, c in enumerate(self.columns)}

    @property
    def time(self) -> np.ndarray:
        return self.column("time")

    @property
    def dt(self) -> float:
        t = self.time
        return float(np.median(np.diff(t))) if len(t) > 1 else 0.0

    @property
    def name(self) -> str:
        return self.path.resolve().name


def load_run(run_dir: str | Path, required: tuple[str, ...] = REQUIRED) -> Run:
    """Read ``RUN_DIR/timeseries.csv`` (and ``summary.json`` if present).

    Raises ConfigError naming what is missing: the folder, the time series, or its columns.
    """
    path = Path(run_dir)
    if not path.is_dir():
        raise ConfigError(f"run directory {path} does not exist")
    csv = path / "timeseries.csv"
    if not csv.is_file():
        raise ConfigError(f"{path} has no timeseries.csv (write one with geyer-gait simulate "
                          f"--out {path})")
    with csv.open() as f:
        header = f.readline().strip().split(",")
    try:
        data = np.loadtxt(csv, delimiter=",", skiprows=1, ndmin=2)
    except ValueError as e:
        raise ConfigError(f"{csv} is not a numeric CSV: {e}") from None
    if data.shape[0] < 2 or data.shape[1] != len(header):
        raise ConfigError(f"{csv} has {data.shape[0]} rows of {data.shape[1]} values for "
                          f"{len(header)} columns; need a recorded time series")
    missing = [c for c in required if c not in header]
    if missing:
        raise ConfigError(f"{csv} lacks the columns {', '.join(missing[:6])}"
                          + (f" (and {len(missing) - 6} more)" if len(missing) > 6 else ""))
    summary: dict = {}
    sj = path / "summary.json"
    if sj.is_file():
        try:
            summary = json.loads(sj.read_text())
        except json.JSONDecodeError as e:
            raise ConfigError(f"{sj} is not valid JSON: {e}") from None
    mass = summary.get("body_mass_kg")
    if mass is None:
        from geyer_env.model import load_biped

        biped = load_biped()
        mass, weight = biped.body_mass, biped.body_weight
    else:
        weight = float(mass) * 9.81
    return Run(path=path, columns=header, data=data, summary=summary, body_mass=float(mass),
               body_weight=float(weight))


def result_run(result, summary: dict, body_mass: float, path: str | Path = "<memory>") -> Run:
    """A recorded :class:`geyer_env.simulation.Result` as a :class:`Run`, without files: the
    same columns ``simulate`` writes to ``timeseries.csv``; ``summary`` as ``summarize`` gives
    it, ``body_mass`` [kg] (weight = mass x 9.81, as :func:`load_run` reads it)."""
    if result.records.shape[0] < 2:
        raise ConfigError(f"{path}: the run recorded {result.records.shape[0]} rows; need a "
                          "recorded time series (record=True)")
    return Run(path=Path(path), columns=list(result.columns), data=result.records,
               summary=summary, body_mass=float(body_mass), body_weight=float(body_mass) * 9.81)


# ---- events ------------------------------------------------------------------------------------

def fill_short_gaps(on: np.ndarray, min_gap: int) -> np.ndarray:
    """Contact with losses shorter than ``min_gap`` samples (between two contacts) filled in."""
    out = on.copy()
    offs = np.flatnonzero(on[:-1] & ~on[1:]) + 1   # first sample off
    ons = np.flatnonzero(~on[:-1] & on[1:]) + 1    # first sample on again
    for o in offs:
        nxt = ons[ons > o]
        if len(nxt) and nxt[0] - o < min_gap:
            out[o:nxt[0]] = True
    return out


@dataclass
class Events:
    """Gait events of both legs, as sample indices of the run (index 0 = right, 1 = left)."""

    strikes: list[np.ndarray]
    toe_offs: list[np.ndarray]
    stance: np.ndarray            # (n, 2) bool, cleaned contact
    time: np.ndarray = field(repr=False)


def detect_events(load_bw: np.ndarray, time: np.ndarray, body_weight: float,
                  min_swing_s: float = MIN_SWING_FOR_STEP_S) -> Events:
    """Heel strikes, toe-offs and stance of each foot from its vertical load [BW] per sample."""
    dt = float(np.median(np.diff(time)))
    strikes = heel_strikes(load_bw, dt, body_weight, min_swing_s)
    min_gap = int(round(min_swing_s / dt))
    stance = np.zeros(load_bw.shape, dtype=bool)
    toe_offs = []
    for leg in range(2):
        on = fill_short_gaps(load_bw[:, leg] * body_weight > CONTACT_THRESHOLD_N, min_gap)
        stance[:, leg] = on
        toe_offs.append(np.flatnonzero(on[:-1] & ~on[1:]) + 1)
    return Events(strikes=strikes, toe_offs=toe_offs, stance=stance, time=time)


def run_events(run: Run) -> Events:
    """:func:`detect_events` on a run's summed heel and ball vertical forces."""
    load = np.stack([(run.column(f"grf_heel_{s}_z_N") + run.column(f"grf_ball_{s}_z_N"))
                     / run.body_weight for s in ("r", "l")], axis=1)
    return detect_events(load, run.time, run.body_weight)


@dataclass
class Cycle:
    """One gait cycle of one leg: sample indices of its heel strikes and toe-off."""

    leg: int          # 0 right, 1 left
    start: int
    end: int
    toe_off: int
    t_start: float
    t_end: float
    t_toe_off: float

    @property
    def duration(self) -> float:
        return self.t_end - self.t_start

    @property
    def stance_pct(self) -> float:
        return 100.0 * (self.t_toe_off - self.t_start) / self.duration


def gait_cycles(events: Events, skip_strides: int = SKIP_STRIDES) -> list[list[Cycle]]:
    """Complete cycles of each leg after the first ``skip_strides`` (list: right, left)."""
    t = events.time
    out = []
    for leg in range(2):
        hs = events.strikes[leg]
        cycles = []
        for k in range(skip_strides, len(hs) - 1):
            a, b = int(hs[k]), int(hs[k + 1])
            offs = events.toe_offs[leg]
            inside = offs[(offs > a) & (offs < b)]
            if not len(inside):
                continue  # no swing: not a gait cycle
            to = int(inside[-1])
            cycles.append(Cycle(leg, a, b, to, float(t[a]), float(t[b]), float(t[to])))
        out.append(cycles)
    return out


def require_cycles(cycles: list[list[Cycle]], events: Events, skip_strides: int,
                   where: str = "run") -> None:
    """ConfigError unless each leg has at least one complete cycle after the skipped strides."""
    n = [len(c) for c in cycles]
    if min(n) < 1:
        hs = [len(s) for s in events.strikes]
        raise ConfigError(
            f"too few strides to analyse in {where}: {hs[0]} right and {hs[1]} left heel "
            f"strikes give {n[0]} right and {n[1]} left complete cycles after skipping "
            f"{skip_strides} strides; need at least {skip_strides + 2} heel strikes per leg "
            f"(a longer run or a smaller --skip-strides)")


def normalise(time: np.ndarray, y: np.ndarray, t0: float, t1: float,
              n: int = N_POINTS) -> np.ndarray:
    """``y`` resampled at ``n`` equally spaced instants from ``t0`` to ``t1`` (0-100 %)."""
    return np.interp(np.linspace(t0, t1, n), time, y)


def normalise_cycles(time: np.ndarray, y: np.ndarray, cycles: list[Cycle]) -> np.ndarray:
    """(n_cycles, 101) array of ``y`` over each cycle."""
    if not cycles:
        return np.zeros((0, N_POINTS))
    return np.stack([normalise(time, y, c.t_start, c.t_end) for c in cycles])
