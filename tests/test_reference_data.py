"""The reference data ship inside the package and are used from any folder without
``../shared``: every file is there, unchanged (hashes pinned), documented in PROVENANCE.md, and
``analyze``/``compare`` find them from a clean install outside the checkout."""

from __future__ import annotations

import hashlib
import json
import os
import shutil
import subprocess
from pathlib import Path

import pytest

from geyer_env.analysis import reference as rf

#: sha256 of every shipped file, as derived (see PROVENANCE.md: "kept byte for byte")
SHA256 = {
    "aging/boyer2017_trends.csv":
        "ee95be22715bb4a0300d3e829881b7396010fe99c6d07fde00a41ff089454811",
    "aging/thelen2003_aging.csv":
        "14e533d93a2815ad13ea9de55a9a10026c60e6ce06b2d65aafe624b702082570",
    "emg_timing/emg_normalActivation.json":
        "d2d74e14f269210a699afd1c12b5df2e4816db55b60d21a887bbb4c4932285dd",
    "emg_timing/stp_Normals.txt":
        "fb85b0598eeb24775e136f39b9184ee0d02f51de726df3eda7b77ddcafc7c630",
    "schreiber2019/per_cycle_scalars.csv":
        "287e3a921c33f366e21ed3f7fb768d08fa0a872acd3dd350eca4dec603925fc6",
    "schreiber2019/scalars_summary_by_condition.csv":
        "b17a0fcf30fdb3107af7ca148ab7357460688dc2750eada1a2d3148e2e124f29",
    "schreiber2019/tidy_C4_self_selected.csv":
        "b3711f84b713eb3baed684da8258147a8bb19a213f0517dd66ca290d1d93184c",
    "schreiber2019/tidy_C4_self_selected_age_le35.csv":
        "f7f4e557ba6ce18f7b77d20dc3cf54bd90c5add983e68a878d177c4666be0f4a",
    "schreiber2019/tidy_C5_fast.csv":
        "9027fc8181b33e1838d2b42abcb393f7e9bae11f459cdd057d5426b816764840",
    "schreiber2019/tidy_C5_fast_age_le35.csv":
        "8f0476e091c6492afc5d9ea9b779b6caa70371e195ae486ce8de50209334bbbf",
}


def test_every_reference_file_ships_unchanged_and_is_documented() -> None:
    root = rf.PACKAGED_ROOT
    assert root.is_dir() and root.parent.name == "geyer_env"
    shipped = {f.relative_to(root).as_posix() for f in root.rglob("*")
               if f.is_file() and f.suffix in (".csv", ".json", ".txt")}
    assert shipped == set(SHA256)
    for name, digest in SHA256.items():
        assert hashlib.sha256((root / name).read_bytes()).hexdigest() == digest, name
    provenance = (root / "PROVENANCE.md").read_text()
    for folder in ("schreiber2019/", "emg_timing/", "aging/"):
        assert f"`{folder}`" in provenance
    assert "CC BY 4.0" in provenance and "Schreiber" in provenance


def test_the_default_reference_is_the_packaged_one_unless_overridden(tmp_path: Path,
                                                                      monkeypatch) -> None:
    monkeypatch.delenv("GEYER_REFERENCE_DIR", raising=False)
    assert rf.default_root() == rf.PACKAGED_ROOT
    assert len(rf.load_trends(rf.PACKAGED_ROOT / "aging" / "boyer2017_trends.csv")) == 23
    monkeypatch.setenv("GEYER_REFERENCE_DIR", str(tmp_path))
    assert rf.default_root() == tmp_path


@pytest.mark.skipif(shutil.which("geyer-gait") is None, reason="package not installed")
def test_analyze_and_compare_use_the_packaged_data_from_any_folder(tmp_path: Path) -> None:
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "GEYER_REFERENCE_DIR")}

    def gg(*args: str) -> subprocess.CompletedProcess:
        return subprocess.run(["geyer-gait", *args], cwd=tmp_path, capture_output=True,
                              text=True, env=env, timeout=600)

    r = gg("simulate", "--params", "gh2010", "--duration", "8", "--out", "run", "--quiet")
    assert r.returncode == 0, r.stderr
    r = gg("analyze", "run", "--no-figures")
    assert r.returncode == 0, r.stderr
    assert "No human reference" not in r.stdout + r.stderr and " vs " in r.stdout, r.stdout
    r = gg("compare", "run", "run", "--json", "--no-figures")
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout.strip().splitlines()[-1])
    assert out["total"] == 23
