"""Campaign files: the distributions randomized variants of the scenarios are drawn from.

A campaign is a TOML file (the shipped default: ``cocarry campaign --print-default``):

.. code-block:: toml

    name = "envelope"
    description = "..."
    walk_s = 16.0              # walking time of a variant's intention [s]

    [parameters.partner_speed_mps]
    uniform = [0.03, 0.2]      # a real number drawn uniformly in [low, high]
    [parameters.stops]
    integers = [0, 3]          # an integer drawn uniformly in [low, high]
    [parameters.sustained_force_side]
    choices = [-1, 1]          # one of the values, equally likely
    [parameters.push_duration_s]
    value = 0.2                # always this value

Every parameter a campaign may vary is in :data:`PARAMETERS`, with the range its
distribution must stay in and what it changes in a scenario
(:mod:`cocarry.campaign.variants`). A parameter the file leaves out keeps the
scenario's own value. Errors are :class:`CampaignError` and name the file, the key and
what would have been valid, as for scenarios.
"""

from __future__ import annotations

import math
import tomllib
from collections.abc import Mapping
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from types import MappingProxyType
from typing import Any

import numpy as np

from cocarry.carry.scenario import ScenarioError


class CampaignError(ScenarioError):
    """A campaign file that cannot be used (same fields as :class:`ScenarioError`)."""


@dataclass(frozen=True)
class Parameter:
    """A parameter a campaign may vary.

    Attributes:
        name: Key in ``[parameters]``.
        low: Smallest value a distribution may reach (in the parameter's unit).
        high: Largest value.
        integer: Whether values are integers.
        doc: What it changes in a scenario, with its unit.
    """

    name: str
    low: float
    high: float
    integer: bool
    doc: str


PARAMETERS: Mapping[str, Parameter] = MappingProxyType(
    {
        p.name: p
        for p in (
            Parameter(
                "partner_speed_mps",
                0.0,
                0.4,
                False,
                "speed of every walking leg of the intention path (the human's for a "
                "follower, the reference path's for a leader) [m/s]",
            ),
            Parameter("stops", 0, 5, True, "number of stops in the intention path [-]"),
            Parameter("stop_duration_s", 0.1, 10.0, False, "length of each stop [s]"),
            Parameter(
                "heading_change_deg",
                -90.0,
                90.0,
                False,
                "the path's legs alternate between the start heading and the start "
                "heading plus this [deg]",
            ),
            Parameter(
                "partner_damping_n_s_per_m",
                5.0,
                500.0,
                False,
                "the human's admittance damping B_h [N s/m]",
            ),
            Parameter("partner_mass_kg", 0.5, 100.0, False, "the human's admittance mass M_h [kg]"),
            Parameter(
                "sustained_force_n",
                0.0,
                200.0,
                False,
                "the partner's sustained sideways push on the object from 1 s into the "
                "carry to its end, ramped in over 1 s [N]",
            ),
            Parameter(
                "sustained_force_side",
                -1,
                1,
                True,
                "its direction: +1 toward the robot's left (+y), -1 toward its right [-]",
            ),
            Parameter(
                "push_force_n",
                0.0,
                500.0,
                False,
                "a short push on the object, by the environment [N]",
            ),
            Parameter("push_heading_deg", -360.0, 360.0, False, "its direction, world frame [deg]"),
            Parameter("push_duration_s", 0.01, 5.0, False, "its duration [s]"),
            Parameter(
                "push_time_fraction",
                0.0,
                1.0,
                False,
                "its start, as a fraction of the carry time [-]",
            ),
            Parameter(
                "object_mass_scale",
                0.1,
                5.0,
                False,
                "the object's simulated mass over the scenario's [-]",
            ),
            Parameter(
                "mass_belief_error",
                -0.9,
                2.0,
                False,
                "relative error of the mass the controller believes the object has [-]",
            ),
            Parameter("noise_seed", 0, 2**31 - 1, True, "seed of the wrist sensors' noise [-]"),
            Parameter("floor_friction", 0.05, 3.0, False, "floor-sole friction coefficient [-]"),
        )
    }
)
"""Every parameter a campaign may vary."""


@dataclass(frozen=True)
class Distribution:
    """How one parameter is drawn.

    Attributes:
        kind: ``"uniform"``, ``"integers"``, ``"choices"`` or ``"value"``.
        values: The bounds (uniform, integers), the choices, or the one value.
    """

    kind: str
    values: tuple[float, ...]

    def draw(self, rng: np.random.Generator) -> float:
        """One value."""
        if self.kind == "uniform":
            return float(rng.uniform(self.values[0], self.values[1]))
        if self.kind == "integers":
            return float(rng.integers(int(self.values[0]), int(self.values[1]) + 1))
        if self.kind == "choices":
            return float(self.values[int(rng.integers(len(self.values)))])
        return float(self.values[0])

    def describe(self) -> dict[str, list[float]]:
        """As written in the file."""
        return {self.kind: list(self.values)}


DISTRIBUTION_KINDS: tuple[str, ...] = ("uniform", "integers", "choices", "value")


@dataclass(frozen=True)
class CampaignSpec:
    """A parsed campaign file.

    Attributes:
        name: Campaign name.
        description: One paragraph.
        source: The file.
        walk_s: Walking time of a variant's intention path, stops excluded [s]; the
            ``--short`` runs scale it with the family's ``short.time_scale``.
        parameters: Parameter name -> its distribution, in file order.
    """

    name: str
    description: str
    source: str
    walk_s: float
    parameters: Mapping[str, Distribution]

    def draw(self, rng: np.random.Generator) -> dict[str, float]:
        """One variant's values, drawn in file order from ``rng``."""
        return {name: d.draw(rng) for name, d in self.parameters.items()}

    def envelope(self) -> dict[str, dict[str, list[float]]]:
        """The declared distributions (for ``campaign.json``)."""
        return {name: d.describe() for name, d in self.parameters.items()}


def _error(source: str, key: str, problem: str, valid: tuple[str, ...] = ()) -> CampaignError:
    return CampaignError(source, key, problem, valid)


def _number(source: str, key: str, value: Any, p: Parameter) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise _error(source, key, f"wrong type: {value!r} is not a number")
    try:
        value = float(value)
    except OverflowError:
        raise _error(source, key, f"a {len(str(value))}-digit integer is too large") from None
    if not math.isfinite(value):
        raise _error(source, key, f"{value!r} is not finite")
    if not p.low <= value <= p.high:
        raise _error(source, key, f"{value!r} is outside [{p.low:g}, {p.high:g}] ({p.doc})")
    if p.integer and not value.is_integer():
        raise _error(source, key, f"{value!r} is not an integer ({p.doc})")
    return value


def _distribution(source: str, name: str, data: Any) -> Distribution:
    key = f"parameters.{name}"
    if name not in PARAMETERS:
        raise _error(source, key, "unknown parameter", tuple(PARAMETERS))
    p = PARAMETERS[name]
    if not isinstance(data, dict) or len(data) != 1:
        raise _error(
            source, key, f"expected one of {', '.join(DISTRIBUTION_KINDS)}", DISTRIBUTION_KINDS
        )
    kind, raw = next(iter(data.items()))
    where = f"{key}.{kind}"
    if kind not in DISTRIBUTION_KINDS:
        raise _error(source, where, "unknown distribution", DISTRIBUTION_KINDS)
    if kind == "value":
        return Distribution(kind, (_number(source, where, raw, p),))
    if not isinstance(raw, list) or not raw:
        raise _error(source, where, f"wrong type: {raw!r}, expected a list of numbers")
    values = tuple(_number(source, f"{where}[{i}]", v, p) for i, v in enumerate(raw))
    if kind in ("uniform", "integers"):
        if len(values) != 2 or values[0] > values[1]:
            raise _error(source, where, f"{list(raw)!r}: expected [low, high] with low <= high")
        if kind == "integers" and not p.integer:
            raise _error(source, where, f"{name} is a real number: use uniform")
    return Distribution(kind, values)


def parse_campaign(text: str, source: str = "<string>") -> CampaignSpec:
    """Parse and validate a campaign from TOML text; ``source`` names it in errors."""
    try:
        data = tomllib.loads(text)
    except ValueError as err:  # TOMLDecodeError, or an integer of too many digits
        raise _error(source, "", f"not valid TOML: {err}") from None
    except RecursionError:
        raise _error(source, "", "not valid TOML: nested too deeply") from None
    known = ("name", "description", "walk_s", "parameters")
    for key in data:
        if key not in known:
            raise _error(source, key, "unknown key", known)
    name = data.get("name")
    if not isinstance(name, str) or not name:
        raise _error(source, "name", "missing field or not a string")
    description = data.get("description", "")
    if not isinstance(description, str):
        raise _error(source, "description", "not a string")
    walk = data.get("walk_s")
    if isinstance(walk, bool) or not isinstance(walk, int | float) or not 1.0 <= walk <= 600.0:
        raise _error(source, "walk_s", f"{walk!r}: expected a number of seconds in [1, 600]")
    params = data.get("parameters", {})
    if not isinstance(params, dict):
        raise _error(source, "parameters", "expected a table of [parameters.NAME] tables")
    distributions = {n: _distribution(source, n, d) for n, d in params.items()}
    return CampaignSpec(
        name=name,
        description=description,
        source=source,
        walk_s=float(walk),
        parameters=MappingProxyType(distributions),
    )


DEFAULT_CAMPAIGN = "envelope"
"""The shipped campaign the command uses unless given another."""


def shipped_campaign_path(name: str = DEFAULT_CAMPAIGN) -> Path:
    """Path of a shipped campaign file."""
    path = Path(str(resources.files("cocarry.campaign") / "campaigns" / f"{name}.toml"))
    if not path.is_file():
        raise _error(name, "", "no shipped campaign of that name", (DEFAULT_CAMPAIGN,))
    return path


def load_campaign(name_or_path: str | Path | None = None) -> CampaignSpec:
    """A shipped campaign by name (default: :data:`DEFAULT_CAMPAIGN`), or a file."""
    if name_or_path is None:
        path = shipped_campaign_path()
    else:
        candidate = Path(name_or_path)
        if candidate.suffix == ".toml" or candidate.is_file():
            if not candidate.is_file():
                raise _error(str(candidate), "", "no such file")
            path = candidate
        else:
            path = shipped_campaign_path(str(name_or_path))
    try:
        text = path.read_text(encoding="utf-8")
    except UnicodeDecodeError as err:
        raise _error(str(path), "", f"not UTF-8 text: {err.reason}") from None
    except OSError as err:
        raise _error(str(path), "", f"cannot read the file: {err.strerror or err}") from None
    return parse_campaign(text, str(path))
