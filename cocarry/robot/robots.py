"""The registry of robot descriptions shipped with cocarry: the TOML files of
``cocarry/robot/descriptions/`` (their format: :mod:`cocarry.robot.files`).

Adding a robot is adding one file there, named after the robot (``NAME.toml``, with
``name = "NAME"``): nothing else. The shipped ones are Talos (the default), the Unitree G1
and Aldebaran Romeo.
"""

from __future__ import annotations

import functools
from pathlib import Path

from cocarry.errors import UnknownNameError
from cocarry.robot.description import RobotDescription
from cocarry.robot.files import RobotFileError, load_description

DESCRIPTIONS_DIR = Path(__file__).with_name("descriptions")
"""Folder of the shipped description files."""
DEFAULT_ROBOT = "talos"


def robot_names() -> list[str]:
    """Names of every registered robot."""
    return list(_shipped_names())


@functools.cache
def _shipped_names() -> tuple[str, ...]:
    """The description files' names, the folder listed once per process."""
    return tuple(sorted(path.stem for path in DESCRIPTIONS_DIR.glob("*.toml")))


@functools.cache
def _load(name: str) -> RobotDescription:
    path = DESCRIPTIONS_DIR / f"{name}.toml"
    description = load_description(path)
    if description.name != name:
        problem = f"{description.name!r} is not the file's name"
        raise RobotFileError(str(path), "name", problem, [name])
    return description


def get_description(name: str) -> RobotDescription:
    """The description of a registered robot; an unknown name lists the valid ones."""
    if name not in _shipped_names():
        raise UnknownNameError("robot", name, _shipped_names())
    return _load(name)
