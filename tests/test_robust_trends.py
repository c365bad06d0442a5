"""``geyer-gait compare-pairs``: the ageing trends over several young/aged pairs, on real walks
of the shipped young and aged sets (two pairs: the thesis' and the metabolic fitness')."""

from __future__ import annotations

import json
import os
import statistics
import subprocess
import sys
from pathlib import Path

import pytest

from geyer_env.analysis.compare import compare
from geyer_env.analysis.robust_trends import format_table, robust_trends

REPO = Path(__file__).resolve().parent.parent
PAIRS = (("young-1.3-thesis", "aged-1.3-thesis"), ("young-1.3-metabolic", "aged-1.3-metabolic"))


def cli(*args: str, cwd: Path) -> subprocess.CompletedProcess:
    env = dict(os.environ, PYTHONPATH=str(REPO))
    return subprocess.run([sys.executable, "-m", "geyer_env.cli", *args], capture_output=True,
                          text=True, cwd=cwd, env=env, timeout=600)


@pytest.fixture(scope="module")
def runs(tmp_path_factory) -> Path:
    """The four walks, written by the real ``simulate`` command (in this process)."""
    from geyer_env.cli import main

    root = tmp_path_factory.mktemp("pairs")
    for young, aged in PAIRS:
        for name, cond in ((young, []), (aged, ["--condition", "aged"])):
            assert main(["simulate", "--params", name, *cond, "--duration", "9", "--out",
                         str(root / name), "--quiet"]) == 0
    return root


def test_each_pair_counts_as_compare_does_and_the_verdicts_follow(runs: Path) -> None:
    pairs = [(runs / y, runs / a) for y, a in PAIRS]
    res = robust_trends(pairs)
    single = [compare(y, a, figures_on=False) for y, a in pairs]
    assert [p["confirmed"] for p in res["pairs"]] == [s["confirmed"] for s in single]
    assert res["single_run_confirmed"] == single[0]["confirmed"]
    assert res["total"] == 23 and res["n_young"] == 2
    for k, t in enumerate(res["trends"]):
        per_pair = [s["trends"][k] for s in single]
        assert t["metric"] == per_pair[0]["metric"]
        assert t["confirmed_pairs"] == sum(p["confirmed"] for p in per_pair)
        sign = 1 if t["expected"] == "increase" else -1
        sd = statistics.stdev([p["a"] for p in per_pair])
        effects = [sign * (p["b"] - p["a"]) / sd for p in per_pair]
        assert t["mean_effect_young_sd"] == pytest.approx(statistics.fmean(effects))
        want = ("reproduced" if all(p["confirmed"] for p in per_pair) else "contradicted"
                if all(sign * (p["b"] - p["a"]) < 0 for p in per_pair) else "noise")
        assert t["verdict"] == want
    both = sum(all(s["trends"][k]["confirmed"] for s in single) for k in range(23))
    assert res["confirmed_in_every_pair"] == both <= min(s["confirmed"] for s in single)


def test_one_pair_has_no_spread_and_the_command_reports_it(runs: Path) -> None:
    one = robust_trends([(runs / PAIRS[0][0], runs / PAIRS[0][1])])
    assert one["n_young"] == 1 and all(t["mean_effect_young_sd"] is None for t in one["trends"])
    assert one["confirmed_in_every_pair"] == one["single_run_confirmed"]
    args = [a for y, g in PAIRS for a in ("--pair", y, g)]
    r = cli("compare-pairs", *args, "--json", cwd=runs)
    assert r.returncode == 0, r.stderr
    res = json.loads(r.stdout)
    assert len(res["pairs"]) == 2 and len(res["trends"]) == 23
    text = format_table(res)
    assert f"confirmed in every pair: {res['confirmed_in_every_pair']} of 23" in text
    r = cli("compare-pairs", "--pair", "young-1.3-thesis", "no-such-run", cwd=runs)
    assert r.returncode == 2 and "no-such-run" in r.stderr and len(r.stderr.splitlines()) == 1
