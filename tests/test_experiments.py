"""Short versions of the experiment scripts, so that they cannot rot."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent


def run(script: str, *args: str, cwd: Path) -> subprocess.CompletedProcess:
    env = dict(os.environ, PYTHONPATH=str(REPO))
    return subprocess.run([sys.executable, str(REPO / "experiments" / script), *args],
                          capture_output=True, text=True, cwd=cwd, env=env, timeout=600)


def test_validation_experiment_short(tmp_path: Path) -> None:
    r = run("validation.py", "--trials", "3", "--duration", "2", "--workers", "1",
            "--check-duration", "6", "--out", str(tmp_path / "v"), cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    res = json.loads((tmp_path / "v" / "validation.json").read_text())
    assert res["known_gait"]["speed_m_s"] > 1.0 and not res["known_gait"]["fell"]
    assert res["target_speed_m_s"] == round(res["known_gait"]["speed_m_s"], 3)
    assert "Table 3.1" in r.stdout and (tmp_path / "v" / "best.toml").is_file()


def test_option_sensitivity_experiment_short(tmp_path: Path) -> None:
    out = tmp_path / "o.json"
    r = run("option_sensitivity.py", "--duration", "3", "--json", str(out), cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    rows = {row["run"]: row for row in json.loads(out.read_text())}
    assert not rows["gh2010 defaults"]["fell"]
    assert rows["hfl_length_rectified=True"]["time_alive_s"] < 3.0  # falls after ~2 s
