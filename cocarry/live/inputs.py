"""The person's inputs in live mode: the actions, their keys, and the walking intention.

One table, :data:`BINDINGS`, lists every action with its key; the viewer's key callback,
the on-screen list, the README's table and the script loader all read it.

An action either changes the walking :class:`Intention` (the velocity the simulated
human's body means to walk at, :meth:`cocarry.sim.human.HumanPartner.steer`) or is an
event for the carrying FSM (:data:`cocarry.carry.scenario.EVENTS`).

The keys avoid the MuJoCo viewer's own shortcuts: every letter toggles a visualisation
or rendering flag there, the digits 0-5 geom groups, Tab, Space, Backspace (reset!),
Esc, Page Up, ``[`` ``]`` and F1-F7 have their uses. In the passive viewer the arrows,
``-`` and ``=`` do nothing (they step or pace the viewer's own physics, which does not
run), and Home, End, Enter and the digits 6-9 are free.

Turning: the agents' bodies keep the heading they started with (turning on the spot is
issue 12); the turn keys rotate the *direction of the intended walk* (the heading of
motion) by :data:`TURN_STEP_DEG`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from cocarry.carry.scenario import EVENTS
from cocarry.errors import UnknownNameError

SPEED_DEFAULT_MPS = 0.1
"""The pace the intention starts with [m/s] (the stretcher partner's)."""
SPEED_STEP_MPS = 0.05
"""Change of the pace per ``faster`` or ``slower`` [m/s]."""
SPEED_MIN_MPS = 0.05
SPEED_MAX_MPS = 0.3
"""Range of the pace [m/s]: the follower's walking generator keeps up to about 0.3 m/s."""
TURN_STEP_DEG = 15.0
"""Rotation of the walking direction per ``turn_left`` or ``turn_right`` [deg]."""

MOTIONS: dict[str, float] = {"forward": 0.0, "left": 90.0, "back": 180.0, "right": -90.0}
"""Walking motions and their direction from the heading of motion [deg] (``stand``: none).

The walking stop is ``stand``: ``stop`` is the FSM's event that halts the robot in its safe
state (:mod:`cocarry.carry.fsm`), which live mode does not bind to a key."""


@dataclass(frozen=True)
class KeyBinding:
    """One action and the key that sends it.

    Attributes:
        action: The action's name (also its name in a script).
        key: The key as printed on screen and in the README.
        code: Its GLFW key code (what the viewer's key callback receives).
        text: What it does.
    """

    action: str
    key: str
    code: int
    text: str


BINDINGS: tuple[KeyBinding, ...] = (
    KeyBinding("forward", "Up", 265, "walk forward (along the walking direction)"),
    KeyBinding("back", "Down", 264, "walk backward"),
    KeyBinding("left", "Left", 263, "walk sideways to the left"),
    KeyBinding("right", "Right", 262, "walk sideways to the right"),
    KeyBinding("turn_left", "Home", 268, f"turn the walking direction {TURN_STEP_DEG:g} deg left"),
    KeyBinding("turn_right", "End", 269, f"turn the walking direction {TURN_STEP_DEG:g} deg right"),
    KeyBinding("faster", "=", 61, f"walk {SPEED_STEP_MPS:g} m/s faster"),
    KeyBinding("slower", "-", 45, f"walk {SPEED_STEP_MPS:g} m/s slower"),
    KeyBinding("stand", "Enter", 257, "stop walking (stand)"),
    KeyBinding("start", "6", 54, "FSM event start: go for the grasp now"),
    KeyBinding("place", "7", 55, "FSM event place: put the object down"),
    KeyBinding("lead", "8", 56, "FSM event lead: the robot leads"),
    KeyBinding("follow", "9", 57, "FSM event follow: the robot follows"),
)
ACTIONS: tuple[str, ...] = tuple(b.action for b in BINDINGS)
FSM_ACTIONS: tuple[str, ...] = tuple(a for a in ACTIONS if a in EVENTS)
"""The actions that are FSM events (sent to :meth:`cocarry.carry.fsm.CarryFsm.request`)."""
_BY_CODE = {b.code: b.action for b in BINDINGS}


def action_for_key(code: int) -> str | None:
    """The action of a GLFW key code, or None for a key live mode does not use."""
    return _BY_CODE.get(code)


def require_action(name: str, where: str = "") -> str:
    """``name`` if it is an action, else the :class:`UnknownNameError` listing them."""
    if name not in ACTIONS:
        raise UnknownNameError("action", name, ACTIONS, where)
    return name


@dataclass
class Intention:
    """The walk the person means: a motion along or across a walking direction, at a pace.

    Attributes:
        motion: ``"stand"`` or one of :data:`MOTIONS`.
        speed_mps: The pace [m/s], in [``SPEED_MIN_MPS``, ``SPEED_MAX_MPS``].
        heading_deg: The walking direction, world frame [deg] (0 = +x, the robot's
            forward at the start; 90 = +y, to the robot's left).
    """

    motion: str = "stand"
    speed_mps: float = SPEED_DEFAULT_MPS
    heading_deg: float = 0.0

    def apply(self, action: str) -> str | None:
        """Apply one action; return it if it is an FSM event (the caller sends it), else None.

        Raises:
            UnknownNameError: not an action.
        """
        require_action(action)
        if action in FSM_ACTIONS:
            return action
        if action == "stand" or action in MOTIONS:
            self.motion = action
        elif action in ("faster", "slower"):
            step = SPEED_STEP_MPS if action == "faster" else -SPEED_STEP_MPS
            self.speed_mps = min(SPEED_MAX_MPS, max(SPEED_MIN_MPS, self.speed_mps + step))
        else:  # turn_left, turn_right
            step = TURN_STEP_DEG if action == "turn_left" else -TURN_STEP_DEG
            self.heading_deg = (self.heading_deg + step + 180.0) % 360.0 - 180.0
        return None

    def v_world_mps(self) -> np.ndarray:
        """The intended velocity, world frame [m/s] (zero when standing)."""
        if self.motion == "stand":
            return np.zeros(2)
        angle = math.radians(self.heading_deg + MOTIONS[self.motion])
        return self.speed_mps * np.array([math.cos(angle), math.sin(angle)])

    def describe(self) -> str:
        """One line for the overlay: ``forward 0.10 m/s, direction 15 deg``."""
        pace = "" if self.motion == "stand" else f" {self.speed_mps:.2f} m/s"
        return f"{self.motion}{pace}, direction {self.heading_deg:+.0f} deg"
