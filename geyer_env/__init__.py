"""geyer_env: Geyer & Herr (2010) neuromuscular reflex walker in MuJoCo, with a Gymnasium env.

Importing the package registers ``geyer_env/Walker-v0``.
"""

from __future__ import annotations

import os

from geyer_env import paths as _paths

__version__ = "0.1.0"
#: Version of the model (skeleton, muscles, contact, reflex laws); stored with every result.
MODEL_VERSION = "gh2010-mujoco-1"

# In a source checkout the top-level controllers/ folder is this package's ``controllers``
# subpackage (pyproject.toml maps it there when installing).
if not (_paths.PACKAGE_DIR / "controllers").is_dir():
    __path__.append(str(_paths.PACKAGE_DIR.parent))  # noqa: F821 (package __path__)

os.environ.setdefault("MUJOCO_GL", "egl")


def _check_compiled_cache() -> None:
    from geyer_env import jitcache

    roots = [_paths.PACKAGE_DIR]
    if not (_paths.PACKAGE_DIR / "controllers").is_dir():
        roots.append(_paths.PACKAGE_DIR.parent / "controllers")
    jitcache.invalidate_stale(roots, _paths.PACKAGE_DIR / "__pycache__" / jitcache.STAMP_NAME)


_check_compiled_cache()  # before any compiled function is loaded (see geyer_env.jitcache)


def _register() -> None:
    import gymnasium as gym

    if "geyer_env/Walker-v0" not in gym.registry:
        gym.register(id="geyer_env/Walker-v0", entry_point="geyer_env.env:WalkerEnv")


_register()
