"""The aged-versus-young study: the notebook and the script in short mode (10 s walks)."""

from __future__ import annotations

import csv
import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parent.parent
EXP = REPO / "experiments"
# the study compares against the human reference data of shared/ (beside the checkout in CI)


def test_study_notebook_short(tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
                              short_study, thesis_short_study) -> None:
    """The notebook in short mode, in folders that already hold the script's short studies of
    both trios: the notebook keeps those walks (its default, GEYER_STUDY_REUSE=1) and runs the
    rest (the examples, the comparisons, the figures)."""
    nbformat = pytest.importorskip("nbformat")
    nbclient = pytest.importorskip("nbclient")
    pytest.importorskip("ipykernel")
    study_out, study_run = short_study
    assert study_run.returncode == 0, study_run.stderr
    shutil.copytree(study_out, tmp_path / "nb")
    shutil.copytree(thesis_short_study, tmp_path / "nb-force")
    walked = {(d, n): (tmp_path / d / n / "summary.json").stat().st_mtime_ns
              for d in ("nb", "nb-force") for n in ("young", "aged-1.0", "aged-1.3")}
    monkeypatch.setenv("GEYER_STUDY_SHORT", "1")
    monkeypatch.setenv("GEYER_STUDY_OUT", str(tmp_path / "nb"))
    monkeypatch.delenv("GEYER_STUDY_REUSE", raising=False)
    monkeypatch.setenv("PYTHONPATH", os.pathsep.join(
        [str(REPO), *filter(None, [os.environ.get("PYTHONPATH")])]))
    monkeypatch.setenv("MPLBACKEND", "Agg")
    nb = nbformat.read(EXP / "aged_vs_young.ipynb", as_version=4)
    for cell in nb.cells:
        if cell.cell_type == "code":
            cell.outputs = []
    nbclient.NotebookClient(nb, timeout=300, kernel_name="python3",
                            resources={"metadata": {"path": str(EXP)}}).execute()
    text = "".join(o.get("text", "") + json.dumps(o.get("data", {}))
                   for c in nb.cells if c.cell_type == "code" for o in c.outputs)
    assert not any(o.get("output_type") == "error"
                   for c in nb.cells if c.cell_type == "code" for o in c.outputs)
    assert "short mode: True" in text
    assert "hip_heel_strike_angle" in text and "ankle_power_absorption_peak" in text
    assert "Confirmed: aged-1.0" in text and "| aged speed | confirmed in every pair |" in text
    assert "| self-selected-aged |" in text and "| aged-1.3-exo10 |" in text
    assert "| spastic-seed0 |" in text and "| thesis trio:" in text
    assert (tmp_path / "nb" / "trends.csv").is_file()
    assert (tmp_path / "nb" / "exo" / "exo_aged.json").is_file()
    assert (tmp_path / "nb-force" / "study.json").is_file()
    assert not (tmp_path / "nb" / "young" / "figures").exists()  # short mode: no figures
    assert walked == {(d, n): (tmp_path / d / n / "summary.json").stat().st_mtime_ns
                      for d, n in walked}  # the script's walks were kept, not walked again


@pytest.fixture(scope="module")
def short_study(tmp_path_factory) -> tuple[Path, subprocess.CompletedProcess]:
    """The study script in short mode: its output folder and the finished process."""
    cwd = tmp_path_factory.mktemp("study")
    out = cwd / "s"
    env = dict(os.environ, PYTHONPATH=str(REPO))
    r = subprocess.run([sys.executable, str(EXP / "aged_vs_young.py"), "--short", "--out",
                        str(out)], capture_output=True, text=True, cwd=cwd, env=env,
                       timeout=300)
    return out, r


def test_study_script_short(short_study) -> None:
    out, r = short_study
    assert r.returncode == 0, r.stderr
    res = json.loads((out / "study.json").read_text())
    assert res["short"] and res["duration_s"] == 10.0
    for name in ("young", "aged-1.0", "aged-1.3"):
        st = res["spatiotemporal"][name]
        assert st["n_cycles"] >= 4 and st["cadence_steps_per_min"] > 60
        summary = json.loads((out / name / "summary.json").read_text())
        assert st["cost_of_transport_umberger_J_per_kg_m"] == summary[
            "cost_of_transport_umberger_J_per_kg_m"] > 1.0
    assert abs(res["spatiotemporal"]["aged-1.0"]["speed_m_s"] - 1.0) < 0.05
    with (out / "trends.csv").open() as f:
        rows = list(csv.DictReader(f))
    assert len(rows) == 23
    for name in ("aged-1.0", "aged-1.3"):
        n = sum(row[f"{name}_confirmed"] == "True" for row in rows)
        assert n == res["confirmed"][name] and res["total"][name] == 23
    assert "| speed [m/s] |" in (out / "spatiotemporal.md").read_text()
    assert (out / "spatiotemporal.csv").is_file()
    assert "Confirmed: aged-1.0" in r.stdout and "| cadence [steps/min] |" in r.stdout
    # the default trio is the predictive gait's representative pair, with the seed pairs'
    # robust counts (short mode: the committed 60-s result) and the self-selected speeds
    assert res["fitness"] == "gait" and res["sets"]["aged-1.3"] == "aged-1.3"
    seeds = json.loads((EXP / "aged_seeds.json").read_text())
    rep = seeds["representative"]["seed"]
    assert res["sets"]["young"].endswith(f"experiments/params/young-1.3-seed{rep}.toml")
    assert res["robust"]["representative"]["seed"] == rep
    for v in ("1.3", "1.0"):
        assert (res["robust"]["per_speed"][v]["confirmed_in_every_pair"]
                == seeds["trends"][v]["confirmed_in_every_pair"])
    ss = res["self_selected"]
    for name, cond in (("self-selected-young", []), ("self-selected-aged", ["aged"])):
        summary = json.loads((out / name / "summary.json").read_text())
        assert [c["name"] for c in summary["conditions"]] == cond
        assert not ss["runs"][name]["fell"] and ss["runs"][name]["speed_m_s"] > 0.5
    assert ss["aged_slower"] == (ss["runs"]["self-selected-aged"]["speed_m_s"]
                                 < ss["runs"]["self-selected-young"]["speed_m_s"])
    assert "| aged speed | confirmed in every pair |" in (out / "robust.md").read_text()
    # a walk is reused only for the same set, duration and conditions
    sys.path.insert(0, str(EXP))
    try:
        import aged_vs_young as avy
    finally:
        sys.path.remove(str(EXP))
    assert avy._reusable(out / "aged-1.0", 10.0, "aged-1.0", ["aged"])
    assert not avy._reusable(out / "aged-1.0", 10.0, "aged-1.0", ["aged", "weak-plantarflexors"])
    assert not avy._reusable(out / "young", 10.0, "young-1.3-thesis", ["aged"])
    assert not avy._reusable(out / "young", 20.0, "young-1.3-thesis", [])


@pytest.fixture(scope="module")
def thesis_short_study(tmp_path_factory) -> Path:
    """The study script in short mode on the thesis' trio (``--fitness force``: sets that no
    later re-ship changes), its output folder."""
    cwd = tmp_path_factory.mktemp("study-force")
    out = cwd / "s"
    env = dict(os.environ, PYTHONPATH=str(REPO))
    r = subprocess.run([sys.executable, str(EXP / "aged_vs_young.py"), "--short", "--fitness",
                        "force", "--out", str(out)], capture_output=True, text=True, cwd=cwd,
                       env=env, timeout=300)
    assert r.returncode == 0, r.stderr
    return out


def _restore(study: Path, names: list[str], out: Path) -> tuple[dict, str]:
    """restore_reflexes.py on ``study`` with the young set's ``names``, 10-s walks: its JSON and
    its stdout."""
    js = out.with_suffix(".json")
    env = dict(os.environ, PYTHONPATH=str(REPO))
    r = subprocess.run([sys.executable, str(EXP / "restore_reflexes.py"), str(study), "--names",
                        *names, "--duration", "10", "--out", str(out), "--json", str(js)],
                       capture_output=True, text=True, cwd=out.parent, env=env, timeout=300)
    assert r.returncode == 0, r.stderr
    return json.loads(js.read_text()), r.stdout


def test_restore_reflexes_walks_the_aged_sets_with_young_reflexes(thesis_short_study,
                                                                   tmp_path: Path) -> None:
    """The counterfactual: each aged set with the named parameters of the young set (and only
    those), walked under the study's conditions and scored against the study's young walk; a
    walk that falls is reported with its own time and no trends. On the thesis' trio (frozen
    sets): young TA reflexes on both aged sets walk 10 s and move the ankle at heel strike;
    young balance gains tip aged-1.3 over."""
    from geyer_env.controllers import params as pr

    study = thesis_short_study
    sets = json.loads((study / "study.json").read_text())["sets"]
    before = {t["metric"]: t for t in json.loads((study / "study.json").read_text())["trends"]}
    young = pr.load(sets["young"])
    fell = {}
    for names, label in ((["G_TA", "l_off_TA", "G_SOLTA"], "ta"),
                         (["k_p", "k_d", "theta_ref"], "balance")):
        out = tmp_path / label
        res, stdout = _restore(study, names, out)
        for a in ("aged-1.0", "aged-1.3"):
            aged = pr.load(sets[a])
            restored = pr.load(out / f"1-{a}" / "params.toml")
            for n in pr.REFLEX_NAMES:
                assert restored.reflex[n] == (young if n in names else aged).reflex[n], n
            walk = json.loads((out / f"1-{a}" / "walk" / "summary.json").read_text())
            assert [c["name"] for c in walk["conditions"]] == ["aged"]
            got = res["results"][0][a]
            # the tool reports the walk as it went: a fall with the walk's own time, no trends
            assert got["fell"] == walk["fell"] and got["time_alive_s"] == walk["time_alive_s"]
            s = res["summary"][a]
            assert s["fell"] == int(walk["fell"])
            fell[label, a] = walk["fell"]
            if walk["fell"]:
                assert s["mean_after"] is None and not got.get("after")
                continue
            assert len(got["after"]) == 23
            if label == "ta":  # the TA reflexes set the ankle at heel strike
                assert abs(got["after_values"]["ankle_heel_strike_angle"]
                           - before["ankle_heel_strike_angle"][a]) > 0.5
            if got["on_target"]:
                assert s["mean_after"] == sum(got["after"].values())
        falls = " | ".join(f"{res['summary'][a]['fell']}/1" for a in ("aged-1.0", "aged-1.3"))
        assert f"| fall | {falls} |" in stdout
    assert fell == {("ta", "aged-1.0"): False, ("ta", "aged-1.3"): False,
                    ("balance", "aged-1.0"): False, ("balance", "aged-1.3"): True}
    env = dict(os.environ, PYTHONPATH=str(REPO))
    bad = subprocess.run([sys.executable, str(EXP / "restore_reflexes.py"), str(study),
                          "--names", "G_TAA"], capture_output=True, text=True, env=env)
    assert bad.returncode == 2 and "unknown reflex parameter 'G_TAA'" in bad.stderr


def test_trend_reach_scores_each_trial_by_the_trends_of_its_walk(short_study,
                                                                  tmp_path: Path) -> None:
    """The reachability search: its first trial is the start set, walked as the study walks it
    and scored in memory exactly as ``compare`` scores the study's walk; a resumed search keeps
    its trials, one with other settings is refused."""
    import optuna

    sys.path.insert(0, str(EXP))
    try:
        import trend_reach as tr
    finally:
        sys.path.remove(str(EXP))
    study, _ = short_study
    out = tmp_path / "reach"
    env = dict(os.environ, PYTHONPATH=str(REPO))
    cmd = [sys.executable, str(EXP / "trend_reach.py"), "--young", str(study / "young"),
           "--start", "aged-1.3", "--target-speed", "1.3", "--trials", "3",
           "--trial-duration", "10", "--walk", "10", "--out", str(out)]
    r = subprocess.run(cmd, capture_output=True, text=True, cwd=tmp_path, env=env, timeout=300)
    assert r.returncode == 0, r.stderr
    res = json.loads((out / "result.json").read_text())
    reach = optuna.load_study(study_name=tr.STUDY, storage=f"sqlite:///{out / 'study.db'}")
    first = reach.trials[0]
    from geyer_env.controllers import params as pr

    start = pr.load("aged-1.3")
    assert all(first.params[n] == start.reflex[n] for n in first.params)
    counted = json.loads((study / "study.json").read_text())["confirmed"]["aged-1.3"]
    assert first.user_attrs["confirmed"] == counted == res["start"]["confirmed"]
    # the start's walk (simulate, same 10 s, Umberger effort at 1.3 m/s) is the trial's episode
    assert res["start"]["fitness"] == pytest.approx(first.user_attrs["fitness"], abs=1e-9)
    a = first.user_attrs
    on = abs(a["speed_m_s"] - 1.3) <= 0.05
    assert first.value == pytest.approx(1 + counted + a["fitness"] / 100 if on
                                        else 0.5 * (1 - abs(a["speed_m_s"] - 1.3) / 1.3))
    assert len(reach.trials) == 3 and res["search"]["trials"] == 3
    if on:  # at least the start is on target: the best on-target trial was walked and scored
        top = res["search"]["walked"][0]
        assert (out / "top-1.toml").is_file() and len(top["metrics"]) == top["confirmed"]
    assert "Reachability search" in r.stdout
    again = subprocess.run(cmd, capture_output=True, text=True, cwd=tmp_path, env=env,
                           timeout=300)
    assert again.returncode == 0, again.stderr
    assert len(optuna.load_study(study_name=tr.STUDY,
                                 storage=f"sqlite:///{out / 'study.db'}").trials) == 3
    other = subprocess.run([*cmd[:-2], "--seed", "2", "--out", str(out)], capture_output=True,
                           text=True, cwd=tmp_path, env=env, timeout=300)
    assert other.returncode == 1 and "holds a search with other settings (seed)" in other.stderr
    bad = subprocess.run([*cmd[:3], str(tmp_path / "missing"), *cmd[4:-1], str(tmp_path / "b")],
                         capture_output=True, text=True, cwd=tmp_path, env=env, timeout=300)
    assert bad.returncode == 1 and bad.stderr.strip().splitlines() == [
        f"trend_reach: run directory {tmp_path / 'missing'} does not exist"]
    assert not (tmp_path / "b" / "study.db").exists()
    # fallen < off target < on target, then the count, then the fitness
    values = [tr.trial_value(True, 5.0, 10.0, None, 1.3, None, 50.0),
              tr.trial_value(False, 10.0, 10.0, 1.0, 1.3, 20, 90.0),
              tr.trial_value(False, 10.0, 10.0, 1.3, 1.3, 12, 40.0),
              tr.trial_value(False, 10.0, 10.0, 1.3, 1.3, 12, 90.0),
              tr.trial_value(False, 10.0, 10.0, 1.3, 1.3, 13, 10.0)]
    assert values == sorted(values) and len(set(values)) == 5


@pytest.mark.slow  # exploratory research; its script's short run stays in CI
def test_the_shipped_reach_set_confirms_its_documented_count(tmp_path: Path) -> None:
    """``experiments/params/aged-1.3-reach17.toml`` (trend_reach.md): walked 60 s under
    --condition aged it keeps 1.3 m/s and confirms 17 of the 23 trends against
    young-1.3-metabolic, with shorter, more frequent steps than the young model."""
    env = dict(os.environ, PYTHONPATH=str(REPO))

    def walk(name: str, params: str, *cond: str) -> dict:
        cmd = [sys.executable, "-m", "geyer_env.cli", "simulate", "--params", params,
               "--duration", "60", "--record-hz", "500", "--out", str(tmp_path / name),
               "--quiet"]
        for c in cond:
            cmd += ["--condition", c]
        r = subprocess.run(cmd, capture_output=True, text=True, env=env, timeout=300)
        assert r.returncode == 0, r.stderr
        return json.loads((tmp_path / name / "summary.json").read_text())

    young = walk("young", "young-1.3-metabolic")
    aged = walk("aged", str(EXP / "params" / "aged-1.3-reach17.toml"), "aged")
    assert not aged["fell"] and abs(aged["mean_speed_m_s"] - 1.3) <= 0.05
    assert aged["step_length_m"] < young["step_length_m"]
    assert aged["cadence_steps_per_min"] > young["cadence_steps_per_min"]
    for name in ("young", "aged"):
        r = subprocess.run([sys.executable, "-m", "geyer_env.analysis.cli", "analyze",
                            str(tmp_path / name), "--no-figures"], capture_output=True,
                           text=True, env=env, timeout=300)
        assert r.returncode == 0, r.stderr
    r = subprocess.run([sys.executable, "-m", "geyer_env.analysis.cli", "compare",
                        str(tmp_path / "young"), str(tmp_path / "aged"), "--json",
                        "--no-figures"], capture_output=True, text=True, env=env, timeout=300)
    assert r.returncode == 0, r.stderr
    assert json.loads(r.stdout)["confirmed"] == 17


@pytest.mark.parametrize("args, message", [
    (["--set", "old=aged-1.0"], "--set: unknown run 'old'; allowed: young, aged-1.0, aged-1.3"),
    (["--set", "aged-1.0"], "--set 'aged-1.0': expected RUN=PARAMS"),
    (["--fitness", "speed"], "invalid choice: 'speed'")])
def test_study_script_rejects_bad_sets_before_simulating(tmp_path: Path, args, message) -> None:
    out = tmp_path / "s"
    r = subprocess.run([sys.executable, str(EXP / "aged_vs_young.py"), "--out", str(out), *args],
                       capture_output=True, text=True, cwd=tmp_path,
                       env=dict(os.environ, PYTHONPATH=str(REPO)), timeout=60)
    assert r.returncode == 2 and message in r.stderr.strip().splitlines()[-1]
    assert not out.exists()
