"""Locating the model files shipped by example-robot-data (installed from PyPI, offline)."""

from __future__ import annotations

import functools
import sysconfig
from pathlib import Path

from cocarry.errors import CocarryError


@functools.cache
def share_dir() -> Path:
    """The folder that ``package://example-robot-data/...`` URIs are relative to."""
    for key in ("purelib", "platlib", "data"):
        candidate = Path(sysconfig.get_paths()[key]) / "cmeel.prefix" / "share"
        if (candidate / "example-robot-data" / "robots").is_dir():
            return candidate
    raise CocarryError(
        "example-robot-data is not installed in this environment "
        "(expected <site-packages>/cmeel.prefix/share/example-robot-data); "
        "install it with `pip install example-robot-data`"
    )


def robots_dir() -> Path:
    """example-robot-data's ``robots`` folder."""
    return share_dir() / "example-robot-data" / "robots"


def resolve_package_uri(uri: str) -> Path:
    """Turn a ``package://pkg/rel/path`` URI (or a plain path) into a file path."""
    if uri.startswith("package://"):
        return share_dir() / uri[len("package://") :]
    return Path(uri)


def robot_file(relative: str) -> Path:
    """A file under example-robot-data's ``robots`` folder; missing files raise."""
    path = robots_dir() / relative
    if not path.is_file():
        raise CocarryError(f"model file {relative!r} not found under {robots_dir()}")
    return path
