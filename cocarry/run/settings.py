"""Controller settings overridden by name: a scenario's ``[gains.wpg]`` / ``[gains.wbc]``
tables and a campaign's ``--set wpg.NAME=VALUE``.

A setting is a dotted path into a frozen parameter dataclass
(:class:`cocarry.wpg.params.WalkingParams` for ``wpg``,
:class:`cocarry.wbc.controller.WbcParams` for ``wbc``,
:class:`cocarry.control.force_monitor.ForceMonitorParams` for ``monitor``), for example
``impedance.damping_ns_per_m`` or ``predictor``. :func:`apply_settings` rebuilds
the dataclasses along the path with :func:`dataclasses.replace`, so every value
goes through the ``__post_init__`` check of the parameter set that receives it: a
bad value is refused with that set's own message (its valid range), an unknown
name with the list of the names that exist at that level.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from typing import Any, TypeVar

from cocarry.errors import CocarryError
from cocarry.robot.description import RobotDescription

P = TypeVar("P")

CONTROLLERS: tuple[str, ...] = ("wpg", "wbc", "monitor")
"""Controllers whose parameters a setting may name (``monitor``: the dangerous-force
monitor, :class:`cocarry.control.force_monitor.ForceMonitorParams`)."""


def controller_defaults(robot: str | None = None) -> dict[str, Any]:
    """Each controller's default parameter set, which a setting is checked against: with
    a ``robot`` name, the closed loop's for that robot, its own settings applied (a
    robot's figures bound some settings: the G1's feet stand at least 0.21 m apart)."""
    from cocarry.control.force_monitor import ForceMonitorParams
    from cocarry.wbc.controller import WbcParams
    from cocarry.wpg.params import WalkingParams

    defaults = {"wpg": WalkingParams(), "wbc": WbcParams(), "monitor": ForceMonitorParams()}
    if robot is None:
        return defaults
    from cocarry.robot.model import load_robot
    from cocarry.run.runner import walking_params  # the runner imports this module

    model = load_robot(robot)
    out: dict[str, Any] = {"wpg": walking_params(model)}
    for controller in ("wbc", "monitor"):
        out[controller] = with_robot_settings(defaults[controller], model.description, controller)
    return out


class SettingError(CocarryError, ValueError):
    """A controller setting that names nothing or has a value its parameter set refuses."""


def parse_assignment(text: str) -> tuple[str, str, float | str]:
    """``"wpg.impedance.damping_ns_per_m=40"`` -> ``("wpg", "impedance.damping_ns_per_m", 40.0)``.

    The value is a number when it reads as a finite one, a string otherwise."""
    name, sep, raw = text.partition("=")
    controller, dot, path = name.strip().partition(".")
    if not sep or not dot or not path or controller not in CONTROLLERS or not raw.strip():
        raise SettingError(
            f"setting {text!r}: expected CONTROLLER.NAME=VALUE with CONTROLLER one of "
            f"{', '.join(CONTROLLERS)} (e.g. wpg.predictor=linear)"
        )
    value: float | str
    try:
        value = float(raw)
    except ValueError:
        value = raw.strip()
    if isinstance(value, float) and not math.isfinite(value):
        raise SettingError(f"setting {text!r}: {raw.strip()!r} is not a finite number")
    return controller, path.strip(), value


def _converted(owner: str, current: Any, value: float | str) -> Any:
    """``value`` in the type of the field it replaces (numbers stay numbers, etc.)."""
    if isinstance(current, bool):
        if isinstance(value, str) and value.lower() in ("true", "false"):
            return value.lower() == "true"
        raise SettingError(f"{owner}: {value!r} is not true or false")
    if isinstance(current, int):
        if isinstance(value, float) and value.is_integer():
            return int(value)
        raise SettingError(f"{owner}: {value!r} is not an integer")
    if isinstance(current, float):
        if isinstance(value, float):
            return value
        raise SettingError(f"{owner}: {value!r} is not a number")
    if isinstance(current, str):
        if isinstance(value, str):
            return value
        raise SettingError(f"{owner}: {value!r} is not a name")
    if isinstance(current, tuple) and isinstance(value, float):
        return tuple(value for _ in current)  # a per-axis or per-joint weight, set on all
    raise SettingError(f"{owner}: a {type(current).__name__} cannot be set from {value!r}")


_Tree = dict[str, "_Tree | float | str"]
"""Settings grouped by parameter set: a field name -> a value, or the settings of the
parameter set it holds."""


def _replace(params: Any, tree: _Tree, owner: str) -> Any:
    """``params`` with every field of ``tree`` set, all at once: the fields of one
    parameter set are validated together (``robot.feet_distance_m`` and
    ``robot.feet_distance_min_m`` set in either order)."""
    if not dataclasses.is_dataclass(params) or isinstance(params, type):
        raise SettingError(f"{owner}: {type(params).__name__} has no fields to set")
    names = [f.name for f in dataclasses.fields(params)]
    changes: dict[str, Any] = {}
    for head, value in tree.items():
        if head not in names:
            raise SettingError(f"{owner}: unknown name {head!r}; valid: {', '.join(names)}")
        current = getattr(params, head)
        where = f"{owner}.{head}" if owner else head
        if isinstance(value, dict):
            changes[head] = _replace(current, value, where)
        else:
            changes[head] = _converted(where, current, value)
    try:
        return dataclasses.replace(params, **changes)
    except CocarryError as err:
        shown = ", ".join(
            f"{owner}.{k} = {v!r}" for k, v in tree.items() if not isinstance(v, dict)
        )
        raise SettingError(f"{shown or owner}: {err}") from None


def apply_settings(params: P, settings: Mapping[str, float | str], controller: str) -> P:
    """``params`` with every dotted ``name -> value`` of ``settings`` applied.

    Args:
        params: A frozen parameter dataclass.
        settings: Dotted field path -> number or name.
        controller: The controller's name, for the error messages (``"wpg"``).
    """
    tree: _Tree = {}
    for name, value in settings.items():
        *parents, leaf = name.split(".")
        node = tree
        for part in parents:
            child = node.setdefault(part, {})
            if not isinstance(child, dict):
                raise SettingError(f"{controller}.{name}: {part!r} is set as a value too")
            node = child
        if isinstance(node.get(leaf), dict):
            raise SettingError(f"{controller}.{name}: {leaf!r} is a parameter set, not a value")
        node[leaf] = value
    return _replace(params, tree, controller)


def robot_settings(description: RobotDescription, controller: str) -> Mapping[str, float | str]:
    """The robot's own settings for ``controller`` (its description's
    ``controller_settings``), applied before a scenario's.

    Raises:
        SettingError: the description names a controller that does not exist.
    """
    unknown = sorted(set(description.controller_settings) - set(CONTROLLERS))
    if unknown:
        raise SettingError(
            f"robot {description.name!r}: controller_settings names {unknown}; "
            f"valid: {', '.join(CONTROLLERS)}"
        )
    return description.controller_settings.get(controller, {})


def with_robot_settings(params: P, description: RobotDescription, controller: str) -> P:
    """``params`` with the robot's own settings for ``controller`` applied
    (:func:`robot_settings`), before a scenario's."""
    return apply_settings(params, robot_settings(description, controller), controller)


def check_scenario_gains(
    gains: Mapping[str, Mapping[str, float | str]],
    source: str,
    defaults: Mapping[str, Any],
) -> None:
    """Refuse a scenario's ``[gains.*]`` before anything runs.

    A controller's settings are applied together to ``defaults[controller]`` (the
    parameter set that receives them, e.g. ``{"wpg": WalkingParams(), "wbc": WbcParams()}``),
    so the parameter set's own checks see them, whatever their order in the file. When
    they are refused, the first that is refused on its own is named; if none is, all
    the refused set's are.

    Raises:
        SettingError: naming the file, the ``gains.CONTROLLER.NAME`` key and why.
    """
    for controller, settings in gains.items():
        params = defaults[controller]
        try:
            apply_settings(params, settings, controller)
            continue
        except SettingError as together:
            combined = together
        for name, value in settings.items():
            try:
                apply_settings(params, {name: value}, controller)
            except SettingError as err:
                why = str(err).removeprefix(f"{controller}.{name} = {value!r}: ")
                raise SettingError(f"{source}: gains.{controller}.{name}: {why}") from None
        raise SettingError(f"{source}: gains.{combined}") from None
