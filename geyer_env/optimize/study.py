"""``geyer-gait optimize``: a resumable, multi-process Optuna study over the reflex parameters.

Each trial takes the starting set (``--params``), replaces the parameters of the space by the
sampler's values, walks one episode with :class:`geyer_env.simulation.Simulation` and returns
its episode return (the fitness, maximised): the same number the Gymnasium env gives when
driven by ``reflex_policy()`` with the same parameters, target speed and duration.

Storage
    Any Optuna RDB URL; by default the SQLite file ``runs/studies/<study>.db``. The storage runs
    with heartbeats (``--heartbeat`` seconds, grace period 3 x that) and
    ``RetryHeartbeatStaleTrialCallback``: a trial whose worker stopped beating is failed and its
    parameters are queued again.
Workers
    ``--workers K`` starts K processes (``spawn``), each loading the study and asking for one
    trial at a time. A lock shared by the workers of one command makes "count the trials, then
    create one" atomic, so the study never overshoots ``--trials`` (workers of other commands on
    the same storage, e.g. on other machines, can overshoot by at most their number - 1).
    The parent process shows the progress bar, and when a worker dies (e.g. SIGKILL) fails its
    running trial at once, queues its parameters again and starts a replacement worker.
Counting
    ``--trials N`` is the total: the command runs until the study holds N trials that are
    COMPLETE or FAIL, not counting a failed trial whose parameters were queued again (its retry
    takes its place), and until no trial is RUNNING. Running the command again with a larger N
    continues the study.
"""

from __future__ import annotations

import dataclasses
import datetime as _dt
import math
import os
import re
import socket
import statistics
import sys
import time
import warnings
from collections.abc import Callable
from pathlib import Path
from typing import Any

import optuna
from optuna.storages import RDBStorage, RetryHeartbeatStaleTrialCallback
from optuna.trial import FrozenTrial, TrialState

from geyer_env import conditions as cn
from geyer_env import cutoffs as co
from geyer_env.controllers import params as pr
from geyer_env.errors import ConfigError
from geyer_env.fitness import GAIT_MEASURE_FIELDS, Task, target_speed_for
from geyer_env.optimize import samplers as sm
from geyer_env.optimize import space as spc

STUDIES_DIR = Path("runs") / "studies"
MAX_RETRY = 3
_NAME = re.compile(r"^[A-Za-z0-9][A-Za-z0-9_.-]{0,127}$")
FINISHED = (TrialState.COMPLETE, TrialState.FAIL)


class OptimizeError(RuntimeError):
    """The study could not be run to its end (a worker failed); the message is one line."""


@dataclasses.dataclass(frozen=True)
class Config:
    study: str
    sampler: str
    trials: int
    target_speed: float | None  # None: not given (required unless the objective self-selects)
    duration: float = 10.0
    storage: str | None = None
    workers: int = 1
    params: str = "default"
    space: str = "table1"
    seed: int = 0
    export: str | None = None
    heartbeat: int = 5
    quiet: bool = False
    cutoffs: bool = True
    effort: str | None = None  # None: the objective's (geyer_env.fitness)
    conditions: tuple[str, ...] = ()
    w_limit: float | None = None     # fitness gait measures (geyer_env.fitness)
    w_grf: float | None = None
    grf_max: float | None = None
    w_head: float | None = None
    head_height: float | None = None
    objective: str = "thesis"
    w_ankle_limit: float | None = None
    w_activation: float | None = None
    sigma0: float | None = None          # CMA-ES initial step, a fraction of each range
    popsize: int | None = None           # CMA-ES trials per generation; None: Optuna's default
    converge_window: int | None = None   # stop rule (see converged): off when None
    converge_tol: float = 0.01
    converge_settle: float | None = None  # the rule's settle check; None: SETTLE_PER_TOL x tol


# --------------------------------------------------------------------------- storage


class RetryStaleTrial(RetryHeartbeatStaleTrialCallback):
    """Optuna's retry of a stale trial, without the dead run's worker and fail reason."""

    def __call__(self, study: optuna.Study, trial: FrozenTrial) -> None:
        import copy

        t = copy.deepcopy(trial)
        t.user_attrs = {k: v for k, v in t.user_attrs.items()
                        if k not in ("worker", "fail_reason", "sampler")}
        super().__call__(study, t)


def _retry_callback() -> RetryStaleTrial:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", optuna.exceptions.ExperimentalWarning)
        return RetryStaleTrial(max_retry=MAX_RETRY)


def check_study_name(name: str) -> None:
    if not _NAME.match(name):
        raise ConfigError(f"study name {name!r} must be 1-128 letters, digits, '_', '-' or '.', "
                          "starting with a letter or digit")


def default_db_path(study: str) -> Path:
    return STUDIES_DIR / f"{study}.db"


def storage_url(study: str, storage: str | None) -> str:
    """The storage URL: ``--storage`` as given, or the study's default SQLite file."""
    if storage:
        return storage
    return f"sqlite:///{default_db_path(study).resolve()}"


def sqlite_file(url: str) -> Path | None:
    """The database file of a ``sqlite:///FILE`` URL; None for other URLs."""
    if not url.startswith("sqlite:"):
        return None
    try:
        from sqlalchemy.engine import make_url

        db = make_url(url).database
    except Exception as e:  # noqa: BLE001 (any malformed URL is bad input)
        raise ConfigError(f"malformed storage URL {url!r}: {e}") from None
    if not db or db == ":memory:" or db.startswith("file::memory:"):
        raise ConfigError(f"storage {url!r} is an in-memory SQLite database, which worker "
                          "processes cannot share; give a file, e.g. sqlite:///runs/x.db")
    return Path(db)


def _redact(url: str) -> str:
    try:
        from sqlalchemy.engine import make_url

        return make_url(url).render_as_string(hide_password=True)
    except Exception:  # noqa: BLE001
        return url


#: pip package of each SQLAlchemy database driver, for the error when one is missing.
DRIVER_PACKAGES = {"psycopg": "psycopg[binary]", "psycopg2": "psycopg2-binary",
                   "pg8000": "pg8000", "asyncpg": "asyncpg", "mysqldb": "mysqlclient",
                   "pymysql": "PyMySQL", "mysqlconnector": "mysql-connector-python",
                   "oracledb": "oracledb", "pyodbc": "pyodbc"}


def check_driver(url: str) -> None:
    """Refuse a storage URL whose database driver is not installed, naming the package."""
    try:
        from sqlalchemy.engine import make_url

        dialect = make_url(url).get_dialect()
    except Exception as e:  # noqa: BLE001 (malformed URL or unknown database)
        raise ConfigError(f"storage {_redact(url)}: {type(e).__name__}: {e}; allowed: "
                          "sqlite:///FILE, postgresql+psycopg2://..., or another SQLAlchemy "
                          "URL") from None
    try:
        dialect.import_dbapi()
    except ImportError as e:
        driver = dialect.driver
        package = DRIVER_PACKAGES.get(driver, driver)
        hint = (" (psycopg2 is what `pip install \".[test]\"` brings: use "
                "postgresql+psycopg2://...)" if driver == "psycopg" else "")
        raise ConfigError(f"storage {_redact(url)}: its database driver {driver!r} is not "
                          f"installed ({e}); install it with `pip install {package}`"
                          f"{hint}") from None


def open_storage(url: str, heartbeat: int = 5) -> RDBStorage:
    """An RDB storage with heartbeats and retries of stale trials; one-line error if it fails."""
    check_driver(url)
    kwargs: dict[str, Any] = {"pool_pre_ping": True}
    if url.startswith("sqlite:"):
        kwargs = {"connect_args": {"timeout": 60}}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", optuna.exceptions.ExperimentalWarning)
        try:
            storage = RDBStorage(
                url, engine_kwargs=kwargs, heartbeat_interval=int(heartbeat),
                grace_period=3 * int(heartbeat),
                heartbeat_stale_trial_callback=_retry_callback())
        except Exception as e:  # noqa: BLE001 (driver errors have no common base class)
            reason = str(e).strip().splitlines()[0] if str(e).strip() else type(e).__name__
            raise ConfigError(f"cannot open storage {_redact(url)}: {type(e).__name__}: "
                              f"{reason}") from None
    if url.startswith("sqlite:"):
        _sqlite_wal(storage)
    return storage


def _sqlite_wal(storage: RDBStorage) -> None:
    """SQLite in WAL mode with normal syncing: a trial's ~30 small commits cost half as much,
    and readers (the progress bar, other workers) do not block the writer. Local disks only."""
    import sqlalchemy

    def on_connect(dbapi_connection: Any, _record: Any) -> None:
        cur = dbapi_connection.cursor()
        cur.execute("PRAGMA journal_mode=WAL")
        cur.execute("PRAGMA synchronous=NORMAL")
        cur.close()

    sqlalchemy.event.listen(storage.engine, "connect", on_connect)
    storage.engine.dispose()  # connections opened while creating the tables lack the pragmas


def load_existing(study: str, storage: str | None, heartbeat: int = 5) -> optuna.Study:
    """Load a study for reading (report, export) without creating anything."""
    check_study_name(study)
    url = storage_url(study, storage)
    f = sqlite_file(url)
    if f is not None and not f.is_file():
        raise ConfigError(f"no study '{study}': {f} does not exist")
    st = open_storage(url, heartbeat)
    try:
        return optuna.load_study(study_name=study, storage=st)
    except KeyError:
        raise ConfigError(f"no study '{study}' in {_redact(url)}") from None


# --------------------------------------------------------------------------- counting


def retried_numbers(trials: list[FrozenTrial]) -> set[int]:
    """Numbers of failed trials whose parameters were queued again (their retry replaces them)."""
    out: set[int] = set()
    for t in trials:
        out.update(t.system_attrs.get("retry_history", []))
    return out


def counts(study: optuna.Study) -> dict[str, Any]:
    """Trials toward ``--trials`` (``counted``), by state, and the best value so far."""
    trials = study.get_trials(deepcopy=False)
    retried = retried_numbers(trials)
    c = {"counted": 0, "running": 0, "complete": 0, "fail": 0, "waiting": 0, "best": None,
         "best_number": None}
    for t in trials:
        if t.state == TrialState.RUNNING:
            c["running"] += 1
        elif t.state == TrialState.WAITING:
            c["waiting"] += 1
        elif t.state == TrialState.COMPLETE:
            c["complete"] += 1
            if t.value is not None and (c["best"] is None or t.value > c["best"]):
                c["best"], c["best_number"] = t.value, t.number
        elif t.state == TrialState.FAIL:
            c["fail"] += 1
        if t.state in (TrialState.COMPLETE, TrialState.FAIL, TrialState.RUNNING) \
                and t.number not in retried:
            c["counted"] += 1
    return c


#: the stop rule's settle check, when not given: the window's median within this many times
#: --converge-tol of the best
SETTLE_PER_TOL = 10.0


def converged(trials: list[FrozenTrial], window: int, tol: float,
              settle: float | None = None) -> dict[str, Any] | None:
    """The stop rule of ``--converge-window``: converged once the best fitness rose by less
    than ``tol`` fitness points over the last ``window`` complete trials (in trial-number
    order), i.e. best(all) - best(all but the last ``window``) < ``tol``, **and** the median
    fitness of those ``window`` trials lies within ``settle`` points of the best (default
    ``SETTLE_PER_TOL`` x ``tol``): the search's population has reached its best, so a best
    sampled early by luck, while most trials still fall, does not stop it (SCONE's optimiser
    measures its progress on the generations' median for the same reason). None until then
    (and while there are no more than ``window`` complete trials)."""
    settle = SETTLE_PER_TOL * tol if settle is None else settle
    values = [t.value for t in sorted(trials, key=lambda t: t.number)
              if t.state == TrialState.COMPLETE and t.value is not None]
    if len(values) <= window:
        return None
    best, before = max(values), max(values[:-window])
    median = float(statistics.median(values[-window:]))
    if best - before >= tol or best - median > settle:
        return None
    return {"complete_trials": len(values), "best": best, "gain_over_window": best - before,
            "window": window, "tol": tol, "median_over_window": median, "settle": settle}


def fail_and_retry(study: optuna.Study, trial: FrozenTrial, reason: str) -> None:
    """Fail a RUNNING trial whose worker is gone and queue its parameters again."""
    st = study._storage
    try:
        st.set_trial_user_attr(trial._trial_id, "fail_reason", reason)
        if not st.set_trial_state_values(trial._trial_id, state=TrialState.FAIL):
            return
    except optuna.exceptions.UpdateFinishedTrialError:
        return  # someone else finished it first
    _retry_callback()(study, st.get_trial(trial._trial_id))


def sweep_orphans(study: optuna.Study, grace: float, dead_workers: set[str] = frozenset()) \
        -> int:
    """Fail (and queue again) trials whose worker is gone; returns how many.

    A RUNNING trial is orphaned when its worker is one of ``dead_workers`` (known dead), when
    its heartbeat is older than the grace period (Optuna's check), or when it never got as far as
    recording its worker and started more than ``grace`` seconds ago.
    """
    n = 0
    now = _dt.datetime.now()
    for t in study.get_trials(deepcopy=False, states=(TrialState.RUNNING,)):
        worker = t.user_attrs.get("worker")
        if worker in dead_workers:
            fail_and_retry(study, t, f"worker process {worker} died during the trial")
            n += 1
        elif worker is None and t.datetime_start is not None \
                and (now - t.datetime_start).total_seconds() > grace:
            fail_and_retry(study, t, "worker lost before the trial started")
            n += 1
    before = counts(study)["fail"]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", optuna.exceptions.ExperimentalWarning)
        optuna.storages.fail_stale_trials(study)
    return n + counts(study)["fail"] - before


# --------------------------------------------------------------------------- the trial


def package_versions() -> dict[str, str]:
    """Versions stored with a study: the simulation's and the optimiser's packages."""
    from geyer_env.summary import package_versions as base

    return base(extra=("optuna", "scikit-optimize", "scikit-learn", "cmaes", "sqlalchemy"))


def worker_token() -> str:
    return f"{socket.gethostname()}:{os.getpid()}"


class _Gate:
    """The workers' shared lock around 'count the trials, create one'; never held for long."""

    def __init__(self, lock: Any, timeout: float = 30.0) -> None:
        self.lock, self.timeout, self.held = lock, timeout, False

    def acquire(self) -> None:
        # a worker killed while holding it must not stall the others: go on after the timeout
        self.held = self.lock.acquire(timeout=self.timeout) if self.lock is not None else False

    def release(self) -> None:
        if self.held:
            self.held = False
            self.lock.release()


def evaluate(params: pr.ReflexParams, task: Task, cutoffs: co.Cutoffs = co.OFF,
             best_trace: list[float] | None = None, conditions: Any = None,
             seed: int = 0) -> Any:
    """One episode of the walker; the trial's value is its ``episode_return``.

    With ``cutoffs`` the episode stops early when a rule of thesis 3.2.2 fires (the value is
    then the return so far); ``best_trace`` is the best trial's return at each second.
    ``conditions`` apply to the model, their random numbers seeded by ``seed``.
    """
    from geyer_env.simulation import Simulation

    return Simulation(params, task=task, cutoffs=cutoffs, conditions=conditions,
                      seed=seed).run(task.duration, best_trace=best_trace)


def best_trace(study: optuna.Study) -> list[float] | None:
    """Return-per-second trace of the study's best complete trial (None before any)."""
    try:
        best = study.best_trial
    except ValueError:
        return None
    trace = best.user_attrs.get("return_trace")
    return [float(x) for x in trace] if trace else None


def split_values(values: dict[str, float]) -> tuple[dict[str, float], dict[str, float]]:
    """A trial's values as (reflex parameters, condition fields)."""
    reflex = {n: v for n, v in values.items() if n in pr.TUNABLE}
    return reflex, {n: v for n, v in values.items() if n not in pr.TUNABLE}


def _first_beat(trial: optuna.Trial) -> None:
    """Record the trial's heartbeat now, before its worker. Optuna's heartbeat thread writes the
    first beat asynchronously, and a RUNNING trial with no beat is never stale to Optuna: a
    command killed in between left a trial that its next run waited for for ever."""
    storage = trial.study._storage
    if getattr(storage, "get_heartbeat_interval", lambda: None)():
        storage.record_heartbeat(trial._trial_id)


def make_objective(space: spc.Space, start: pr.ReflexParams, task: Task, sampler_name: str,
                   gate: _Gate | None = None, cutoffs: co.Cutoffs = co.OFF,
                   conditions: cn.ConditionSet | None = None, condition_seed: int = 0):
    token = worker_token()
    conditions = conditions or cn.ConditionSet()

    def objective(trial: optuna.Trial) -> float:
        _first_beat(trial)  # a trial that names its worker always goes stale once it is dead
        trial.set_user_attr("worker", token)
        if gate is not None:
            gate.release()  # the trial exists in the storage: other workers may count it now
        values = {n: trial.suggest_float(n, r.low, r.high, log=r.log)
                  for n, r in space.ranges.items()}
        trial.set_user_attr("sampler", sampler_name)
        try:
            reference = best_trace(trial.study) if cutoffs.enabled else None
            reflex, fields = split_values(values)
            res = evaluate(start.with_values(**reflex), task, cutoffs, reference,
                           conditions.with_values(fields), condition_seed)
            if not math.isfinite(res.episode_return):
                raise FloatingPointError(f"episode return is {res.episode_return}")
        except Exception as e:
            trial.set_user_attr("fail_reason", f"{type(e).__name__}: {e}"[:500])
            raise
        trial.set_user_attr("fell", bool(res.fell))
        trial.set_user_attr("fall_reason", res.fall_reason)
        trial.set_user_attr("time_alive_s", float(res.time_alive))
        # which rule ended the trial and when ("" / full duration when none did)
        trial.set_user_attr("stop_reason", res.fall_reason)
        trial.set_user_attr("stop_time_s", float(res.time_alive))
        trial.set_user_attr("cut_off", bool(res.cut_off))
        trial.set_user_attr("return_trace", [round(x, 9) for x in res.return_trace])
        # the fitness' terms (fitness.TERMS), fitness points summed over the episode
        trial.set_user_attr("terms", {k: round(v, 9) for k, v in res.terms.items()})
        if res.self_selected:  # what the cost per distance came from (fitness.TERMS' effort)
            trial.set_user_attr("self_selected", {k: round(v, 9) if isinstance(v, float) else v
                                                  for k, v in res.self_selected.items()})
        return float(res.episode_return)

    return objective


def run_trials(study: optuna.Study, objective_factory, n_target: int, lock: Any = None,
               converge: tuple[int, float, float | None] | None = None,
               alive: Callable[[], bool] | None = None) -> None:
    """Run trials one at a time until the study counts ``n_target`` (see :func:`counts`) or,
    with ``converge`` = (window, tol, settle), until the stop rule :func:`converged` holds, or
    ``alive()`` (when given) turns false."""
    gate = _Gate(lock)
    objective = objective_factory(gate)
    while alive is None or alive():
        gate.acquire()
        try:
            if counts(study)["counted"] >= n_target:
                return
            if converge is not None and converged(study.get_trials(deepcopy=False),
                                                  *converge):
                return
            study.optimize(objective, n_trials=1, catch=(Exception,))
        finally:
            gate.release()


@dataclasses.dataclass(frozen=True)
class WorkerSpec:
    url: str
    study: str
    heartbeat: int
    sampler: str
    seed: int
    worker_seed: int
    n_target: int
    space: dict[str, list[Any]]
    space_source: str
    start: dict[str, Any]
    start_name: str
    task: dict[str, Any]
    x0: dict[str, float]
    sigma0: float | None = None
    popsize: int | None = None
    converge: tuple[int, float, float | None] | None = None
    cutoffs: dict[str, Any] = dataclasses.field(default_factory=lambda: co.OFF.to_dict())
    conditions: list[dict[str, Any]] = dataclasses.field(default_factory=list)
    condition_seed: int = 0


def _die_with_parent() -> Callable[[], bool]:
    """Make this worker process end when the ``optimize`` process that started it ends, however
    it ends (a SIGKILL included): on Linux the kernel sends the worker SIGTERM when its parent
    dies (``prctl(PR_SET_PDEATHSIG)``); everywhere, the returned check (is the parent still
    ours?) stops the trial loop between trials. A worker killed mid-trial leaves that trial
    RUNNING; its stale heartbeat fails it and queues it again on the next run, as for any kill.
    Without this a killed parent left its workers running trials on their own."""
    import signal

    parent = os.getppid()
    if sys.platform.startswith("linux"):
        import ctypes

        try:
            libc = ctypes.CDLL(None, use_errno=True)
            libc.prctl(1, int(signal.SIGTERM), 0, 0, 0)  # 1 = PR_SET_PDEATHSIG
        except (OSError, AttributeError):
            pass  # no prctl: the check below still stops the loop between trials
    if os.getppid() != parent:  # the parent died before the signal was armed
        raise SystemExit(1)
    return lambda: os.getppid() == parent


def worker_main(spec: WorkerSpec, lock: Any) -> None:
    """Entry point of a worker process (Ctrl-C is the parent's: it stops the workers)."""
    import signal

    parent_alive = _die_with_parent()
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    optuna.logging.set_verbosity(optuna.logging.ERROR)
    warnings.simplefilter("ignore", optuna.exceptions.ExperimentalWarning)
    try:
        storage = open_storage(spec.url, spec.heartbeat)
        space = spc.Space.from_attr(spec.space, source=spec.space_source)
        start = pr.from_mapping(spec.start, name=spec.start_name)
        task = Task(**spec.task)
        conds = cn.from_records(spec.conditions)
        sampler = sm.make_sampler(spec.sampler, seed=spec.seed, worker_seed=spec.worker_seed,
                                  space=space.distributions(),
                                  start=space.start_values(start, conds), x0=spec.x0,
                                  sigma0=spec.sigma0, popsize=spec.popsize)
        study = optuna.load_study(study_name=spec.study, storage=storage, sampler=sampler)
        cut = co.Cutoffs(**spec.cutoffs)
        run_trials(study, lambda gate: make_objective(space, start, task, spec.sampler, gate,
                                                      cut, conds, spec.condition_seed),
                   spec.n_target, lock, spec.converge, alive=parent_alive)
    except Exception as e:  # noqa: BLE001 (report one line, exit non-zero)
        print(f"geyer-gait optimize: worker {os.getpid()}: error: {type(e).__name__}: {e}",
              file=sys.stderr)
        sys.exit(1)


# --------------------------------------------------------------------------- the command


def _cutoffs(cfg: Config) -> co.Cutoffs:
    """The early cut-off rules of a study: the thesis' rules, or none (``--no-cutoffs``)."""
    return co.Cutoffs() if cfg.cutoffs else co.OFF


def _task(cfg: Config) -> Task:
    """The study's Task; ``--target-speed`` is required by a target-speed objective and
    refused by a self-selected one (fitness.target_speed_for)."""
    if cfg.target_speed is not None and not (0.0 < cfg.target_speed <= 5.0):
        raise ConfigError(f"--target-speed {cfg.target_speed:g} m/s is outside (0, 5]")
    target = target_speed_for(cfg.objective, cfg.target_speed)
    if not (0.0 < cfg.duration <= 3600.0):
        raise ConfigError(f"--duration {cfg.duration:g} s is outside (0, 3600]")
    return Task(target_speed=target, duration=cfg.duration, effort=cfg.effort,
                w_limit=cfg.w_limit, w_grf=cfg.w_grf, grf_max=cfg.grf_max, w_head=cfg.w_head,
                head_height=cfg.head_height, objective=cfg.objective,
                w_ankle_limit=cfg.w_ankle_limit, w_activation=cfg.w_activation)


def _converge(cfg: Config) -> tuple[int, float, float | None] | None:
    return None if cfg.converge_window is None else (cfg.converge_window, cfg.converge_tol,
                                                     cfg.converge_settle)


#: CMA-ES' initial step ``sigma0`` allowed, as a fraction of each parameter's range
SIGMA0_RANGE = (1e-4, 0.5)


#: CMA-ES' population (trials per generation) allowed
POPSIZE_RANGE = (2, 10000)


def check_sigma0(sigma0: float, flag: str = "--sigma0") -> None:
    """Raise ConfigError (naming ``flag`` and the range) unless ``sigma0`` is a finite number
    within SIGMA0_RANGE."""
    lo, hi = SIGMA0_RANGE
    if not (math.isfinite(sigma0) and lo <= sigma0 <= hi):
        raise ConfigError(f"{flag} {sigma0:g} is outside [{lo:g}, {hi:g}] (a fraction of each "
                          "parameter's range)")


def _cma_popsize(study: optuna.Study, cfg: Config, space: spc.Space) -> int | None:
    """The population CMA-ES runs with in this study and space (None: Optuna's default).

    Optuna stores CMA-ES' state with the trials and keeps its population on a resume whatever
    the sampler is given, so the population is fixed once a generation of this space has been
    drawn: a resume takes it from the study (user attribute ``cma_popsize``, per space), and a
    different ``--popsize`` is refused rather than silently ignored. For a state that predates
    the attribute, the population is the latest CMA-ES run's in the same space source, as its
    run record holds it (``popsize``; a run recorded before the flag existed ran Optuna's
    default)."""
    if cfg.sampler != "cmaes":
        return cfg.popsize
    key = sm.space_key(space.distributions())
    stored = dict(study.user_attrs.get("cma_popsize", {}))
    gen = f"cma:{key}:generation"
    if not any(gen in t.system_attrs for t in study.get_trials(deepcopy=False)):
        study.set_user_attr("cma_popsize", {**stored, key: cfg.popsize})
        return cfg.popsize
    if key in stored:
        was = stored[key]
    else:
        runs = [r for r in study.user_attrs.get("runs", [])
                if r.get("sampler") == "cmaes" and r.get("space") == space.source]
        was = runs[-1].get("popsize") if runs else None
    if cfg.popsize is not None and cfg.popsize != was:
        runs = f"{was} trials per generation" if was else "Optuna's default population"
        raise ConfigError(f"--popsize {cfg.popsize}: study '{cfg.study}' already runs CMA-ES "
                          f"with {runs} in this space, which its stored state keeps; resume "
                          "without --popsize, or start a new study from its best (--params)")
    return was


def _check_config(cfg: Config) -> None:
    check_study_name(cfg.study)
    sm.check_available(cfg.sampler)
    if cfg.trials < 1:
        raise ConfigError(f"--trials must be >= 1, got {cfg.trials}")
    if not (1 <= cfg.workers <= 64):
        raise ConfigError(f"--workers must be in 1..64, got {cfg.workers}")
    if not (1 <= cfg.heartbeat <= 3600):
        raise ConfigError(f"--heartbeat must be in 1..3600 s, got {cfg.heartbeat}")
    if cfg.sigma0 is not None:
        if cfg.sampler != "cmaes":
            raise ConfigError(f"--sigma0 applies to --sampler cmaes only, not {cfg.sampler}")
        check_sigma0(cfg.sigma0)
    if cfg.popsize is not None:
        if cfg.sampler != "cmaes":
            raise ConfigError(f"--popsize applies to --sampler cmaes only, not {cfg.sampler}")
        lo, hi = POPSIZE_RANGE
        if not lo <= cfg.popsize <= hi:
            raise ConfigError(f"--popsize {cfg.popsize} is outside {lo}..{hi} trials per "
                              "generation")
    if cfg.converge_window is not None and not (1 <= cfg.converge_window <= 10**7):
        raise ConfigError(f"--converge-window must be in 1..10000000 trials, got "
                          f"{cfg.converge_window}")
    if not (math.isfinite(cfg.converge_tol) and 0.0 < cfg.converge_tol <= 100.0):
        raise ConfigError(f"--converge-tol {cfg.converge_tol:g} is outside (0, 100] fitness "
                          "points")
    if cfg.converge_settle is not None and not (
            math.isfinite(cfg.converge_settle) and 0.0 < cfg.converge_settle <= 100.0):
        raise ConfigError(f"--converge-settle {cfg.converge_settle:g} is outside (0, 100] "
                          "fitness points")


def _comparable(records: list[dict[str, Any]]) -> list[tuple[str, Any]]:
    """Conditions as a study compares them: names and resolved fields (not where they were
    read from), through JSON like the stored attribute."""
    import json

    return [(r["name"], json.loads(json.dumps(r["fields"]))) for r in records]


def _check_resume(study: optuna.Study, start: pr.ReflexParams, task: Task,
                  space: spc.Space, cutoffs: co.Cutoffs | None = None,
                  conditions: cn.ConditionSet | None = None) -> None:
    """A study keeps its task, cut-offs, conditions and starting set; its space may change,
    but not a log flag."""
    from geyer_env import MODEL_VERSION

    a = study.user_attrs
    if conditions is not None and \
            _comparable(a.get("conditions", [])) != _comparable(conditions.records()):
        was = ", ".join(r["name"] for r in a.get("conditions", [])) or "none"
        now = ", ".join(conditions.names) or "none"
        raise ConfigError(f"study '{study.study_name}' was created with conditions [{was}]; "
                          f"got [{now}] (or the same names with other fields): its trial values "
                          "would not be comparable")
    if cutoffs is not None and a.get("cutoffs", co.OFF.to_dict()) != cutoffs.to_dict():
        was = "on" if a.get("cutoffs", {}).get("enabled") else "off"
        raise ConfigError(f"study '{study.study_name}' was run with early cut-offs {was}; "
                          "resume it with the same setting (--no-cutoffs turns them off)")
    mode = a.get("speed_mode", "target")  # a study from before the speed modes had a target
    if mode != task.speed_mode:
        raise ConfigError(f"study '{study.study_name}' was created with speed_mode {mode!r}; "
                          f"got {task.speed_mode!r} (--objective {task.objective}; its trial "
                          "values would not be comparable)")
    if task.self_selected and float(a.get("v_min_m_s", task.v_min)) != float(task.v_min):
        raise ConfigError(f"study '{study.study_name}' was created with v_min "
                          f"{float(a['v_min_m_s']):g} m/s; got {task.v_min:g} (its trial values "
                          "would not be comparable)")
    was_per = a.get("activation_per", "time")  # a study from before the field: per time
    if was_per != task.activation_per or (
            task.activation_per == "distance" and float(a.get("v_ref_m_s")) != task.v_ref):
        raise ConfigError(f"study '{study.study_name}' was created with activation_per "
                          f"{was_per!r} (v_ref {a.get('v_ref_m_s')}); got "
                          f"{task.activation_per!r} (v_ref {task.v_ref:g}; its trial values "
                          "would not be comparable)")
    checked = [("duration_s", task.duration, "--duration")]
    if not task.self_selected:  # a self-selected study has no target speed
        checked.insert(0, ("target_speed_m_s", task.target_speed, "--target-speed"))
    for key, now, flag in checked:
        if key in a and float(a[key]) != float(now):
            raise ConfigError(f"study '{study.study_name}' was created with {flag} {a[key]:g}; "
                              f"got {now:g} (its trial values would not be comparable)")
    if a.get("objective", "thesis") != task.objective:
        raise ConfigError(f"study '{study.study_name}' was created with --objective "
                          f"{a.get('objective', 'thesis')}; got {task.objective} (its trial "
                          "values would not be comparable)")
    if a.get("effort", "force") != task.effort:
        raise ConfigError(f"study '{study.study_name}' was created with --effort "
                          f"{a.get('effort', 'force')}; got {task.effort} (its trial values "
                          "would not be comparable)")
    default = Task()  # a study from before the gait measures had them off
    for key, field, flag in GAIT_MEASURE_FIELDS:
        was, now = float(a.get(key, getattr(default, field))), float(getattr(task, field))
        if was != now:
            raise ConfigError(f"study '{study.study_name}' was created with {flag} {was:g}; "
                              f"got {now:g} (its trial values would not be comparable)")
    # options and reflex gains (e.g. the swing-knee gains) the study predates took their
    # defaults (as a partial parameter file does): compare the stored set filled with them
    if "start_reflex" in a:
        stored = stored_start(a)
        if stored.to_dict()["reflex"] != start.to_dict()["reflex"] or \
                stored.options != start.options:
            raise ConfigError(f"study '{study.study_name}' started from the set "
                              f"'{a.get('params')}'; --params {start.name} differs from it")
    if a.get("model_version", MODEL_VERSION) != MODEL_VERSION:
        raise ConfigError(f"study '{study.study_name}' was run with model "
                          f"{a['model_version']}; this is {MODEL_VERSION}")
    past: dict[str, Any] = {}
    for t in study.get_trials(deepcopy=False):
        past.update(t.distributions)
    spc.check_against_study(space, past)


def stored_start(attrs: dict[str, Any]) -> pr.ReflexParams:
    """The set a study started from, as its user attributes (or its archive's header) store
    it: reflex gains and options the study predates take their defaults, as a partial
    parameter file does."""
    return pr.from_mapping({"reflex": attrs["start_reflex"],
                            "options": attrs.get("start_options") or {}})


def _create(study_name: str, storage: RDBStorage, cfg: Config, start: pr.ReflexParams,
            task: Task, space: spc.Space, conditions: cn.ConditionSet) -> optuna.Study:
    from geyer_env import MODEL_VERSION

    study = optuna.create_study(study_name=study_name, storage=storage, direction="maximize")
    attrs = {
        # speed_mode, v_min_m_s, target_speed_m_s (None when self-selected)
        **task.speed_record(), "duration_s": task.duration,
        "objective": task.objective,
        "w_speed": task.w_speed, "w_effort": task.w_effort, "effort": task.effort,
        **task.gait_measure_record(),
        "params": start.name, "params_source": start.source,
        "start_reflex": start.to_dict()["reflex"], "start_options": start.options,
        "seed": cfg.seed, "model_version": MODEL_VERSION, "versions": package_versions(),
        "cutoffs": _cutoffs(cfg).to_dict(),
        # every trial walks with these conditions, their random numbers from this seed
        "conditions": conditions.records(), "condition_seed": cfg.seed,
        "created": _dt.datetime.now().isoformat(timespec="seconds"),
        "space_history": [],
    }
    for k, v in attrs.items():
        study.set_user_attr(k, v)
    return study


def _record_run(study: optuna.Study, cfg: Config, space: spc.Space, n_before: int) -> None:
    a = study.user_attrs
    if a.get("space") != space.to_attr():
        hist = list(a.get("space_history", []))
        hist.append({"from_trial": n_before, "source": space.source, "space": space.to_attr()})
        study.set_user_attr("space_history", hist)
        study.set_user_attr("space", space.to_attr())
        study.set_user_attr("space_source", space.source)
    runs = list(a.get("runs", []))
    runs.append({"sampler": cfg.sampler, "seed": cfg.seed, "workers": cfg.workers,
                 "trials": cfg.trials, "space": space.source, "sigma0": cfg.sigma0,
                 "popsize": cfg.popsize,
                 "started": _dt.datetime.now().isoformat(timespec="seconds"),
                 "versions": package_versions()})
    study.set_user_attr("runs", runs)


class _Bar:
    def __init__(self, total: int, initial: int, name: str, quiet: bool) -> None:
        self.bar = None
        if not quiet:
            from tqdm import tqdm

            self.bar = tqdm(total=total, initial=min(initial, total), unit="trial",
                            desc=f"study {name}", file=sys.stderr, dynamic_ncols=True)

    def update(self, c: dict[str, Any]) -> None:
        if self.bar is None:
            return
        self.bar.n = min(c["counted"] - c["running"], self.bar.total)
        best = "-" if c["best"] is None else f"{c['best']:.3f}"
        self.bar.set_postfix_str(f"best {best}, running {c['running']}, failed {c['fail']}",
                                 refresh=False)
        self.bar.refresh()

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()


def _run_round(cfg: Config, url: str, study: optuna.Study, space: spc.Space,
               start: pr.ReflexParams, task: Task, round_no: int, bar: _Bar,
               conditions: cn.ConditionSet) -> list[str]:
    """Start the workers and supervise them until they all exit; returns their errors."""
    import multiprocessing as mp

    ctx = mp.get_context("spawn")
    lock = ctx.Lock()
    n_before = len(study.get_trials(deepcopy=False))
    base = dict(url=url, study=cfg.study, heartbeat=cfg.heartbeat, sampler=cfg.sampler,
                seed=cfg.seed, n_target=cfg.trials, space=space.to_attr(),
                space_source=space.source, start={"reflex": start.to_dict()["reflex"],
                                                  "options": start.options},
                start_name=start.name,
                task=dataclasses.asdict(task),
                sigma0=cfg.sigma0, popsize=cfg.popsize, converge=_converge(cfg),
                cutoffs=_cutoffs(cfg).to_dict(), conditions=conditions.records(),
                condition_seed=int(study.user_attrs.get("condition_seed", cfg.seed)))
    c = counts(study)
    x0 = space.start_values(start, conditions)
    if c["best_number"] is not None:  # CMA-ES starts from the best trial so far
        x0.update({n: v for n, v in study.trials[c["best_number"]].params.items() if n in x0})
    base["x0"] = x0
    host = socket.gethostname()
    spawned = 0

    def spawn() -> Any:
        nonlocal spawned
        spec = WorkerSpec(worker_seed=sm._seed(cfg.seed, n_before, round_no, spawned), **base)
        spawned += 1
        p = ctx.Process(target=worker_main, args=(spec, lock), daemon=False)
        p.start()
        return p

    procs = [spawn() for _ in range(cfg.workers)]
    errors: list[str] = []
    max_spawn = 3 * cfg.workers
    try:
        while procs:
            time.sleep(0.25)
            for p in list(procs):
                if p.is_alive():
                    continue
                p.join()
                procs.remove(p)
                if p.exitcode == 0:
                    continue
                sweep_orphans(study, 3 * cfg.heartbeat, {f"{host}:{p.pid}"})
                if p.exitcode < 0 and spawned < max_spawn:
                    procs.append(spawn())  # killed by a signal: replace it
                else:
                    errors.append(f"worker {p.pid} exited with status {p.exitcode}")
            bar.update(counts(study))
    except BaseException:
        for p in procs:
            p.terminate()
        for p in procs:
            p.join()
        sweep_orphans(study, 3 * cfg.heartbeat, {f"{host}:{p.pid}" for p in procs})
        raise
    return errors


def _exit_on_sigterm() -> Callable[[], None]:
    """While a study runs, SIGTERM (``kill``, a batch system's stop) exits like Ctrl-C: the
    workers are terminated and their trials swept (exit status 143). Returns the restorer of
    the previous handler. Only the main thread may set handlers: elsewhere nothing changes."""
    import signal
    import threading

    if threading.current_thread() is not threading.main_thread():
        return lambda: None

    def stop(signum: int, _frame: Any) -> None:
        raise SystemExit(128 + signum)

    previous = signal.signal(signal.SIGTERM, stop)
    return lambda: signal.signal(signal.SIGTERM, previous)


def optimize(cfg: Config) -> dict[str, Any]:
    """Run (or continue) the study to ``cfg.trials`` trials; returns a summary dict."""
    optuna.logging.set_verbosity(optuna.logging.WARNING)
    _check_config(cfg)
    task = _task(cfg)
    start = pr.load(cfg.params)
    if start.defaulted and not cfg.quiet:
        print(f"note: {start.defaulted_note()}", file=sys.stderr)
    conditions = cn.resolve(list(cfg.conditions))
    space = spc.load(cfg.space, conditions)
    if cfg.export:
        export_path = Path(cfg.export)
        if export_path.is_dir():
            raise ConfigError(f"--export {cfg.export} is a folder; give a .toml file path")
    url = storage_url(cfg.study, cfg.storage)
    db = sqlite_file(url)
    if db is not None and not db.is_file():
        space.check_start(start, conditions)  # a new study: its first trial is the start
        if cfg.storage is None:
            db.parent.mkdir(parents=True, exist_ok=True)
        elif not db.parent.is_dir():
            raise ConfigError(f"cannot open storage {url}: folder {db.parent} does not exist")
    storage = open_storage(url, cfg.heartbeat)
    try:
        study = optuna.load_study(study_name=cfg.study, storage=storage)
        _check_resume(study, start, task, space, _cutoffs(cfg), conditions)
    except KeyError:
        space.check_start(start, conditions)
        study = _create(cfg.study, storage, cfg, start, task, space, conditions)
    n_before = len(study.get_trials(deepcopy=False))
    cfg = dataclasses.replace(cfg, popsize=_cma_popsize(study, cfg, space))
    _record_run(study, cfg, space, n_before)
    if not study.user_attrs.get("start_enqueued"):
        study.enqueue_trial(space.start_values(start, conditions),
                            user_attrs={"role": "start"})
        study.set_user_attr("start_enqueued", True)

    grace = 3 * cfg.heartbeat
    if isinstance(study.user_attrs.get("converged"), dict) and not (
            _converge(cfg) and converged(study.get_trials(deepcopy=False), *_converge(cfg))):
        study.set_user_attr("converged", None)  # resumed past an earlier stop: running again
    c = counts(study)
    bar = _Bar(cfg.trials, c["counted"] - c["running"], cfg.study, cfg.quiet)
    rounds = 0
    restore = _exit_on_sigterm()
    try:
        while True:
            sweep_orphans(study, grace)
            c = counts(study)
            bar.update(c)
            stop = _converge(cfg) and converged(study.get_trials(deepcopy=False),
                                                *_converge(cfg))
            if stop and c["running"] == 0:
                study.set_user_attr("converged", stop)
                break
            if c["counted"] < cfg.trials and not stop:
                before = c["complete"] + c["fail"]
                errors = _run_round(cfg, url, study, space, start, task, rounds, bar,
                                    conditions)
                rounds += 1
                c = counts(study)
                if errors and c["complete"] + c["fail"] == before:
                    raise OptimizeError("; ".join(errors) + " (see the messages above)")
                if rounds > 10 + cfg.trials:
                    raise OptimizeError("the study makes no progress")
                continue
            if c["running"] == 0:
                break
            time.sleep(min(1.0, cfg.heartbeat))  # trials of a killed run: wait till stale
    finally:
        restore()
        bar.close()
    c = counts(study)
    out = {"study": cfg.study, "storage": _redact(url), **c,
           "converged": study.user_attrs.get("converged") if _converge(cfg) else None}
    if cfg.export:
        out["export"] = str(export_best(study, cfg.export, start))
        extra = export_best_conditions(study, cfg.export)
        if extra:
            out["export_conditions"] = [str(p) for p in extra]
    return out


# --------------------------------------------------------------------------- export


def best_params(study: optuna.Study, start: pr.ReflexParams | None = None,
                budget: int | None = None, walk_s: float | None = None, max_walks: int = 50
                ) -> tuple[pr.ReflexParams, FrozenTrial, list[tuple[int, float]]]:
    """The best trial's full parameter set (starting set + the trial's sampled values), the
    trial, and the better trials passed over by the walk check: [(trial number, time alive
    [s])], best first.

    ``budget``: look only at the study's first ``budget`` trials (trial numbers below it,
    whatever their state), so that studies run for different lengths are compared at the same
    number of evaluations. ``walk_s``: the best of those whose set walks ``walk_s`` seconds
    without falling (trials walked best first, at most ``max_walks``), the trials' own
    evaluation lengthened: the study's conditions (with the trial's condition values) and seed,
    no early cut-offs. No trial that walks: ConfigError."""
    trials = study.get_trials(deepcopy=False)
    if budget is not None:
        if isinstance(budget, bool) or not isinstance(budget, int) or not \
                1 <= budget <= len(trials):
            raise ConfigError(f"budget {budget!r} is outside [1, {len(trials)}] (the trials of "
                              f"study '{study.study_name}')")
        trials = [t for t in trials if t.number < budget]
    done = [t for t in trials if t.state == TrialState.COMPLETE and t.value is not None]
    if not done:
        raise ConfigError(f"study '{study.study_name}' has no completed trial to export")
    ranked = sorted(done, key=lambda t: (-t.value, t.number))
    if walk_s is None:
        return trial_params(study, ranked[0], start), ranked[0], []
    if not (math.isfinite(walk_s) and walk_s > 0):
        raise ConfigError(f"walk check = {walk_s!r} s is outside its allowed range (0, inf)")
    from geyer_env.simulation import Simulation

    a = study.user_attrs
    conds = cn.from_records(a.get("conditions", []))
    fell: list[tuple[int, float]] = []
    for t in ranked[:max_walks]:
        params = trial_params(study, t, start)
        res = Simulation(params, conditions=conds.with_values(split_values(t.params)[1]),
                         seed=int(a.get("condition_seed", a.get("seed")) or 0)).run(walk_s)
        if not res.fell:
            return params, t, fell
        fell.append((t.number, float(res.time_alive)))
    raise ConfigError(f"walk check: none of the best {len(fell)} trials of study "
                      f"'{study.study_name}' walks {walk_s:g} s without falling")


def trial_params(study: optuna.Study, trial: FrozenTrial,
                 start: pr.ReflexParams | None = None) -> pr.ReflexParams:
    """A trial's full parameter set: the study's starting set (or ``start``) with the trial's
    sampled reflex values."""
    if start is None:
        a = study.user_attrs
        start = pr.from_mapping({"reflex": a["start_reflex"], "options": a["start_options"]},
                                name=a.get("params", "start"))
    return start.with_values(**split_values(trial.params)[0])


def export_best(study: optuna.Study, path: str | Path, start: pr.ReflexParams | None = None,
                budget: int | None = None, walk_s: float | None = None,
                preamble: str = "") -> Path:
    """Write the best trial's parameters as a TOML file that ``simulate --params`` reads
    (``budget``: the best of the first ``budget`` trials; ``walk_s``: the best that walks that
    long without falling; see :func:`best_params`). ``preamble``: lines written as comments
    before the generated header (what the set is for, how to walk it; a leading ``#`` on a
    line is kept as one)."""
    params, best, fell = best_params(study, start, budget, walk_s)
    a = study.user_attrs
    gm = {**Task().gait_measure_record(), **{k: a[k] for k, _, _ in GAIT_MEASURE_FIELDS if k in a}}
    path = Path(path)
    within = (f" (best of its first {budget} trials; the study has {len(study.trials)})"
              if budget is not None else "")
    if walk_s is not None:
        within += (f" (the best that walks {walk_s:g} s without falling"
                   + ("; passed over: " + ", ".join(f"trial {n} fell at {t:.1f} s"
                                                    for n, t in fell) if fell else "") + ")")
    header = (f"Best trial of study '{study.study_name}'{within} (geyer-gait optimize): trial "
              f"{best.number}, fitness {best.value:.6f}\n"
              f"{_speed_text(a)}, duration {a.get('duration_s')} s,"
              f" starting set '{a.get('params')}', sampler {best.user_attrs.get('sampler', '?')}"
              f", model {a.get('model_version')}\n"
              f"fitness: objective {a.get('objective', 'thesis')}, effort "
              f"{a.get('effort', 'force')}, gait measures w_limit "
              f"{gm['w_limit']:g} w_ankle_limit {gm['w_ankle_limit']:g} w_grf {gm['w_grf']:g}\n"
              f"grf_max {gm['grf_max_bw']:g} BW w_head {gm['w_head']:g} head_height "
              f"{gm['head_height_m']:g} m w_activation {gm['w_activation']:g}"
              + (f" per distance (v_ref {a.get('v_ref_m_s')} m/s)"
                 if a.get("activation_per") == "distance" else "") + "; "
              "conditions ["
              + ", ".join(r["name"] for r in a.get("conditions", [])) + f"], seed {a.get('seed')}\n"
              + state_text(study))
    lines = [re.sub(r"^#\s?", "", line) for line in preamble.strip("\n").splitlines()]
    if lines:
        header = "\n".join(lines) + "\n" + header
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(params.to_toml(header))
    pr.load(path)  # it must read back
    return path


def state_text(study: optuna.Study) -> str:
    """Where the study stood: its trials by state and the stop rule's verdict (the
    ``converged`` record ``optimize --converge-window`` leaves when the rule stopped it)."""
    trials = study.get_trials(deepcopy=False)
    n = {s: sum(t.state == s for t in trials) for s in (TrialState.COMPLETE, TrialState.FAIL)}
    c = study.user_attrs.get("converged")
    rule = (f"stopped by the rule: best up by {c['gain_over_window']:.4f} < {c['tol']:g} over "
            f"its last {c['window']} complete trials" if isinstance(c, dict) and "window" in c
            else "not stopped by the rule")
    if isinstance(c, dict) and "median_over_window" in c:
        rule += (f", their median {c['best'] - c['median_over_window']:.4f} below the best "
                 f"(settle {c['settle']:g})")
    return (f"study state: {len(trials)} trials ({n[TrialState.COMPLETE]} complete, "
            f"{n[TrialState.FAIL]} failed), {rule}")


def _speed_text(attrs: dict[str, Any]) -> str:
    """The study's speed as its export header and report title name it."""
    if attrs.get("speed_mode") == "self_selected":
        return f"self-selected speed (v_min {attrs.get('v_min_m_s')} m/s)"
    return f"target speed {attrs.get('target_speed_m_s')} m/s"


def best_conditions(study: optuna.Study) -> tuple[cn.ConditionSet, FrozenTrial | None]:
    """The study's conditions with the best trial's values of any condition fields it
    sampled (the conditions as stored when the study has no complete trial)."""
    conds = cn.from_records(study.user_attrs.get("conditions", []))
    done = [t for t in study.get_trials(deepcopy=False, states=(TrialState.COMPLETE,))
            if t.value is not None]
    if not done:
        return conds, None
    best = max(done, key=lambda t: (t.value, -t.number))
    return conds.with_values(split_values(best.params)[1]), best


def export_best_conditions(study: optuna.Study, path: str | Path) -> list[Path]:
    """Beside the exported parameter file FILE.toml, write FILE-<condition>.toml for each
    condition whose fields the study optimised, with the best trial's values."""
    conds, best = best_conditions(study)
    if best is None or not split_values(best.params)[1]:
        return []
    stored = {r["name"]: r for r in study.user_attrs.get("conditions", [])}
    path = Path(path)
    out = []
    for c in conds.conditions:
        if _comparable([c.record()]) == _comparable([stored[c.name]]):
            continue  # not optimised
        p = path.with_name(f"{path.stem}-{c.name}.toml")
        p.write_text(f"# condition '{c.name}' with the best values of study "
                     f"'{study.study_name}' (trial {best.number}, fitness {best.value:.6f})\n"
                     + c.to_toml())
        cn.load(p)  # it must read back
        out.append(p)
    return out
