"""Variants: a shipped scenario (a *family*) with a campaign's drawn values written in.

A variant is a complete scenario file, written by :func:`variant_toml` from the
family's own TOML data, so that one command reruns it alone
(``cocarry run VARIANT.toml --seed N``) and every value goes through the scenario
checks. What each drawn parameter (:data:`cocarry.campaign.spec.PARAMETERS`) changes:

* **The intention path** (the human's path for a follower, the reference path for a
  leader, both for a blended role) is rebuilt when it walks at all: ``stops + 1``
  legs (two when there is no stop, so that a heading change happens mid-walk)
  sharing the campaign's walking time, at ``partner_speed_mps``, alternating between
  the family's start heading and that heading plus ``heading_change_deg``, with a
  stop of ``stop_duration_s`` between consecutive legs. The family's segments after
  its last walking one (a final stop) follow. A family whose intention never walks
  (``sustained-force``: the robot stands) keeps its path.
* **The other times of the carry** (the other path, role switches, the carry time)
  are mapped with the intention: a time within the family's walk keeps its fraction
  of it (a switch just before the end of the walk stays just before it), a later one
  keeps its distance to the walk's end.
* **The partner**: its admittance damping and mass.
* **Forces on the object** (``[[pushes]]``): the partner's sustained lateral force
  (``sustained_force_n`` toward ``sustained_force_side``, ``by = "partner"``: the
  human pushes sideways and keeps its course) from 1 s into the carry to its end,
  ramped in over 1 s; a push by the environment of ``push_force_n`` along
  ``push_heading_deg`` for ``push_duration_s``, at ``push_time_fraction`` of the carry
  time.
* **The object**: its simulated mass (``object_mass_scale`` times the family's) and
  the controller's belief of it (off by ``mass_belief_error``).
* **The world**: the floor friction. ``noise_seed`` is the run's ``--seed``.
"""

from __future__ import annotations

import copy
import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

import tomli_w

from cocarry.carry.scenario import OBJECT_KINDS, Role
from cocarry.run.settings import CONTROLLERS

SUSTAINED_FORCE_START_S = 1.0
"""A sustained force starts this long into the carry, ramped in over as long [s]."""
WALKING_MIN_MPS = 1e-9
"""A path segment walks when its speed exceeds this [m/s]."""


@dataclass(frozen=True)
class Variant:
    """One drawn variant of a family.

    Attributes:
        family: The shipped scenario it varies.
        index: Its number in the campaign (the run index).
        name: Scenario name of the variant (its output folder).
        values: Parameter name -> drawn value.
        seed: The run's sensor-noise seed.
        toml: The complete scenario file.
    """

    family: str
    index: int
    name: str
    values: Mapping[str, float]
    seed: int
    toml: str


def _segments(data: Mapping[str, Any], *keys: str) -> list[dict[str, Any]]:
    node: Any = data
    for key in keys:
        node = node.get(key, {}) if isinstance(node, dict) else {}
    return list(node) if isinstance(node, list) else []


def _walk_end_s(path: list[dict[str, Any]]) -> float:
    """End of a path's last walking segment [s] (0 if it never walks)."""
    t = end = 0.0
    for seg in path:
        t += float(seg["duration_s"])
        if float(seg.get("speed_mps", 0.0)) > WALKING_MIN_MPS:
            end = t
    return end


def _time_map(old_end_s: float, new_end_s: float) -> Callable[[float], float]:
    """Times within the old walk keep their fraction of it, later ones their distance
    to its end."""

    def mapped(t_s: float) -> float:
        if t_s <= old_end_s:
            return t_s * new_end_s / old_end_s
        return t_s + new_end_s - old_end_s

    return mapped


def _retimed(path: list[dict[str, Any]], mapped: Callable[[float], float]) -> list[dict[str, Any]]:
    """A path whose segment boundaries are moved by ``mapped``."""
    out, t, t_new = [], 0.0, 0.0
    for seg in path:
        t += float(seg["duration_s"])
        end = mapped(t)
        if end - t_new > 1e-6:
            out.append({**seg, "duration_s": end - t_new})
            t_new = end
    return out


def _after_walk(path: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """The segments of a path after its last walking one (a final stop)."""
    end, t, tail = _walk_end_s(path), 0.0, []
    for seg in path:
        t += float(seg["duration_s"])
        if t > end + 1e-9:
            tail.append(seg)
    return tail


def _legs(values: Mapping[str, float], heading_deg: float, walk_s: float) -> list[dict[str, Any]]:
    """The rebuilt walking part of an intention path (see the module docstring)."""
    stops = int(values.get("stops", 0))
    speed = float(values["partner_speed_mps"])
    change = float(values.get("heading_change_deg", 0.0))
    stop_s = float(values.get("stop_duration_s", 2.0))
    legs = stops + 1 if stops > 0 else 2
    path: list[dict[str, Any]] = []
    for i in range(legs):
        if i > 0 and stops > 0:
            path.append({"speed_mps": 0.0, "heading_deg": heading_deg, "duration_s": stop_s})
        leg_heading = heading_deg + (change if i % 2 == 1 else 0.0)
        path.append({"speed_mps": speed, "heading_deg": leg_heading, "duration_s": walk_s / legs})
    return path


def _intention_keys(data: Mapping[str, Any]) -> list[tuple[str, str]]:
    """The table paths of the intention paths (see the module docstring)."""
    role = data.get("role", {}).get("default")
    human, leader = ("human", "path"), ("leader", "path")
    if role == Role.FOLLOWER:
        return [human]
    if role == Role.LEADER:
        return [leader]
    return [human, leader]


def _set_path(data: dict[str, Any], keys: tuple[str, str], path: list[dict[str, Any]]) -> None:
    data.setdefault(keys[0], {})[keys[1]] = path


def apply_values(
    data: Mapping[str, Any], values: Mapping[str, float], walk_s: float
) -> dict[str, Any]:
    """A family's TOML data with the drawn values written in (module docstring)."""
    out = copy.deepcopy(dict(data))
    intentions = _intention_keys(out)
    walking = [k for k in intentions if _walk_end_s(_segments(out, *k)) > 0.0]
    if "partner_speed_mps" in values and walking:
        old_end = max(_walk_end_s(_segments(out, *k)) for k in walking)
        new_path = []
        for keys in walking:
            path = _segments(out, *keys)
            moving = [s for s in path if float(s.get("speed_mps", 0.0)) > WALKING_MIN_MPS]
            heading = float(moving[0].get("heading_deg", 0.0))
            new_path = _legs(values, heading, walk_s)
            _set_path(out, keys, new_path + _after_walk(path))
        new_end = sum(float(s["duration_s"]) for s in new_path)
        mapped = _time_map(old_end, new_end)
        for keys in (("human", "path"), ("leader", "path")):
            if keys not in walking and _segments(out, *keys):
                _set_path(out, keys, _retimed(_segments(out, *keys), mapped))
        for switch in _segments(out, "role", "switch"):
            switch["time_s"] = mapped(float(switch["time_s"]))
        durations = out.setdefault("durations", {})
        durations["carry_s"] = mapped(float(durations["carry_s"]))
    human = out.setdefault("human", {})
    if "partner_damping_n_s_per_m" in values:
        human["admittance_damping_n_s_per_m"] = float(values["partner_damping_n_s_per_m"])
    if "partner_mass_kg" in values:
        human["admittance_mass_kg"] = float(values["partner_mass_kg"])
    carry_s = float(out["durations"]["carry_s"])
    pushes = list(out.get("pushes", []))
    sustained = float(values.get("sustained_force_n", 0.0))
    if sustained > 0.0 and carry_s > 2 * SUSTAINED_FORCE_START_S:
        side = 1.0 if values.get("sustained_force_side", 1.0) >= 0 else -1.0
        pushes.append(
            {
                "time_s": SUSTAINED_FORCE_START_S,
                "force_n": sustained,
                "heading_deg": 90.0 * side,
                "ramp_s": SUSTAINED_FORCE_START_S,
                "by": "partner",
            }
        )
    if float(values.get("push_force_n", 0.0)) > 0.0:
        pushes.append(
            {
                "time_s": float(values.get("push_time_fraction", 0.5)) * carry_s,
                "duration_s": float(values.get("push_duration_s", 0.2)),
                "force_n": float(values["push_force_n"]),
                "heading_deg": float(values.get("push_heading_deg", 0.0)),
            }
        )
    if pushes:
        out["pushes"] = pushes
    obj = out.setdefault("object", {})
    mass = float(obj.get("mass_kg", OBJECT_KINDS[obj["kind"]].default_mass_kg))
    mass *= float(values.get("object_mass_scale", 1.0))
    obj["mass_kg"] = mass
    if "mass_belief_error" in values:
        obj["believed_mass_kg"] = mass * (1.0 + float(values["mass_belief_error"]))
    if "floor_friction" in values:
        out.setdefault("world", {})["floor_friction"] = float(values["floor_friction"])
    return out


def shortened_data(data: Mapping[str, Any], time_scale: float | None = None) -> dict[str, Any]:
    """A scenario's TOML data as its short version: the walking durations, switch,
    event and push times scaled by ``time_scale`` (default: the file's
    ``short.time_scale``), exactly as :meth:`cocarry.carry.scenario.Scenario.shortened`
    does (a test holds the two together). Variants of a ``--short`` campaign start
    from it, so that a variant file runs as written."""
    out = copy.deepcopy(dict(data))
    k = float(out.get("short", {}).get("time_scale", 0.3)) if time_scale is None else time_scale
    for keys in (("human", "path"), ("human", "force"), ("leader", "path"), ("approach", "path")):
        for seg in _segments(out, *keys):
            seg["duration_s"] = float(seg["duration_s"]) * k
    timed: tuple[tuple[str, ...], ...] = (("role", "switch"), ("events",), ("pushes",))
    for where in timed:
        for item in _segments(out, *where):
            item["time_s"] = float(item["time_s"]) * k
    durations = out.setdefault("durations", {})
    durations["carry_s"] = float(durations["carry_s"]) * k
    return out


def with_settings(
    data: Mapping[str, Any], settings: Mapping[str, Mapping[str, float | str]]
) -> dict[str, Any]:
    """TOML data with controller settings (controller -> dotted name -> value) added to
    its ``[gains.*]`` tables (the run applies and checks them)."""
    out = copy.deepcopy(dict(data))
    for controller in CONTROLLERS:
        for dotted, value in settings.get(controller, {}).items():
            node = out.setdefault("gains", {}).setdefault(controller, {})
            *parents, leaf = dotted.split(".")
            for name in parents:
                node = node.setdefault(name, {})
            node[leaf] = value
    return out


def _rounded(value: Any) -> Any:
    """Floats kept to 9 significant digits (a variant file stays readable)."""
    if isinstance(value, float) and math.isfinite(value):
        return float(f"{value:.9g}")
    if isinstance(value, dict):
        return {k: _rounded(v) for k, v in value.items()}
    if isinstance(value, list):
        return [_rounded(v) for v in value]
    return value


def variant_toml(
    family_data: Mapping[str, Any],
    name: str,
    description: str,
    values: Mapping[str, float],
    walk_s: float,
    settings: Mapping[str, Mapping[str, float | str]] | None = None,
) -> str:
    """The variant's complete scenario file."""
    data = apply_values(family_data, values, walk_s)
    data = with_settings(data, settings or {})
    data["name"] = name
    data["description"] = description
    data.pop("short", None)  # a variant is run as written
    return tomli_w.dumps(_rounded(data))
