"""Fingerprints of recorded walks: the shipped parameter sets' trajectories, bit for bit.

``python tests/trajectories.py`` rewrites ``tests/data/trajectories.json`` from the code in
this checkout. Do that only for a change that is meant to alter the model's floating-point
results, and say so in the commit; ``tests/test_pipeline.py`` compares every case against the
file. The file in git was written by the code before the MuJoCo pipeline was trimmed
(geyer_env/pipeline.py), so that test shows the trimmed pipeline walks exactly as before.
"""

from __future__ import annotations

import hashlib
import json
import platform
import sys
from pathlib import Path

import mujoco
import numpy as np

from geyer_env.simulation import Simulation

HERE = Path(__file__).resolve().parent
FILE = HERE / "data" / "trajectories.json"
ROOT = HERE.parent


def shipped_sets() -> list[str]:
    """Every parameter file that ships: the package's sets and the experiments' sets."""
    sets = sorted(p.stem for p in (ROOT / "controllers" / "params").glob("*.toml"))
    exp = (ROOT / "experiments" / "params").glob("*.toml")
    sets += sorted(str(p.relative_to(ROOT)) for p in exp)
    return sets


def cases() -> dict[str, dict]:
    """name -> keyword arguments of Simulation plus the walk's duration [s]."""
    out: dict[str, dict] = {}
    for s in shipped_sets():
        cond = ["aged"] if Path(s).stem.startswith("aged") else None
        out[s] = {"params": s, "conditions": cond, "duration": 4.0}
    out["default@1ms"] = {"params": "default", "timestep": 0.001, "duration": 4.0}
    out["default+exo-ankle+push"] = {"params": "default", "conditions": ["exo-ankle", "push"],
                                     "duration": 4.0}
    out["default+spastic-plantarflexors"] = {"params": "default", "seed": 3,
                                             "conditions": ["spastic-plantarflexors"],
                                             "duration": 2.0}
    out["gh2010@geyer-contact"] = {"params": "gh2010", "contact": "geyer", "duration": 0.4}
    return out


def fingerprint(case: dict) -> dict:
    """Walk one case, recording every step; hashes of the rows and the exact end state."""
    kw = {k: v for k, v in case.items() if k != "duration"}
    params = kw.pop("params")
    if params.endswith(".toml"):
        params = str(ROOT / params)
    sim = Simulation(params, **kw)
    res = sim.run(case["duration"], record=True)
    d = sim.data
    return {
        "steps": int(res.steps),
        "fall_reason": res.fall_reason,
        "return": float(res.episode_return).hex(),
        "records_sha256": hashlib.sha256(np.ascontiguousarray(res.records).tobytes()).hexdigest(),
        "load_sha256": hashlib.sha256(np.ascontiguousarray(res.load_full).tobytes()).hexdigest(),
        "qpos_end": [float(v).hex() for v in d.qpos],
        "qvel_end": [float(v).hex() for v in d.qvel],
    }


def main() -> int:
    out = {
        "written_by": "tests/trajectories.py",
        "mujoco": mujoco.__version__,
        "numpy": np.__version__,
        "machine": platform.machine(),
        "cases": {name: dict(case, **fingerprint(case)) for name, case in cases().items()},
    }
    FILE.parent.mkdir(parents=True, exist_ok=True)
    FILE.write_text(json.dumps(out, indent=1) + "\n")
    print(f"wrote {len(out['cases'])} cases to {FILE}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
