"""Argument parsers shared by the command-line modules (one-line, field-naming errors)."""

from __future__ import annotations

import argparse
import math


def positive(name: str):
    """An argparse ``type`` accepting a finite number > 0; errors name the flag ``name``."""

    def parse(text: str) -> float:
        try:
            x = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{name} must be a number, got {text!r}") from None
        if not math.isfinite(x) or x <= 0:
            raise argparse.ArgumentTypeError(f"{name} must be > 0, got {text}")
        return x

    return parse
