"""Gait analysis: segmentation, clinical conventions, metrics by value, figures, compare, video,
bad input. One 8 s gh2010 walk (500 Hz) and one 8 s walk with another theta_ref per module."""

from __future__ import annotations

import csv
import json
import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from geyer_env.analysis import conventions as cv
from geyer_env.analysis import cycles as cy
from geyer_env.analysis import figures
from geyer_env.analysis import reference as rf
from geyer_env.analysis.cli import main
from geyer_env.analysis.metrics import PEAK_DEFS
from geyer_env.errors import ConfigError

REPO = Path(__file__).resolve().parent.parent
REF_ROOT = rf.default_root()


def simulate(out: Path, *extra: str) -> Path:
    env = dict(os.environ, PYTHONPATH=str(REPO))
    r = subprocess.run([sys.executable, "-m", "geyer_env.cli", "simulate", "--duration", "8",
                        "--out", str(out), "--quiet", *extra], capture_output=True, text=True,
                       env=env, timeout=600)
    assert r.returncode == 0, r.stderr
    return out


@pytest.fixture(scope="module")
def walk(tmp_path_factory) -> Path:
    return simulate(tmp_path_factory.mktemp("gh2010") / "gh2010", "--params", "gh2010",
                    "--record-hz", "500")


@pytest.fixture(scope="module")
def analysed(walk: Path) -> dict:
    assert main(["analyze", str(walk)]) == 0
    return json.loads((walk / "metrics.json").read_text())


@pytest.fixture(scope="module")
def variant(tmp_path_factory) -> Path:
    d = tmp_path_factory.mktemp("variant")
    (d / "lean.toml").write_text("[reflex]\ntheta_ref = 0.09\n")
    return simulate(d / "lean", "--params", str(d / "lean.toml"))


def read_csv(path: Path) -> tuple[list[str], np.ndarray]:
    header = path.open().readline().strip().split(",")
    return header, np.loadtxt(path, delimiter=",", skiprows=1)


# ---- segmentation on a synthetic signal --------------------------------------------------------

def synthetic_load(fs: float = 200.0):
    """Two feet with known heel strikes (uneven strides), 60 % stance, flicker after touchdown.

    Returns the time, the (n, 2) load in BW and the heel-strike sample indices of each foot.
    """
    strides = np.array([200, 220, 190, 210, 240, 200])  # samples (1.0 ... 1.2 s)
    t = np.arange(1400) / fs
    load = np.zeros((len(t), 2))
    truth = []
    for leg, start in enumerate((40, 140)):
        hs = start + np.concatenate([[0], np.cumsum(strides)])
        hs = hs[hs < len(t) - 100]
        for a, b in zip(hs[:-1], hs[1:], strict=True):
            load[a:a + int(0.6 * (b - a)), leg] = 1.0
            load[a + 4:a + 7, leg] = 0.0  # 15 ms loss of contact: flicker, not a step
        truth.append(hs)
    return t, load, truth


def test_segmentation_finds_the_known_heel_strikes_toe_offs_and_normalises_cycles():
    t, load, truth = synthetic_load()
    ev = cy.detect_events(load, t, body_weight=784.8)
    for leg in range(2):
        # the first touchdown has no swing before it in the data, so it is not counted (the
        # rule of summary.heel_strikes); the last one has no stance after it in the data
        assert ev.strikes[leg].tolist() == truth[leg][1:-1].tolist()
        a, b = truth[leg][1], truth[leg][2]
        assert ev.toe_offs[leg][ev.toe_offs[leg] > a][0] == a + int(0.6 * (b - a))
    cycles = cy.gait_cycles(ev, skip_strides=1)
    assert [len(c) for c in cycles] == [len(truth[0]) - 4, len(truth[1]) - 4]
    for leg, cyc in enumerate(cycles):
        for k, c in enumerate(cyc):
            a, b = truth[leg][k + 2], truth[leg][k + 3]
            assert (c.start, c.end) == (a, b)
            assert c.stance_pct == pytest.approx(100 * int(0.6 * (b - a)) / (b - a))
    # a signal that is sin(2 pi phase) in every cycle, whatever its duration, normalises to it
    phase = np.zeros_like(t)
    hs = truth[0]
    for a, b in zip(hs[:-1], hs[1:], strict=True):
        phase[a:b] = np.arange(b - a) / (b - a)
    y = np.sin(2 * np.pi * phase)
    norm = cy.normalise_cycles(t, y, cycles[0])
    assert norm.shape == (len(cycles[0]), 101)
    assert np.allclose(norm[:, :-1], np.sin(2 * np.pi * cy.PCT[:-1] / 100), atol=1e-3)


def test_short_contact_losses_are_filled_long_ones_kept():
    on = np.array([1, 1, 0, 0, 1, 1, 0, 0, 0, 0, 0, 1], dtype=bool)
    assert cy.fill_short_gaps(on, 3).tolist() == [1, 1, 1, 1, 1, 1, 0, 0, 0, 0, 0, 1]


# ---- conventions -------------------------------------------------------------------------------

def test_known_geyer_pose_gives_known_clinical_angles():
    d = math.radians
    a = cv.clinical_angles(phi_ankle=d(100), phi_knee=d(150), phi_hip=d(160), theta=d(10))
    assert a["hip_flexion_deg"] == pytest.approx(20.0)
    assert a["knee_flexion_deg"] == pytest.approx(30.0)
    assert a["ankle_dorsiflexion_deg"] == pytest.approx(-10.0)  # 10 deg plantarflexed
    assert a["thigh_inclination_deg"] == pytest.approx(10.0)
    assert a["trunk_forward_lean_deg"] == pytest.approx(10.0)
    # standing straight: all zero
    z = cv.clinical_angles(d(90), d(180), d(180), 0.0)
    assert all(abs(float(v)) < 1e-12 for v in z.values())


def test_moment_and_power_signs():
    # an extensor torque while the knee flexes (phi_knee falling) absorbs power
    assert cv.clinical_moment(50.0, "knee") == 50.0
    assert cv.joint_power(50.0, -2.0) == -100.0
    # plantarflexor torque while plantarflexing (push-off) generates power
    assert cv.joint_power(100.0, 3.0) == 300.0


def test_forward_kinematics_matches_mujoco_and_the_clinical_angles():
    import mujoco

    from geyer_env.model import load_biped, q_to_geyer

    b = load_biped()
    m, data = b.model, mujoco.MjData(b.model)
    q = {"root_x": 0.3, "root_z": 0.95, "root_pitch": 0.12, "hip_r": -0.4, "knee_r": 0.5,
         "ankle_r": -0.2, "hip_l": 0.2, "knee_l": 0.1, "ankle_l": 0.3}
    for name, v in q.items():
        data.qpos[m.jnt_qposadr[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, name)]] = v
    mujoco.mj_kinematics(m, data)
    for s in ("r", "l"):
        p = cv.segment_points(q["root_x"], q["root_z"], q["root_pitch"], q[f"hip_{s}"],
                              q[f"knee_{s}"], q[f"ankle_{s}"])
        for site in ("heel", "ball"):
            xpos = data.site_xpos[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, f"{site}_{s}")]
            assert np.allclose(p[site], xpos[[0, 2]], atol=1e-9)
        phi = q_to_geyer([q[f"ankle_{s}"], q[f"knee_{s}"], q[f"hip_{s}"]])
        thigh = p["knee"] - p["hip"]
        incl = math.degrees(math.atan2(thigh[0], -thigh[1]))  # forward of the vertical
        assert cv.thigh_inclination_deg(phi[2], q["root_pitch"]) == pytest.approx(incl)
    # the right hip is flexed (q_hip < 0): its knee is ahead of the hip
    assert cv.segment_points(0, 1, 0, -0.4, 0, 0)["knee"][0] > 0


# ---- metrics on a real run by value ------------------------------------------------------------

def test_spatiotemporal_metrics_by_value(walk: Path, analysed: dict):
    m = analysed
    summary = json.loads((walk / "summary.json").read_text())
    t0, t1 = m["analysis_window_s"]
    hs = np.sort(np.concatenate([m["heel_strikes_s"]["r"], m["heel_strikes_s"]["l"]]))
    steps = int(np.sum((hs >= t0 - 1e-9) & (hs < t1 - 1e-9)))
    assert steps == m["steps_in_window"] > 0
    assert m["cadence_steps_per_min"] == pytest.approx(60.0 * steps / (t1 - t0), rel=1e-12)
    # the same window as summary.json, whose events are at the full 2 kHz rate
    assert m["cadence_steps_per_min"] == pytest.approx(summary["cadence_steps_per_min"],
                                                       rel=5e-3)
    assert m["speed_m_s"] == pytest.approx(summary["mean_speed_m_s"], rel=5e-3)
    right = np.array(m["heel_strikes_s"]["r"])[3:]
    assert m["per_leg"]["r"]["stride_time_s"] == pytest.approx(np.diff(right).mean(), rel=1e-9)
    assert m["per_leg"]["r"]["n_cycles"] == len(right) - 1
    assert m["stride_time_s"] == pytest.approx(120.0 / m["cadence_steps_per_min"], rel=0.02)
    assert m["stride_length_m"] == pytest.approx(m["speed_m_s"] * m["stride_time_s"], rel=0.02)
    step_sum = m["per_leg"]["r"]["step_length_m"] + m["per_leg"]["l"]["step_length_m"]
    assert step_sum == pytest.approx(m["stride_length_m"], rel=0.02)
    assert m["stance_pct"] + m["swing_pct"] == pytest.approx(100.0)
    assert m["double_support_pct"] == pytest.approx(
        m["initial_double_support_pct"] + m["terminal_double_support_pct"])
    # walking: stance > 50 %, double support = 2 x (stance - 50 %) for a symmetric gait
    assert 50 < m["stance_pct"] < 65
    assert m["double_support_pct"] == pytest.approx(2 * (m["stance_pct"] - 50), abs=1.5)
    asym = m["asymmetry_pct"]["stride_time_s"]
    r, l = m["per_leg"]["r"]["stride_time_s"], m["per_leg"]["l"]["stride_time_s"]
    assert asym == pytest.approx(200 * (r - l) / (r + l))


def test_cycles_csv_is_tidy_and_its_angles_come_from_the_raw_series(walk: Path, analysed: dict):
    rows = list(csv.DictReader((walk / "cycles.csv").open()))
    assert set(rows[0]) == {"gait_cycle_pct", "variable", "mean", "sd", "n_cycles", "side"}
    names = {r["variable"] for r in rows}
    for v in ("hip_flexion_deg", "knee_flexion_deg", "ankle_dorsiflexion_deg",
              "hip_extension_moment_Nm_per_kg", "knee_extension_moment_Nm_per_kg",
              "ankle_plantarflexion_moment_Nm_per_kg", "hip_power_W_per_kg",
              "knee_power_W_per_kg", "ankle_power_W_per_kg", "grf_vertical_BW",
              "grf_anteroposterior_BW", "trunk_forward_lean_deg", "thigh_inclination_deg",
              "stim_SOL", "act_HFL", "force_VAS_N", "force_GAS_per_Fmax"):
        assert v in names
    knee = [r for r in rows if r["variable"] == "knee_flexion_deg" and r["side"] == "r"]
    assert [int(r["gait_cycle_pct"]) for r in knee] == list(range(101))
    # independently: knee flexion at the right heel strikes straight from the CSV
    header, data = read_csv(walk / "timeseries.csv")
    t = data[:, header.index("time")]
    phi = data[:, header.index("obs_phi_knee_r")]
    hs = analysed["heel_strikes_s"]["r"][3:-1]
    at_hs = [180.0 - math.degrees(phi[np.argmin(np.abs(t - x))]) for x in hs]
    assert float(knee[0]["mean"]) == pytest.approx(np.mean(at_hs), abs=1e-3)
    assert int(knee[0]["n_cycles"]) == analysed["per_leg"]["r"]["n_cycles"]
    # moments per kg: net torque (muscles + limits) / 80 kg, at 40 % of the pooled cycle
    mom = [r for r in rows if r["variable"] == "ankle_plantarflexion_moment_Nm_per_kg"
           and r["side"] == "both"]
    si = [r for r in rows if r["variable"] == "ankle_plantarflexion_moment_Nm"
          and r["side"] == "both"]
    assert float(mom[40]["mean"]) == pytest.approx(float(si[40]["mean"]) / 80.0, rel=1e-4)
    assert float(mom[40]["mean"]) > 0.5  # mid-stance plantarflexor moment


def test_trunk_posture_follows_the_balance_set_point(walk: Path, analysed: dict,
                                                     variant: Path):
    # the cycle-normalised mean lean equals the time average of the recorded pitch over the
    # analysed cycles; a lower theta_ref (0.09 vs 0.105 rad) walks more upright
    header, data = read_csv(walk / "timeseries.csv")
    t = data[:, header.index("time")]
    theta = np.degrees(data[:, header.index("obs_theta")])
    t0, t1 = analysed["analysis_window_s"]
    window = (t >= t0) & (t < t1)
    assert analysed["trunk_lean_mean_deg"] == pytest.approx(theta[window].mean(), abs=0.3)
    assert 0 < analysed["trunk_lean_rom_deg"] < theta[window].max() - theta[window].min() + 1e-9
    assert main(["analyze", str(variant)]) == 0
    lean = json.loads((variant / "metrics.json").read_text())["trunk_lean_mean_deg"]
    assert lean < analysed["trunk_lean_mean_deg"] - 0.3


def test_head_accelerations_agree_with_the_kernel_and_need_their_columns(walk: Path,
                                                                          analysed: dict,
                                                                          tmp_path: Path):
    # analyze rebuilds the head point's acceleration from the recorded hip and trunk
    # accelerations; the kernel recorded its magnitude: AP^2 + vertical^2 = mean |a|^2
    header, data = read_csv(walk / "timeseries.csv")
    t = data[:, header.index("time")]
    t0, t1 = analysed["analysis_window_s"]
    window = (t >= t0 - 1e-9) & (t < t1 - 1e-9)
    mag = data[window, header.index("head_acc_m_s2")]
    ap, vert = analysed["head_acc_rms_ap_m_s2"], analysed["head_acc_rms_vertical_m_s2"]
    assert analysed["head_acc_height_m"] == 0.65
    assert ap ** 2 + vert ** 2 == pytest.approx(np.mean(mag ** 2), rel=0.02)
    assert ap > 0.3 and vert > 0.3
    # a run recorded before these columns existed: the keys are there, with no value
    old = tmp_path / "old"
    old.mkdir()
    (old / "summary.json").write_text((walk / "summary.json").read_text())
    keep = [i for i, c in enumerate(header) if c not in ("hip_ax_m_s2", "head_acc_m_s2")]
    np.savetxt(old / "timeseries.csv", data[:, keep], delimiter=",",
               header=",".join(header[i] for i in keep), comments="")
    assert main(["analyze", str(old), "--no-figures"]) == 0
    m = json.loads((old / "metrics.json").read_text())
    assert m["head_acc_rms_ap_m_s2"] is None and m["trunk_lean_mean_deg"] is not None


def test_23_peak_metrics(analysed: dict):
    p = analysed["peaks"]
    assert len(p) == 23 == len(PEAK_DEFS)
    assert p["hip_range_of_motion"]["value"] == pytest.approx(
        p["hip_peak_flexion"]["value"] + p["hip_peak_extension"]["value"])
    assert 70 < p["knee_peak_flexion_swing"]["value"] < 100  # docs/model.md: 91 deg
    assert p["knee_peak_flexion_swing"]["at_pct"] > analysed["stance_pct"]
    assert p["ankle_plantarflexion_moment_peak"]["value_per_kg"] == pytest.approx(
        p["ankle_plantarflexion_moment_peak"]["value"] / 80.0)
    assert p["ankle_power_generation_peak"]["value"] > 50  # push-off
    assert p["ankle_toe_off_angle"]["at_pct"] == pytest.approx(analysed["stance_pct"])
    for k in ("hip_power_absorption_peak", "knee_flexion_moment_peak"):
        assert p[k]["value"] > 0  # magnitudes


def test_reference_comparison_picks_the_nearest_speed_and_scores_curves(analysed: dict):
    ref = analysed["reference"]
    assert ref["condition"]["condition"] == "C5"  # 1.37 m/s: nearer 1.54 (C5) than 1.10 (C4)
    knee = ref["curves"]["knee_flexion_deg"]
    assert knee["r"] > 0.8 and 0 < knee["rms"] < 30 and 0 <= knee["pct_within_1sd"] <= 100
    assert ref["curves"]["trunk_forward_lean_deg"]["offset_removed"] is True
    sol = ref["stim_timing"]["SOL"]
    assert sol["emg_muscle"] == "SOLEUS" and sol["model_on"] and 0 <= sol["agreement_pct"] <= 100
    assert sol["threshold"] == pytest.approx(max(rf.STIM_ON_ABS, rf.STIM_ON_REL * max(
        r for r in [float(x["mean"]) for x in csv.DictReader((Path(analysed["run"])
                    / "cycles.csv").open()) if x["variable"] == "stim_SOL"
                    and x["side"] == "both"])))


def test_a_runs_own_cycles_csv_as_reference_scores_perfectly(walk: Path, analysed: dict,
                                                               tmp_path: Path):
    import shutil

    ref = tmp_path / "own.csv"
    shutil.copy(walk / "cycles.csv", ref)
    assert main(["analyze", str(walk), "--reference", str(ref), "--no-figures"]) == 0
    scores = json.loads((walk / "metrics.json").read_text())["reference"]["curves"]
    for var in ("hip_flexion_deg", "knee_flexion_deg", "ankle_power_W_per_kg"):
        assert scores[var]["rms"] == pytest.approx(0.0, abs=1e-4)
        assert scores[var]["r"] == pytest.approx(1.0) and scores[var]["pct_within_1sd"] == 100
    assert main(["analyze", str(walk), "--no-figures"]) == 0  # restore the default reference


def test_score_curve_by_value():
    mean, sd = np.zeros(101), np.ones(101)
    s = rf.score_curve(np.linspace(-2, 2, 101), mean, sd)
    assert s["pct_within_1sd"] == pytest.approx(100 * 51 / 101)
    assert s["rms"] == pytest.approx(np.sqrt(np.mean(np.linspace(-2, 2, 101) ** 2)))
    assert rf.score_curve(np.arange(101.0), np.arange(101.0) * 2 + 3, sd)["r"] == pytest.approx(1)


def test_score_curve_splits_the_error_into_an_offset_and_gait_phases():
    """A curve 5 above the reference everywhere and 10 more in mid swing only (75-86 %):
    the mean error, the RMS about it and each of Perry's phases read what was put in."""
    ref, sd = np.sin(np.linspace(0, 2 * np.pi, 101)) * 20, np.ones(101)
    model = ref + 5.0
    model[75:87] += 10.0
    s = rf.score_curve(model, ref, sd)
    bump = 12 / 101
    assert s["mean_error"] == pytest.approx(5 + 10 * bump)
    assert s["rms_about_mean_error"] == pytest.approx(10 * np.sqrt(bump * (1 - bump)))
    assert s["rms"] ** 2 == pytest.approx(s["mean_error"] ** 2 + s["rms_about_mean_error"] ** 2)
    ph = s["phases"]
    assert [n for n, _, _ in rf.PHASES] == list(ph)
    assert ph["mid_swing"] == {"rms": pytest.approx(15.0), "mean_error": pytest.approx(15.0)}
    for name in ("loading_response", "mid_stance", "terminal_stance", "pre_swing",
                 "initial_swing", "terminal_swing"):
        assert ph[name]["rms"] == pytest.approx(5.0) and ph[name]["mean_error"] == pytest.approx(5)
    covered = sorted(i for _, a, b in rf.PHASES for i in range(a, b))
    assert covered == list(range(101))  # every point in exactly one phase


def test_figures_and_report_are_written(walk: Path, analysed: dict):
    names = ["angles", "moments", "powers", "grf", "trunk", "stimulation", "muscle_forces"]
    html = (walk / "report.html").read_text()
    for n in names:
        f = walk / "figures" / f"{n}.png"
        assert f.stat().st_size > 10_000 and figures.has_ink(f)
        assert f"figures/{n}.png" in html
    assert "knee_peak_flexion_swing" in html and "cadence_steps_per_min" in html


# ---- compare -----------------------------------------------------------------------------------

def test_compare_json_on_two_runs(walk: Path, variant: Path, analysed: dict, capsys,
                                  tmp_path: Path):
    assert main(["compare", str(walk), str(variant), "--json", "--out", str(tmp_path)]) == 0
    res = json.loads(capsys.readouterr().out)
    assert res["total"] == 23 == len(res["trends"])
    assert res["confirmed"] == sum(t["confirmed"] for t in res["trends"])
    trends = {t["metric"]: t for t in res["trends"]}
    for t in res["trends"]:
        assert {"metric", "expected", "a", "b", "confirmed"} <= set(t)
        assert t["expected"] in ("increase", "decrease")
        sign = 1 if t["expected"] == "increase" else -1
        assert t["confirmed"] == ((t["b"] - t["a"]) * sign > 0)
        assert t["a"] == pytest.approx(analysed["peaks"][t["metric"]]["value"])
    assert trends["hip_heel_strike_angle"]["expected"] == "increase"       # older more flexed
    assert trends["ankle_heel_strike_angle"]["expected"] == "decrease"     # more plantarflexed
    assert trends["ankle_toe_off_angle"]["expected"] == "increase"         # less plantarflexed
    for k in ("ankle_plantarflexion_moment_peak", "ankle_power_generation_peak"):
        assert trends[k]["expected"] == "decrease"                         # literature, flipped
        assert "literature" in trends[k]["direction_source"]
    assert trends["knee_range_of_motion"]["doubtful"] is True
    assert "thesis" in trends["knee_range_of_motion"]["direction_source"]
    for n in ("angles", "stimulation"):
        assert figures.has_ink(tmp_path / f"{n}.png")


# ---- video -------------------------------------------------------------------------------------

def test_stick_gif_and_mujoco_video_have_the_expected_frame_count(walk: Path, tmp_path: Path):
    import imageio.v3 as iio

    header, data = read_csv(walk / "timeseries.csv")
    t = data[:, header.index("time")]
    for args, fps in ((["--stick", "--format", "gif"], 5), (["--format", "mp4"], 3)):
        out = tmp_path / f"v_{fps}.{args[-1]}"
        assert main(["render", str(walk), "--fps", str(fps), "--out", str(out), *args]) == 0
        expected = int(math.floor((t[-1] - t[0]) * fps + 1e-9)) + 1
        frames = iio.imread(out)
        assert frames.shape == (expected, 480, 640, 3)
        assert float(np.ptp(frames[-1])) > 0


# ---- bad input ---------------------------------------------------------------------------------

def test_bad_inputs_give_one_line_errors(walk: Path, tmp_path: Path, capsys):
    bad_ref = tmp_path / "ref.csv"
    bad_ref.write_text("gait_cycle_pct,variable,mean,sd\n"
                       + "".join(f"{p},knee_valgus_deg,0,1\n" for p in range(101)))
    no_cols = tmp_path / "cols.csv"
    no_cols.write_text("pct,variable,mean\n0,knee_flexion_deg,1\n")
    (tmp_path / "empty").mkdir()
    cases = [
        (["analyze", str(tmp_path / "missing")], "does not exist"),
        (["analyze", str(tmp_path / "empty")], "has no timeseries.csv"),
        (["analyze", str(walk), "--skip-strides", "20", "--no-figures"],
         "too few strides to analyse"),
        (["analyze", str(walk), "--reference", str(bad_ref), "--no-figures"],
         "unknown variables: knee_valgus_deg"),
        (["analyze", str(walk), "--reference", str(no_cols), "--no-figures"],
         "lacks the columns gait_cycle_pct, sd"),
        (["render", str(tmp_path / "empty")], "has no timeseries.csv"),
    ]
    for argv, message in cases:
        assert main(argv) == 2, argv
        err = capsys.readouterr().err
        assert message in err and err.count("\n") == 1, err
    with pytest.raises(ConfigError, match="too few strides"):
        from geyer_env.analysis.report import Analysis

        Analysis(walk, skip_strides=20)
