"""A robot description file: the TOML form of a :class:`RobotDescription`.

The shipped robots are files in ``cocarry/robot/descriptions/``
(:mod:`cocarry.robot.robots` lists them); adding a humanoid is writing one. Keys, with
lengths in m, frame angles in deg and joint angles in rad::

    name, urdf, srdf?, srdf_reference_state?, armature_kg_m2, gripper_joints?, notes?
    hold_object_position_m? = [x, y, z]     an object held in both hands (demos)
    torso = FRAME
    gains = [{ pattern, kp, kd }, ...]          first matching rule wins
    [reference_posture_rad]   JOINT = angle, ...  (optional)
    [feet.left], [feet.right]    sole = FRAME, length_m, width_m, contact_thickness_m?,
                                 contact_time_constant_s?
    [hands.left], [hands.right]  grasp = FRAME, ft_sensor = FRAME, ft_link
    [surfaces]                NAME = FRAME, ...  (chest, left_shoulder, left_forearm...)
    [controller_settings.wpg], [controller_settings.wbc]   "dotted.name" = value

    FRAME = { parent, xyz_m? = [x, y, z], rpy_deg? = [roll, pitch, yaw] }

``urdf`` and ``srdf`` are relative to example-robot-data's ``robots`` folder. A key
that is missing, unknown or of the wrong type is refused before anything is built, in
one line naming the file, the key and what is valid (:class:`RobotFileError`).
"""

from __future__ import annotations

import math
import tomllib
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import Any

from cocarry.errors import FileKeyError
from cocarry.robot.description import (
    SIDES,
    FootSpec,
    FrameSpec,
    GainRule,
    HandSpec,
    RobotDescription,
)

FRAME_KEYS = ("parent", "xyz_m", "rpy_deg")


class RobotFileError(FileKeyError):
    """A robot description file that cannot be loaded (:class:`cocarry.errors.FileKeyError`)."""


class _Table:
    """One TOML table of the file, read key by key; unknown keys are refused."""

    def __init__(self, source: str, path: str, data: Any) -> None:
        self.source, self.path = source, path
        if not isinstance(data, dict):
            raise RobotFileError(source, path, f"expected a table, got {type(data).__name__}")
        self.data: dict[str, Any] = data

    def where(self, key: str) -> str:
        """The dotted path of ``key`` in this table."""
        return f"{self.path}.{key}" if self.path else key

    def error(self, key: str, problem: str, valid: Iterable[str] = ()) -> RobotFileError:
        return RobotFileError(self.source, self.where(key), problem, valid)

    def only(self, allowed: Iterable[str]) -> None:
        """Refuse any key outside ``allowed``."""
        allowed = tuple(allowed)
        for key in self.data:
            if key not in allowed:
                raise self.error(key, "unknown key", allowed)

    def _get(self, key: str, required: bool) -> Any:
        if key not in self.data:
            if required:
                raise self.error(key, "missing")
            return None
        return self.data[key]

    def string(self, key: str, required: bool = True) -> str | None:
        value = self._get(key, required)
        if value is not None and not isinstance(value, str):
            raise self.error(key, f"expected a string, got {value!r}")
        return value

    def number(
        self, key: str, *, minimum: float | None = None, default: float | None = None
    ) -> float:
        value = self._get(key, default is None)
        if value is None:
            return float(default)  # type: ignore[arg-type]  # required: _get raised
        finite = isinstance(value, int | float) and math.isfinite(value)
        if isinstance(value, bool) or not finite:
            raise self.error(key, f"expected a finite number, got {value!r}")
        if minimum is not None and value < minimum:
            raise self.error(key, f"{value!r} is below its minimum", [f">= {minimum}"])
        return float(value)

    def vector3(self, key: str) -> tuple[float, float, float]:
        value = self._get(key, False)
        if value is None:
            return (0.0, 0.0, 0.0)
        ok = isinstance(value, list) and len(value) == 3
        if not ok or any(isinstance(v, bool) or not isinstance(v, int | float) for v in value):
            raise self.error(key, f"expected 3 numbers, got {value!r}")
        return (float(value[0]), float(value[1]), float(value[2]))

    def table(self, key: str, required: bool = True) -> _Table | None:
        value = self._get(key, required)
        if value is None:
            return None
        return _Table(self.source, self.where(key), value)

    def frame(self, key: str) -> FrameSpec:
        """A FRAME (module docstring): its angles converted to rad."""
        t = self.table(key)
        assert t is not None
        t.only(FRAME_KEYS)
        rpy_deg = t.vector3("rpy_deg")
        return FrameSpec(
            parent=str(t.string("parent")),
            xyz_m=t.vector3("xyz_m"),
            rpy_rad=(math.radians(rpy_deg[0]), math.radians(rpy_deg[1]), math.radians(rpy_deg[2])),
        )

    def sides(self, key: str) -> dict[str, _Table]:
        """A table holding exactly one sub-table per side."""
        t = self.table(key)
        assert t is not None
        t.only(SIDES)
        for side in SIDES:
            if side not in t.data:
                raise t.error(side, "missing", SIDES)
        return {side: _Table(self.source, t.where(side), t.data[side]) for side in SIDES}


def _gains(top: _Table) -> tuple[GainRule, ...]:
    rules = top.data.get("gains")
    if not isinstance(rules, list) or not rules:
        raise top.error("gains", "expected a non-empty list of { pattern, kp, kd }")
    out = []
    for k, rule in enumerate(rules):
        t = _Table(top.source, f"gains[{k}]", rule)
        t.only(("pattern", "kp", "kd"))
        kp, kd = t.number("kp", minimum=0.0), t.number("kd", minimum=0.0)
        out.append(GainRule(str(t.string("pattern")), kp, kd))
    return tuple(out)


def _numbers(top: _Table, key: str) -> dict[str, float]:
    """An optional table of names -> numbers (the reference posture)."""
    t = top.table(key, required=False)
    if t is None:
        return {}
    return {name: t.number(name) for name in t.data}


def _settings(top: _Table) -> dict[str, dict[str, float | str]]:
    t = top.table("controller_settings", required=False)
    if t is None:
        return {}
    out: dict[str, dict[str, float | str]] = {}
    for controller in t.data:
        c = t.table(controller)
        assert c is not None
        values: dict[str, float | str] = {}
        for name, value in c.data.items():
            if isinstance(value, bool) or not isinstance(value, int | float | str):
                raise c.error(name, f"expected a number or a name, got {value!r}")
            values[name] = float(value) if isinstance(value, int | float) else value
        out[controller] = values
    return out


TOP_KEYS = (
    "name",
    "urdf",
    "srdf",
    "srdf_reference_state",
    "armature_kg_m2",
    "gripper_joints",
    "notes",
    "torso",
    "gains",
    "reference_posture_rad",
    "feet",
    "hands",
    "surfaces",
    "controller_settings",
    "hold_object_position_m",
)


def description_from_toml(data: Mapping[str, Any], source: str) -> RobotDescription:
    """The description that the parsed TOML ``data`` of ``source`` holds (module docstring)."""
    top = _Table(source, "", dict(data))
    top.only(TOP_KEYS)
    feet = {}
    for side, t in top.sides("feet").items():
        t.only(("sole", "length_m", "width_m", "contact_thickness_m", "contact_time_constant_s"))
        feet[side] = FootSpec(
            sole=t.frame("sole"),
            length_m=t.number("length_m"),
            width_m=t.number("width_m"),
            contact_thickness_m=t.number("contact_thickness_m", default=0.02),
            contact_time_constant_s=(
                t.number("contact_time_constant_s") if "contact_time_constant_s" in t.data else None
            ),
        )
    hands = {}
    for side, t in top.sides("hands").items():
        t.only(("grasp", "ft_sensor", "ft_link"))
        hands[side] = HandSpec(
            grasp=t.frame("grasp"), ft_sensor=t.frame("ft_sensor"), ft_link=str(t.string("ft_link"))
        )
    surfaces_table = top.table("surfaces", required=False)
    surfaces = {}
    if surfaces_table is not None:
        surfaces = {name: surfaces_table.frame(name) for name in surfaces_table.data}
    grippers = top.data.get("gripper_joints", [])
    if not isinstance(grippers, list) or not all(isinstance(j, str) for j in grippers):
        raise top.error("gripper_joints", f"expected a list of joint names, got {grippers!r}")
    return RobotDescription(
        name=str(top.string("name")),
        urdf=str(top.string("urdf")),
        srdf=top.string("srdf", required=False),
        srdf_reference_state=top.string("srdf_reference_state", required=False),
        reference_posture_rad=_numbers(top, "reference_posture_rad"),
        feet=feet,  # type: ignore[arg-type]  # keys are the SIDES
        hands=hands,  # type: ignore[arg-type]
        surfaces=surfaces,
        torso=top.frame("torso"),
        gains=_gains(top),
        armature_kg_m2=top.number("armature_kg_m2", minimum=0.0),
        gripper_joints=tuple(grippers),
        controller_settings=_settings(top),
        hold_object_position_m=top.vector3("hold_object_position_m")
        if "hold_object_position_m" in top.data
        else None,
        notes=top.string("notes", required=False) or "",
    )


def load_description(path: Path) -> RobotDescription:
    """The description in the TOML file ``path``; a bad file raises :class:`RobotFileError`."""
    try:
        data = tomllib.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError) as err:
        raise RobotFileError(str(path), "", f"cannot be read: {err}") from None
    except tomllib.TOMLDecodeError as err:
        raise RobotFileError(str(path), "", f"is not valid TOML: {err}") from None
    return description_from_toml(data, str(path))
