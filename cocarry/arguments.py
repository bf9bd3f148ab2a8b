"""Command-line values checked as they are parsed: numbers in their ranges, output folders.

Each function here is an ``argparse`` ``type=``: it returns the parsed value or
raises :class:`argparse.ArgumentTypeError` with the valid range, so argparse
prints the usage line and ``error: argument --NAME: ...`` and exits with code 2
before anything runs. Not a number, ``nan``, ``inf``, a negative count or a zero
duration are all refused here, never passed on.
"""

from __future__ import annotations

import argparse
import math
import os
from collections.abc import Callable
from pathlib import Path

SEED_MAX = 2**32 - 1
"""Largest seed a NumPy generator takes from the command line [-]."""


def _range_text(low: float, high: float, low_open: bool, unit: str) -> str:
    left = "(" if low_open else "["
    return f"{left}{low:g}, {high:g}]{unit and ' ' + unit}"


def real(low: float, high: float, unit: str = "", low_open: bool = False) -> Callable[[str], float]:
    """A type for a finite number in ``[low, high]`` (``(low, high]`` if ``low_open``)."""
    valid = _range_text(low, high, low_open, unit)

    def parse(text: str) -> float:
        try:
            value = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r} is not a number; valid: {valid}") from None
        if not (math.isfinite(value) and (value > low if low_open else value >= low)) or (
            value > high
        ):
            raise argparse.ArgumentTypeError(f"{text!r} is out of range; valid: {valid}")
        return value

    parse.__name__ = "number"  # argparse names the type in "invalid number value"
    return parse


def integer(low: int, high: int, what: str = "") -> Callable[[str], int]:
    """A type for an integer in ``[low, high]``."""
    valid = f"an integer in [{low}, {high}]{what and ' ' + what}"

    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(
                f"{text!r} is not an integer; valid: {valid}"
            ) from None
        if not low <= value <= high:
            raise argparse.ArgumentTypeError(f"{text!r} is out of range; valid: {valid}")
        return value

    parse.__name__ = "integer"
    return parse


seed = integer(0, SEED_MAX)
"""A random seed: an integer in [0, 2^32 - 1]."""


def output_problem(path: Path) -> str | None:
    """Why ``path`` cannot be an output folder (None: it can).

    It must be a folder or not exist yet, and the nearest folder that exists on its
    way (itself or a parent) must be writable, so that the run can create it.
    """
    try:
        if path.exists() and not path.is_dir():
            return "is a file, not a folder"
        existing = path
        while not existing.exists():
            if existing.parent == existing:
                break
            existing = existing.parent
        if existing.exists() and not existing.is_dir():
            return f"cannot be created: {existing} is a file"
        if not os.access(existing, os.W_OK | os.X_OK):
            shown = "" if existing == path else f" ({existing} is not)"
            return f"is not writable{shown}"
    except (OSError, ValueError) as err:
        return f"is not a usable path ({err})"
    return None


def output_folder(text: str) -> Path:
    """A type for an output folder: refuses a file or an unwritable place."""
    path = Path(text)
    problem = output_problem(path)
    if problem is not None:
        raise argparse.ArgumentTypeError(f"{text!r} {problem}; valid: a writable folder")
    return path
