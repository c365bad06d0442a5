"""The trunk's angular-momentum budget (experiments/trunk_budget.py) closes on real MuJoCo walks."""

from __future__ import annotations

import json
import sys
from pathlib import Path

import pytest

from geyer_env import cli

REPO = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(REPO / "experiments"))
import trunk_budget as tb  # noqa: E402


@pytest.fixture(scope="module")
def walk(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("budget") / "young"
    assert cli.main(["simulate", "--params", "young-1.3-thesis", "--duration", "10", "--record-hz",
                     "500", "--out", str(out), "--quiet"]) == 0
    return out


def test_hat_segment_is_read_from_the_model() -> None:
    # spec §1.2: HAT 53.5 kg, 3.0 kg m^2, COM 0.35 m above the hip joints
    assert tb.hat_body() == pytest.approx((53.5, 3.0, 0.35))


def test_the_budget_closes_and_its_terms_sum_to_the_pitch_rise(walk: Path) -> None:
    res = tb.budget(walk)
    assert res["cycles"] >= 6
    # I theta'' from MuJoCo equals the hip torques plus the hip force's moment: a wrong sign, a
    # wrong inertia or COM height leaves a residual of the size of the signal
    assert res["residual_rms_Nm"] < 0.1 * res["I_ddtheta_rms_Nm"]
    m = res["mean"]
    parts = sum(m[k] for k, _ in tb.TERMS)
    assert parts == pytest.approx(m["pitch_rise"], abs=0.5)
    assert m["pitch_rise"] > 2.0 and 5.0 < m["peak_pct"] <= 30.0
    # early stance: the loading leg's hip holds the trunk back, braking pitches it forward
    assert m["hip_lead"] < 0 < m["reaction_horizontal"]
    # the static share is m g h sin(theta): forward for a forward-leaning trunk
    assert m["reaction_vertical_static"] > 0
    bins = res["profile_bins_pct"]
    lead = [row[res["profile_terms"].index("hip_lead")] for row in res["profile_Nm"]]
    assert len(lead) == len(bins) and min(lead) < -50.0


def test_command_prints_the_table_and_names_a_bad_folder(walk: Path, tmp_path: Path,
                                                          capsys: pytest.CaptureFixture) -> None:
    js = tmp_path / "b.json"
    assert tb.main([str(walk), "--json", str(js)]) == 0
    text = capsys.readouterr().out
    assert "| hip torque, trailing leg |" in text and "**pitch rise**" in text
    saved = json.loads(js.read_text())
    assert saved[0]["mean"] == tb.budget(walk)["mean"]  # same recording, same numbers
    with pytest.raises(SystemExit, match="has no timeseries.csv"):
        tb.budget(tmp_path)
    # many runs print pooled: range (median) and each forward source's share of the push
    table = tb.pooled(saved * (tb.MAX_COLUMNS + 1))
    m = saved[0]["mean"]
    push = sum(m[k] for k in tb.FORWARD)
    assert f"({m['hip_trail']:+.1f}) | {100 * m['hip_trail'] / push:.0f} % |" in table
    assert f"{tb.MAX_COLUMNS + 1} runs" in table
