"""Speed of ``geyer-gait optimize``: trial wall time, sampler overhead, projected study time.

1. Trial throughput: a real study through the command's own machinery (SQLite storage in a
   temporary folder, worker processes, heartbeats), ``--trials`` trials of ``--duration`` s.
   The space is a sliver around Table I (+-0.1 % on G_SOL) so that every trial walks the whole
   episode, as the trials of a converging study do; random trials that fall early are cheaper.
   Measured from the trials' own start/complete times, so process start-up is excluded.
2. Sampler overhead: ``sample_relative`` (GBRT + EI refit and acquisition over 10 000
   candidates, 22 parameters of the Table I space) on a synthetic SQLite study with N completed
   random trials, N = 200 and 1000 by default; the study's get_trials is included.
3. Projection of a 1000-trial study on the given number of workers: per trial
   (trial wall + mean sampler overhead over the study) / workers.

    python experiments/optimize_speed.py [--trials 40] [--duration 10] [--workers 2]
                                         [--at 200 1000] [--json out.json]
"""

from __future__ import annotations

import argparse
import json
import statistics
import tempfile
import time
import warnings
from pathlib import Path

import numpy as np
import optuna
from optuna.trial import TrialState

from geyer_env.optimize import samplers as sm
from geyer_env.optimize import space as spc
from geyer_env.optimize import study as st


def trial_throughput(n: int, duration: float, workers: int) -> dict:
    with tempfile.TemporaryDirectory() as tmp:
        space = Path(tmp) / "sliver.toml"
        space.write_text("[space.G_SOL]\nlow = 1.1988\nhigh = 1.2012\n")
        url = f"sqlite:///{tmp}/speed.db"
        t0 = time.perf_counter()
        st.optimize(st.Config(study="speed", storage=url, sampler="random", trials=n,
                              workers=workers, target_speed=1.3, duration=duration,
                              space=str(space), quiet=True))
        command_s = time.perf_counter() - t0
        study = optuna.load_study(study_name="speed", storage=url)
        done = [t for t in study.trials if t.state == TrialState.COMPLETE]
        walked = sum(not t.user_attrs["fell"] for t in done)
        # skip each worker's first trial (imports and numba cache load happen inside it)
        by_worker: dict[str, list] = {}
        for t in sorted(done, key=lambda t: t.datetime_start):
            by_worker.setdefault(t.user_attrs["worker"], []).append(t)
        steady = [t for ts in by_worker.values() for t in ts[1:]]
        durations = [(t.datetime_complete - t.datetime_start).total_seconds() for t in steady]
        first = min(t.datetime_start for t in steady)
        last = max(t.datetime_complete for t in steady)
        span = (last - first).total_seconds()
    return {"trials": n, "duration_s": duration, "workers": workers, "walked_full": walked,
            "trial_wall_s_median": statistics.median(durations),
            "throughput_s_per_trial": span / len(steady), "command_wall_s": command_s}


def sampler_overhead(n_trials: int, repeats: int = 3) -> dict:
    space = spc.load("table1")
    dists = space.distributions()
    rng = np.random.default_rng(0)
    with tempfile.TemporaryDirectory() as tmp:
        url = f"sqlite:///{tmp}/synthetic.db"
        storage = optuna.storages.RDBStorage(url)  # no heartbeat: asked by hand below
        study = optuna.create_study(study_name="syn", storage=storage, direction="maximize")
        for _ in range(n_trials):
            params = {n: float(rng.uniform(d.low, d.high)) for n, d in dists.items()}
            study.add_trial(optuna.trial.create_trial(params=params, distributions=dists,
                                                      value=float(rng.uniform(20, 97))))
        sampler = sm.GbrtEiSampler(dists, seed=0)
        times = []
        for _ in range(repeats):
            trial = study.ask()
            frozen = study._storage.get_trial(trial._trial_id)
            t0 = time.perf_counter()
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                x = sampler.sample_relative(study, frozen, sampler.infer_relative_search_space(
                    study, frozen))
            times.append(time.perf_counter() - t0)
            assert len(x) == len(dists)
            study.tell(trial, state=TrialState.FAIL)
        t0 = time.perf_counter()
        study.get_trials(deepcopy=False)
        get_trials_s = time.perf_counter() - t0
    return {"completed_trials": n_trials, "sample_relative_s": statistics.median(times),
            "get_trials_s": get_trials_s}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--trials", type=int, default=40)
    ap.add_argument("--duration", type=float, default=10.0)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--at", type=int, nargs="+", default=[200, 1000])
    ap.add_argument("--json", default=None)
    a = ap.parse_args()
    optuna.logging.set_verbosity(optuna.logging.WARNING)
    sm.apply_skopt_shim()
    out = {"throughput": trial_throughput(a.trials, a.duration, a.workers),
           "gbrt_ei": [sampler_overhead(n) for n in a.at]}
    tp = out["throughput"]
    print(f"trial of {a.duration:g} s (walks it all): {tp['trial_wall_s_median']:.3f} s wall "
          f"each; {a.workers} workers: one trial every {tp['throughput_s_per_trial']:.3f} s")
    for g in out["gbrt_ei"]:
        print(f"gbrt-ei sample_relative at {g['completed_trials']} trials: "
              f"{g['sample_relative_s']:.3f} s (get_trials {g['get_trials_s']:.3f} s)")
    # overhead grows about linearly with the trials: mean over a 1000-trial study
    pts = sorted((g["completed_trials"], g["sample_relative_s"]) for g in out["gbrt_ei"])
    if len(pts) >= 2:
        (n0, s0), (n1, s1) = pts[0], pts[-1]
        slope = (s1 - s0) / (n1 - n0)
        mean_overhead = max(0.0, s0 + slope * (500 - n0))
    else:
        mean_overhead = pts[0][1]
    per_trial = (tp["trial_wall_s_median"] + mean_overhead) / a.workers
    out["projection_1000"] = {"mean_sampler_overhead_s": mean_overhead,
                              "gbrt_ei_s": 1000 * per_trial,
                              "random_or_tpe_s": 1000 * tp["throughput_s_per_trial"]}
    print(f"projected 1000 trials on {a.workers} workers: gbrt-ei {1000 * per_trial / 60:.1f} "
          f"min (mean sampler overhead {mean_overhead:.3f} s/trial); without a costly sampler "
          f"{1000 * tp['throughput_s_per_trial'] / 60:.1f} min")
    if a.json:
        Path(a.json).write_text(json.dumps(out, indent=2) + "\n")


if __name__ == "__main__":
    main()
