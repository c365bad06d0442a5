"""Reading the project's TOML data files: a shipped name or a user's file path."""

from __future__ import annotations

import tomllib
from pathlib import Path
from typing import Any

from geyer_env.errors import ConfigError


def read(name_or_path: str | Path, folder: Path, kind: str) -> tuple[dict[str, Any], Path]:
    """Parse ``folder/<name>.toml`` if such a shipped file exists, else the file at the path.

    ``kind`` names the file type in error messages ("parameter set", "space", ...). Returns the
    parsed mapping and the file's path; a missing file, malformed TOML or an unreadable file
    raises ConfigError with one line naming it.
    """
    text = str(name_or_path)
    path = folder / f"{text}.toml"
    if not path.is_file():
        path = Path(text)
        if not path.is_file():
            shipped = ", ".join(sorted(p.stem for p in folder.glob("*.toml")))
            raise ConfigError(f"{kind} '{text}' not found: not a shipped {kind} ({shipped}) "
                              "and no such file")
    try:
        return tomllib.loads(path.read_text()), path
    except tomllib.TOMLDecodeError as e:
        raise ConfigError(f"{path}: malformed TOML: {e}") from None
    except (OSError, UnicodeDecodeError) as e:
        raise ConfigError(f"{path}: cannot read: {e}") from None
