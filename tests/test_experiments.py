"""Short versions of the experiment scripts, so that they cannot rot."""

from __future__ import annotations

import csv
import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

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


def _png_has_ink(path: Path) -> bool:
    import matplotlib.image as mpimg

    img = mpimg.imread(path)
    return img.shape[0] > 200 and float(img[..., :3].std()) > 0.05


def test_spasticity_example_short(tmp_path: Path) -> None:
    out = tmp_path / "sp"
    r = run("spasticity.py", "--short", "--out", str(out), cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    res = json.loads((out / "spasticity.json").read_text())
    rows = {row["name"]: row for row in res["runs"]}
    healthy, sp0, sp1 = rows["healthy"], rows["spastic-seed0"], rows["spastic-seed1"]
    assert not healthy["fell"] and not sp0["fell"]
    # spastic plantarflexors: more SOL and GAS drive, a plantarflexed (equinus) foot at heel
    # strike and less dorsiflexion in stance than the healthy gait of the same reflexes
    assert sp0["sol_mean_stim"] > healthy["sol_mean_stim"] + 0.05
    assert sp0["gas_mean_stim"] > healthy["gas_mean_stim"] + 0.05
    assert sp0["ankle_heel_strike_angle_deg"] < healthy["ankle_heel_strike_angle_deg"] - 5.0
    assert sp0["ankle_peak_dorsiflexion_stance_deg"] < healthy["ankle_peak_dorsiflexion_stance_deg"]
    # the random factor is seeded: two seeds walk differently, each recorded with its seed
    assert (sp0["seed"], sp1["seed"]) == (0, 1) and sp0["speed_m_s"] != sp1["speed_m_s"]
    # the sweep's condition files are the shipped condition with only velocity_gain changed
    text = (out / "conditions" / "spastic-gain-0.4.toml").read_text()
    assert "velocity_gain = 0.4" in text and "k = 1.3" in text
    assert "| spastic-seed0 |" in r.stdout and _png_has_ink(out / "spasticity.png")
    again = run("spasticity.py", "--out", str(out), "--replot", "--figure",
                str(tmp_path / "again.png"), cwd=tmp_path)
    assert again.returncode == 0, again.stderr
    assert _png_has_ink(tmp_path / "again.png")


def test_exo_aged_example_short(tmp_path: Path) -> None:
    """The thesis' trio: its aged sets push off at the time the shipped profile assumes; each is
    re-adapted with the device and, as the control, without it (real studies on SQLite, the
    stop rule's flags and CMA-ES' step passed on, each study's state recorded); the default
    re-adaptation of this trio is TPE's, which takes no step."""
    out = tmp_path / "exo"
    r = run("exo_aged.py", "--trio", "force", "--short", "--out", str(out), "--adapt-trials",
            "2", "--adapt-converge", "--adapt-sampler", "cmaes", "--adapt-sigma0", "0.05",
            cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    res = json.loads((out / "exo_aged.json").read_text())
    assert res["adapt_trials"] == 2 and res["adapt_converge"] == {"window": 1300, "tol": 0.01}
    assert res["adapt_sigma0"] == 0.05 and res["adapt_sampler"] == "cmaes"
    adapted = [row for row in res["runs"] if row.get("adapted_from")]
    assert sorted(row["name"] for row in adapted) == [
        f"aged-1.3-thesis-exo{p}-adapted" for p in (0, 10)]  # --short: the last aged run
    for row in adapted:
        cmd = row["optimize_command"]
        assert "--converge-window 1300 --converge-tol 0.01" in cmd and "--trials 2" in cmd
        assert "--duration 1 " in cmd and "--condition aged" in cmd
        assert ("exo-ankle-10Nm.toml" in cmd) == (row["peak_torque_Nm"] == 10.0)
        assert row["study_trials"] == 2 and row["study_converged"] is None  # 2 < the window
        assert Path(row["params"]).is_file() and "time_alive_s" in row
        # the step reaches the re-adaptation study, which records it
        assert row["study_sigma0"] == 0.05 and "--sampler cmaes" in cmd
        assert "--sigma0 0.05" in cmd
    no_cap = run("exo_aged.py", "--short", "--out", str(out), "--adapt-converge", cwd=tmp_path)
    assert no_cap.returncode != 0 and "--adapt-converge needs --adapt-trials" in no_cap.stderr
    tpe_step = run("exo_aged.py", "--trio", "force", "--short", "--out", str(out),
                   "--adapt-trials", "2", "--adapt-sigma0", "0.05", cwd=tmp_path)
    assert tpe_step.returncode != 0 and "--adapt-sigma0 is CMA-ES' step" in tpe_step.stderr
    for bad in ("0.9", "nan"):
        wide = run("exo_aged.py", "--short", "--out", str(out), "--adapt-trials", "2",
                   "--adapt-sampler", "cmaes", "--adapt-sigma0", bad, cwd=tmp_path)
        assert wide.returncode == 2 and "outside [0.0001, 0.5]" in wide.stderr, wide.stderr
    # the trio's own re-adaptation (TPE, as its aged sets were found): no step passed or
    # recorded; one real study, run by the function the script calls
    sys.path.insert(0, str(REPO / "experiments"))
    import aged_vs_young
    from exo_aged import adapt, exo_torque_by_phase, runs

    tpe_out = tmp_path / "tpe"
    trio = aged_vs_young.trio("force")
    runs(1.0, (0.0, 10.0), tpe_out, trio)  # writes the exo condition files
    how = dict(aged_vs_young.ADAPTATION["force"])
    assert how["sampler"] == "tpe"
    tpe = adapt("aged-1.3", trio["aged-1.3"], 10.0, 2, tpe_out, how, converge=True, trial_s=1.0)
    assert tpe["study_sigma0"] is None and "--sigma0" not in tpe["optimize_command"]
    assert "--sampler tpe" in " ".join(tpe["optimize_command"])
    assert tpe["study_trials"] == 2 and Path(tpe["params"]).is_file()
    assert res["sets"] == {"young": "young-1.3-thesis", "aged-1.0": "aged-1.0-thesis",
                           "aged-1.3": "aged-1.3-thesis"}
    rows = {row["name"].replace("-thesis", ""): row for row in res["runs"]}
    assert not rows["young"]["fell"]
    for model in ("aged-1.0", "aged-1.3"):
        bare, exo = rows[f"{model}-exo0"], rows[f"{model}-exo10"]
        assert "device_mean_power_W" not in bare and "--condition aged" in bare["command"]
        # the device pushes the ankle into plantarflexion at push-off: positive net work
        assert exo["device_mean_power_W"] > 0 and exo["device_work_per_stride_J"] > 0
    # the device torque over its gait phase follows the declared profile: 10 N m at 48 %
    phase, tau = exo_torque_by_phase(out / "aged-1.3-thesis-exo10")
    assert 47.0 <= phase[int(np.nanargmax(tau))] <= 49.0
    assert abs(float(np.nanmax(tau)) - 10.0) < 0.5 and abs(float(np.nanmean(tau[70:]))) < 1e-9
    assert "| aged-1.3-thesis-exo10 |" in r.stdout and _png_has_ink(out / "exo_aged.png")
    again = run("exo_aged.py", "--out", str(out), "--replot", "--figure",
                str(tmp_path / "again.png"), cwd=tmp_path)
    assert again.returncode == 0, again.stderr
    assert _png_has_ink(tmp_path / "again.png")


def test_aged_fitness_experiment_short(tmp_path: Path) -> None:
    # two trials per study: each study's best is its start, young-1.3-thesis, which falls under aged
    out = tmp_path / "af"
    r = run("aged_fitness.py", "--seeds", "3", "--trials", "2", "--trial-duration", "2",
            "--short", "--out", str(out), cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    res = json.loads((out / "aged_fitness.json").read_text())
    (row,) = res["seeds"]
    assert row["seed"] == 3 and "aged-1.0 fell at 1.9" in row["error"]
    for name in ("young", "aged-1.0", "aged-1.3"):
        cmd = row["optimize_commands"][name]
        assert "--effort umberger" in cmd and "--seed 3" in cmd
        assert ("--condition aged" in cmd) == name.startswith("aged")
        assert (out / "seed-3" / f"{name}.toml").is_file()
    assert "| 3 | aged-1.0 fell at 1.9" in r.stdout


def test_aged_fitness_pools_only_trios_that_keep_their_target_speeds() -> None:
    sys.path.insert(0, str(REPO / "experiments"))
    import aged_fitness as af

    assert af.off_target({"young": 1.33, "aged-1.0": 1.049, "aged-1.3": 1.2}) == {"aged-1.3": 1.2}
    assert af.off_target({"young": 1.249, "aged-1.0": 0.95}) == {"young": 1.249}
    trio = {"speed_m_s": {"young": 1.31, "aged-1.0": 1.322, "aged-1.3": 1.29},
            "cadence_steps_per_min": {"young": 90.0, "aged-1.0": 91.0, "aged-1.3": 92.0},
            "step_length_m": {"young": 0.85, "aged-1.0": 0.86, "aged-1.3": 0.84},
            "confirmed": {"aged-1.0": 9, "aged-1.3": 10}, "study": "s.json"}
    rows = [{"seed": 1, **trio, "off_target": {}},
            {"seed": 4, **trio, "off_target": af.off_target(trio["speed_m_s"])},
            {"seed": 2, "error": "aged-1.0 fell at 2.1 s"}]
    assert [r["seed"] for r in af.pooled(rows)] == [1]
    md = af.markdown(rows, "umberger")
    assert "| 4 (off target, not pooled: aged-1.0 1.322 m/s) | 9/23 | 10/23 |" in md
    assert "| 2 | aged-1.0 fell at 2.1 s |" in md


def test_aged_fitness_local_readaptation_starts_the_aged_studies_from_the_young_set(
        tmp_path: Path) -> None:
    import optuna

    from geyer_env.controllers import params as pr

    out = tmp_path / "af"
    r = run("aged_fitness.py", "--seeds", "4", "--trials", "1", "--aged-trials", "2",
            "--trial-duration", "2", "--short", "--readapt", "local", "--limit-penalty", "2",
            "--aged-condition", "weak-plantarflexors", "--parallel", "2", "--out", str(out),
            "--aged-space", str(REPO / "experiments" / "spaces" / "trunk-held.toml"), cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    res = json.loads((out / "aged_fitness_local.json").read_text())
    assert res["readapt"] == "local" and res["gait_measures"] == {"--limit-penalty": 2.0}
    (row,) = res["seeds"]
    young = out / "seed-4" / "young.toml"
    assert "--sampler tpe" in row["optimize_commands"]["young"]
    assert "--condition" not in row["optimize_commands"]["young"]
    assert res["aged_conditions"] == ["weak-plantarflexors"]
    for name in ("aged-1.0", "aged-1.3"):
        cmd = row["optimize_commands"][name]
        assert f"--params {young}" in cmd and "--sampler cmaes" in cmd
        assert "--limit-penalty 2" in cmd and "--trials 2" in cmd
        study = optuna.load_study(study_name=f"{name}-local-umberger-s4",
                                  storage=f"sqlite:///{out / 'seed-4' / 'studies'}"
                                          f"/{name}-local.db")
        assert study.user_attrs["start_reflex"] == pr.load(str(young)).reflex
        assert study.user_attrs["w_limit"] == 2.0 and len(study.trials) == 2
        assert "--condition aged --condition weak-plantarflexors" in cmd
        assert [c["name"] for c in study.user_attrs["conditions"]] == ["aged",
                                                                       "weak-plantarflexors"]
        # --aged-space: the aged studies search all of Table I but theta_ref, which keeps the
        # young set's value in every trial
        assert "trunk-held.toml" in cmd
        space = study.user_attrs["space"]
        assert "theta_ref" not in space and len(space) == 21
        assert {t.params.get("theta_ref") for t in study.trials} == {None}
    young_study = optuna.load_study(study_name="young-umberger-s4",
                                    storage=f"sqlite:///{out / 'seed-4' / 'studies'}/young.db")
    assert "theta_ref" in young_study.user_attrs["space"]


@pytest.mark.slow  # exploratory research; its script's short run stays in CI
def test_aged_fitness_aged_start_and_space_change_only_the_aged_studies(tmp_path: Path) -> None:
    import math

    import optuna

    from geyer_env.controllers import params as pr

    out = tmp_path / "af"
    lean = REPO / "experiments" / "params" / "young-1.3-lean4.toml"
    r = run("aged_fitness.py", "--seeds", "5", "--trials", "1", "--trial-duration", "2",
            "--short", "--aged-start", str(lean), "--aged-space",
            str(REPO / "experiments" / "spaces" / "trunk-held.toml"), "--parallel", "3",
            "--out", str(out), cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    res = json.loads((out / "aged_fitness.json").read_text())
    assert res["aged_start"] == str(lean) and res["start"] == "young-1.3-thesis"
    young = pr.load("young-1.3-thesis").reflex

    def study(name: str) -> optuna.Study:
        return optuna.load_study(study_name=f"{name}-umberger-s5",
                                 storage=f"sqlite:///{out / 'seed-5' / 'studies'}/{name}.db")

    assert study("young").user_attrs["start_reflex"] == young
    for name in ("aged-1.0", "aged-1.3"):
        start = study(name).user_attrs["start_reflex"]
        assert start["theta_ref"] == pytest.approx(young["theta_ref"] + math.radians(4.0))
        assert {k: v for k, v in start.items() if k != "theta_ref"} == \
            {k: v for k, v in young.items() if k != "theta_ref"}
        assert "theta_ref" not in study(name).user_attrs["space"]
    r = run("aged_fitness.py", "--aged-start", str(lean), "--readapt", "local", cwd=tmp_path)
    assert r.returncode != 0 and "--aged-start is for --readapt global" in r.stderr


def _study_json(path: Path, verdicts: dict[str, list[bool]], young_step: float,
                aged_step: float) -> Path:
    """A study.json in the layout aged_vs_young.py writes, with chosen verdicts."""
    trends = [{"metric": f"m{i}", "expected": "increase",
               "aged-1.0_confirmed": v10, "aged-1.3_confirmed": v13}
              for i, (v10, v13) in enumerate(zip(verdicts["aged-1.0"], verdicts["aged-1.3"],
                                                 strict=True))]
    st = {"young": {"step_length_m": young_step, "cadence_steps_per_min": 90.0},
          "aged-1.0": {"step_length_m": 0.7, "cadence_steps_per_min": 85.0},
          "aged-1.3": {"step_length_m": aged_step, "cadence_steps_per_min": 90.0 * young_step
                       / aged_step}}
    path.mkdir(parents=True)
    (path / "study.json").write_text(json.dumps({"trends": trends, "spatiotemporal": st}))
    return path


def test_trend_consensus_counts_the_studies_confirming_each_trend(tmp_path: Path) -> None:
    a = _study_json(tmp_path / "a", {"aged-1.0": [True, True, False, False],
                                     "aged-1.3": [True, False, False, True]}, 0.9, 0.85)
    b = _study_json(tmp_path / "b", {"aged-1.0": [True, False, False, True],
                                     "aged-1.3": [True, False, True, True]}, 0.8, 0.9)
    c = _study_json(tmp_path / "c", {"aged-1.0": [True, True, False, False],
                                     "aged-1.3": [False, False, True, True]}, 0.8, 0.75)
    out, js = tmp_path / "c.md", tmp_path / "c.json"
    r = run("trend_consensus.py", str(a), str(b / "study.json"), str(c), "--out", str(out),
            "--json", str(js), cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    res = json.loads(js.read_text())
    assert [row["aged-1.0_n"] for row in res["rows"]] == [3, 2, 0, 1]
    assert [row["aged-1.3_n"] for row in res["rows"]] == [2, 0, 2, 3]
    p10, p13 = res["pooled"]["aged-1.0"], res["pooled"]["aged-1.3"]
    assert p10["counts"] == [2, 2, 2] and (p10["unanimous"], p10["majority"], p10["never"]) \
        == (1, 2, 1)
    assert p13["counts"] == [2, 3, 2] and (p13["unanimous"], p13["majority"], p13["never"]) \
        == (1, 3, 1)
    assert p13["mean"] == pytest.approx(7 / 3)
    assert [s["shorter_and_more_frequent"] for s in res["steps"]] == [True, False, True]
    assert "| m0 | increase | YYY | 3/3 | YY. | 2/3 |" in out.read_text()
    assert res["posture"] is None  # no trend values, no trunk lean: no posture section
    assert res["metabolic_cost"] is None  # no summary.json beside the study.json
    bad = tmp_path / "bad.json"
    bad.write_text("{}")
    r = run("trend_consensus.py", str(a), str(bad), cwd=tmp_path)
    assert r.returncode != 0 and "not a study.json" in r.stderr


def test_trend_consensus_relates_the_trends_to_the_trunk_lean(tmp_path: Path) -> None:
    # metric m0 grows with the aged-minus-young lean, m1 falls with it; study b gives its
    # leans in the spatio-temporal table, study a only in MODEL/cycles.csv (older studies)
    def study(name: str, lean: dict[str, float], m0: dict, m1: dict, table: bool) -> Path:
        d = tmp_path / name
        d.mkdir()
        trends = [{"metric": m, "expected": "increase", **v,
                   **{f"{a}_confirmed": v[a] > v["young"] for a in ("aged-1.0", "aged-1.3")}}
                  for m, v in (("m0", m0), ("m1", m1))]
        st = {n: {"step_length_m": 0.8, "cadence_steps_per_min": 90.0} for n in lean}
        for n, x in lean.items():
            if table:
                st[n]["trunk_lean_mean_deg"] = x
            else:  # a mean cycle whose mean is x - 1/101 (the same offset for every model)
                (d / n).mkdir()
                rows = ["gait_cycle_pct,variable,mean,sd,n_cycles,side"]
                rows += [f"{p},trunk_forward_lean_deg,{x + (1 if p % 2 else -1)},0,4,both"
                         for p in range(101)]
                rows += [f"{p},trunk_forward_lean_deg,99,0,2,r" for p in range(101)]
                (d / n / "cycles.csv").write_text("\n".join(rows) + "\n")
        (d / "study.json").write_text(json.dumps({"trends": trends, "spatiotemporal": st}))
        return d

    a = study("a", {"young": 8.0, "aged-1.0": 4.0, "aged-1.3": 10.0},
              {"young": 30.0, "aged-1.0": 26.0, "aged-1.3": 31.0},
              {"young": 5.0, "aged-1.0": 6.0, "aged-1.3": 4.0}, table=False)
    b = study("b", {"young": 9.0, "aged-1.0": 6.0, "aged-1.3": 9.0},
              {"young": 30.0, "aged-1.0": 28.0, "aged-1.3": 29.5},
              {"young": 5.0, "aged-1.0": 5.5, "aged-1.3": 5.2}, table=True)
    js, md = tmp_path / "c.json", tmp_path / "c.md"
    r = run("trend_consensus.py", str(a), str(b), "--json", str(js), "--out", str(md),
            cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    p = json.loads(js.read_text())["posture"]
    assert p["d_lean_deg"] == pytest.approx([-4.0, 2.0, -3.0, 0.0])
    assert (p["n_forward"], p["n_back"]) == (1, 3)  # equal lean counts as not forward
    m0, m1 = p["rows"]
    assert m0["r"] == pytest.approx(float(np.corrcoef([-4, 2, -3, 0], [-4, 1, -2, -0.5])[0, 1]))
    assert m0["r"] > 0.9 and m1["r"] < -0.9
    assert (m0["confirmed_forward"], m0["confirmed_back"]) == (1, 0)
    assert (m1["confirmed_forward"], m1["confirmed_back"]) == (0, 3)
    assert p["mean_confirmed_forward"] == 1.0 and p["mean_confirmed_back"] == 1.0
    assert "| m0 | +0.9" in md.read_text() and "| 1 | 8.0 | -4.0 | +2.0 |" in md.read_text()


def test_trend_consensus_scores_the_trends_against_the_young_models_spread(
        tmp_path: Path) -> None:
    # m0 (expected increase) and m1 (expected decrease); studies a and d share their young
    # model, so three distinct young models set SD_young
    young = {"a": (10.0, 5.0), "b": (12.0, 4.0), "c": (14.0, 6.0), "d": (10.0, 5.0)}
    aged = {"a": ((13.0, 4.5), (9.0, 5.5)), "b": ((12.5, 2.0), (12.0, 4.0)),
            "c": ((10.0, 6.5), (17.0, 5.9)), "d": ((10.5, 2.5), (11.0, 5.0))}
    paths = []
    for name, y in young.items():
        trends = []
        for i, (m, exp) in enumerate((("m0", "increase"), ("m1", "decrease"))):
            v = {"young": y[i], "aged-1.0": aged[name][0][i], "aged-1.3": aged[name][1][i]}
            g = 1 if exp == "increase" else -1
            trends.append({"metric": m, "expected": exp, **v,
                           **{f"{a}_confirmed": g * (v[a] - v["young"]) > 0
                              for a in ("aged-1.0", "aged-1.3")}})
        d = tmp_path / name
        d.mkdir()
        st = {n: {"step_length_m": 0.8, "cadence_steps_per_min": 90.0}
              for n in ("young", "aged-1.0", "aged-1.3")}
        (d / "study.json").write_text(json.dumps({"trends": trends, "spatiotemporal": st}))
        cot = {"young": 3.5, "aged-1.0": 3.0 if name == "d" else 5.25, "aged-1.3": 4.2}
        for model, c in cot.items():  # the models' summary.json beside the study.json
            (d / model).mkdir()
            (d / model / "summary.json").write_text(json.dumps(
                {"cost_of_transport_umberger_J_per_kg_m": c}))
        paths.append(str(d))
    js, md = tmp_path / "n.json", tmp_path / "n.md"
    r = run("trend_consensus.py", *paths, "--json", str(js), "--out", str(md), cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    nf = json.loads(js.read_text())["noise"]
    assert nf["n_young"] == 3
    sd0, sd1 = np.std([10, 12, 14], ddof=1), np.std([5, 4, 6], ddof=1)   # 2.0, 1.0
    assert [row["sd_young"] for row in nf["rows"]] == pytest.approx([sd0, sd1])
    # six ordered pairs of distinct young models: a->b confirms m0 and m1 (2), b->a none (0),
    # a->c m0 (1), c->a m1 (1), b->c m0 (1), c->b m1 (1)
    assert sorted(nf["null_counts"]) == [0, 1, 1, 1, 1, 2]
    assert nf["null_mean"] == pytest.approx(1.0)
    m0, m1 = nf["rows"]
    assert m0["aged-1.0_effect"] == pytest.approx([1.5, 0.25, -2.0, 0.25])
    assert m1["aged-1.0_effect"] == pytest.approx([0.5, 2.0, -0.5, 2.5])
    assert m0["aged-1.0_beyond"] == 1 and m1["aged-1.0_beyond"] == 2
    assert m0["aged-1.3_effect"] == pytest.approx([-0.5, 0.0, 1.5, 0.5])
    assert nf["summary"]["aged-1.0"]["beyond_counts"] == [1, 1, 0, 1]
    s10 = nf["summary"]["aged-1.0"]   # mean effects: m0 0.0, m1 +1.125
    assert (s10["robust_confirmed"], s10["robust_contradicted"]) == (1, 0)
    assert s10["mean_confirmed"] == 1   # m0's mean effect is 0: not confirmed
    assert "| m0 | 2 | +0.00 | 1/4 |" in md.read_text()
    mc = json.loads(js.read_text())["metabolic_cost"]
    assert mc["higher"] == {"aged-1.0": 3, "aged-1.3": 4}
    assert mc["median_ratio"]["aged-1.0"] == pytest.approx(1.5)   # 1.5, 1.5, 1.5, 0.857
    assert mc["ratio"]["aged-1.3"] == pytest.approx([1.2] * 4)
    assert "| 4 | 3.50 / 3.00 / 4.20 | 0.86 | 1.20 |" in md.read_text()


def test_reflex_shifts_counts_the_parameter_changes_of_the_aged_models(tmp_path: Path) -> None:
    # three studies; G_TA rises in every aged model, G_SOL falls in aged-1.0 only; study c's
    # aged-1.3 has l_off_TA at the Table I search bound 0.80
    young_ta = {"a": 1.0, "b": 1.2, "c": 1.4}
    paths = []
    for name, ta in young_ta.items():
        d = tmp_path / name
        d.mkdir()
        sets = {"young": {"G_TA": ta}, "aged-1.0": {"G_TA": ta + 0.5, "G_SOL": 1.0},
                "aged-1.3": {"G_TA": ta + 0.3, "l_off_TA": 0.80 if name == "c" else 0.71}}
        files = {}
        for model, values in sets.items():
            f = d / f"{model}.toml"
            f.write_text("[reflex]\n" + "".join(f"{k} = {v}\n" for k, v in values.items()))
            files[model] = str(f)
        (d / "study.json").write_text(json.dumps({"trends": [], "spatiotemporal": {},
                                                  "sets": files}))
        paths.append(str(d))
    js, md = tmp_path / "s.json", tmp_path / "s.md"
    r = run("reflex_shifts.py", *paths, "--json", str(js), "--out", str(md), cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    res = json.loads(js.read_text())
    assert (res["n"], res["n_young"]) == (3, 3)
    rows = {row["name"]: row for row in res["rows"]}
    ta = rows["G_TA"]
    assert ta["sd_young"] == pytest.approx(0.2) and ta["young_median"] == pytest.approx(1.2)
    assert (ta["aged-1.0"]["up"], ta["aged-1.0"]["down"]) == (3, 0)
    assert ta["aged-1.0"]["median_change"] == pytest.approx(0.5)
    assert ta["aged-1.0"]["median_change_sd"] == pytest.approx(2.5)
    sol = rows["G_SOL"]  # Table I 1.2 -> 1.0 in aged-1.0; unchanged in aged-1.3
    assert (sol["aged-1.0"]["down"], sol["aged-1.3"]["up"], sol["aged-1.3"]["down"]) == (3, 0, 0)
    assert sol["aged-1.0"]["median_change_sd"] is None  # every young set has Table I's G_SOL
    assert (rows["l_off_TA"]["aged-1.3"]["at_low"], rows["l_off_TA"]["aged-1.3"]["at_high"]) \
        == (0, 1)
    assert res["rows"][0]["name"] == "G_TA"  # the most one-sided change first
    assert "| G_TA | 1.2 (1–1.4) | 3 / 0 | +0.5 (+2.5) | 0 / 0 |" in md.read_text()
    no_sets = tmp_path / "x"
    no_sets.mkdir()
    (no_sets / "study.json").write_text(json.dumps({"trends": [], "spatiotemporal": {}}))
    r = run("reflex_shifts.py", str(no_sets), cwd=tmp_path)
    assert r.returncode != 0 and "names no 'sets'" in r.stderr


def _cycles_csv(path: Path, curves: dict[str, np.ndarray]) -> None:
    """A cycles.csv with the given mean curves on side 'both' (and a decoy on side 'r')."""
    path.parent.mkdir(parents=True, exist_ok=True)
    rows = ["gait_cycle_pct,variable,mean,sd,n_cycles,side"]
    for var, y in curves.items():
        rows += [f"{p},{var},{y[p]:.6g},0,10,both" for p in range(101)]
        rows += [f"{p},{var},99,0,5,r" for p in range(101)]
    path.write_text("\n".join(rows) + "\n")


def test_power_distribution_reads_the_phase_peaks_of_every_model(tmp_path: Path) -> None:
    from geyer_env.analysis.reference import default_root

    pct = np.arange(101)

    def bump(at: float, height: float) -> np.ndarray:
        return height * np.exp(-0.5 * ((pct - at) / 4.0) ** 2)

    def model(h1: float, h3: float, knee: float, a2: float) -> dict[str, np.ndarray]:
        return {"hip_power_W_per_kg": bump(10, h1) + bump(60, h3) - bump(40, 1.0),
                "knee_power_W_per_kg": bump(20, knee) - bump(55, 2.0),
                "ankle_power_W_per_kg": bump(52, a2) - bump(30, 0.5)}

    study = tmp_path / "s"
    for name, args in (("young", (0.5, 3.0, 0.4, 2.0)), ("aged-1.0", (0.8, 2.0, 0.3, 2.5)),
                       ("aged-1.3", (0.4, 1.0, 0.6, 1.0))):
        _cycles_csv(study / name / "cycles.csv", model(*args))
    js = tmp_path / "p.json"
    r = run("power_distribution.py", str(study), "--json", str(js), cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    res = json.loads(js.read_text())
    young = res["rows"][0]["peaks"]["young"]
    assert young["H1"] == {"W_per_kg": pytest.approx(0.5, abs=1e-3), "at_pct": 10.0}
    assert young["H3"] == {"W_per_kg": pytest.approx(3.0, abs=1e-3), "at_pct": 60.0}
    assert young["A2"]["W_per_kg"] == pytest.approx(2.0, abs=1e-3)
    assert young["K_gen"]["at_pct"] == 20.0
    assert res["aged_larger_than_young"]["aged-1.0"] == {"H1": 1, "H3": 0, "K_gen": 0, "A2": 1}
    assert res["aged_larger_than_young"]["aged-1.3"] == {"H1": 0, "H3": 0, "K_gen": 1, "A2": 0}
    assert "| 1 | young | 0.50 (10 %) | 3.00 (60 %) |" in r.stdout
    root = default_root()
    if root is not None:  # the human rows come from the reference files themselves
        hip = {}
        with (root / "schreiber2019" / "tidy_C4_self_selected.csv").open() as f:
            for row in csv.DictReader(f):
                if row["variable"] == "hip_power_W_per_kg":
                    hip[int(float(row["gait_cycle_pct"]))] = float(row["mean"])
        human = res["human"]["humans, self-selected (1.10 m/s)"]
        assert human["H3"]["W_per_kg"] == pytest.approx(max(hip[p] for p in range(40, 76)))
        assert 0 < human["H1"]["W_per_kg"] < human["H3"]["W_per_kg"]
    (study / "aged-1.3" / "cycles.csv").unlink()
    r = run("power_distribution.py", str(study), cwd=tmp_path)
    assert r.returncode != 0 and "does not exist" in r.stderr


def test_young_power_survey_rewalks_the_best_trials_of_a_study(tmp_path: Path) -> None:
    # a real two-trial study from young-1.3-thesis (trial 0 is the start set itself, which walks at
    # 1.30 m/s); the survey rebuilds its trials, walks and reads their power bursts
    import optuna

    db = tmp_path / "young.db"
    env = dict(os.environ, PYTHONPATH=str(REPO))
    r = subprocess.run([sys.executable, "-m", "geyer_env.cli", "optimize", "--study", "ys",
                        "--storage", f"sqlite:///{db}", "--sampler", "random", "--trials", "2",
                        "--workers", "1", "--duration", "2", "--target-speed", "1.3",
                        "--params", "young-1.3-thesis", "--seed", "1", "--quiet"],
                       capture_output=True, text=True, env=env, timeout=600, cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    out = tmp_path / "survey"
    r = run("young_power_survey.py", str(db), "--top", "2", "--duration", "10", "--out",
            str(out), cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    res = json.loads((out / "survey.json").read_text())
    study = optuna.load_study(study_name="ys", storage=f"sqlite:///{db}")
    best = sorted((t for t in study.trials if t.value is not None),
                  key=lambda t: (-t.value, t.number))
    assert [row["trial"] for row in res["rows"]] == [t.number for t in best]
    start = [row for row in res["rows"] if row["trial"] == 0][0]
    assert not start["fell"] and abs(start["speed_m_s"] - 1.3) < 0.05
    walk = next(out.glob("*-ys-t0")) / "walk"
    sys.path.insert(0, str(REPO / "experiments"))
    import power_distribution as pdist

    assert start["peaks"] == pdist.peaks(pdist.read_curves(walk / "cycles.csv"))
    hip = max(start["peaks"]["H1"]["W_per_kg"], start["peaks"]["H3"]["W_per_kg"])
    assert start["hip_to_ankle"] == pytest.approx(hip / start["peaks"]["A2"]["W_per_kg"])
    assert res["summary"]["n_walked"] == 2 and res["summary"]["n_on_target"] >= 1
    # the gait measures next to adults': from the walk's own metrics and mean cycle
    metrics = json.loads((walk / "metrics.json").read_text())
    for key in ("cadence_steps_per_min", "step_length_m", "head_acc_rms_ap_m_s2"):
        assert start[key] == metrics[key] is not None
    assert start["hip_rom_deg"] == metrics["peaks"]["hip_range_of_motion"]["value"]
    grf = [float(row["mean"]) for row in csv.DictReader((walk / "cycles.csv").open())
           if row["variable"] == "grf_vertical_BW" and row["side"] == "both"]
    assert start["grf_vertical_peak_bw"] == max(grf) > 1.0

    # the early-stance hip burst of the same walks, split into moment and speed (P = M omega)
    js = tmp_path / "early.json"
    r = run("early_stance_hip.py", str(out), "--json", str(js), cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    early = json.loads(js.read_text())
    row = [w for w in early["rows"] if w["walk"] == str(walk)][0]
    assert row["H1"] == pytest.approx(start["peaks"]["H1"]["W_per_kg"])
    assert row["H1_at_pct"] == start["peaks"]["H1"]["at_pct"]
    assert row["moment_at_H1"] * row["omega_at_H1"] == pytest.approx(row["H1"], rel=1e-12)
    assert row["reflex"] == start["reflex"]  # read back from the trial's params.toml

    def curve(variable: str) -> list[float]:
        return [float(x["mean"]) for x in csv.DictReader((walk / "cycles.csv").open())
                if x["variable"] == variable and x["side"] == "both"]

    ap = curve("grf_anteroposterior_BW")
    assert row["braking_peak_bw"] == pytest.approx(-min(ap[:31])) and row["braking_peak_bw"] > 0
    assert row["moment_peak_0_30"] == max(curve("hip_extension_moment_Nm_per_kg")[:31])
    assert len(early["rows"]) == sum(not w["fell"] for w in res["rows"])
    assert "| M at H1 [N m/kg] |" in r.stdout
    for adult in early["adults"].values():  # adults' hip moment in loading response is small
        assert 0 < adult["moment_peak_0_30"] < 1.0 and adult["trunk_pitch_rise_deg"] < 2.0
    r = run("early_stance_hip.py", str(tmp_path), cwd=tmp_path)  # no */walk folders there
    assert r.returncode != 0 and "not a young_power_survey output" in r.stderr


def test_young_power_survey_summary_ranks_the_ratio() -> None:
    sys.path.insert(0, str(REPO / "experiments"))
    import young_power_survey as yps

    rows = [{"fell": False, "speed_m_s": 1.3 + d, "hip_to_ankle": h, "fitness": f,
             "reflex": {"G_HFL": g, "k_p": 1.0}}
            for d, h, f, g in ((0.0, 2.0, 80.0, 0.5), (0.02, 0.8, 70.0, 0.1),
                               (-0.04, 1.5, 75.0, 0.3), (0.2, 0.1, 90.0, 0.0))]
    rows.append({"fell": True, "fitness": 10.0, "reflex": {"G_HFL": 0.2, "k_p": 1.0}})
    s = yps.summarise(rows, 1.3)
    assert (s["n_walked"], s["n_fell"], s["n_on_target"]) == (5, 1, 3)  # 1.5 m/s is off target
    assert (s["ratio_min"], s["ratio_median"], s["ratio_max"]) == (0.8, 1.5, 2.0)
    assert s["n_ratio_below_1"] == 1
    assert s["rho_fitness"] == pytest.approx(1.0) and s["rho_reflex"]["G_HFL"] == pytest.approx(1.0)
    assert s["rho_reflex"]["k_p"] is None  # constant: no correlation


#: The optima of three optimiser seeds of the young gait (issue 17 item 5), each study run on
#: to the stop rule
YOUNG_SEEDS = [REPO / "experiments" / "params" / f"young-1.3-seed{s}.toml" for s in (1, 2, 3)]
#: The same seeds' sets of the first 1,396 trials: the starts of the converged studies
YOUNG_SEEDS_1396 = [REPO / "experiments" / "human_gait" / f"young-1.3-seed{s}-1396.toml"
                    for s in (1, 2, 3)]


def test_the_young_seed_sets_at_one_budget_share_model_objective_and_each_walk_1_3() -> None:
    """The three 1,396-trial seed files are one search run from three optimiser seeds: same
    model variant, contact, objective, start, space and trial budget, seeds 1, 2, 3, different
    reflexes; each walks 20 s at 1.3 +- 0.05 m/s without a fall."""
    import re

    from geyer_env.controllers import params as pr
    from geyer_env.fitness import Task

    texts = [f.read_text() for f in YOUNG_SEEDS_1396]
    sets = [pr.load(f) for f in YOUNG_SEEDS_1396]
    assert all(p.options == sets[0].options for p in sets)
    assert sets[0].options["muscle_set"] == "rf_bfsh" and sets[0].options["foot_contact"] == "pad"
    budgets = set()
    for seed, text in enumerate(texts, start=1):
        assert f"study 'young-rfbt1-seed{seed}'" in text and f"seed {seed}\n" in text
        assert "objective gait" in text and "target speed 1.3 m/s, duration 20.0 s" in text
        assert "starting set 'start-gh2010-rf-bfsh-pad'" in text
        budgets.add(int(re.search(r"best of its first (\d+) trials", text).group(1)))
    assert len(budgets) == 1, f"seed files at different budgets {budgets}"
    for i in range(3):
        for j in range(i + 1, 3):
            assert sets[i].reflex != sets[j].reflex
    for p in sets:
        res, speed = _walk(p, task=Task(1.3, 20.0, objective="gait"), duration=20.0,
                           record_every=20)
        assert not res.fell and abs(speed - 1.3) < 0.05, (p.name, res.fall_reason, speed)


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_the_shipped_young_seed_is_its_converged_study_and_walks_60s_at_1_3(seed: int) -> None:
    """experiments/params/young-1.3-seedS.toml is the best that walks 60 s of the study
    young-1.3-seedS-cont (the copy in experiments/human_gait under the shipping header): that
    study started from exactly the 1,396-trial set of the same seed (its archive's start), ran
    with the same objective and seed and was stopped by the rule; the set walks 60 s at
    1.3 +- 0.05 m/s without a fall."""
    from geyer_env.controllers import params as pr
    from geyer_env.fitness import Task

    f = YOUNG_SEEDS[seed - 1]
    cont = REPO / "experiments" / "human_gait" / f"young-1.3-seed{seed}-cont.toml"
    text, p = f.read_text(), pr.load(f)
    assert text.endswith(cont.read_text()) and p.reflex == pr.load(cont).reflex
    assert f"study 'young-1.3-seed{seed}-cont'" in text and f"seed {seed}\n" in text
    assert "objective gait" in text and "target speed 1.3 m/s, duration 20.0 s" in text
    assert "the best that walks 60 s without falling" in text
    assert ", stopped by the rule" in text and "--converge-window 1300 --converge-tol 0.01" in text
    start = pr.load(YOUNG_SEEDS_1396[seed - 1])
    assert p.options == start.options
    assert _archived_start(f"young-1.3-seed{seed}-cont") == start.to_dict()["reflex"]
    res, speed = _walk(p, task=Task(1.3, 60.0, objective="gait"), duration=60.0,
                       record_every=20)
    assert not res.fell and abs(speed - 1.3) <= 0.05, (res.fall_reason, res.time_alive, speed)


def test_young_1_3_is_the_step_speed_seed_3_optimum_and_its_old_sets_keep_their_studies():
    """The shipped young-1.3 is a copy of young-stepspeed-seed3: the IPOP seed-3 optimum searched
    on with the gait-step-speed objective to the stop rule (human_gait.md, "Speed per step"),
    with the nine-muscle options of the sets before it (GH10's printed swing HFL law, Song &
    Geyer's knee-velocity brakes). It is chosen by that objective's own score: over 60 s it
    scores above the other two step-speed seeds and young-hamrect-ipop-seed2 (young-1.3
    before it; documented 99.249 against 99.228, 99.214, 99.191), and walks 1.3 +- 0.05 m/s.
    The sets it replaced stay in experiments/human_gait and differ from it; young-rfb-seed2
    (young-1.3 earlier) is where the young self-selected studies started, so their commands
    resume from those files."""
    from geyer_env.controllers import params as pr
    from geyer_env.fitness import Task
    from geyer_env.paths import data_dir

    text = (data_dir("controllers") / "params" / "young-1.3.toml").read_text()
    hg = REPO / "experiments" / "human_gait"
    shipped = hg / "young-stepspeed-seed3.toml"
    assert text.endswith(shipped.read_text()) and "study 'young-stepspeed-seed3'" in text
    assert "stopped by the rule" in text and "objective gait-step-speed" in text
    young = pr.load("young-1.3")
    assert young.options["ham_hfl_rectified"] is True
    assert (young.options["rf_swing_law"], young.options["bfsh_swing_law"]) == (
        "knee_velocity", "knee_velocity")
    before = pr.load(hg / "young-hamrect-ipop-seed2.toml")
    assert young.options == before.options
    scores = {}
    rivals = {"before": before, **{f"seed{k}": pr.load(hg / f"young-stepspeed-seed{k}.toml")
                                   for k in (1, 2)}}
    for name, p in (("young-1.3", young), *rivals.items()):
        res, speed = _walk(p, task=Task(1.3, 60.0, objective="gait-step-speed"), duration=60.0,
                           record_every=20)
        assert not res.fell and abs(speed - 1.3) <= 0.05, (name, res.fall_reason, speed)
        scores[name] = res.episode_return
    assert all(scores["young-1.3"] > scores[k] for k in rivals), scores
    for old_file in ("young-hamrect-ipop-seed2.toml", "young-hamrect-wide-seed3.toml",
                     "young-hamrect-seed3.toml", "young-kvkv-seed3.toml", "young-rfb-seed2.toml"):
        assert pr.load(hg / old_file).reflex != young.reflex
    old = pr.load(hg / "young-rfb-seed2.toml")
    for study in ("young-self-selected", "young-self-selected-seed2", "young-ss-pd"):
        assert _archived_start(study) == old.to_dict()["reflex"], study


def test_the_rectified_hfl_seeds_start_alike_and_converge_onto_one_gait() -> None:
    """experiments/human_gait/young-hamrect-seed{1,2,3}.toml (issue 17, "GH10's printed swing
    HFL law"): three optimiser seeds' studies from exactly start-hamrect.toml (the archives'
    starts), with its options (ham_hfl_rectified on) and the same objective; over 60 s each
    walks at 1.3 +- 0.05 m/s, with a peak vertical GRF at most 1.5 BW (documented 1.32-1.46)
    and a hip range under the braked seed 3's (documented 49-57 against 57.3), and the three
    meet the issue's repeatability target (documented: cadence spread 2.0 steps/min, worst
    pair hip 4.0, knee 4.4 deg RMSE)."""
    sys.path.insert(0, str(REPO / "experiments"))
    import human_gait as hg

    from geyer_env.controllers import params as pr

    g = REPO / "experiments" / "human_gait"
    start = pr.load(g / "start-hamrect.toml")
    ref = hg.reference_at(hg.SPEED)
    braked = hg.measure(str(g / "young-kvkv-seed3.toml"), 60.0, ref)
    rows = []
    for seed in (1, 2, 3):
        f = g / f"young-hamrect-seed{seed}.toml"
        text = f.read_text()
        assert f"study 'young-hamrect-seed{seed}'" in text and f"seed {seed}\n" in text
        assert "objective gait" in text and "starting set 'start-hamrect'" in text
        assert _archived_start(f"young-hamrect-seed{seed}") == start.to_dict()["reflex"]
        assert pr.load(f).options == start.options
        row = hg.measure(str(f), 60.0, ref)
        assert not row["fell"] and abs(row["speed_m_s"] - 1.3) <= 0.05, (seed, row["speed_m_s"])
        assert row["peak_grf_BW"] <= 1.5, (seed, row["peak_grf_BW"])
        assert row["hip_range_deg"] < braked["hip_range_deg"], (seed, row["hip_range_deg"])
        rows.append(row)
    rep = hg.repeatability(rows)
    assert rep["repeatable"], rep


BRAKED_STARTS = {1: "start-kvkv-seed1.toml", 2: "start-kvkv-seed2.toml", 3: "start-kvkv.toml"}


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_the_braked_seed_is_its_converged_seed_with_the_brakes_on_and_leaves_the_limit(seed):
    """experiments/human_gait/young-kvkv-seedS.toml: its study started from exactly
    start-kvkv(-seedS).toml (the archive's start), which is young-1.3-seedS with the two
    swing-knee laws switched to knee_velocity and the two brake gains set, nothing else
    changed; same objective and seed as young-1.3-seedS. Over 60 s it walks at 1.3 +- 0.05 m/s
    and pays under a fifth of young-1.3-seedS's knee-limit term (measured 0.003-0.03 against
    0.31-0.32 points): BFSH, not the limit, brakes its terminal swing."""
    from geyer_env.controllers import params as pr
    from geyer_env.fitness import Task

    hg = REPO / "experiments" / "human_gait"
    f = hg / f"young-kvkv-seed{seed}.toml"
    text, braked = f.read_text(), pr.load(f)
    assert f"study 'young-kvkv-seed{seed}'" in text and f"seed {seed}\n" in text
    assert "objective gait" in text and "the best that walks 60 s without falling" in text
    start, unbraked = pr.load(hg / BRAKED_STARTS[seed]), pr.load(YOUNG_SEEDS[seed - 1])
    assert _archived_start(f"young-kvkv-seed{seed}") == start.to_dict()["reflex"]
    s_start, s_old = start.to_dict(), unbraked.to_dict()

    def changed(part: str) -> set[str]:
        return {k for k, v in s_start[part].items() if v != s_old[part][k]}

    assert changed("reflex") == {"G_RF_knee_v", "G_BFSH_knee_v"}
    assert changed("options") == {"rf_swing_law", "bfsh_swing_law"}
    assert braked.options == start.options
    terms = {}
    for name, params in (("braked", braked), ("unbraked", unbraked)):
        res, speed = _walk(params, task=Task(1.3, 60.0, objective="gait"), duration=60.0,
                           record_every=50)
        assert not res.fell and abs(speed - 1.3) <= 0.05, (name, res.fall_reason, speed)
        terms[name] = res.terms["limit_knee"]
    assert terms["braked"] < 0.2 * terms["unbraked"], terms


def _swing_stops(params: str, conditions: list[str]) -> tuple[float, float, float]:
    """12 s of ``params`` recorded every step, after the first 4 s, right leg with its foot off
    the ground: the largest knee soft-limit moment [N m], the fastest knee rate while the limit
    pushes with > 1 N m [rad/s] (0 if it never does), and the muscles' largest knee flexion
    moment [N m, negative: the sign of the limit's moment against extension, which brakes the
    extending knee]."""
    from geyer_env.fitness import Task
    from geyer_env.simulation import Simulation

    sim = Simulation(params, conditions=conditions, task=Task(target_speed=1.3, duration=12.0))
    res = sim.run(12.0, record=True, record_every=1)
    swing = (res.column("time") > 4.0) & (res.load_full[:, 0] <= 0.0)
    lim = np.abs(res.column("tau_limit_knee_r_Nm"))
    stopped = swing & (lim > 1.0)
    rate = np.abs(res.column("qvel_knee_r"))
    return (float(lim[swing].max()), float(rate[stopped].max()) if stopped.any() else 0.0,
            float(res.column("tau_muscle_knee_r_Nm")[swing].min()))


def test_the_swing_knee_brake_takes_the_stop_off_the_knee_limit() -> None:
    """The documented knee-limit stop (experiments/human_gait.md, aged_seeds.md): walking
    young-1.3-seed3 (RF's length reflex, BFSH on HAM's force), the knee extends past its soft
    limit (5 deg of flexion) in terminal swing at > 10 rad/s and the limit stops it with
    > 200 N m; young-kvkv-seed3 (the same optimum with BFSH braking the knee's extension rate,
    searched on) ends its swing with the limit under a tenth of that (measured 17 N m over
    60 s), and
    its muscles brake the knee harder (largest flexion moment in swing, measured -25 against
    -16 N m); aged-1.3 under --condition aged ends its swing off the limit."""
    peak, rate, moment = _swing_stops(str(YOUNG_SEEDS[2]), [])
    assert peak > 200.0 and rate > 10.0, (peak, rate)
    braked = str(REPO / "experiments" / "human_gait" / "young-kvkv-seed3.toml")
    braked_peak, braked_rate, braked_moment = _swing_stops(braked, [])
    assert braked_peak < 0.1 * peak and braked_rate < 5.0, (braked_peak, braked_rate)
    assert braked_moment < 1.3 * moment < 0.0, (braked_moment, moment)
    peak_aged, _, _ = _swing_stops("aged-1.3", ["aged"])
    assert peak_aged == 0.0, peak_aged


def test_the_knee_limit_charged_ten_times_lowers_the_stop_but_keeps_it() -> None:
    """experiments/human_gait/young-klim10-seed3.toml (young-1.3-seed3's study with the knee
    limit charged 10x; experiments/human_gait.md): its archive starts from exactly
    young-1.3-seed3, its header says the rule stopped it; over 60 s it walks at 1.3 +- 0.05 m/s,
    and its knee-limit term (scored at the gait objective's weight) is about two thirds of
    young-1.3-seed3's (documented 0.21 against 0.31 points) and far from zero: the stop stays."""
    from geyer_env.controllers import params as pr
    from geyer_env.fitness import Task

    f = REPO / "experiments" / "human_gait" / "young-klim10-seed3.toml"
    head = f.read_text().split("[reflex]")[0]
    assert "NOT a model set" in head and "--limit-penalty 15.7" in head
    assert "stopped by the rule" in head
    assert _archived_start("young-klim10-seed3") == pr.load(YOUNG_SEEDS[2]).to_dict()["reflex"]
    terms = {}
    for name, params in (("young", YOUNG_SEEDS[2]), ("klim10", f)):
        res, speed = _walk(str(params), task=Task(target_speed=1.3, duration=60.0,
                                                  objective="gait"),
                           duration=60.0, record_every=50)
        assert not res.fall_reason, (name, res.fall_reason)
        assert abs(speed - 1.3) <= 0.05, (name, speed)
        terms[name] = res.terms["limit_knee"]
    assert terms["young"] == pytest.approx(0.306, abs=0.005)
    assert 0.15 < terms["klim10"] < 0.8 * terms["young"], terms


def test_self_selected_terms_bins_the_archived_trials_by_speed(tmp_path: Path) -> None:
    """self_selected_terms.py on the committed young-self-selected archive: every trial that
    walked its 20 s has fitness = alive - the penalties it records (the terms are the fitness'
    decomposition); the speed bins hold those trials and the study's best; and the measured
    trade-off: the cost-of-transport term falls with speed while the per-time terms rise."""
    sys.path.insert(0, str(REPO / "experiments"))
    import self_selected_terms as sst

    _, walking = sst.walking_trials(REPO / "experiments/studies/young-self-selected.jsonl")
    assert len(walking) > 1000
    for t in walking:
        penalties = sum(t["terms"][k] for k in sst.PENALTIES)
        assert t["terms"]["alive"] == pytest.approx(100.0)
        assert t["terms"]["alive"] - penalties == pytest.approx(t["value"], abs=1e-6)
    r = run("self_selected_terms.py", "--studies", "young-self-selected", "--out",
            str(tmp_path / "o"), cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    rec = json.loads((tmp_path / "o" / "terms_by_speed.json").read_text())["studies"][0]
    assert (tmp_path / "o" / "terms_by_speed.png").stat().st_size > 10_000
    bins = rec["bins"]
    assert sum(b["n"] for b in bins) <= rec["walking_trials"] == len(walking)
    best = max(walking, key=lambda t: t["value"])
    assert rec["best"]["value"] == best["value"]
    assert max(b["best_fitness"] for b in bins) == best["value"]
    # re-scored as run, the best trial is the study's own best; with the cost of transport
    # alone, a trial scores alive - effort - speed
    assert rec["rescored"]["as run"]["best_trial"] == best["number"]
    alone = rec["rescored"]["cost of transport alone"]
    top = next(t for t in walking if t["number"] == alone["best_trial"])
    assert sst.rescore(top, None) == max(100.0 - t["terms"]["effort"] - t["terms"]["speed"]
                                         for t in walking)
    for b in bins:
        inside = [t for t in walking if b["speed_lo_m_s"] <= t["speed"] < b["speed_hi_m_s"]]
        assert b["n"] == len(inside) >= sst.MIN_BIN
    effort = [b["mean_points"]["effort"] for b in bins]
    assert all(a > b for a, b in zip(effort, effort[1:], strict=False)), effort
    assert bins[-1]["per_time_points"] > bins[0]["per_time_points"] + (effort[0] - effort[-1])
    bad = run("self_selected_terms.py", "--studies", "no-such-study", "--out",
              str(tmp_path / "x"), cwd=tmp_path)
    assert bad.returncode != 0 and "no-such-study.jsonl" in bad.stderr
    assert not (tmp_path / "x").exists()


def test_the_experiments_data_files_load_as_declared() -> None:
    """Every start set, search space and condition file the experiments cite is valid and
    says what its header says it changes."""
    from geyer_env import conditions as cn
    from geyer_env.controllers import params as pr
    from geyer_env.optimize import space as sp

    young = pr.load("young-1.3-thesis")
    declared = {"young-1.3-lean4.toml": {"theta_ref"},
                "young-1.3-retraction.toml": {"swing_retraction_drive"},
                "young-1.3-lead.toml": {"lead_leg_hip_drive"},
                "young-1.3-hamrect.toml": {"ham_hfl_rectified", "G_HFL"}}
    self_selected = [REPO / "experiments" / "params" / f"{a}-self-selected.toml"
                     for a in ("young", "aged")]
    files = sorted(f for f in (REPO / "experiments" / "params").glob("young-*.toml")
                   if f not in YOUNG_SEEDS + self_selected)
    assert {f.name for f in files} == set(declared)
    reach = sorted((REPO / "experiments" / "params").glob("aged-*-reach*.toml"))
    n_aged = sum(len(f) for f in AGED_SEEDS.values())
    assert len(reach) + len(files) + len(YOUNG_SEEDS) + n_aged + len(self_selected) == len(
        list((REPO / "experiments" / "params").glob("*")))
    table1 = sp.load("table1").ranges
    for f in reach:  # trend_reach.md: the metabolic aged set with Table I values, labelled
        speed = f.name.split("-")[1]
        start = pr.load(f"aged-{speed}-metabolic")
        p = pr.load(f)
        assert "NOT a model of ageing" in f.read_text().splitlines()[0]
        assert p.options == start.options
        assert {k for k in p.reflex if p.reflex[k] != start.reflex[k]} <= set(table1)
        assert all(table1[k].contains(p.reflex[k]) for k in table1)
    for f in files:
        p = pr.load(f)
        changed = {k for k in young.reflex if p.reflex[k] != young.reflex[k]}
        changed |= {k for k in young.options if p.options[k] != young.options[k]}
        assert changed == declared[f.name], f"{f.name} changes {changed} of young-1.3-thesis"
    hamrect = pr.load(REPO / "experiments/params/young-1.3-hamrect.toml")
    assert hamrect.options["ham_hfl_rectified"] is True and hamrect.reflex["G_HFL"] == 1.0
    assert pr.load(REPO / "experiments/params/young-1.3-retraction.toml").options[
        "swing_retraction_drive"] == 0.1
    assert pr.load(REPO / "experiments/params/young-1.3-lead.toml").options[
        "lead_leg_hip_drive"] == 0.25
    for f in sorted((REPO / "experiments" / "spaces").glob("*.toml")):
        assert sp.load(f).names
    capped = sp.load(REPO / "experiments/spaces/kp-capped.toml").ranges
    assert (capped["k_p"].low, capped["k_p"].high) == (1.78, 3.0)
    assert capped["k_d"] == sp.load("table1").ranges["k_d"]  # the rest is Table I's
    held = sp.load(REPO / "experiments/spaces/ta-held.toml").names
    assert set(sp.load("table1").names) - set(held) == {"G_TA", "l_off_TA", "G_SOLTA"}
    ta = cn.resolve([str(REPO / "experiments/conditions/ta-stretch-reflex.toml")])
    cmus = ta.kernel(0.0005, 0).cmus
    i_ta = [7 * leg + 1 for leg in range(2)]  # TA of both legs, nothing else
    assert np.flatnonzero(cmus[cn.CM_KV]).tolist() == i_ta
    assert (cmus[cn.CM_KV, i_ta] == 2.0).all() and (cmus[cn.CM_TONE] == 0.0).all()


def test_exo_rl_experiment_short(tmp_path: Path) -> None:
    """The env's exo mode driven by CMA-ES: a short run writes its record, and every
    controller it reports walks with a finite cost of transport."""
    r = run("exo_rl.py", "--generations", "1", "--popsize", "2", "--episode", "3",
            "--settle", "1.5", "--out", str(tmp_path / "x"), cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    res = json.loads((tmp_path / "x" / "exo_rl.json").read_text())
    for key in ("no_assistance", "declared_profile", "trained"):
        assert not res[key]["fell"] and 1.0 < res[key]["cot_J_per_kg_m"] < 20.0, key
    assert len(res["weights"]) == 6 and len(res["history"]) == 1
    assert res["settings"]["conditions"] == ["aged", "exo-ankle"] and "mujoco" in res["versions"]
    assert "trained by CMA-ES" in r.stdout



def test_human_gait_reference_is_the_adults_interpolated_in_speed() -> None:
    sys.path.insert(0, str(REPO / "experiments"))
    import human_gait as hg

    root = hg.rf.default_root() / "schreiber2019"
    conds = hg.rf.read_conditions(root / "scalars_summary_by_condition.csv")
    c4 = hg.rf.load_tidy(root / "tidy_C4_self_selected.csv")
    c5 = hg.rf.load_tidy(root / "tidy_C5_fast.csv")
    at_c4 = hg.reference_at(conds["C4"]["speed_m_s"])
    assert np.allclose(at_c4.curves["knee_flexion_deg"][0], c4.curves["knee_flexion_deg"][0])
    mid = hg.reference_at(0.5 * (conds["C4"]["speed_m_s"] + conds["C5"]["speed_m_s"]))
    assert np.allclose(mid.curves["grf_vertical_BW"][0], 0.5 * (
        c4.curves["grf_vertical_BW"][0] + c5.curves["grf_vertical_BW"][0]))
    assert hg.reference_at(1.3).condition["speed_m_s"] == pytest.approx(1.3)


def test_human_gait_measures_the_artefacts_and_reads_a_study(tmp_path: Path) -> None:
    """On a real walk the measures find what the issue reports of the thesis' young-1.3-thesis: the
    stance knee below 2 deg (on its soft limit) and a GRF far above 1.5 BW; a real study's
    convergence is read from its storage."""
    r = subprocess.run([sys.executable, "-m", "geyer_env.cli", "optimize", "--study", "hg",
                        "--sampler", "random", "--trials", "3", "--target-speed", "1.3",
                        "--duration", "0.5", "--objective", "gait", "--quiet",
                        "--storage", f"sqlite:///{tmp_path / 'hg.db'}"], capture_output=True,
                       text=True, cwd=tmp_path, env=dict(os.environ, PYTHONPATH=str(REPO)),
                       timeout=300)
    assert r.returncode == 0, r.stderr
    res = run("human_gait.py", "--sets", "young-1.3-thesis", "--walk", "12", "--studies", "hg",
              "--storage-dir", str(tmp_path), "--out", str(tmp_path / "out"), cwd=tmp_path)
    assert res.returncode == 0, res.stderr
    out = json.loads((tmp_path / "out" / "human_gait.json").read_text())
    young = out["sets"][0]
    assert young["stance_knee_min_deg"] < 2.0 and not young["targets_met"]["stance_knee_min_deg"]
    assert young["peak_grf_BW"] > 2.0 and not young["targets_met"]["peak_grf_BW"]
    assert young["targets_met"]["speed_m_s"]  # it does walk at 1.3 m/s
    assert young["n_targets_met"] == sum(young["targets_met"].values())
    # the walk is also scored with the gait objective: its terms add up to that score
    terms = young["gait_terms"]
    assert young["gait_fitness"] == pytest.approx(
        terms["alive"] - sum(v for k, v in terms.items() if k != "alive"), abs=1e-6)
    assert not young["fell"] and young["time_alive_s"] == pytest.approx(12.0)
    assert terms["limit_knee"] > 0.5  # it hangs on its knee limit, and the objective says so
    # each curve's error split into its offset and the rest, and per gait phase: the thesis'
    # set hangs on its knee limit in mid stance, so its knee there is below the adults'
    for var in ("hip_flexion_deg", "knee_flexion_deg", "ankle_dorsiflexion_deg"):
        assert young[f"{var}_rmse"] ** 2 == pytest.approx(
            young[f"{var}_mean_error"] ** 2 + young[f"{var}_rmse_about_mean_error"] ** 2)
        assert set(young[f"{var}_phases"]) >= {"mid_stance", "terminal_swing"}
    assert young["knee_flexion_deg_phases"]["mid_stance"]["mean_error"] < -5.0
    study = out["studies"][0]
    assert study["objective"] == "gait" and study["complete"] == 3
    assert study["best_so_far"][-1][1] == study["best"]
    assert _png_has_ink(tmp_path / "out" / "human_gait_curves.png")
    assert _png_has_ink(tmp_path / "out" / "human_gait_convergence.png")


def test_human_gait_sets_take_changes_checked_like_a_parameter_file() -> None:
    """--sets NAME:KEY=VALUE,...: the set with those values changed, labelled with them; an
    unknown parameter or a value out of its range is refused naming it."""
    sys.path.insert(0, str(REPO / "experiments"))
    import human_gait as hg

    from geyer_env.controllers import params as pr
    from geyer_env.errors import ConfigError

    p, label = hg.load_case("young-1.3:G_BFSH_knee_v=0.018,G_RF_knee_v=0")
    base = pr.load("young-1.3").to_dict()["reflex"]
    got = p.to_dict()["reflex"]
    assert got["G_BFSH_knee_v"] == 0.018 and got["G_RF_knee_v"] == 0.0
    assert {k: v for k, v in got.items() if k not in ("G_BFSH_knee_v", "G_RF_knee_v")} == {
        k: v for k, v in base.items() if k not in ("G_BFSH_knee_v", "G_RF_knee_v")}
    assert label == "young-1.3 (G_BFSH_knee_v=0.018,G_RF_knee_v=0)"
    assert hg.load_case("young-1.3") == (pr.load("young-1.3"), "young-1.3")
    with pytest.raises(ConfigError, match="G_NOPE"):
        hg.load_case("young-1.3:G_NOPE=1")
    with pytest.raises(ConfigError, match="G_SOL"):
        hg.load_case("young-1.3:G_SOL=-5")


def test_human_gait_repeatability_is_the_seeds_pairwise_curve_rmse_and_cadence_spread() -> None:
    """The repeatability check measures what the issue's target says: every seed at 1.3 +- 0.05
    m/s, cadences within 6 steps/min, hip and knee mean curves within 5 deg RMSE pairwise."""
    sys.path.insert(0, str(REPO / "experiments"))
    import human_gait as hg

    pct = np.linspace(0.0, 2 * np.pi, 101)

    def row(name: str, speed: float, cadence: float, hip_shift: float, knee_gain: float) -> dict:
        return {"name": name, "fell": False, "speed_m_s": speed, "cadence_steps_per_min": cadence,
                "curves": {"hip_flexion_deg": (20 * np.cos(pct) + hip_shift).tolist(),
                           "knee_flexion_deg": (30 * knee_gain * (1 - np.cos(pct))).tolist()}}

    two = hg.repeatability([row("a", 1.30, 108.0, 0.0, 1.0), row("b", 1.32, 111.0, 3.0, 1.0)])
    assert two["pairs"][0]["hip_flexion_deg_rmse"] == pytest.approx(3.0)
    assert two["pairs"][0]["knee_flexion_deg_rmse"] == pytest.approx(0.0)
    assert two["cadence_spread_steps_per_min"] == pytest.approx(3.0)
    assert two["repeatable"]
    three = hg.repeatability([row("a", 1.30, 108.0, 0.0, 1.0), row("b", 1.32, 111.0, 3.0, 1.0),
                              row("c", 1.36, 115.0, 0.0, 1.2)])
    assert len(three["pairs"]) == 3
    # knee 30*0.2*(1-cos): RMSE = 6*sqrt(1.5) over a whole period, above 5 deg
    assert three["worst_pair_rmse_deg"]["knee_flexion_deg"] == pytest.approx(
        6 * np.sqrt(1.5), rel=0.02)
    assert not three["targets_met"]["knee_flexion_deg_rmse_le_5"]
    assert not three["targets_met"]["speed_each_1.3_pm_0.05"]  # c walks 1.36 m/s
    assert not three["targets_met"]["cadence_spread_le_6"]  # 115 - 108 = 7
    assert three["targets_met"]["hip_flexion_deg_rmse_le_5"] and not three["repeatable"]


#: The aged re-adaptations of the three young seeds (issue 18 item 1), per speed
AGED_SEEDS = {v: [REPO / "experiments" / "params" / f"aged-{v}-seed{s}.toml" for s in (1, 2, 3)]
              for v in ("1.3", "1.0")}


@pytest.mark.parametrize("v", ["1.3", "1.0"])
def test_the_aged_seed_sets_are_re_adapted_from_their_young_seed_like_it(v: str) -> None:
    """Each aged-V-seedS.toml is the study aged-V-seedS-cont: started from exactly the shipped
    young-1.3-seedS (its archive's start) under the aged condition, with the young seeds'
    objective, model variant and space, target V, seed S; its header's verdict is its archive's
    (at 1.3 m/s all stopped by the rule); the best that walks 60 s, and it walks 60 s under the
    aged condition at V +- 0.05 m/s (issue 18's target)."""
    from geyer_env.controllers import params as pr
    from geyer_env.fitness import Task

    for seed, f in enumerate(AGED_SEEDS[v], start=1):
        young = pr.load(YOUNG_SEEDS[seed - 1])
        text, p = f.read_text(), pr.load(f)
        assert f"study 'aged-{v}-seed{seed}-cont'" in text and f"seed {seed}\n" in text
        assert f"starting set 'young-1.3-seed{seed}-cont'" in text
        assert f"target speed {v} m/s, duration 20.0 s" in text and "objective gait" in text
        assert "conditions [aged]" in text and "--space local-rf-bfsh" in text
        assert "the best that walks 60 s without falling" in text
        # the header's verdict is the archived study's: stopped by the rule, or still running
        # when exported (then the archive is the interim one the set came from)
        with (REPO / "experiments" / "studies" / f"aged-{v}-seed{seed}-cont.jsonl").open() as a:
            verdict = json.loads(a.readline())["user_attrs"].get("converged")
        assert (", stopped by the rule" in text) == isinstance(verdict, dict)
        assert (", not stopped by the rule" in text) == (not isinstance(verdict, dict))
        if v == "1.3":  # all three stopped by the rule
            assert isinstance(verdict, dict) and verdict["window"] == 1300
        assert _archived_start(f"aged-{v}-seed{seed}-cont") == young.to_dict()["reflex"]
        assert p.options == young.options  # same model variant and contact
        assert p.reflex != young.reflex
        res, speed = _walk(p, conditions=["aged"], task=Task(float(v), 60.0, objective="gait"),
                           duration=60.0, record_every=20)
        assert not res.fell and abs(speed - float(v)) <= 0.05, (f.name, res.fall_reason, speed)


@pytest.mark.parametrize("v, seed", [(v, s) for v in ("1.3", "1.0") for s in (1, 2, 3)])
def test_the_kept_aged_seed_sets_start_from_the_1396_trial_young_sets(v: str, seed: int) -> None:
    """The aged sets re-adapted from the 1,396-trial young seeds, kept in experiments/aged_seeds:
    study aged-V-seedS, whose archive starts from exactly young-1.3-seedS-1396.toml."""
    from geyer_env.controllers import params as pr

    f = REPO / "experiments" / "aged_seeds" / f"aged-{v}-seed{seed}-1396.toml"
    text, start = f.read_text(), pr.load(YOUNG_SEEDS_1396[seed - 1])
    assert f"study 'aged-{v}-seed{seed}'" in text and "conditions [aged]" in text
    assert f"--params experiments/human_gait/young-1.3-seed{seed}-1396.toml" in text
    assert _archived_start(f"aged-{v}-seed{seed}") == start.to_dict()["reflex"]
    assert pr.load(f).options == start.options


def test_aged_seeds_short_scores_the_trends_over_the_three_seed_pairs(tmp_path: Path) -> None:
    """aged_seeds.py walks the young and aged seed sets, and its per-trend counts are the
    pairs' own `compare --json` verdicts summed (checked against the command for every pair)."""
    r = run("aged_seeds.py", "--short", "--speeds", "1.3", "--out", str(tmp_path / "s"),
            cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    res = json.loads((tmp_path / "s" / "aged_seeds.json").read_text())
    assert set(res["runs"]) == {f"young-seed{s}" for s in (1, 2, 3)} | {
        f"aged-1.3-seed{s}" for s in (1, 2, 3)}
    for s in (1, 2, 3):
        row = res["runs"][f"aged-1.3-seed{s}"]
        assert row["conditions"] == ["aged"] and row["target_speed_m_s"] == 1.3
        assert row["at_target"] == (not row["fell"] and abs(row["speed_m_s"] - 1.3) <= 0.05)
    sc = res["trends"]["1.3"]
    assert len(sc["pairs"]) == 3 and sc["total"] == len(sc["trends"]) == 23
    per_pair = []
    for s in (1, 2, 3):
        out = subprocess.run([sys.executable, "-m", "geyer_env.analysis.cli", "compare",
                              f"young-seed{s}", f"aged-1.3-seed{s}", "--json", "--no-figures"],
                             capture_output=True, text=True, cwd=tmp_path / "s",
                             env=dict(os.environ, PYTHONPATH=str(REPO)), timeout=300)
        assert out.returncode == 0, out.stderr
        per_pair.append(json.loads(out.stdout))
    assert [p["confirmed"] for p in sc["pairs"]] == [p["confirmed"] for p in per_pair]
    for i, t in enumerate(sc["trends"]):
        assert t["confirmed_pairs"] == sum(p["trends"][i]["confirmed"] for p in per_pair)
    assert sc["confirmed_in_every_pair"] == sum(t["confirmed_pairs"] == 3 for t in sc["trends"])
    assert "Confirmed in every pair" in (tmp_path / "s" / "aged_seeds.md").read_text()


def test_the_self_selected_young_set_has_no_target_speed_and_walks_above_v_min() -> None:
    """young-self-selected.toml is the study of the self-selected objective (no target speed in
    its header, v_min 0.5 m/s) from the set young-1.3 was then (experiments/human_gait/
    young-rfb-seed2.toml) on the same model, run until the stop rule stopped it; it walks 60 s
    without a fall above v_min, at a speed of its own choosing."""
    from geyer_env.controllers import params as pr
    from geyer_env.fitness import Task

    f = REPO / "experiments" / "params" / "young-self-selected.toml"
    text, p = f.read_text(), pr.load(f)
    assert "study 'young-self-selected'" in text and "objective gait-self-selected" in text
    assert "self-selected speed (v_min 0.5 m/s)" in text and "target speed 1.3" not in text
    assert "starting set 'young-1.3'" in text and "stopped by the rule" in text
    assert "the best that walks 60 s without falling" in text
    then = pr.load(REPO / "experiments" / "human_gait" / "young-rfb-seed2.toml")
    assert p.options == then.options
    res, speed = _walk(p, task=Task(duration=60.0, objective="gait-self-selected"),
                       duration=60.0, record_every=20)
    assert not res.fell and speed > 0.5, (res.fall_reason, speed)


def _walk(params, *args, duration: float, record_every: int, **kwargs):
    """A recorded walk of ``duration`` s of Simulation(params, *args, **kwargs): its Result and
    its mean speed over the whole walk [m/s] (summary.json's ``mean_speed_m_s``)."""
    from geyer_env.simulation import Simulation
    from geyer_env.summary import summarize

    sim = Simulation(params, *args, **kwargs)
    res = sim.run(duration, record=True, record_every=record_every)
    return res, summarize(res, sim.biped.body_weight)["mean_speed_m_s"]


def _archived_start(study: str) -> dict:
    """The reflex values a study started from, as its committed archive's header holds them;
    gains the study predates take their defaults, as its resume check fills them."""
    from geyer_env.optimize.study import stored_start

    with (REPO / "experiments" / "studies" / f"{study}.jsonl").open() as f:
        return stored_start(json.loads(f.readline())["user_attrs"]).to_dict()["reflex"]


def _score_20s(p, objective: str = "gait") -> float:
    """The 20-s fitness of set ``p`` at 1.3 m/s under ``objective`` (a study trial's walk)."""
    from geyer_env.fitness import Task
    from geyer_env.simulation import Simulation

    return Simulation(p, task=Task(1.3, 20.0, objective=objective)).run(20.0).episode_return


def _exported_fitness(text: str) -> float:
    """The trial fitness an exported set's header states."""
    import re

    return float(re.search(r"fitness (\d+\.\d+)\n", text).group(1))


def _continued(study: str, start_file: Path):
    """The exported set of a gait-objective continuation study (experiments/human_gait/
    STUDY.toml), checked to have started from exactly ``start_file``, with its model options:
    (the set, its file's text, the start)."""
    from geyer_env.controllers import params as pr

    text = (REPO / "experiments" / "human_gait" / f"{study}.toml").read_text()
    start = pr.load(start_file)
    assert f"study '{study}'" in text and "objective gait" in text
    assert _archived_start(study) == start.to_dict()["reflex"]
    p = pr.load(REPO / "experiments" / "human_gait" / f"{study}.toml")
    assert p.options == start.options
    return p, text, start


@pytest.mark.parametrize("aged, study, seed, young", [
    ("experiments/params/aged-self-selected.toml", "aged-self-selected-v2", 1,
     "experiments/params/young-self-selected.toml"),
    ("experiments/self_selected/aged-self-selected-from-2000.toml", "aged-self-selected", 1,
     "experiments/self_selected/young-self-selected-2000.toml"),
    ("experiments/self_selected/aged-self-selected-from-2000-seed2.toml",
     "aged-self-selected-seed2", 2, "experiments/self_selected/young-self-selected-2000.toml")])
def test_the_self_selected_aged_set_is_the_young_one_re_adapted_and_walks_60s(
        aged: str, study: str, seed: int, young: str) -> None:
    """The shipped aged-self-selected.toml is the self-selected study re-adapted under the aged
    condition from the shipped (converged) young-self-selected set, and the two kept earlier
    aged sets from the young set of the first 2,000 trials (same objective, model and space,
    no target speed): each study's archive starts from exactly that young file's values; each
    set, exported with the walk check, walks 60 s under the aged condition without a fall,
    above v_min."""
    from geyer_env.controllers import params as pr

    f = REPO / aged
    text, p = f.read_text(), pr.load(f)
    assert f"study '{study}'" in text and "objective gait-self-selected" in text
    assert f"conditions [aged], seed {seed}\n" in text and "stopped by the rule" in text
    assert "self-selected speed (v_min 0.5 m/s)" in text and "target speed 1." not in text
    assert "the best that walks 60 s without falling" in text
    start = pr.load(REPO / young)
    assert p.options == start.options
    assert _archived_start(study) == start.to_dict()["reflex"]
    res, speed = _walk(p, conditions=["aged"], duration=60.0, record_every=20)
    assert not res.fell and speed > 0.5, (res.fall_reason, res.time_alive, speed)


def test_the_representative_aged_pair_is_the_medoid_seeds_files() -> None:
    """controllers/params/aged-1.0.toml and aged-1.3.toml are the representative seed's aged
    sets (the medoid of experiments/aged_seeds.json) under the shipping header, and the study's
    young run is that seed's young set; the thesis' pair keeps its values as aged-*-thesis."""
    sys.path.insert(0, str(REPO / "experiments"))
    import aged_seeds
    import aged_vs_young as avy

    from geyer_env.controllers import params as pr

    res = json.loads((REPO / "experiments" / "aged_seeds.json").read_text())
    rep = res["representative"]
    dist = {int(k): v for k, v in rep["summed_rmse_deg"].items()}
    assert rep["seed"] == min(dist, key=lambda k: (dist[k], k))
    for v in ("1.0", "1.3"):
        shipped = REPO / "controllers" / "params" / f"aged-{v}.toml"
        seed_file = REPO / "experiments" / "params" / f"aged-{v}-seed{rep['seed']}.toml"
        assert shipped.read_text() == aged_seeds.ship_header(v, rep["seed"]) + seed_file.read_text()
        assert pr.load(f"aged-{v}").reflex == pr.load(seed_file).reflex
        assert pr.load(f"aged-{v}-thesis").options.get("muscle_set", "gh2010") == "gh2010"
    assert avy.GAIT_YOUNG == f"experiments/params/young-1.3-seed{rep['seed']}.toml"
    assert avy.trio("gait") == {"young": str(REPO / avy.GAIT_YOUNG), "aged-1.0": "aged-1.0",
                                "aged-1.3": "aged-1.3"}


def test_aged_seeds_export_writes_each_study_best_under_the_seed_header(tmp_path: Path) -> None:
    """aged_seeds --export's writer: a real study named aged-1.3-seed1 (random sampler, three
    short trials of the aged walker, SQLite) gives aged-1.3-seed1.toml with its best trial's
    values under the seed header, the study's trials and the stop rule's verdict; with walk_s,
    the header names the walk check."""
    sys.path.insert(0, str(REPO / "experiments"))
    import aged_seeds
    import optuna

    from geyer_env.controllers import params as pr

    env = dict(os.environ, PYTHONPATH=str(REPO))
    r = subprocess.run([sys.executable, "-m", "geyer_env.cli", "optimize", "--study",
                        "aged-1.3-seed1", "--sampler", "random", "--trials", "3", "--duration",
                        "0.5", "--target-speed", "1.3", "--condition", "aged", "--params",
                        str(YOUNG_SEEDS[0]), "--space", "local-rf-bfsh", "--objective", "gait",
                        "--seed", "1", "--quiet"], capture_output=True, text=True, cwd=tmp_path,
                       env=env, timeout=600)
    assert r.returncode == 0, r.stderr
    storage = tmp_path / "runs" / "studies"
    [f] = aged_seeds.export([1], ["1.3"], None, storage, params_dir=tmp_path)
    assert f == tmp_path / "aged-1.3-seed1.toml" and not list(tmp_path.glob("*.tmp"))
    study = optuna.load_study(study_name="aged-1.3-seed1",
                              storage=f"sqlite:///{storage / 'aged-1.3-seed1.db'}")
    text = f.read_text()
    assert text.startswith(aged_seeds.seed_header("1.3", 1))
    assert f"trial {study.best_trial.number}, fitness {study.best_value:.6f}" in text
    assert "study state: 3 trials (3 complete, 0 failed), not stopped by the rule" in text
    assert pr.load(f).reflex == pr.load(YOUNG_SEEDS[0]).with_values(
        **{k: v for k, v in study.best_params.items() if k in pr.load(f).reflex}).reflex
    # --walk-check: the best trial that walks that long under the study's conditions, named so
    [g] = aged_seeds.export([1], ["1.3"], None, storage, params_dir=tmp_path / "walked",
                            walk_s=0.3)
    head = g.read_text().split("[reflex]")[0]
    assert head.startswith(aged_seeds.seed_header("1.3", 1))
    assert "(the best that walks 0.3 s without falling" in head
    assert "study state: 3 trials (3 complete, 0 failed)" in head
    # --study-suffix: the same study under the name aged-1.3-seed1-cont writes aged-1.3-seed1.toml
    # under a header naming that study and the young file it started from
    optuna.copy_study(from_study_name="aged-1.3-seed1",
                      from_storage=f"sqlite:///{storage / 'aged-1.3-seed1.db'}",
                      to_storage=f"sqlite:///{storage / 'aged-1.3-seed1-cont.db'}",
                      to_study_name="aged-1.3-seed1-cont")
    [h] = aged_seeds.export([1], ["1.3"], None, storage, params_dir=tmp_path / "cont",
                            suffix="-cont")
    assert h == tmp_path / "cont" / "aged-1.3-seed1.toml"
    head = h.read_text().split("[reflex]")[0]
    assert head.startswith(aged_seeds.seed_header("1.3", 1, "-cont"))
    assert "--study aged-1.3-seed1-cont " in head and "aged-1.3-seed1-cont.jsonl" in head
    assert "--params experiments/params/young-1.3-seed1.toml " in head
    assert "Best trial of study 'aged-1.3-seed1-cont'" in head
    assert pr.load(h).reflex == pr.load(f).reflex


def test_swing_landing_reads_the_braked_swing_and_its_heavier_landing(tmp_path: Path) -> None:
    """experiments/swing_landing.py on the braked seed-3 optimum (young-kvkv-seed3) as is and
    with RF's swing-knee brake at 0.3 s/rad (experiments/human_gait.md, "What the swing and the
    landing do"; documented over 20 s: swing 0.42 against 0.56 s, swing knee 90 against 69
    deg, centre of mass at -0.11 against -0.35 m/s at contact, landing peak 1.7 against 3.2
    BW): with the brake RF reaches far higher activation, the knee peaks lower and straightens
    sooner, the swing lasts longer and the body lands faster and harder; a case that falls is
    refused with one line."""
    out = tmp_path / "sl"
    r = run("swing_landing.py", "--walk", "12", "--skip", "4", "--out", str(out), cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    res = json.loads((out / "swing_landing.json").read_text())
    base, braked = res["cases"]
    assert braked["overrides"] == {"G_RF_knee_v": 0.3} and base["overrides"] == {}
    assert braked["swing_RF_peak"] > base["swing_RF_peak"] + 0.5
    assert braked["swing_knee_peak_deg"] < base["swing_knee_peak_deg"] - 10.0
    assert braked["knee_below_10deg_ms"] < base["knee_below_10deg_ms"] - 50.0
    assert braked["swing_s"] > base["swing_s"] + 0.08
    assert braked["com_vz_at_contact_m_s"] < base["com_vz_at_contact_m_s"] - 0.1 < 0.0
    assert braked["landing_peak_grf_BW"] > base["landing_peak_grf_BW"] + 0.5
    assert base["heel_first"] > 0.9 and 0.0 < base["forefoot_contact_ms"] < 120.0
    # GH10's unrectified HAM->HFL term, not HFL's own length reflex, drives the swing hip
    # (documented +0.80 against +0.06 of stimulation over the first 50 ms of swing)
    assert base["hfl_drive_ham"] > 5.0 * abs(base["hfl_drive_length"]) > 0.0
    assert _png_has_ink(out / "swing_landing.png")
    case = "experiments/human_gait/young-kvkv-seed3.toml:ham_hfl_rectified=true"
    bad = run("swing_landing.py", "--walk", "6", "--skip", "1", "--case", case,
              "--out", str(out), cwd=tmp_path)
    assert bad.returncode != 0
    assert bad.stderr.strip().splitlines()[-1].startswith(f"--case {case}: fell at ")


def test_a_light_rf_brake_on_the_rectified_seed3_gives_a_persons_swing_knee_at_a_price(
        tmp_path: Path) -> None:
    """The rectified-HFL seed 3 (young-hamrect-seed3, young-1.3 when measured) with RF's brake
    at 0.05 s/rad, not re-tuned (experiments/human_gait.md, "What the swing and the landing
    do"; documented over 20 s: swing knee 80 -> 68 deg, inside the adults' 50-72, but the swing
    0.41 -> 0.56 s, 113 -> 91 steps/min, the landing 1.3 -> 2.6 BW and the 20-s score 98.82 ->
    98.13)."""
    out = tmp_path / "rf"
    young = "experiments/human_gait/young-hamrect-seed3.toml"  # young-1.3 when measured
    r = run("swing_landing.py", "--walk", "12", "--skip", "4", "--case", young,
            "--case", f"{young}:G_RF_knee_v=0.05", "--out", str(out), "--name", "rf",
            cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    base, braked = json.loads((out / "rf.json").read_text())["cases"]
    assert base["swing_knee_peak_deg"] > 72.0 > braked["swing_knee_peak_deg"] > 50.0
    assert braked["swing_RF_peak"] > base["swing_RF_peak"] + 0.1
    assert braked["swing_s"] > base["swing_s"] + 0.1
    assert braked["landing_peak_grf_BW"] > base["landing_peak_grf_BW"] + 1.0
    assert braked["gait_fitness"] < base["gait_fitness"] - 0.3
    sys.path.insert(0, str(REPO / "experiments"))
    from swing_landing import case_label

    assert case_label("young-1.3:G_RF_knee_v=0.05") == "young-1.3 (G_RF_knee_v=0.05)"
    assert case_label("experiments/human_gait/young-kvkv-seed3.toml") == "young-kvkv-seed3"


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_the_ipop_restarts_continue_the_wide_optima_with_a_doubled_population(seed):
    """experiments/human_gait/young-hamrect-ipop-seed{1,2,3}.toml (issue 17, human_gait.md,
    "IPOP restarts"): each study started from exactly its wider-bounds seed's exported
    optimum, same space, objective, step and seed, with CMA-ES' population doubled to 26
    (recorded with the run); each exported set re-walks its trial's 20-s fitness and beats its
    start on it (documented 98.998 / 99.085 / 99.013 against 98.945 / 98.874 / 99.009). HFL's
    length gain ends below 0.4 in seeds 1 and 3 (Table I 0.35; documented 0.21 / 0.35) and
    comes down from 1.27 to below 0.8 in seed 2 (documented 0.72), on a hill of its own
    (test_optimum_line_finds_the_ipop_seed_2_on_a_higher_hill_of_its_own)."""


    study = f"young-hamrect-ipop-seed{seed}"
    p, text, start = _continued(
        study, REPO / "experiments" / "human_gait" / f"young-hamrect-wide-seed{seed}.toml")
    assert f"seed {seed}\n" in text and "--popsize 26" in text
    with (REPO / "experiments" / "studies" / f"{study}.jsonl").open() as fh:
        run = json.loads(fh.readline())["user_attrs"]["runs"][0]
    assert run["popsize"] == 26 and run["sigma0"] == 0.05 and run["seed"] == seed
    assert run["space"].endswith("space-hamrect-wide.toml")

    new = _score_20s(p)
    assert new == pytest.approx(_exported_fitness(text), abs=1e-6)
    assert new > _score_20s(start)
    assert p.reflex["G_HFL"] < (0.8 if seed == 2 else 0.4) < start.reflex["G_HFL"] + 0.5


def test_optimum_line_finds_the_ipop_seed_2_on_a_higher_hill_of_its_own(tmp_path):
    """experiments/optimum_line_ipop.json (human_gait.md, "IPOP restarts"): after the restarts
    with the doubled population, the line from IPOP seed 2 (the highest, 99.085 over 20 s) to
    IPOP seed 3 dips at least 0.3 below both ends (documented: 98.61, 0.40 below seed 3), every
    point walking; the line from seed 1 to seed 3 stays within 0.05 of seed 1 (documented
    0.044): seed 2 climbed a higher hill of its own, seeds 1 and 3 share one."""
    g = "experiments/human_gait/young-hamrect-ipop-seed{}.toml"
    r = run("optimum_line.py", "--pair", f"{g.format(2)},{g.format(3)}", "--pair",
            f"{g.format(1)},{g.format(3)}", "--steps", "4", "--extend", "0",
            "--out", str(tmp_path), cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    two_three, one_three = json.loads((tmp_path / "optimum_line.json").read_text())["lines"]
    for pair in (two_three, one_three):
        assert pair["interior_all_walk"], pair
    assert two_three["score_a"] > two_three["score_b"] > one_three["score_a"]
    assert two_three["interior_min_score"] < min(two_three["score_a"],
                                                 two_three["score_b"]) - 0.3
    assert one_three["interior_min_score"] > one_three["score_a"] - 0.05


def test_optimum_line_finds_seed_2_on_a_hill_of_its_own_and_seeds_1_and_3_on_one(tmp_path):
    """experiments/optimum_line.py (20-s walks, the gait objective): the line's ends are the two
    sets exactly (their trials' fitness, documented 98.874, 99.009 and 98.945); every interior
    point walks; between seeds 2 and 3 every interior point scores at least 0.3 below both ends
    (documented: a plateau 0.44 below seed 2), between seeds 1 and 3 none more than 0.05 below
    seed 1 (documented 0.015). Bad input: one set, or sets of different models, is refused."""
    import re

    g = "experiments/human_gait/young-hamrect-wide-seed{}.toml"
    r = run("optimum_line.py", "--pair", f"{g.format(2)},{g.format(3)}", "--pair",
            f"{g.format(1)},{g.format(3)}", "--steps", "4", "--extend", "0",
            "--out", str(tmp_path), cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    res = json.loads((tmp_path / "optimum_line.json").read_text())
    two_three, one_three = res["lines"]
    for ln in (two_three, one_three):
        assert [pt["t"] for pt in ln["points"]] == [0.0, 0.25, 0.5, 0.75, 1.0]
        for end, key in ((ln["pair"][0], "score_a"), (ln["pair"][1], "score_b")):
            header = (REPO / end).read_text()
            fitness = float(re.search(r"fitness (\d+\.\d+)\n", header).group(1))
            assert ln[key] == pytest.approx(fitness, abs=1e-6)
        assert ln["interior_all_walk"]
    assert two_three["interior_max_score"] < min(two_three["score_a"],
                                                 two_three["score_b"]) - 0.3
    assert one_three["interior_min_score"] > one_three["score_a"] - 0.05
    assert (tmp_path / "optimum_line.png").stat().st_size > 10_000
    one = run("optimum_line.py", "--pair", "young-1.3", "--out", str(tmp_path), cwd=tmp_path)
    assert one.returncode != 0 and "expected two sets separated by a comma" in one.stderr
    mixed = run("optimum_line.py", "--pair", "young-1.3,young-1.3-thesis", "--out",
                str(tmp_path), cwd=tmp_path)
    assert mixed.returncode != 0 and "different model options" in mixed.stderr


def test_the_wider_bounds_seeds_continue_their_rectified_optima_and_each_scores_higher():
    """experiments/human_gait/young-hamrect-wide-seed{1,2,3}.toml (issue 17, "Wider bounds for
    the rectified law"): each study started from exactly its rectified seed's exported optimum,
    in space-hamrect-wide.toml, and was stopped by the rule; each exported set re-walks its
    trial's 20-s fitness (the gait objective) and beats the set it started from on it
    (documented 98.945 / 98.874 / 99.009 against 98.770 / 98.674 / 98.817); seeds 1 and 3 take
    HFL's length gain back into Table I's +-25 % (documented 0.28, 0.31), seed 2 does not
    (1.27)."""
    import re

    from geyer_env.fitness import Task
    from geyer_env.optimize import space as sp
    from geyer_env.simulation import Simulation

    g = REPO / "experiments" / "human_gait"
    wide, local_ranges = sp.load(g / "space-hamrect-wide.toml").ranges, sp.load("local").ranges
    local = local_ranges["G_HFL"]
    assert wide["G_HFL"].low < local.low and wide["k_d"].high > local_ranges["k_d"].high

    def score(p) -> float:
        return Simulation(p, task=Task(1.3, 20.0, objective="gait")).run(20.0).episode_return

    in_table_i = []
    for seed in (1, 2, 3):
        p, text, start = _continued(f"young-hamrect-wide-seed{seed}",
                                    g / f"young-hamrect-seed{seed}.toml")
        assert f"seed {seed}\n" in text and "stopped by the rule" in text
        fitness = float(re.search(r"fitness (\d+\.\d+)\n", text).group(1))
        new = score(p)
        assert new == pytest.approx(fitness, abs=1e-6)
        assert new > score(start)
        in_table_i.append(local.low <= p.reflex["G_HFL"] <= local.high)
    assert in_table_i == [True, False, True]


def test_half_bfsh_brake_retuned_scores_higher_with_a_deeper_swing_knee():
    """experiments/human_gait/young-bfsh-half-seed3.toml (issue 17, human_gait.md, "What
    stands in the way", a labelled fit to the answer): started from exactly start-bfsh-half.toml
    (young-1.3 with BFSH's brake at 0.018 s/rad), the brake held, stopped by the rule; it
    re-walks its trial's 20-s fitness, beats young-1.3 on it (documented 99.060 against
    99.009), has switched RF's brake off and swings the knee deeper (documented 86 against
    76 deg) with a knee curve further from the adults' (RMSE 17.5 against 11.7 deg)."""
    import re

    sys.path.insert(0, str(REPO / "experiments"))
    import human_gait as hg

    from geyer_env.controllers import params as pr

    g = REPO / "experiments" / "human_gait"
    f = g / "young-bfsh-half-seed3.toml"
    text = f.read_text()
    assert "A FIT TO THE ANSWER" in text and "study 'young-bfsh-half-seed3'" in text
    assert "stopped by the rule" in text and "objective gait" in text
    start = pr.load(g / "start-bfsh-half.toml")
    assert _archived_start("young-bfsh-half-seed3") == start.to_dict()["reflex"]
    wide3 = g / "young-hamrect-wide-seed3.toml"  # young-1.3 when the study ran
    assert start.to_dict()["reflex"] == pr.load(wide3).with_values(
        G_BFSH_knee_v=0.018).to_dict()["reflex"]
    p = pr.load(f).to_dict()["reflex"]
    assert p["G_BFSH_knee_v"] == 0.018 and p["G_RF_knee_v"] < 0.005
    ref = hg.reference_at()
    held, young = hg.measure(str(f), 20.0, ref), hg.measure(str(wide3), 20.0, ref)
    fitness = float(re.search(r"fitness (\d+\.\d+)\n", text).group(1))
    assert held["gait_fitness"] == pytest.approx(fitness, abs=1e-6)
    assert held["gait_fitness"] > young["gait_fitness"]
    assert held["swing_knee_peak_deg"] > young["swing_knee_peak_deg"] + 5.0
    assert held["knee_flexion_deg_rmse"] > young["knee_flexion_deg_rmse"] + 3.0


def test_wide_seed_3_falls_with_spastic_plantarflexors_unless_hfl_length_gain_is_raised():
    """experiments/spasticity.md: young-hamrect-wide-seed3 (young-1.3 until the IPOP restarts,
    G_HFL 0.31) falls within 2 s with spastic-plantarflexors (documented 1.3 s, hip_too_low);
    the same set with only HFL's length gain raised to 1.0, as in the rectified seed 3 that
    walks it, walks 20 s at about 1 m/s (documented 0.99), its healthy speed cut by a quarter
    like the other spastic walks."""
    from geyer_env.controllers import params as pr
    from geyer_env.simulation import Simulation

    young = pr.load(REPO / "experiments" / "human_gait" / "young-hamrect-wide-seed3.toml")
    res = Simulation(young, conditions=["spastic-plantarflexors"]).run(10.0)
    assert res.fell and res.time_alive < 2.0 and res.fall_reason == "hip_too_low"
    raised = young.with_values(G_HFL=1.0)
    res, speed = _walk(raised, conditions=["spastic-plantarflexors"], duration=20.0,
                       record_every=20)
    assert not res.fell and 0.85 < speed < 1.1


def test_human_gait_also_scores_the_same_walks_with_other_objectives(tmp_path):
    """human_gait.py --also-score (human_gait.md, "Speed per step"): every walk is scored with
    each named objective as well (fitness_NAME, terms_NAME); scored again with `gait` it gives
    exactly its gait_fitness, and under gait-step-speed only the speed term differs from
    `gait`'s. An unknown objective is refused in one line before any walk."""
    r = run("human_gait.py", "--sets", "young-1.3", "--walk", "10", "--also-score", "gait",
            "gait-step-speed", "--out", str(tmp_path), "--name", "hg", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    row = json.loads((tmp_path / "hg.json").read_text())["sets"][0]
    assert row["fitness_gait"] == row["gait_fitness"]
    lo, hi = row["hip_speed_range_m_s"]
    assert 0.0 < row["hip_speed_sd_m_s"] < 0.3 and lo < row["speed_m_s"] < hi
    step, gait = row["terms_gait-step-speed"], row["gait_terms"]
    assert step["speed"] < gait["speed"]
    assert all(step[k] == gait[k] for k in gait if k != "speed")
    assert row["fitness_gait-step-speed"] == pytest.approx(
        row["gait_fitness"] + gait["speed"] - step["speed"], abs=1e-9)
    bad = run("human_gait.py", "--sets", "young-1.3", "--also-score", "fastest", "--out",
              str(tmp_path), cwd=tmp_path)
    assert bad.returncode != 0 and "fastest" in bad.stderr
    assert not (tmp_path / "human_gait.json").exists()


@pytest.mark.parametrize("seed, start", [(2, "young-hamrect-ipop-seed2"),
                                         (3, "young-hamrect-ipop-seed3")])
def test_the_step_speed_searches_brake_the_swing_knee_more_than_their_starts(seed, start):
    """experiments/human_gait/young-stepspeed-seed{2,3}.toml (human_gait.md, "Speed per step"):
    searched with gait-step-speed from exactly the IPOP seed's optimum (the archive's start;
    seed 2's was young-1.3 then), same space, step and seed; each exported set re-walks its trial's
    20-s gait-step-speed fitness and beats its start on it. Both swing-knee brakes end stronger
    than the start's (RF's flexion brake, BFSH's extension brake), and over 60 s the swing
    knee peaks lower than the start's (documented: see human_gait_step_speed.json)."""

    sys.path.insert(0, str(REPO / "experiments"))
    import human_gait as hg

    from geyer_env.controllers import params as pr

    study = f"young-stepspeed-seed{seed}"
    g = REPO / "experiments" / "human_gait"
    text = (g / f"{study}.toml").read_text()
    assert "objective gait-step-speed" in text and f"seed {seed}\n" in text

    start_set = pr.load(g / f"{start}.toml")
    assert _archived_start(study) == start_set.to_dict()["reflex"]
    p = pr.load(g / f"{study}.toml")
    assert p.options == start_set.options
    with (REPO / "experiments" / "studies" / f"{study}.jsonl").open() as fh:
        head = json.loads(fh.readline())["user_attrs"]
    assert head["objective"] == "gait-step-speed" and head["speed_measure"] == "step_mean"

    new = _score_20s(p, "gait-step-speed")
    assert new == pytest.approx(_exported_fitness(text), abs=1e-6)
    assert new > _score_20s(start_set, "gait-step-speed")
    gains, gains0 = p.to_dict()["reflex"], start_set.to_dict()["reflex"]
    for brake in ("G_RF_knee_v", "G_BFSH_knee_v"):
        assert gains[brake] > gains0[brake], brake
    ref = hg.reference_at()
    knee, knee0 = (hg.measure(str(f), 60.0, ref)["swing_knee_peak_deg"]
                   for f in (g / f"{study}.toml", g / f"{start}.toml"))
    assert knee < knee0 - 2.0


def test_the_step_speed_search_from_ipop_seed_1_stopped_on_its_start():
    """experiments/human_gait/young-stepspeed-seed1.toml (human_gait.md, "Speed per step"): the
    gait-step-speed search from exactly IPOP seed 1's optimum stopped by the rule with its
    start the best (trial 0): the exported set is IPOP seed 1's reflexes exactly, and it
    re-walks the trial's 20-s gait-step-speed fitness (documented 99.184)."""

    from geyer_env.controllers import params as pr

    g = REPO / "experiments" / "human_gait"
    text = (g / "young-stepspeed-seed1.toml").read_text()
    assert "trial 0, fitness" in text and "stopped by the rule" in text
    assert "objective gait-step-speed" in text
    start = pr.load(g / "young-hamrect-ipop-seed1.toml")
    assert _archived_start("young-stepspeed-seed1") == start.to_dict()["reflex"]
    p = pr.load(g / "young-stepspeed-seed1.toml")
    assert p.to_dict()["reflex"] == start.to_dict()["reflex"] and p.options == start.options
    assert _score_20s(p, "gait-step-speed") == pytest.approx(_exported_fitness(text), abs=1e-6)


def test_the_step_speed_ipop_restart_of_seed_2_swings_the_knee_in_target_and_joins_seeds_1_3():
    """experiments/human_gait/young-stepspeed-ipop-seed2.toml (human_gait.md, "Speed per step"):
    step-speed seed 2 restarted from exactly its exported optimum with the population doubled
    (26, recorded with the run), same objective, space, step and seed, to the stop rule; it
    re-walks its trial's 20-s gait-step-speed fitness and beats its start. Over 60 s its swing
    knee peaks within the issue's 50-72 deg (documented 69.3), and with step-speed seeds 1 and
    3 it meets the repeatability target (documented: cadence spread 5.2 steps/min, curves
    within 1.6 deg hip and 4.6 deg knee)."""

    sys.path.insert(0, str(REPO / "experiments"))
    import human_gait as hg


    g = REPO / "experiments" / "human_gait"
    study = "young-stepspeed-ipop-seed2"
    p, text, start = _continued(study, g / "young-stepspeed-seed2.toml")
    assert "objective gait-step-speed" in text and "--popsize 26" in text
    with (REPO / "experiments" / "studies" / f"{study}.jsonl").open() as fh:
        run_rec = json.loads(fh.readline())["user_attrs"]["runs"][0]
    assert run_rec["popsize"] == 26 and run_rec["seed"] == 2

    new = _score_20s(p, "gait-step-speed")
    assert new == pytest.approx(_exported_fitness(text), abs=1e-6)
    assert new > _score_20s(start, "gait-step-speed")
    ref = hg.reference_at()
    rows = [hg.measure(str(g / f), 60.0, ref) for f in (
        "young-stepspeed-seed1.toml", f"{study}.toml", "young-stepspeed-seed3.toml")]
    assert 50.0 <= rows[1]["swing_knee_peak_deg"] <= 72.0
    assert hg.repeatability(rows)["repeatable"]
