"""The compiled-code cache follows every source file, not only the one a function lives in."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from geyer_env import jitcache
from geyer_env.paths import PACKAGE_DIR

REPO = Path(__file__).resolve().parent.parent


def _cache_file(root: Path, name: str) -> Path:
    f = root / "__pycache__" / name
    f.parent.mkdir(parents=True, exist_ok=True)
    f.write_bytes(b"compiled")
    return f


def test_cache_files_go_when_any_source_changes_and_stay_otherwise(tmp_path: Path) -> None:
    a, b = tmp_path / "pkg", tmp_path / "controllers"
    for root, text in ((a, "x = 1\n"), (b, "def law():\n    return 0.01\n")):
        root.mkdir()
        (root / "mod.py").write_text(text)
    stamp = a / "__pycache__" / jitcache.STAMP_NAME
    first = _cache_file(a, "kernel.run_steps-1.py311.nbi")
    assert jitcache.invalidate_stale([a, b], stamp)  # no record yet: unknown provenance
    assert not first.exists() and stamp.read_text().strip() == jitcache.source_hash([a, b])
    kept = [_cache_file(a, "kernel.run_steps-1.py311.nbi"), _cache_file(b, "mod.law-1.py311.nbc")]
    assert not jitcache.invalidate_stale([a, b], stamp)  # same sources: the cache stays
    assert all(f.exists() for f in kept)
    (b / "mod.py").write_text("def law():\n    return 0.02\n")  # the *other* root's file
    assert jitcache.invalidate_stale([a, b], stamp)
    assert not any(f.exists() for f in kept)
    other = _cache_file(a, "notes.txt")  # only numba's index and data files are removed
    (a / "mod.py").write_text("x = 2\n")
    jitcache.invalidate_stale([a, b], stamp)
    assert other.exists()


def test_importing_the_package_records_the_hash_of_its_sources() -> None:
    roots = [PACKAGE_DIR]
    if not (PACKAGE_DIR / "controllers").is_dir():
        roots.append(PACKAGE_DIR.parent / "controllers")
    stamp = PACKAGE_DIR / "__pycache__" / jitcache.STAMP_NAME
    assert stamp.read_text().strip() == jitcache.source_hash(roots)


@pytest.mark.slow
def test_an_edited_reflex_law_reaches_the_cached_kernel(tmp_path: Path) -> None:
    """Compile and cache the kernel in a copy of the checkout, edit only controllers/reflex.py
    (the kernel's own file stays as it was), and walk again: the new law runs."""
    for name in ("geyer_env", "controllers", "assets"):
        shutil.copytree(REPO / name, tmp_path / name,
                        ignore=shutil.ignore_patterns("__pycache__"))
    env = dict(os.environ, PYTHONPATH=str(tmp_path))
    code = ("from geyer_env.simulation import Simulation; "
            "print(repr(Simulation('gh2010').run(1.0).episode_return))")

    def walk() -> float:
        r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                           env=env, cwd=tmp_path, timeout=900)
        assert r.returncode == 0, r.stderr
        return float(r.stdout.strip().splitlines()[-1])

    before = walk()
    assert list((tmp_path / "geyer_env" / "__pycache__").glob("kernel.run_steps*.nbi"))
    reflex = tmp_path / "controllers" / "reflex.py"
    text = reflex.read_text()
    assert text.count("    s0 = 0.01\n") == 1
    reflex.write_text(text.replace("    s0 = 0.01\n", "    s0 = 0.05\n"))
    after = walk()
    assert after != before
    for f in tmp_path.rglob("*.nb[ic]"):  # a cold compile of the edited sources agrees
        f.unlink()
    assert walk() == after
