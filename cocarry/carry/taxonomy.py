"""The taxonomy of collaborative carrying (paper Sec. II-A).

A carrying task is classified by two relations:

* agent-object, the *grasp type*: ``hand`` (contacts only on the hands) or
  ``body`` (contacts on other body parts too: forearms, chest, shoulders);
* agent-agent, the *relative pose*: *near* when the agents can touch each other
  (their horizontal distance is at most a touch distance), *far* otherwise; and,
  for each agent, where it sees the other: *front* (inside its nominal field of
  view), *side* (outside the nominal but inside the extended field of view, i.e.
  reachable by turning the head and torso) or *back* (outside both).

Every scenario declares its :class:`TaxonomyClass`; :func:`classify` computes the
class from the agents' initial geometry, and :func:`check_declared_class` says
whether the declaration agrees.
"""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass

from cocarry.errors import InvalidValueError


class GraspType(enum.StrEnum):
    """Agent-object relation (paper Sec. II-A)."""

    HAND = "hand"
    """Contact points only on the hands or grippers."""
    BODY = "body"
    """Contact points on body parts beyond the hands (arms, torso, shoulders)."""


class Proximity(enum.StrEnum):
    """Translation part of the agent-agent relation: can the agents touch?"""

    NEAR = "near"
    FAR = "far"


class View(enum.StrEnum):
    """Orientation part of the agent-agent relation, seen by one agent."""

    FRONT = "front"
    """The other agent is inside the nominal field of view."""
    SIDE = "side"
    """Outside the nominal but inside the extended field of view."""
    BACK = "back"
    """Outside the extended field of view."""


@dataclass(frozen=True)
class TaxonomyClass:
    """The class of a collaborative carrying task.

    Attributes:
        grasp: The robot's grasp type.
        proximity: Whether the agents can touch each other.
        robot_view: Where the robot sees the human.
        human_view: Where the human sees the robot.
    """

    grasp: GraspType
    proximity: Proximity
    robot_view: View
    human_view: View

    def label(self) -> str:
        """Compact label, e.g. ``hand/far/front-back`` (robot's view first)."""
        return f"{self.grasp}/{self.proximity}/{self.robot_view}-{self.human_view}"


@dataclass(frozen=True)
class TaxonomyParameters:
    """Thresholds of the relative-pose classification.

    Defaults are for adult humans and human-size humanoids.

    Attributes:
        touch_distance_m: Largest horizontal distance between the agents' base
            positions at which one can touch the other [m] (arm reach about
            0.7 m plus a torso half-depth about 0.15 m, rounded up).
        nominal_fov_half_angle_deg: Half-angle of the nominal field of view,
            agent at rest, head straight [deg] (human binocular field about 120 deg).
        extended_fov_half_angle_deg: Half-angle of the extended field of view,
            reachable by turning the head and torso [deg].
    """

    touch_distance_m: float = 1.0
    nominal_fov_half_angle_deg: float = 60.0
    extended_fov_half_angle_deg: float = 120.0

    def __post_init__(self) -> None:
        if not self.touch_distance_m > 0:
            raise InvalidValueError("touch_distance_m", self.touch_distance_m, "> 0 [m]")
        if not 0 < self.nominal_fov_half_angle_deg <= self.extended_fov_half_angle_deg <= 180:
            raise InvalidValueError(
                "fov half-angles",
                (self.nominal_fov_half_angle_deg, self.extended_fov_half_angle_deg),
                "0 < nominal <= extended <= 180 [deg]",
            )


@dataclass(frozen=True)
class AgentPose:
    """An agent's planar pose.

    Attributes:
        p_world_agent: Horizontal position (x, y) of the agent's base in the world [m].
        heading_deg: Direction the agent's torso faces, from the world x axis,
            counter-clockwise [deg].
    """

    p_world_agent: tuple[float, float]
    heading_deg: float


def bearing_deg(observer: AgentPose, other: AgentPose) -> float:
    """Angle of ``other`` seen from ``observer``, from its heading, in [-180, 180) [deg]."""
    dx = other.p_world_agent[0] - observer.p_world_agent[0]
    dy = other.p_world_agent[1] - observer.p_world_agent[1]
    angle = math.degrees(math.atan2(dy, dx)) - observer.heading_deg
    return (angle + 180.0) % 360.0 - 180.0


def classify_view(observer: AgentPose, other: AgentPose, params: TaxonomyParameters) -> View:
    """Front, side or back: where ``observer`` sees ``other``."""
    angle = abs(bearing_deg(observer, other))
    if angle <= params.nominal_fov_half_angle_deg:
        return View.FRONT
    if angle <= params.extended_fov_half_angle_deg:
        return View.SIDE
    return View.BACK


def classify(
    grasp: GraspType,
    robot: AgentPose,
    human: AgentPose,
    params: TaxonomyParameters | None = None,
) -> TaxonomyClass:
    """The taxonomy class of a task from the grasp type and the agents' poses."""
    params = params or TaxonomyParameters()
    distance = math.dist(robot.p_world_agent, human.p_world_agent)
    return TaxonomyClass(
        grasp=grasp,
        proximity=Proximity.NEAR if distance <= params.touch_distance_m else Proximity.FAR,
        robot_view=classify_view(robot, human, params),
        human_view=classify_view(human, robot, params),
    )


@dataclass(frozen=True)
class ClassCheck:
    """Comparison of a declared taxonomy class with the one computed from geometry.

    Attributes:
        declared: The class the scenario declares.
        computed: The class computed by :func:`classify`.
        mismatches: ``"field: declared X, computed Y"`` per disagreeing field.
    """

    declared: TaxonomyClass
    computed: TaxonomyClass
    mismatches: tuple[str, ...]

    @property
    def ok(self) -> bool:
        """True when the declaration matches the geometry."""
        return not self.mismatches


def check_declared_class(
    declared: TaxonomyClass,
    robot: AgentPose,
    human: AgentPose,
    params: TaxonomyParameters | None = None,
) -> ClassCheck:
    """Compare a declared class with the class of the agents' geometry."""
    computed = classify(declared.grasp, robot, human, params)
    mismatches = tuple(
        f"{name}: declared {getattr(declared, name)}, computed {getattr(computed, name)}"
        for name in ("proximity", "robot_view", "human_view")
        if getattr(declared, name) != getattr(computed, name)
    )
    return ClassCheck(declared=declared, computed=computed, mismatches=mismatches)
