"""Per-state problems of the carrying FSM (paper eq. 41-46).

A :class:`StateProblem` only *declares* what a state uses: how the CoM is
servoed, which contacts and hold constraints are on, which frames are servoed,
whether the object frame is. The controller composes the QP from its reusable
tasks and constraints accordingly; switching state never rebuilds anything.
The base objectives and constraints (posture, ``||lambda||^2``, torque and
joint limits, friction cones) are part of every state.
"""

from __future__ import annotations

import itertools
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Literal

from cocarry.errors import InvalidValueError, require_choice
from cocarry.robot.description import SIDES, Side, other_side
from cocarry.wbc.tasks import FrameMode

ServoMode = Literal["tracking", "set_point"]
Phase = Literal["double", "left", "right"]
PHASES: tuple[Phase, ...] = ("double", "left", "right")
GRASP_PHASES = ("pregrasp", "squeeze", "release")


def foot_contact(side: Side) -> str:
    """Name of a foot's contact (``left_foot`` / ``right_foot``)."""
    return f"{side}_foot"


def sole_frame(side: Side) -> str:
    """Name of a foot's sole frame (``left_sole`` / ``right_sole``)."""
    return f"{side}_sole"


@dataclass(frozen=True)
class FrameServo:
    """A frame servoed by a tracking (29) or set-point (30) task.

    Attributes:
        frame: Operational frame (cocarry name).
        mode: ``"tracking"`` uses the reference's velocity and acceleration,
            ``"set_point"`` zeroes them.
        role: ``"swing"`` (reference: the swing-foot trajectory) or ``"grasp"``
            (reference: the frame's own set-point).
        axes: ``"pose"``, ``"position"`` or ``"orientation"``: which rows the task has.
    """

    frame: str
    mode: ServoMode
    role: Literal["swing", "grasp"]
    axes: FrameMode = "pose"


@dataclass(frozen=True)
class StateProblem:
    """What one FSM state asks of the whole-body QP.

    Attributes:
        name: State name (``double_support``, ``hold_walk:left``...).
        com: How the CoM is servoed.
        contacts: Active contacts (names registered in the controller).
        frames: Frames servoed by tasks.
        holds: Grasp frames held together: n-1 hold constraints between
            consecutive frames (44-46); empty when nothing is held.
        object_task: Whether the held object's frame is servoed (set-point).
        hold_axes: What the holds keep between consecutive frames: the full relative
            pose, or the relative position only (a body grasp: between the chest and a
            forearm the arm has 5 joints, too few to hold a 6D relative pose).
    """

    name: str
    com: ServoMode
    contacts: tuple[str, ...]
    frames: tuple[FrameServo, ...] = ()
    holds: tuple[str, ...] = ()
    object_task: bool = False
    hold_axes: Literal["pose", "position"] = "pose"

    def hold_pairs(self) -> list[tuple[str, str]]:
        """Consecutive grasp-frame pairs ``(i, i + 1)`` constrained together."""
        return list(itertools.pairwise(self.holds))


def _feet(phase: Phase) -> tuple[tuple[str, ...], tuple[FrameServo, ...]]:
    require_choice("support phase", phase, PHASES)
    if phase == "double":
        return tuple(foot_contact(s) for s in SIDES), ()
    swing = other_side(phase)
    return (foot_contact(phase),), (FrameServo(sole_frame(swing), "tracking", "swing"),)


def _frames(frames: Sequence[str], minimum: int) -> tuple[str, ...]:
    frames = tuple(frames)
    if len(frames) < minimum or len(set(frames)) != len(frames):
        raise InvalidValueError("grasp frames", frames, f"at least {minimum} distinct frame names")
    return frames


def double_support() -> StateProblem:
    """Double support (41): both feet in contact, CoM tracking the WPG."""
    contacts, _ = _feet("double")
    return StateProblem("double_support", "tracking", contacts)


def single_support(side: Side) -> StateProblem:
    """Single support on ``side`` (42): the other foot tracks the swing trajectory."""
    contacts, frames = _feet(side)
    return StateProblem(f"single_support:{side}", "tracking", contacts, frames)


def grasp(frames: Sequence[str], phase: str = "pregrasp", axes: FrameMode = "pose") -> StateProblem:
    """Pregrasp, squeeze or release (43): grasp frames servoed to set-points, standing.

    ``axes`` selects position, orientation or both for every grasp frame (a
    body-surface contact often needs its position and normal only).
    """
    require_choice("grasp phase", phase, GRASP_PHASES)
    contacts, _ = _feet("double")
    servos = tuple(FrameServo(f, "set_point", "grasp", axes) for f in _frames(frames, 1))
    return StateProblem(f"{phase}", "set_point", contacts, servos)


def hold_lift_place(frames: Sequence[str]) -> StateProblem:
    """Hold while lifting or placing (44): grasp held, object frame and CoM set-points."""
    contacts, _ = _feet("double")
    return StateProblem(
        "hold_lift_place", "set_point", contacts, holds=_frames(frames, 2), object_task=True
    )


def hold_walk(frames: Sequence[str], phase: Phase) -> StateProblem:
    """Hold while walking, in double (45) or single (46) support; CoM tracks the WPG."""
    contacts, servos = _feet(phase)
    return StateProblem(
        f"hold_walk:{phase}",
        "tracking",
        contacts,
        servos,
        holds=_frames(frames, 2),
        object_task=True,
    )
