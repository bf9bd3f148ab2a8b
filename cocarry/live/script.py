"""Timed scripts of live inputs (``cocarry live SCENARIO --script KEYS.toml``).

A script plays the person's inputs at set times, for tests and demos: the same actions
as the keys (:data:`cocarry.live.inputs.BINDINGS`) and drags (:mod:`cocarry.live.drag`)::

    description = "walk, stop, turn, walk on, place"

    [[inputs]]
    time_s = 0.0          # from the start of the carry (the object lifted) [s]
    action = "forward"    # an action of the key table, or "drag"

    [[inputs]]
    time_s = 4.0
    action = "drag"
    body = "object"       # object | human_hand
    offset_m = [0.0, 0.15, 0.0]   # where the grab point is pulled to, from where it is [m]
    duration_s = 1.5      # how long the drag is held [s]

Times count from the start of the carry, so that a script fits any robot however long
its grasp takes. A script is validated like a scenario: an error names the file, the
dotted key and what is valid. The shipped scripts are in ``cocarry/live/scripts``
(:func:`script_names`); ``demo`` walks, stops, turns, walks on and places.
"""

from __future__ import annotations

import tomllib
from dataclasses import dataclass
from importlib import resources
from pathlib import Path

from cocarry.carry.scenario import ScenarioError, _Table, read_scenario_text
from cocarry.live.drag import DRAG_BODIES, Drag
from cocarry.live.inputs import ACTIONS

DRAG_ACTION = "drag"
SCRIPT_TIME_MAX_S = 3600.0
"""Latest time of an input [s]."""
DRAG_OFFSET_MAX_M = 1.0
"""Largest component of a drag's offset [m]."""
DRAG_TIME_MAX_S = 60.0
"""Longest drag [s]."""


@dataclass(frozen=True)
class ScriptInput:
    """One timed input.

    Attributes:
        time_s: When, from the start of the carry [s].
        action: One of :data:`cocarry.live.inputs.ACTIONS`, or ``"drag"``.
        drag: The drag (``action == "drag"``), else None.
        duration_s: How long the drag is held [s] (0 for the other actions).
    """

    time_s: float
    action: str
    drag: Drag | None = None
    duration_s: float = 0.0


@dataclass(frozen=True)
class Script:
    """A timed script of live inputs.

    Attributes:
        name: The script's name (its file's stem).
        source: Its file.
        description: What it does.
        inputs: Its inputs, in time order.
    """

    name: str
    source: str
    description: str
    inputs: tuple[ScriptInput, ...]

    @property
    def end_s(self) -> float:
        """When its last input ends, from the start of the carry [s]."""
        return max((i.time_s + i.duration_s for i in self.inputs), default=0.0)


def _input(t: _Table) -> ScriptInput:
    time_s = t.number("time_s", minimum=0.0, maximum=SCRIPT_TIME_MAX_S)
    action = t.choice("action", (*ACTIONS, DRAG_ACTION))
    if action != DRAG_ACTION:
        t.done()
        return ScriptInput(time_s, action)
    body = t.choice("body", DRAG_BODIES)
    bound = (-DRAG_OFFSET_MAX_M, DRAG_OFFSET_MAX_M)
    offset = t.vec3("offset_m", bounds=(bound, bound, bound))
    duration = t.number("duration_s", positive=True, maximum=DRAG_TIME_MAX_S)
    t.done()
    return ScriptInput(time_s, action, Drag(body, offset), duration)


def parse_script(text: str, source: str = "<string>") -> Script:
    """Parse and validate a script from TOML text; ``source`` names it in errors.

    Raises:
        ScenarioError: not valid TOML, or a key that is missing, unknown or out of range.
    """
    try:
        data = tomllib.loads(text)
    except (tomllib.TOMLDecodeError, ValueError) as err:
        raise ScenarioError(source, "", f"not valid TOML: {err}") from None
    except RecursionError:
        raise ScenarioError(source, "", "not valid TOML: nested too deeply") from None
    top = _Table(source, "", data)
    description = top.string("description", "")
    inputs = [_input(t) for t in top.tables("inputs")]
    top.done()
    if not inputs:
        raise top.error("inputs", "no inputs", ["at least one [[inputs]] table"])
    return Script(
        name=Path(source).stem,
        source=source,
        description=description,
        inputs=tuple(sorted(inputs, key=lambda i: i.time_s)),
    )


def _shipped_dir() -> Path:
    return Path(str(resources.files("cocarry.live") / "scripts"))


def script_names() -> list[str]:
    """Names of the shipped scripts."""
    return sorted(p.stem for p in _shipped_dir().glob("*.toml"))


def load_script(name_or_path: str | Path) -> Script:
    """A shipped script by name, or a script file by path.

    Raises:
        ScenarioError: no such script, or an invalid one (naming the file and the key).
    """
    text = str(name_or_path)
    path = Path(name_or_path)
    if text in script_names() and not path.is_file():
        path = _shipped_dir() / f"{text}.toml"
    elif not path.is_file():
        raise ScenarioError(
            text, "", "no such script (not a shipped name nor a file)", script_names()
        )
    return parse_script(read_scenario_text(path), str(path))
