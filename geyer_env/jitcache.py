"""Keep numba's on-disk cache of the compiled kernel in step with the sources.

Numba keys a cached function by its own source file only: when a function it calls lives in
another file (the kernel calls the reflex laws, the muscle laws, the contact law, ...), editing
that file leaves the caller's cached machine code in place, and the old law keeps running. At
import, :func:`invalidate_stale` hashes every source file of the package and, when the hash
differs from the one recorded with the cache, removes the cached functions (``*.nbi``,
``*.nbc``) so that numba compiles them again from the current sources.
"""

from __future__ import annotations

import hashlib
import os
from collections.abc import Iterable
from pathlib import Path

STAMP_NAME = "geyer_env-sources.sha256"


def source_hash(roots: Iterable[Path]) -> str:
    """SHA-256 of the paths (relative to their root) and contents of every ``*.py`` below."""
    h = hashlib.sha256()
    for root in roots:
        for f in sorted(Path(root).rglob("*.py")):
            h.update(f.relative_to(root).as_posix().encode())
            h.update(b"\0")
            h.update(f.read_bytes())
    return h.hexdigest()


def invalidate_stale(roots: Iterable[Path], stamp: Path) -> bool:
    """Remove the numba cache files under ``roots`` unless ``stamp`` holds their sources' hash;
    then record the hash. Returns whether files were removed. A folder that cannot be written
    (an installation without write access) is left as it is."""
    roots = [Path(r) for r in roots]
    digest = source_hash(roots)
    try:
        if stamp.read_text().strip() == digest:
            return False
    except OSError:
        pass
    removed = False
    for root in roots:
        for f in list(root.rglob("__pycache__/*.nb[ic]")):
            try:
                f.unlink()
                removed = True
            except OSError:
                pass
    try:
        stamp.parent.mkdir(parents=True, exist_ok=True)
        tmp = stamp.with_suffix(f".{os.getpid()}.tmp")
        tmp.write_text(digest + "\n")
        tmp.replace(stamp)
    except OSError:
        pass
    return removed
