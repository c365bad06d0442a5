"""Where the package's data files are, installed or in a source checkout.

Installed, ``assets/`` and ``controllers/`` sit inside the package (``geyer_env/assets``,
``geyer_env/controllers``, mapped by pyproject.toml). In a source checkout they are the
top-level folders beside ``geyer_env/``.
"""

from __future__ import annotations

from pathlib import Path

PACKAGE_DIR = Path(__file__).resolve().parent


def data_dir(name: str) -> Path:
    """The folder ``name`` (``assets`` or ``controllers``), installed or in the checkout."""
    inside = PACKAGE_DIR / name
    if inside.is_dir():
        return inside
    beside = PACKAGE_DIR.parent / name
    if beside.is_dir():
        return beside
    raise FileNotFoundError(f"geyer_env data folder '{name}' is missing from {PACKAGE_DIR}")


def model_path() -> Path:
    """The MJCF model of the biped."""
    return data_dir("assets") / "biped.xml"
