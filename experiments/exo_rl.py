"""Train an ankle-exoskeleton controller in the env's "exo" mode on the aged walker (CMA-ES).

Question: starting from nothing, can an optimiser driving the env's "exo" action find an ankle
assistance that lowers the aged walker's metabolic cost of transport, and how does it compare
with the declared exo-ankle profile? Answer: experiments/exo_rl.md (measured numbers there).

The policy is the device's torque per leg as a function of that leg's gait phase (the device's
own heel-strike clock, ``info["gait_phase_pct"]``): a sum of six non-negative Gaussian bumps
over the stride (centres 10, 25, ..., 85 %, width 8 %), clipped to [0, 1] and scaled by the
device's declared peak (30 N m), the same for both legs. CMA-ES (the ``cmaes`` package) tunes
the six weights from zero (no assistance) to minimise the cost of transport (Umberger 2003
metabolic energy over the distance walked after the first ``--settle`` seconds; a fall scores
the distance it lost). The walker is ``aged-1.3-thesis`` with the ``aged`` condition and the
``exo-ankle`` device, one env step = 10 physics steps (5 ms).

    python experiments/exo_rl.py [--generations 12] [--popsize 8] [--episode 10] [--seed 1]
        [--out runs/exo_rl]

Prints the cost of transport without assistance, with the declared profile and with the
trained controller, and writes ``exo_rl.json`` (weights, history, settings, versions).
"""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path

import numpy as np
from cmaes import CMA

from geyer_env.env import WalkerEnv
from geyer_env.summary import package_versions

CENTRES = np.arange(10.0, 90.0, 15.0)  # % stride
WIDTH = 8.0                            # % stride
PARAMS, CONDITIONS = "aged-1.3-thesis", ("aged", "exo-ankle")
FRAME_SKIP = 10


def assistance(weights: np.ndarray, phase: float) -> float:
    """Fraction of the peak torque at gait phase ``phase`` [% stride] (0 before a heel strike)."""
    if phase < 0.0:
        return 0.0
    u = float(np.sum(np.maximum(weights, 0.0) * np.exp(-0.5 * ((phase - CENTRES) / WIDTH) ** 2)))
    return min(1.0, u)


def episode(weights: np.ndarray | None, seconds: float, settle: float,
            profile: bool = False) -> dict:
    """Walk one episode; ``weights`` None: no assistance; ``profile``: the declared exo-ankle
    profile (the device in its own mode, muscles-only env action = the reflexes)."""
    mode = "residual" if profile else "exo"  # residual with zeros: the reflexes, profile on
    env = WalkerEnv(PARAMS, max_episode_seconds=seconds, conditions=list(CONDITIONS),
                    frame_skip=FRAME_SKIP, action_mode=mode)
    peak = env.action_space.high

    def act(info: dict) -> np.ndarray:
        if profile:
            return np.zeros(14)
        if weights is None:
            return np.zeros(2)
        return peak * np.array([assistance(weights, p) for p in info["gait_phase_pct"]])

    _, info = env.reset()
    info = dict(info, gait_phase_pct=np.full(2, -1.0), metabolic_rate_W=math.nan)
    mass = env.sim.biped.body_mass
    dt = env.dt * FRAME_SKIP
    energy, x0, done, term = 0.0, None, False, False
    while not done:
        _, _, term, trunc, info = env.step(act(info))
        done = term or trunc
        if info["time"] >= settle:
            if x0 is None:
                x0, t0 = info["com_x"], info["time"]
            energy += info["metabolic_rate_W"] * dt  # sampled every env step (200 Hz)
    distance = info["com_x"] - x0 if x0 is not None else 0.0
    env.close()
    cot = energy / (mass * distance) if distance > 0.5 and not term else math.inf
    return {"cot_J_per_kg_m": cot, "fell": bool(term), "distance_m": distance,
            "speed_m_s": distance / (info["time"] - t0) if x0 is not None else 0.0}


def score(r: dict, seconds: float) -> float:
    """What CMA-ES minimises: the cost of transport, or for a fall 100 + metres short of 1 m/s."""
    if r["fell"] or not math.isfinite(r["cot_J_per_kg_m"]):
        return 100.0 + max(0.0, seconds - r["distance_m"])
    return r["cot_J_per_kg_m"]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--generations", type=int, default=12)
    ap.add_argument("--popsize", type=int, default=8)
    ap.add_argument("--episode", type=float, default=10.0, help="seconds per episode")
    ap.add_argument("--settle", type=float, default=3.0, help="seconds before CoT is counted")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--out", default="runs/exo_rl")
    args = ap.parse_args()
    if not args.settle < args.episode:
        raise SystemExit("exo_rl.py: error: --settle must be shorter than --episode")
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)

    none = episode(None, args.episode, args.settle)
    prof = episode(None, args.episode, args.settle, profile=True)
    opt = CMA(mean=np.full(len(CENTRES), 0.05), sigma=0.2,
              bounds=np.tile([0.0, 1.0], (len(CENTRES), 1)), seed=args.seed,
              population_size=args.popsize)
    best_w, best = np.zeros(len(CENTRES)), score(none, args.episode)
    history = []
    for g in range(args.generations):
        told = []
        for _ in range(opt.population_size):
            w = opt.ask()
            s = score(episode(w, args.episode, args.settle), args.episode)
            told.append((w, s))
            if s < best:
                best_w, best = w.copy(), s
        opt.tell(told)
        history.append({"generation": g, "best": best,
                        "mean": float(np.mean([s for _, s in told]))})
        print(f"generation {g:2d}: best CoT {best:.4f} J/(kg m), population mean "
              f"{history[-1]['mean']:.4f}", flush=True)
    trained = episode(best_w, args.episode, args.settle)

    rows = [("no assistance (device worn, zero torque)", none),
            ("declared exo-ankle profile", prof), ("trained by CMA-ES", trained)]
    print(f"\n{'aged-1.3 + exo-ankle':42s} {'CoT J/(kg m)':>13s} {'saved':>7s} {'speed':>6s}")
    for label, r in rows:
        saved = 100.0 * (1.0 - r["cot_J_per_kg_m"] / none["cot_J_per_kg_m"])
        print(f"{label:42s} {r['cot_J_per_kg_m']:13.4f} {saved:6.1f}% {r['speed_m_s']:6.3f}"
              + ("  FELL" if r["fell"] else ""))
    (out / "exo_rl.json").write_text(json.dumps({
        "question": "can CMA-ES in the env's exo mode lower the aged walker's cost of transport?",
        "settings": vars(args) | {"params": PARAMS, "conditions": list(CONDITIONS),
                                  "frame_skip": FRAME_SKIP, "centres_pct": CENTRES.tolist(),
                                  "width_pct": WIDTH},
        "no_assistance": none, "declared_profile": prof, "trained": trained,
        "weights": best_w.tolist(), "history": history, "versions": package_versions(),
    }, indent=1) + "\n")


if __name__ == "__main__":
    main()
