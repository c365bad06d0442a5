"""The command line end to end: simulate (files, summary, video), bench, and bad input."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

REPO = Path(__file__).resolve().parent.parent
SUMMARY_KEYS = {"fell", "time_alive_s", "distance_m", "mean_speed_m_s", "steps",
                "cadence_steps_per_min", "peak_grf_vertical_BW", "mean_trunk_pitch_deg",
                "reflex", "options", "seed", "versions", "model_version"}


def cli(*args: str, cwd: Path | None = None) -> subprocess.CompletedProcess:
    """Run ``python -m geyer_env.cli`` from the checkout."""
    env = dict(os.environ, PYTHONPATH=str(REPO))
    return subprocess.run([sys.executable, "-m", "geyer_env.cli", *args], capture_output=True,
                          text=True, cwd=cwd or REPO, env=env, timeout=600)


@pytest.fixture(scope="module")
def walk_10s(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("walk") / "run"
    r = cli("simulate", "--params", "gh2010", "--duration", "10", "--out", str(out),
            "--quiet")
    assert r.returncode == 0, r.stderr
    return out


def test_simulate_writes_summary_and_timeseries(walk_10s: Path) -> None:
    summary = json.loads((walk_10s / "summary.json").read_text())
    assert SUMMARY_KEYS <= set(summary)
    header = (walk_10s / "timeseries.csv").open().readline().strip().split(",")
    data = np.loadtxt(walk_10s / "timeseries.csv", delimiter=",", skiprows=1)
    assert data.shape[1] == len(header)
    for col in ("time", "S_SOL_r", "A_SOL_r", "F_MTU_SOL_r_N", "l_CE_SOL_r_m", "v_CE_SOL_r_m_s",
                "obs_phi_knee_l", "obs_dphi_knee_l", "tau_muscle_knee_l_Nm",
                "grf_heel_r_z_N", "grf_ball_l_x_N", "obs_theta", "com_x_m", "com_vx_m_s",
                "stance_r", "contact_l"):
        assert col in header
    t = data[:, header.index("time")]
    assert np.allclose(np.diff(t), 1 / 200.0)  # default --record-hz 200
    assert t[-1] == pytest.approx(10.0 - 1 / 200.0)


def test_gh2010_walks_10s_in_a_periodic_gait(walk_10s: Path) -> None:
    s = json.loads((walk_10s / "summary.json").read_text())
    assert s["fell"] is False and s["time_alive_s"] == pytest.approx(10.0)
    assert s["steady_state"] is True
    # GH10: 1.3 m/s at 51 strides/min (102 steps/min); spec 11: 1.28-1.38 m/s on MuJoCo
    assert 1.1 < s["mean_speed_m_s"] < 1.5
    assert 90 < s["cadence_steps_per_min"] < 115
    # cadence is 60 * steps / time over the steady window
    t0, t1 = s["steady_window_s"]
    assert s["stride_time_s"] == pytest.approx((t1 - t0) / s["steady_strides"])
    assert s["cadence_steps_per_min"] == pytest.approx(120.0 / s["stride_time_s"], rel=1e-6)
    assert s["reflex"]["G_SOL"] == 1.2 and s["options"]["hfl_length_rectified"] is False


def test_summary_speed_matches_com_travel(walk_10s: Path) -> None:
    s = json.loads((walk_10s / "summary.json").read_text())
    header = (walk_10s / "timeseries.csv").open().readline().strip().split(",")
    data = np.loadtxt(walk_10s / "timeseries.csv", delimiter=",", skiprows=1)
    t, x = data[:, header.index("time")], data[:, header.index("com_x_m")]
    t0, t1 = s["steady_window_s"]
    v = (np.interp(t1, t, x) - np.interp(t0, t, x)) / (t1 - t0)
    assert v == pytest.approx(s["mean_speed_m_s"], rel=2e-3)


def test_same_inputs_give_identical_files(walk_10s: Path, tmp_path: Path) -> None:
    r = cli("simulate", "--params", "gh2010", "--duration", "10", "--out", str(tmp_path),
            "--quiet")
    assert r.returncode == 0, r.stderr
    assert (tmp_path / "timeseries.csv").read_bytes() == (walk_10s / "timeseries.csv").read_bytes()
    a = json.loads((tmp_path / "summary.json").read_text())
    b = json.loads((walk_10s / "summary.json").read_text())
    assert a == b


def test_set_changes_exactly_the_named_values_of_the_set(tmp_path: Path) -> None:
    """--set walks the set with those values changed, as a file with them would, and says so."""
    import tomllib

    r = cli("simulate", "--params", "gh2010", "--duration", "2", "--out", str(tmp_path / "set"),
            "--set", "G_TA=2.5", "--set", "trailing_leg_rule=touchdown_order", "--quiet")
    assert r.returncode == 0, r.stderr
    s = json.loads((tmp_path / "set" / "summary.json").read_text())
    assert s["params_overrides"] == {"G_TA": 2.5, "trailing_leg_rule": "touchdown_order"}
    table1 = tomllib.loads((REPO / "controllers" / "params" / "gh2010.toml").read_text())
    changed = {k for k, v in s["reflex"].items() if v != table1["reflex"].get(k, v)}
    assert changed == {"G_TA"} and s["reflex"]["G_TA"] == 2.5
    assert s["options"]["trailing_leg_rule"] == "touchdown_order"
    f = tmp_path / "same.toml"  # the same values from a file give the same walk, bit for bit
    f.write_text("[reflex]\nG_TA = 2.5\n[options]\ntrailing_leg_rule = \"touchdown_order\"\n")
    r = cli("simulate", "--params", str(f), "--duration", "2", "--out", str(tmp_path / "file"),
            "--quiet")
    assert r.returncode == 0, r.stderr
    assert ((tmp_path / "set" / "timeseries.csv").read_bytes()
            == (tmp_path / "file" / "timeseries.csv").read_bytes())


def test_video_has_expected_frame_count(tmp_path: Path) -> None:
    import imageio.v3 as iio

    r = cli("simulate", "--duration", "1", "--out", str(tmp_path), "--video", "--quiet")
    assert r.returncode == 0, r.stderr
    frames = iio.imread(tmp_path / "walk.mp4")
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert frames.shape[0] == summary["video_frames"] == 30  # 1 s at 30 fps
    assert frames.shape[1:] == (480, 640, 3) and frames.std() > 10


@pytest.mark.parametrize("args, culprit", [
    (["--duration", "-1"], "--duration"),
    (["--duration", "nan"], "--duration"),
    (["--params", "no_such_set"], "no_such_set"),
    (["--record-hz", "5000"], "--record-hz"),
    (["--timestep", "0.01"], "timestep"),
    (["--set", "G_TA=abc"], "G_TA"),
    (["--set", "G_TA=500"], "G_TA"),
    (["--set", "G_XYZ=1"], "G_XYZ"),
    (["--set", "G_TA"], "NAME=VALUE"),
    (["--set", "trailing_leg_rule=sideways"], "trailing_leg_rule"),
])
def test_bad_input_gives_one_line_error(args: list[str], culprit: str, tmp_path: Path) -> None:
    r = cli("simulate", *args, "--out", str(tmp_path / "x"), "--quiet")
    assert r.returncode == 2
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and culprit in lines[0] and "Traceback" not in r.stderr


@pytest.mark.parametrize("content, culprit", [
    ("[reflex]\nG_SOL = 1.2\nG_XYZ = 3\n", "G_XYZ"),
    ("[reflex]\nG_SOL = nan\n", "G_SOL"),
    ("[reflex]\nG_VAS = -2\n", "G_VAS"),
    ("[reflex\nG_SOL = 1\n", "malformed"),
    ("[options]\ntrailing_leg_rule = \"sideways\"\n", "trailing_leg_rule"),
])
def test_bad_parameter_file_gives_one_line_error(content: str, culprit: str,
                                                 tmp_path: Path) -> None:
    f = tmp_path / "bad.toml"
    f.write_text(content)
    r = cli("simulate", "--params", str(f), "--out", str(tmp_path / "x"), "--quiet")
    assert r.returncode == 2
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and culprit in lines[0], r.stderr
    assert not (tmp_path / "x" / "summary.json").exists()


def test_bench_json_keys_and_ratio() -> None:
    r = cli("bench", "--json", "--duration", "1", "--repeats", "1", "--memory-check", "2")
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout.strip().splitlines()[-1])
    for key in ("bare_us_per_step", "full_us_per_step", "realtime_factor",
                "passive_bare_us_per_step", "stock_bare_us_per_step", "replay_copy_us_per_step"):
        assert out[key] > 0, key
    # the controller's cost is a difference of two timings (it may come out negative on a loaded
    # machine): with one round it is exactly that round's full minus bare
    assert out["controller_us_per_step"] == pytest.approx(out["full_us_per_step"]
                                                          - out["bare_us_per_step"])
    assert out["full_run_walked"] is True
    assert out["realtime_factor"] == pytest.approx(out["timestep_s"] / out["full_us_per_step"]
                                                   * 1e6)
    # the bare step ran on the walk's own states: both replays repeat it bit for bit
    assert out["replay_reproduces_walk"] is True
    assert out["stock_replay_reproduces_walk"] is True
    # walking states are not the passive biped's: contact nearly always, fewer solver iterations
    walking, passive = out["walking"], out["passive"]
    assert walking["steps_without_contact"] < 0.05 < passive["steps_without_contact"]
    assert walking["mean_solver_iterations"] < passive["mean_solver_iterations"]
    assert 1.0 < walking["mean_contacts"] <= 4.0


@pytest.mark.skipif(shutil.which("geyer-gait") is None, reason="package not installed")
def test_installed_console_script_works_outside_the_checkout(tmp_path: Path) -> None:
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    r = subprocess.run(["geyer-gait", "simulate", "--duration", "0.5", "--out", "run", "--quiet"],
                       cwd=tmp_path, capture_output=True, text=True, env=env, timeout=600)
    assert r.returncode == 0, r.stderr
    s = json.loads((tmp_path / "run" / "summary.json").read_text())
    assert "site-packages" in s["params_source"] or "dist-packages" in s["params_source"]


@pytest.mark.slow
def test_gh2010_and_default_walk_60s(tmp_path: Path) -> None:
    for name in ("gh2010", "default"):
        out = tmp_path / name
        r = cli("simulate", "--params", name, "--duration", "60", "--out", str(out), "--quiet")
        assert r.returncode == 0, r.stderr
        s = json.loads((out / "summary.json").read_text())
        assert s["fell"] is False and s["time_alive_s"] == pytest.approx(60.0)
        assert s["steady_strides"] >= 40
        assert 1.1 < s["mean_speed_m_s"] < 1.5


# ---- bad input found in a first try (issue: a product a newcomer can pick up) ----------------
def test_a_duration_that_cannot_be_recorded_is_refused_in_one_line(tmp_path: Path) -> None:
    r = cli("simulate", "--duration", "1e9", "--quiet", "--out", str(tmp_path / "x"))
    assert r.returncode == 2
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and "duration = 1e+09 s" in lines[0] and "allowed" in lines[0], r.stderr
    assert "Traceback" not in r.stderr and not (tmp_path / "x" / "summary.json").exists()


def test_a_parameter_file_without_tables_is_refused_and_a_partial_one_says_what_it_applies(
        tmp_path: Path) -> None:
    empty = tmp_path / "empty.toml"
    empty.write_text("[meta]\nnote = \"nothing else\"\n")
    r = cli("simulate", "--params", str(empty), "--duration", "0.2", "--quiet",
            "--out", str(tmp_path / "e"))
    assert r.returncode == 2
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and "[reflex]" in lines[0] and "[options]" in lines[0], r.stderr

    partial = tmp_path / "gains.toml"
    partial.write_text("[reflex]\nG_SOL = 1.3\n")
    r = cli("simulate", "--params", str(partial), "--duration", "0.2", "--quiet",
            "--out", str(tmp_path / "p"))
    assert r.returncode == 0, r.stderr
    notes = [ln for ln in r.stderr.splitlines() if ln.startswith("note:")]
    assert len(notes) == 1 and "no [options] table" in notes[0]
    s = json.loads((tmp_path / "p" / "summary.json").read_text())
    assert s["params_defaulted_tables"] == ["options"] and s["reflex"]["G_SOL"] == 1.3


def test_a_storage_whose_driver_is_missing_names_the_package(tmp_path: Path) -> None:
    r = cli("optimize", "--study", "nodriver", "--sampler", "random", "--trials", "1",
            "--duration", "0.2", "--target-speed", "1.3",
            "--storage", "postgresql+pg8000://u@127.0.0.1:1/db",
            cwd=tmp_path)
    assert r.returncode == 2
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and "pg8000" in lines[0] and "pip install pg8000" in lines[0], r.stderr
