"""Samplers of the optimisation study: GBRT + EI (the thesis' method), CMA-ES, TPE, random.

``gbrt-ei`` wraps scikit-optimize's ``Optimizer(base_estimator="GBRT", acq_func="EI")`` (thesis
section 3.2.4) as a *stateless* Optuna sampler: at each ask it refits the surrogate from the
study's finished trials in the storage, so any number of worker processes, on any machines,
share one model through the storage alone. Trials still RUNNING elsewhere are told to the
surrogate with the worst value seen so far (a pessimistic constant liar), which steers the
expected improvement away from points other workers are already evaluating.

scikit-optimize 0.10.2 is unmaintained and breaks on current scikit-learn (>= 1.6: its GBRT
"has to be a regressor", because the class' estimator tags never say so) and numpy (>= 2.4:
``np.in1d`` is gone). :func:`apply_skopt_shim` carries the two-line fix; the tests check that
the sampler still proposes model-based points, so a breaking upgrade fails CI.
"""

from __future__ import annotations

import math
import time
import warnings
from collections.abc import Sequence
from typing import Any

import numpy as np
import optuna
from optuna.distributions import BaseDistribution, FloatDistribution
from optuna.samplers import BaseSampler, RandomSampler
from optuna.study import Study
from optuna.trial import FrozenTrial, TrialState

from geyer_env.errors import ConfigError

SAMPLERS = ("gbrt-ei", "cmaes", "tpe", "random")
#: System attribute set on trials whose point came from the GBRT surrogate.
GBRT_ATTR = "gbrt_ei"


def apply_skopt_shim() -> None:
    """Make scikit-optimize 0.10.2 work with numpy >= 2.4 and scikit-learn >= 1.6 (idempotent).

    * ``np.in1d`` (removed in numpy 2.4) is aliased to ``np.isin`` (identical on the 1-D arrays
      skopt passes) when missing.
    * skopt's ``GradientBoostingQuantileRegressor`` gets a ``__sklearn_tags__`` whose
      ``estimator_type`` is ``"regressor"``, which scikit-learn >= 1.6 checks instead of the
      ``_estimator_type`` attribute.
    """
    if not hasattr(np, "in1d"):
        np.in1d = np.isin  # type: ignore[attr-defined]
    from skopt.learning import gbrt

    cls = gbrt.GradientBoostingQuantileRegressor
    if getattr(cls, "_geyer_env_shim", False) or not hasattr(cls, "__sklearn_tags__"):
        return
    original = cls.__sklearn_tags__

    def __sklearn_tags__(self):  # noqa: N807 (scikit-learn's protocol name)
        tags = original(self)
        tags.estimator_type = "regressor"
        return tags

    cls.__sklearn_tags__ = __sklearn_tags__
    cls._geyer_env_shim = True


def _seed(*parts: int) -> int:
    return int(np.random.SeedSequence([int(p) & 0xFFFFFFFF for p in parts]).generate_state(1)[0])


class GbrtEiSampler(BaseSampler):
    """scikit-optimize GBRT surrogate + expected improvement as an Optuna sampler.

    ``space``: the float distributions of the current parameter space. ``fill``: values for
    parameters a past trial did not sample (the space grew); such trials use the starting set's
    values, which they ran with. Past points outside the current ranges (the space was narrowed)
    are left out of the fit. The first ``n_initial_points`` trials, and any parameter outside
    the space, are sampled at random (like skopt's own initial points). ``seed`` makes the
    proposals reproducible: trial number k always uses the candidate set of ``(seed, k)``.
    """

    def __init__(self, space: dict[str, FloatDistribution], *, seed: int | None = None,
                 n_initial_points: int = 10, n_candidates: int = 10000,
                 fill: dict[str, float] | None = None,
                 independent_seed: int | None = None) -> None:
        apply_skopt_shim()
        self._space = dict(space)
        self._seed = 0 if seed is None else int(seed)
        self._n_initial = int(n_initial_points)
        self._n_candidates = int(n_candidates)
        self._fill = dict(fill or {})
        self._random = RandomSampler(seed=independent_seed if independent_seed is not None
                                     else seed)

    def reseed_rng(self) -> None:
        self._random.reseed_rng()

    def infer_relative_search_space(self, study: Study,
                                    trial: FrozenTrial) -> dict[str, BaseDistribution]:
        return {n: d for n, d in self._space.items() if not d.single()}

    def _point(self, t: FrozenTrial, space: dict[str, FloatDistribution]) -> list[float] | None:
        x = []
        for name, d in space.items():
            v = t.params.get(name, self._fill.get(name))
            if v is None or not (d.low <= v <= d.high):
                return None
            x.append(float(v))
        return x

    def sample_relative(self, study: Study, trial: FrozenTrial,
                        search_space: dict[str, BaseDistribution]) -> dict[str, Any]:
        space = {n: d for n, d in search_space.items() if isinstance(d, FloatDistribution)}
        if not space:
            return {}
        trials = study.get_trials(deepcopy=False, states=(TrialState.COMPLETE,
                                                          TrialState.RUNNING))
        X: list[list[float]] = []
        y: list[float] = []
        pending: list[list[float]] = []
        sign = 1.0 if study.direction == optuna.study.StudyDirection.MINIMIZE else -1.0
        for t in trials:
            if t.number == trial.number:
                continue
            x = self._point(t, space)
            if x is None:
                continue
            if t.state == TrialState.COMPLETE:
                if t.value is not None and math.isfinite(t.value):
                    X.append(x)
                    y.append(sign * float(t.value))
            else:
                pending.append(x)
        if len(X) < self._n_initial:
            return {}
        return self._propose(space, X, y, pending, trial, study)

    def _propose(self, space: dict[str, FloatDistribution], X: list[list[float]],
                 y: list[float], pending: list[list[float]], trial: FrozenTrial,
                 study: Study) -> dict[str, Any]:
        from skopt import Optimizer
        from skopt.space import Real

        dims = [Real(d.low, d.high, prior="log-uniform" if d.log else "uniform", name=n)
                for n, d in space.items()]
        opt = Optimizer(dims, base_estimator="GBRT", acq_func="EI", n_initial_points=0,
                        acq_optimizer="sampling",
                        acq_optimizer_kwargs={"n_points": self._n_candidates},
                        random_state=_seed(self._seed, trial.number))
        lie = max(y)  # the worst value so far (skopt minimises)
        t0 = time.perf_counter()
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            opt.tell(X + pending, y + [lie] * len(pending))
            x = opt.ask()
        study._storage.set_trial_system_attr(
            trial._trial_id, GBRT_ATTR, {"n_fit": len(X), "n_pending": len(pending),
                                         "seconds": round(time.perf_counter() - t0, 4)})
        return {n: float(min(max(v, d.low), d.high)) for (n, d), v in zip(space.items(), x,
                                                                           strict=True)}

    def sample_independent(self, study: Study, trial: FrozenTrial, param_name: str,
                           param_distribution: BaseDistribution) -> Any:
        return self._random.sample_independent(study, trial, param_name, param_distribution)

    def after_trial(self, study: Study, trial: FrozenTrial, state: TrialState,
                    values: Sequence[float] | None) -> None:
        self._random.after_trial(study, trial, state, values)


class FixedSpaceSampler(BaseSampler):
    """Optuna sampler ``base`` with the relative search space fixed to the study's current space.

    Optuna's samplers infer the joint search space as the *intersection* of the distributions of
    all past trials, so once a range is widened (thesis section 3.2.5) the widened parameter
    drops out of it for good and CMA-ES and multivariate TPE degrade to independent sampling.
    Fixing the space to the ranges in use keeps them joint; the past trials still count.
    """

    def __init__(self, base: BaseSampler, space: dict[str, FloatDistribution]) -> None:
        self.base = base
        self._space = {n: d for n, d in space.items() if not d.single()}

    def __str__(self) -> str:
        return f"{type(self.base).__name__}(fixed space)"

    def reseed_rng(self) -> None:
        self.base.reseed_rng()

    def infer_relative_search_space(self, study: Study,
                                    trial: FrozenTrial) -> dict[str, BaseDistribution]:
        return dict(self._space)

    def sample_relative(self, study: Study, trial: FrozenTrial,
                        search_space: dict[str, BaseDistribution]) -> dict[str, Any]:
        return self.base.sample_relative(study, trial, search_space)

    def sample_independent(self, study: Study, trial: FrozenTrial, param_name: str,
                           param_distribution: BaseDistribution) -> Any:
        return self.base.sample_independent(study, trial, param_name, param_distribution)

    def before_trial(self, study: Study, trial: FrozenTrial) -> None:
        self.base.before_trial(study, trial)

    def after_trial(self, study: Study, trial: FrozenTrial, state: TrialState,
                    values: Sequence[float] | None) -> None:
        self.base.after_trial(study, trial, state, values)


def check_available(name: str) -> None:
    """Fail early, with one line, when a sampler is unknown or its package is missing.

    Only looks the packages up (importing scikit-optimize costs ~1.5 s; the workers do it).
    """
    import importlib.util

    if name not in SAMPLERS:
        raise ConfigError(f"unknown sampler '{name}'; choose one of {', '.join(SAMPLERS)}")
    needs = {"cmaes": ("cmaes",), "gbrt-ei": ("skopt", "sklearn")}.get(name, ())
    for module in needs:
        if importlib.util.find_spec(module) is None:
            package = {"skopt": "scikit-optimize==0.10.2", "sklearn": "scikit-learn"}.get(
                module, module)
            raise ConfigError(f"sampler {name} needs the package {package} (pip install "
                              f"'{package}')")


def space_key(space: dict[str, FloatDistribution]) -> str:
    """A short fingerprint of a space (names, ranges, scales)."""
    import hashlib

    text = repr(sorted((n, d.low, d.high, d.log) for n, d in space.items()))
    return hashlib.sha256(text.encode()).hexdigest()[:8]


def make_sampler(name: str, *, seed: int, worker_seed: int, space: dict[str, FloatDistribution],
                 start: dict[str, float], x0: dict[str, float] | None = None,
                 sigma0: float | None = None, popsize: int | None = None) -> BaseSampler:
    """The sampler ``name`` for one worker.

    ``seed`` is the study's seed; ``worker_seed`` differs between workers and between runs of
    one study, so that workers never draw the same random sequence. ``start``: the starting
    set's values; ``x0``: where CMA-ES centres its first generation (default ``start``; the
    command passes the best trial so far). CMA-ES keeps its state per space: after a range
    changes it starts a new search distribution at ``x0`` (its state cannot be carried into
    other bounds or dimensions). ``sigma0``: CMA-ES' initial step size as a fraction of each
    parameter's range (Optuna scales every range to [0, 1]; its default is 1/6). ``popsize``:
    CMA-ES' trials per generation (default 4 + floor(3 ln n) for n parameters).
    """
    check_available(name)
    if name == "tpe":
        return FixedSpaceSampler(optuna.samplers.TPESampler(
            seed=worker_seed, constant_liar=True, multivariate=True), space)
    if name == "cmaes":
        centre = {n: float(min(max((x0 or start).get(n, start.get(n, (d.low + d.high) / 2)),
                                   d.low), d.high)) for n, d in space.items()}
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", FutureWarning)  # x0: deprecated, kept until 6.0
            cma = optuna.samplers.CmaEsSampler(x0=centre, sigma0=sigma0, seed=worker_seed,
                                               popsize=popsize,
                                               warn_independent_sampling=False)
        cma._attr_prefix = f"cma:{space_key(space)}:"  # one CMA-ES state per space
        return FixedSpaceSampler(cma, space)
    if name == "random":
        return RandomSampler(seed=worker_seed)
    return GbrtEiSampler(space, seed=seed, fill=start, independent_seed=worker_seed)
