"""Carrying scenarios as TOML data files, loaded into frozen dataclasses.

A scenario says who carries what, how, and with which intention: the robot, the
object and where it starts, the grasp (frames and their pregrasp / squeeze poses
relative to the object), the robot's role, the simulated human partner (its pose,
its path, its force profile, its compliance), the leader's reference path, and
the durations, timeouts and gain overrides of the run. Shipped scenarios live in
``cocarry/carry/scenarios/*.toml``; a user copies one, edits it and passes its
path wherever a scenario name is accepted (:func:`load_scenario`).

Conventions:

* Every physical key carries its unit as a suffix: ``_m``, ``_s``, ``_kg``,
  ``_n``, ``_mps``, ``_deg``; a key with another unit (``duration_ms``) is an
  unknown key, and the error names the valid key.
* The world frame of a scenario is the robot's start frame: origin on the
  ground midway between the soles, x forward, z up. The object frame has its
  origin at the object's centre; ``object.position_m`` and ``object.yaw_deg``
  place it in the world. Grasp poses are given in the object frame.
* A path segment's ``heading_deg`` is the direction of motion in the world frame;
  the agent keeps facing its initial heading (heading 180 walks backwards for a
  robot facing +x). A stop is a segment with ``speed_mps = 0``.
* One clock for the carry: the human's path and force profile, the leader's
  reference path and the role-switch times all count from the *start of the
  carry*, when the object has been lifted (the FSM leaves ``hold_lift``); the
  runner starts the partner's intention then. Scripted event times count from
  the start of the run.

Keys (``?`` optional, with its default; ``[[x]]`` an array of tables), with the
range each value must lie in (``(a, b]`` excludes ``a``; ``|x| <= b`` bounds each
component; ``deg`` angles lie in [-360, 360])::

    name (letters, digits, ``.``, ``_``, ``-``: a name, not a path), description?, robot,
    lift_height_m (0, 0.5]
    [taxonomy]  grasp (hand|body), proximity (near|far), robot_view, human_view (front|side|back)
    [object]    kind (box|carton|tall_carton|rounded_carton|stretcher|bucket|table|pipe),
                mass_kg? (0, 50], believed_mass_kg? (0, 50] (= mass_kg),
                position_m [x,y,z] |x|,|y| <= 20, z in [0, 3], yaw_deg? 0,
                supports? (centre|ends) centre
    [grasp]     type (hand|body), frames [...], squeeze_force_n? 5 (0, 200],
                release_force_n? 1 (0, 200] and < squeeze_force_n,
                reach_tolerance_m? 0.01 (0, 0.2], press_frames? []
    [grasp.pregrasp.FRAME], [grasp.squeeze.FRAME]   position_m [x,y,z] |x| <= 2 (object
                frame), rpy_deg? [0,0,0]
    [role]      default (leader|follower|blend), leader_weight? 0.5 [0, 1],
                follower_trigger_force_n? 1 (0, 300], follower_stop_force_n? 1.0 (0, 300]
                and <= the trigger, follower_stop_delay_s? 0.5 [0, 60],
                leader_max_force_n? 30 (0, 300]
    [[role.switch]]    time_s [0, 600], role
    [human]     position_m [x,y] |x| <= 20, within 0.8 m (arm's reach) of the object's human
                handle, heading_deg, weight_share? 0.5 [0, 1],
                admittance_mass_kg? 5 (0, 200], admittance_damping_n_s_per_m? 60 (0, 2000]
    [[human.path]]     speed_mps [0, 1], heading_deg? 0, duration_s (0, 600], turn_deg? 0
                       [-360, 360] (the motion and the facing turn by it over the
                       segment, at a constant rate: an arc, or a turn on the spot)
    [[human.force]]    force_n [-300, 300], heading_deg? 0, duration_s (0, 600]
    [leader]  [[leader.path]]      (required when the robot ever leads)
    [approach] [[approach.path]]   (optional walk to the object before the grasp)
                (each path and force profile lasts at most 600 s in all)
    [durations] settle_s? 0.5 [0, 60], carry_s (0, 600], place_settle_s? 0.5 [0, 60]
    [timeouts]  approach_s? 60, pregrasp_s? 5, squeeze_s? 5, lift_s? 5, place_s? 5,
                release_s? 5, each (0, 600]
    [[events]]  time_s [0, 3600], event (start|place|stop|resume|lead|follow)
    [[pushes]]  time_s [0, 600], duration_s? (0, 600], force_n [0, 500], heading_deg? 0,
                ramp_s? 0 [0, 60], by? (environment|partner) environment  (a force on the
                object, from the carry start; without duration_s, to the end of the carry)
    [world]     floor_friction? 1.0 [0.05, 3]
    [gains.wpg], [gains.wbc], [gains.monitor]   DOTTED.NAME = number or string, e.g.
                ``impedance.damping_ns_per_m = 40``, ``predictor = "linear"``,
                ``brace_load = 0.7`` (applied to WalkingParams / WbcParams /
                ForceMonitorParams, each value checked by the parameter set that
                receives it: :mod:`cocarry.run.settings`)
    [short]     time_scale? 0.3 (0, 1]   (the CI version, :meth:`Scenario.shortened`)

The ranges are what the pair can physically do: a mass the robot and a human lift
together, forces a person applies by hand, a walking pace, a run of at most ten
minutes of carrying. The file itself must be UTF-8 TOML of at most 1 MB, without
nesting deeper than Python's parser handles, and every number must fit a float.

Errors are :class:`ScenarioError`: they name the file, the dotted key and what
would have been valid.
"""

from __future__ import annotations

import dataclasses
import enum
import math
import re
import tomllib
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from types import MappingProxyType
from typing import Any

import numpy as np
import pinocchio as pin

from cocarry.carry.posture_ik import BODY_FRAMES, GRASP_FRAMES, HAND_FRAMES
from cocarry.carry.taxonomy import (
    AgentPose,
    GraspType,
    Proximity,
    TaxonomyClass,
    View,
    check_declared_class,
)
from cocarry.errors import FileKeyError
from cocarry.robot import get_description, robot_names
from cocarry.run.settings import CONTROLLERS
from cocarry.sim.disturbance import PUSHERS
from cocarry.sim.objects import get_object
from cocarry.spatial import arc

GRAVITY_MPS2 = 9.81
"""Gravity used to convert the paper's object weights [N] to masses [kg] [m/s^2]."""

# Ranges of the scenario keys (the module docstring lists them per key).
MASS_MAX_KG = 50.0
"""Heaviest object a scenario may carry [kg]: what a humanoid and a person lift together
(the shipped objects weigh 0.8 to 2.5 kg; a campaign scales them by up to 5)."""
WALK_SPEED_MAX_MPS = 1.0
"""Fastest walking pace of a path segment [m/s] (a brisk carrying walk)."""
DURATION_MAX_S = 600.0
"""Longest carry, path, force profile, timeout or push [s] (ten minutes of carrying)."""
RUN_TIME_MAX_S = 3600.0
"""Latest time of a scripted event, from the start of the run [s]."""
SETTLE_MAX_S = 60.0
"""Longest standing still before a grasp or a place, or a follower's stop delay [s]."""
HAND_FORCE_MAX_N = 300.0
"""Largest force a person applies by hand, and the largest force threshold or bound [N]."""
GRASP_FORCE_MAX_N = 200.0
"""Largest squeeze or release contact force [N]."""
REACH_TOLERANCE_MAX_M = 0.2
"""Loosest distance under which a grasp target counts as reached [m]."""
ADMITTANCE_MASS_MAX_KG = 200.0
"""Largest virtual mass of the human's hands [kg]."""
ADMITTANCE_DAMPING_MAX_N_S_PER_M = 2000.0
"""Largest virtual damping of the human's hands [N s/m]."""
WORLD_EXTENT_M = 20.0
"""Largest horizontal distance of the object or the human from the robot's start [m]."""
OBJECT_HEIGHT_MAX_M = 3.0
"""Highest object position above the ground [m]."""
GRASP_OFFSET_MAX_M = 2.0
"""Largest coordinate of a grasp pose in the object frame [m]."""
ANGLE_MAX_DEG = 360.0
"""Largest magnitude of an angle [deg]."""
HUMAN_REACH_M = 0.8
"""Largest horizontal distance from the human's body to the handle it holds [m] (arm's reach;
the simulated partner stands 0.35 m behind its grip)."""
FILE_MAX_BYTES = 1_000_000
"""Largest scenario file [bytes]."""
NAME_PATTERN = re.compile(r"[A-Za-z0-9][A-Za-z0-9._-]{0,99}")
"""A scenario name: it names the output folder, so it is a name and not a path."""


@dataclass(frozen=True)
class ObjectKind:
    """A kind of carried object known to the simulation world.

    Attributes:
        name: Object name in the simulation world.
        default_mass_kg: Mass used when the scenario does not override it [kg].
        description: One line for listings.
    """

    name: str
    default_mass_kg: float
    description: str


OBJECT_KINDS: Mapping[str, ObjectKind] = MappingProxyType(
    {
        kind.name: kind
        for kind in (
            ObjectKind("box", 15.0 / GRAVITY_MPS2, "carton box, 15 N as in the paper"),
            ObjectKind("carton", 15.0 / GRAVITY_MPS2, "the same box without handle bars"),
            ObjectKind("tall_carton", 15.0 / GRAVITY_MPS2, "a tall carton box, 15 N"),
            ObjectKind(
                "rounded_carton", 15.0 / GRAVITY_MPS2, "a carton with a rounded near end, 15 N"
            ),
            ObjectKind("stretcher", 13.0 / GRAVITY_MPS2, "stretcher, 13 N as in the paper"),
            ObjectKind("bucket", 8.0 / GRAVITY_MPS2, "bucket, 8 N as in the paper"),
            ObjectKind("table", 2.5, "light table carried by its short edges"),
            ObjectKind("pipe", 2.0, "long pipe"),
        )
    }
)
"""Objects a scenario may carry (names shared with the simulation world)."""

SUPPORT_LAYOUTS: tuple[str, ...] = ("centre", "ends")
"""What the object rests on at the start (:attr:`ObjectSpec.supports`)."""


class Role(enum.StrEnum):
    """The robot's role in the carrying walk (paper Sec. IV)."""

    LEADER = "leader"
    FOLLOWER = "follower"
    BLEND = "blend"


EVENTS: tuple[str, ...] = ("start", "place", "stop", "resume", "lead", "follow")
"""Human-input events a scenario may script or a user may request (see :mod:`cocarry.carry.fsm`)."""


class ScenarioError(FileKeyError):
    """A scenario file that cannot be loaded (:class:`cocarry.errors.FileKeyError`)."""


# --------------------------------------------------------------------- records
@dataclass(frozen=True)
class Pose:
    """A pose in a parent frame.

    Attributes:
        position_m: Origin of the frame in the parent frame [m].
        rpy_deg: Roll, pitch, yaw of the frame in the parent [deg]
            (R = Rz(yaw) Ry(pitch) Rx(roll)).
    """

    position_m: tuple[float, float, float]
    rpy_deg: tuple[float, float, float]

    def se3(self) -> pin.SE3:
        """The pose as a Pinocchio SE3 (parent <- frame)."""
        return pin.SE3(
            pin.rpy.rpyToMatrix(*np.radians(self.rpy_deg)), np.asarray(self.position_m, float)
        )


@dataclass(frozen=True)
class ObjectSpec:
    """The carried object.

    Attributes:
        kind: One of :data:`OBJECT_KINDS`.
        mass_kg: Mass [kg].
        position_m: Object frame origin in the world (robot start) frame [m].
        yaw_deg: Object frame yaw in the world frame [deg].
        supports: What the object rests on at the start and is put down on:
            ``"centre"`` (one pedestal from the floor under its centre) or ``"ends"``
            (two small brackets under the ends of its x axis, as on a wall shelf,
            leaving room below and between them, e.g. for the robot's arm under a box
            it takes on its shoulder).
        believed_mass_kg: The mass the controller believes [kg] (None: ``mass_kg``);
            a campaign sets it off the true mass to test the controller's robustness
            to a wrong belief.
    """

    kind: str
    mass_kg: float
    position_m: tuple[float, float, float]
    yaw_deg: float
    supports: str = "centre"
    believed_mass_kg: float | None = None

    @property
    def controller_mass_kg(self) -> float:
        """The mass the controller believes the object has [kg] (``believed_mass_kg``,
        or the simulated ``mass_kg`` when none is given). It sets what the FSM waits
        for before letting go (the support's share of this weight) and the object's
        weight in the feasibility check; the world simulates ``mass_kg``."""
        return self.mass_kg if self.believed_mass_kg is None else self.believed_mass_kg

    @property
    def controller_weight_n(self) -> float:
        """Weight of :attr:`controller_mass_kg` [N]."""
        return self.controller_mass_kg * GRAVITY_MPS2

    @property
    def weight_n(self) -> float:
        """Weight [N]."""
        return self.mass_kg * GRAVITY_MPS2

    def T_world_object(self, lift_m: float = 0.0) -> pin.SE3:
        """Initial object pose in the world frame, raised by ``lift_m`` [m]."""
        R = pin.rpy.rpyToMatrix(0.0, 0.0, math.radians(self.yaw_deg))
        return pin.SE3(R, np.asarray(self.position_m, float) + np.array([0.0, 0.0, lift_m]))


@dataclass(frozen=True)
class GraspSpec:
    """How the robot grasps the object (paper Sec. V-D3).

    Attributes:
        type: Hand or body grasp.
        frames: Robot operational frames in contact, in hold-constraint order (44).
        pregrasp: Frame -> pregrasp pose in the object frame.
        squeeze: Frame -> squeeze (contact) pose in the object frame.
        squeeze_force_n: Normal contact force at every frame that ends the squeeze [N].
        release_force_n: Normal contact force under which a frame counts as released [N].
        reach_tolerance_m: Distance to a target under which it counts as reached [m].
        press_frames: Frames that only press on the object (by friction), without
            holding it: a hand that steadies a box resting on the shoulder. Holding it
            too would close a stiff loop through the arm, whose position errors then
            show up as large internal forces at the wrist sensor.
    """

    type: GraspType
    frames: tuple[str, ...]
    pregrasp: Mapping[str, Pose]
    squeeze: Mapping[str, Pose]
    squeeze_force_n: float
    release_force_n: float
    reach_tolerance_m: float
    press_frames: tuple[str, ...] = ()


@dataclass(frozen=True)
class RoleSwitch:
    """A timed role change.

    Attributes:
        time_s: Time from the start of the carry [s] (see the module docstring).
        role: Role from then on.
    """

    time_s: float
    role: Role


@dataclass(frozen=True)
class RoleSpec:
    """The robot's role and the force thresholds of the follower.

    Attributes:
        default: Role at the start of the walk.
        leader_weight: Weight of the leader objective in a blended role (47) [-],
            1 = pure leader, 0 = pure follower; ignored otherwise.
        switches: Timed role changes, in time order.
        follower_trigger_force_n: Horizontal interaction force above which a
            follower starts (or resumes) walking [N] (the paper: 1 N).
        follower_stop_force_n: Force under which a walking follower counts the
            partner as stopped [N].
        follower_stop_delay_s: How long the force must stay under the stop
            threshold before the follower stops stepping [s].
        leader_max_force_n: Bound on the horizontal interaction force a leader
            may apply to its partner (21) [N].
    """

    default: Role
    leader_weight: float
    switches: tuple[RoleSwitch, ...]
    follower_trigger_force_n: float
    follower_stop_force_n: float
    follower_stop_delay_s: float
    leader_max_force_n: float

    def role_at(self, carry_time_s: float) -> Role:
        """The role ``carry_time_s`` [s] after the start of the carry."""
        role = self.default
        for switch in self.switches:
            if carry_time_s >= switch.time_s:
                role = switch.role
        return role


@dataclass(frozen=True)
class PathSegment:
    """One segment of a walking intention.

    Attributes:
        speed_mps: Walking speed [m/s]; 0 is a stop.
        heading_deg: Direction of motion in the world frame at the segment's start [deg].
        duration_s: Duration [s].
        turn_deg: How far the direction of motion and the walker's facing turn over the
            segment, at a constant rate [deg] (0: a straight line; with speed 0, a turn
            on the spot). The facing is not the direction of motion: a walker faces
            where it faced at the path's start, turned by the segments' turns.
    """

    speed_mps: float
    heading_deg: float
    duration_s: float
    turn_deg: float = 0.0

    @property
    def turn_rate_radps(self) -> float:
        """The constant turning rate [rad/s] (0 for a segment of no duration)."""
        return math.radians(self.turn_deg) / self.duration_s if self.duration_s > 0 else 0.0

    @property
    def displacement_m(self) -> tuple[float, float]:
        """Planar displacement over the segment (x, y) [m]."""
        rate = self.turn_rate_radps
        dx, dy, _ = arc(self.speed_mps, math.radians(self.heading_deg), rate, self.duration_s)
        return (float(dx), float(dy))


@dataclass(frozen=True)
class ForceSegment:
    """One segment of the partner's force profile.

    Attributes:
        force_n: Horizontal force the partner applies on the object at the end
            of the segment, ramped linearly from the previous segment's value
            (0 before the first) [N]; positive along ``heading_deg``.
        heading_deg: Direction of the force in the world frame [deg].
        duration_s: Duration of the ramp (or hold, if the value is unchanged) [s].
    """

    force_n: float
    heading_deg: float
    duration_s: float


@dataclass(frozen=True)
class HumanSpec:
    """The simulated human partner.

    Attributes:
        position_m: Horizontal position of the human's base in the world (x, y) [m].
        heading_deg: Direction the human faces [deg].
        path: Walking intention, in order, from the start of the carry.
        force_profile: Scripted force on the object, in order, from the start of
            the carry (may be empty).
        admittance_mass_kg: Virtual mass of the hands' admittance [kg].
        admittance_damping_n_s_per_m: Virtual damping of the hands' admittance [N s/m].
        weight_share: Share of the object's weight the human carries [-], in [0, 1].
    """

    position_m: tuple[float, float]
    heading_deg: float
    path: tuple[PathSegment, ...]
    force_profile: tuple[ForceSegment, ...]
    admittance_mass_kg: float
    admittance_damping_n_s_per_m: float
    weight_share: float

    def pose(self) -> AgentPose:
        """Initial planar pose for the taxonomy."""
        return AgentPose(self.position_m, self.heading_deg)


@dataclass(frozen=True)
class Durations:
    """Durations of the run.

    Attributes:
        settle_s: Standing still before the grasp starts [s].
        carry_s: Time from the start of the carry after which a standing robot
            places the object even without a ``place`` event or a completed
            reference path [s] (a follower also waits for a quiet partner).
        place_settle_s: Standing still before placing [s].
    """

    settle_s: float
    carry_s: float
    place_settle_s: float


@dataclass(frozen=True)
class Timeouts:
    """Longest time in each grasp state before the FSM gives up and goes safe [s].

    Attributes:
        approach_s: Walking to the object [s].
        pregrasp_s: Reaching the pregrasp poses [s].
        squeeze_s: Building the squeeze contact forces [s].
        lift_s: Lifting to the lift height [s].
        place_s: Lowering the object back [s].
        release_s: Opening the grasp [s].
    """

    approach_s: float
    pregrasp_s: float
    squeeze_s: float
    lift_s: float
    place_s: float
    release_s: float


@dataclass(frozen=True)
class ScriptedEvent:
    """A human-input event at a given time.

    Attributes:
        time_s: Time from the start of the run [s].
        event: One of :data:`EVENTS`.
    """

    time_s: float
    event: str


@dataclass(frozen=True)
class Push:
    """A horizontal force on the object: a bump, a gust, a third person (the
    environment), or a sideways push of the partner's.

    Attributes:
        time_s: Start, from the start of the carry [s].
        duration_s: How long it lasts, ramps included [s]; None: until the end of the
            carry time (``durations.carry_s``), a sustained force.
        force_n: Magnitude [N].
        heading_deg: Direction in the world frame [deg] (0 = +x, 90 = +y).
        ramp_s: Rise (and fall) time at each end [s]; 0 for a step.
        by: ``"environment"`` (at the object's centre of mass: both carriers may be
            pushed along) or ``"partner"`` (the human's hand adds it, the human keeps
            its course), :mod:`cocarry.sim.disturbance`.
    """

    time_s: float
    duration_s: float | None
    force_n: float
    heading_deg: float
    ramp_s: float = 0.0
    by: str = "environment"

    def end_s(self, carry_s: float) -> float:
        """End of the push from the start of the carry [s] (``carry_s``: the carry time)."""
        return self.time_s + self.duration_s if self.duration_s is not None else carry_s


@dataclass(frozen=True)
class Scenario:
    """A complete carrying scenario.

    Attributes:
        name: Scenario name.
        description: One paragraph for humans.
        source: File the scenario was loaded from.
        robot: Robot name (``cocarry.robot.robot_names()``).
        taxonomy: Declared taxonomy class (Sec. II-A).
        object: The carried object.
        grasp: The grasp.
        role: The robot's role.
        human: The simulated partner.
        leader_path: The robot's reference path when leading, from the start of
            the carry (the leader's reference CoM trajectory (19)).
        approach_path: Walk before the grasp (walking states of Fig. 2); may be empty.
        lift_height_m: Height the object is lifted above its start [m].
        durations: Durations of the run.
        timeouts: Timeouts of the grasp states.
        events: Scripted human input, in time order.
        pushes: Forces on the object from outside the pair, in time order.
        floor_friction: Sliding friction coefficient between the floor and the feet [-].
        gains: Controller name (``wpg``, ``wbc``) -> dotted parameter name -> value
            overrides (:mod:`cocarry.run.settings` applies and checks them).
        short_time_scale: Factor applied to walking durations by :meth:`shortened`
            to get the CI version [-].
    """

    name: str
    description: str
    source: str
    robot: str
    taxonomy: TaxonomyClass
    object: ObjectSpec
    grasp: GraspSpec
    role: RoleSpec
    human: HumanSpec
    leader_path: tuple[PathSegment, ...]
    approach_path: tuple[PathSegment, ...]
    lift_height_m: float
    durations: Durations
    timeouts: Timeouts
    events: tuple[ScriptedEvent, ...]
    pushes: tuple[Push, ...] = ()
    floor_friction: float = 1.0
    gains: Mapping[str, Mapping[str, float | str]] = field(default_factory=dict)
    short_time_scale: float = 0.3

    def robot_pose(self) -> AgentPose:
        """The robot's initial planar pose: the world origin, facing +x."""
        return AgentPose((0.0, 0.0), 0.0)

    def grasp_targets(self, which: str, lift_m: float = 0.0) -> dict[str, pin.SE3]:
        """World poses of the grasp frames for ``which`` in ``("pregrasp", "squeeze")``.

        Args:
            which: ``"pregrasp"`` or ``"squeeze"``.
            lift_m: Height the object is raised above its start pose [m].
        """
        poses = {"pregrasp": self.grasp.pregrasp, "squeeze": self.grasp.squeeze}[which]
        T_world_object = self.object.T_world_object(lift_m)
        return {frame: T_world_object * poses[frame].se3() for frame in self.grasp.frames}

    def shortened(self, time_scale: float | None = None) -> Scenario:
        """The CI version: walking durations, switch and event times scaled by ``time_scale``.

        Speeds, the lift and the grasp timing are unchanged, so the walk is shorter
        but keeps its structure (walk, stop, walk; follower then leader...). Pushes
        start at the scaled time and keep their duration (a bump stays a bump); a
        sustained one still lasts to the end of the (scaled) carry time.
        ``time_scale`` defaults to the file's ``short.time_scale``.
        """
        k = self.short_time_scale if time_scale is None else time_scale
        if not 0 < k <= 1:
            raise ScenarioError(self.source, "short.time_scale", f"{k!r} is not in (0, 1]")

        def paths(segments: tuple[PathSegment, ...]) -> tuple[PathSegment, ...]:
            return tuple(dataclasses.replace(s, duration_s=s.duration_s * k) for s in segments)

        return dataclasses.replace(
            self,
            name=f"{self.name}-short" if not self.name.endswith("-short") else self.name,
            human=dataclasses.replace(
                self.human,
                path=paths(self.human.path),
                force_profile=tuple(
                    dataclasses.replace(s, duration_s=s.duration_s * k)
                    for s in self.human.force_profile
                ),
            ),
            leader_path=paths(self.leader_path),
            approach_path=paths(self.approach_path),
            role=dataclasses.replace(
                self.role,
                switches=tuple(
                    dataclasses.replace(s, time_s=s.time_s * k) for s in self.role.switches
                ),
            ),
            durations=dataclasses.replace(self.durations, carry_s=self.durations.carry_s * k),
            events=tuple(dataclasses.replace(e, time_s=e.time_s * k) for e in self.events),
            pushes=tuple(dataclasses.replace(p, time_s=p.time_s * k) for p in self.pushes),
        )


@dataclass(frozen=True)
class PathSample:
    """A path evaluated at one time.

    Attributes:
        displacement_m: Planar displacement from the path's start (x, y) [m].
        velocity_mps: Planar velocity (x, y) [m/s].
        finished: Whether the time is past the path's end.
    """

    displacement_m: tuple[float, float]
    velocity_mps: tuple[float, float]
    finished: bool


def sample_path(path: tuple[PathSegment, ...], time_s: float) -> PathSample:
    """Displacement and velocity along a path of segments at ``time_s`` [s] from its start.

    Before the start the path is at rest at its origin; after its end, at rest at its
    final point. Used for the leader's reference CoM trajectory (19) and the approach.
    """
    x = y = 0.0
    start = 0.0
    t = max(time_s, 0.0)
    for seg in path:
        if t < start + seg.duration_s:
            rate = seg.turn_rate_radps
            ax, ay, h = arc(seg.speed_mps, math.radians(seg.heading_deg), rate, t - start)
            v = seg.speed_mps
            velocity = (v * math.cos(float(h)), v * math.sin(float(h)))
            return PathSample((x + float(ax), y + float(ay)), velocity, False)
        step = seg.displacement_m
        x += step[0]
        y += step[1]
        start += seg.duration_s
    return PathSample((x, y), (0.0, 0.0), True)


def sample_force(profile: tuple[ForceSegment, ...], time_s: float) -> tuple[float, float]:
    """The partner's scripted horizontal force (x, y) at ``time_s`` [s] from the carry start [N].

    Each segment ramps linearly from the previous segment's end value (0 N before
    the first) to its ``force_n`` along its heading; after the profile, 0 N.
    """
    previous = (0.0, 0.0)
    start = 0.0
    for seg in profile:
        h = math.radians(seg.heading_deg)
        target = (seg.force_n * math.cos(h), seg.force_n * math.sin(h))
        if time_s < start + seg.duration_s:
            a = max(time_s - start, 0.0) / seg.duration_s
            return (
                previous[0] + a * (target[0] - previous[0]),
                previous[1] + a * (target[1] - previous[1]),
            )
        previous = target
        start += seg.duration_s
    return (0.0, 0.0)


# ------------------------------------------------------------------ validation
_UNIT_SUFFIXES = (
    "_n_s_per_m",
    "_mps",
    "_kmh",
    "_deg",
    "_rad",
    "_kg",
    "_lbf",
    "_lb",
    "_min",
    "_ms",
    "_mm",
    "_cm",
    "_kn",
    "_m",
    "_s",
    "_n",
    "_g",
    "_h",
)


def _stem(key: str) -> str:
    """A key without its unit suffix (``duration_ms`` -> ``duration``)."""
    for suffix in sorted(_UNIT_SUFFIXES, key=len, reverse=True):
        if key.endswith(suffix) and len(key) > len(suffix):
            return key[: -len(suffix)]
    return key.rsplit("_", 1)[0] if "_" in key else key


_UNITS = {
    "_n_s_per_m": "N s/m",
    "_mps": "m/s",
    "_deg": "deg",
    "_kg": "kg",
    "_m": "m",
    "_s": "s",
    "_n": "N",
}
"""Unit suffix -> unit shown with a valid range."""


def _unit(key: str) -> str:
    """The unit a key's suffix names (``carry_s`` -> ``" s"``), or ``""``."""
    for suffix in sorted(_UNITS, key=len, reverse=True):
        if key.endswith(suffix):
            return " " + _UNITS[suffix]
    return ""


def _range_text(minimum: float | None, maximum: float | None, positive: bool, unit: str) -> str:
    """``(0, 50] kg``, ``[0, 1]``, ``finite``..."""
    if minimum is None and maximum is None and not positive:
        return f"a finite number{unit and ' in' + unit}"
    low = (
        "(0"
        if positive and (minimum is None or minimum <= 0)
        else (f"[{minimum:g}" if minimum is not None else "(-inf")
    )
    high = f"{maximum:g}]" if maximum is not None else "inf)"
    return f"{low}, {high}{unit}"


def _short_repr(value: object, limit: int = 40) -> str:
    """``repr(value)``, cut to ``limit`` characters (a 4000-digit integer, a long list)."""
    text = repr(value)
    return text if len(text) <= limit else f"{text[: limit - 10]}... ({len(text)} characters)"


def _in_range(
    table: _Table,
    name: str,
    value: float,
    minimum: float | None,
    maximum: float | None,
    positive: bool,
    unit_of: str | None = None,
) -> float:
    """``value`` as a float, or the :class:`ScenarioError` naming its key and range."""
    valid = [_range_text(minimum, maximum, positive, _unit(unit_of or name))]
    try:
        number = float(value)
    except OverflowError:
        raise table.error(name, f"{_short_repr(value)} is too large for a float", valid) from None
    if (
        not math.isfinite(number)
        or (positive and not number > 0)
        or (minimum is not None and number < minimum)
        or (maximum is not None and number > maximum)
    ):
        raise table.error(name, f"{_short_repr(value)} is out of range", valid)
    return number


class _Table:
    """A TOML table being read: remembers its dotted path and which keys were used."""

    def __init__(self, source: str, path: str, data: Mapping[str, Any]) -> None:
        self.source = source
        self.path = path
        self.data = data
        self.known: list[str] = []

    def key(self, name: str) -> str:
        return f"{self.path}.{name}" if self.path else name

    def error(self, name: str, problem: str, valid: Iterable[str] = ()) -> ScenarioError:
        return ScenarioError(self.source, self.key(name), problem, valid)

    def _get(self, name: str, required: bool) -> Any:
        self.known.append(name)
        if name not in self.data:
            wrong_unit = [k for k in self.data if _stem(k) == _stem(name)]
            if wrong_unit:
                raise self.error(wrong_unit[0], f"unknown key (wrong unit? use {name!r})", [name])
            if required:
                raise self.error(name, "missing field")
            return None
        return self.data[name]

    def number(
        self,
        name: str,
        default: float | None = None,
        *,
        minimum: float | None = None,
        maximum: float | None = None,
        positive: bool = False,
    ) -> float:
        """A finite number in its range (``positive``: above 0, exclusive)."""
        value = self._get(name, default is None)
        if value is None:
            return float(default if default is not None else 0.0)  # required: _get raised
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise self.error(
                name,
                f"wrong type: {_short_repr(value)} is a {type(value).__name__}, expected a number",
                [_range_text(minimum, maximum, positive, _unit(name))],
            )
        return _in_range(self, name, value, minimum, maximum, positive)

    def string(self, name: str, default: str | None = None) -> str:
        value = self._get(name, default is None)
        if value is None:
            return str(default)
        if not isinstance(value, str):
            raise self.error(
                name, f"wrong type: {value!r} is a {type(value).__name__}, expected a string"
            )
        return value

    def choice(self, name: str, valid: Iterable[str], default: str | None = None) -> str:
        valid = list(valid)
        value = self.string(name, default)
        if value not in valid:
            raise self.error(name, f"unknown name {value!r}", valid)
        return value

    def vector(
        self,
        name: str,
        size: int,
        default: tuple[float, ...] | None = None,
        bounds: tuple[tuple[float, float], ...] = (),
    ) -> tuple[float, ...]:
        """A list of ``size`` finite numbers, component ``i`` in ``bounds[i]`` (if given)."""
        value = self._get(name, default is None)
        if value is None:
            return tuple(default or ())  # required: _get raised
        if (
            not isinstance(value, list)
            or len(value) != size
            or any(isinstance(v, bool) or not isinstance(v, int | float) for v in value)
        ):
            shown = _short_repr(value)
            raise self.error(name, f"wrong type: {shown}, expected a list of {size} numbers")
        limits: tuple[tuple[float | None, float | None], ...] = bounds or ((None, None),) * size
        return tuple(
            _in_range(self, f"{name}[{i}]", v, low, high, False, unit_of=name)
            for i, (v, (low, high)) in enumerate(zip(value, limits, strict=True))
        )

    def vec2(self, name: str, bounds: tuple[tuple[float, float], ...] = ()) -> tuple[float, float]:
        v = self.vector(name, 2, bounds=bounds)
        return (v[0], v[1])

    def vec3(
        self,
        name: str,
        default: tuple[float, float, float] | None = None,
        bounds: tuple[tuple[float, float], ...] = (),
    ) -> tuple[float, float, float]:
        v = self.vector(name, 3, default, bounds)
        return (v[0], v[1], v[2])

    def table(self, name: str, required: bool = True) -> _Table:
        value = self._get(name, required)
        if value is None:
            value = {}
        if not isinstance(value, dict):
            raise self.error(name, f"wrong type: {value!r}, expected a table")
        return _Table(self.source, self.key(name), value)

    def tables(self, name: str, required: bool = True) -> list[_Table]:
        value = self._get(name, required)
        if value is None:
            return []
        if not isinstance(value, list) or not all(isinstance(v, dict) for v in value):
            raise self.error(
                name, f"wrong type: expected an array of tables ([[{self.key(name)}]])"
            )
        return [_Table(self.source, f"{self.key(name)}[{i}]", v) for i, v in enumerate(value)]

    def done(self) -> None:
        """Raise on the first key that was not read (unknown key, maybe a wrong unit)."""
        for name in self.data:
            if name in self.known:
                continue
            same_stem = [k for k in self.known if _stem(k) == _stem(name) and k != name]
            hint = f"unknown key (wrong unit? use {same_stem[0]!r})" if same_stem else "unknown key"
            raise self.error(name, hint, sorted(set(self.known)))


_ANGLES = ((-ANGLE_MAX_DEG, ANGLE_MAX_DEG),) * 3
"""Bounds of the components of ``rpy_deg`` [deg]."""


def _pose(t: _Table) -> Pose:
    pose = Pose(
        position_m=t.vec3("position_m", bounds=((-GRASP_OFFSET_MAX_M, GRASP_OFFSET_MAX_M),) * 3),
        rpy_deg=t.vec3("rpy_deg", (0.0, 0.0, 0.0), _ANGLES),
    )
    t.done()
    return pose


def _heading(t: _Table, name: str = "heading_deg", default: float | None = 0.0) -> float:
    return t.number(name, default, minimum=-ANGLE_MAX_DEG, maximum=ANGLE_MAX_DEG)


def _segment_duration(t: _Table) -> float:
    return t.number("duration_s", positive=True, maximum=DURATION_MAX_S)


def _check_total(owner: _Table, name: str, durations_s: Iterable[float]) -> None:
    """Refuse a path or profile that lasts longer than :data:`DURATION_MAX_S` in all."""
    total = sum(durations_s)
    if total > DURATION_MAX_S:
        raise owner.error(
            name,
            f"the segments last {total:g} s in all",
            [f"at most {DURATION_MAX_S:g} s in all"],
        )


def _path(owner: _Table, name: str, required: bool = False) -> tuple[PathSegment, ...]:
    """The array of path segments ``owner.name``."""
    segments = []
    for t in owner.tables(name, required=required):
        segments.append(
            PathSegment(
                speed_mps=t.number("speed_mps", minimum=0.0, maximum=WALK_SPEED_MAX_MPS),
                heading_deg=_heading(t),
                duration_s=_segment_duration(t),
                turn_deg=_heading(t, "turn_deg"),
            )
        )
        t.done()
    _check_total(owner, name, (s.duration_s for s in segments))
    return tuple(segments)


def _taxonomy(t: _Table, grasp: GraspType) -> TaxonomyClass:
    declared = GraspType(t.choice("grasp", [g.value for g in GraspType]))
    if declared != grasp:
        raise t.error(
            "grasp", f"declares {declared!r} but grasp.type is {grasp.value!r}", [grasp.value]
        )
    cls = TaxonomyClass(
        grasp=declared,
        proximity=Proximity(t.choice("proximity", [p.value for p in Proximity])),
        robot_view=View(t.choice("robot_view", [v.value for v in View])),
        human_view=View(t.choice("human_view", [v.value for v in View])),
    )
    t.done()
    return cls


def _grasp(t: _Table, robot: str) -> GraspSpec:
    gtype = GraspType(t.choice("type", [g.value for g in GraspType]))
    available = [f for f in GRASP_FRAMES if f in get_description(robot).operational_frames()]
    frames_raw = t._get("frames", True)
    if (
        not isinstance(frames_raw, list)
        or not frames_raw
        or not all(isinstance(f, str) for f in frames_raw)
    ):
        raise t.error(
            "frames",
            f"wrong type: {frames_raw!r}, expected a non-empty list of frame names",
            available,
        )
    for frame in frames_raw:
        if frame not in available:
            raise t.error("frames", f"unknown grasp frame {frame!r} on robot {robot!r}", available)
    if len(set(frames_raw)) != len(frames_raw):
        raise t.error("frames", f"repeated frame in {frames_raw!r}")
    frames = tuple(frames_raw)
    if gtype == GraspType.HAND and any(f not in HAND_FRAMES for f in frames):
        raise t.error(
            "frames", f"a hand grasp uses hand frames only, got {list(frames)}", HAND_FRAMES
        )
    if gtype == GraspType.BODY and not any(f in BODY_FRAMES for f in frames):
        raise t.error(
            "frames", f"a body grasp needs a body-surface frame, got {list(frames)}", BODY_FRAMES
        )
    press = t._get("press_frames", False)
    press = [] if press is None else press
    if not isinstance(press, list) or any(f not in frames for f in press):
        raise t.error("press_frames", f"{press!r} is not a list of the grasp's frames", frames)
    if len(press) == len(frames):
        raise t.error("press_frames", "at least one frame must hold the object", frames)
    poses: dict[str, dict[str, Pose]] = {}
    for which in ("pregrasp", "squeeze"):
        sub = t.table(which)
        poses[which] = {frame: _pose(sub.table(frame)) for frame in frames}
        sub.done()
    spec = GraspSpec(
        type=gtype,
        frames=frames,
        pregrasp=MappingProxyType(poses["pregrasp"]),
        squeeze=MappingProxyType(poses["squeeze"]),
        squeeze_force_n=t.number("squeeze_force_n", 5.0, positive=True, maximum=GRASP_FORCE_MAX_N),
        release_force_n=t.number("release_force_n", 1.0, positive=True, maximum=GRASP_FORCE_MAX_N),
        reach_tolerance_m=t.number(
            "reach_tolerance_m", 0.01, positive=True, maximum=REACH_TOLERANCE_MAX_M
        ),
        press_frames=tuple(press),
    )
    if spec.release_force_n >= spec.squeeze_force_n:
        raise t.error(
            "release_force_n",
            f"{spec.release_force_n!r} is not below squeeze_force_n {spec.squeeze_force_n!r}",
            [f"(0, {spec.squeeze_force_n:g}) N"],
        )
    t.done()
    return spec


def _role(t: _Table) -> RoleSpec:
    roles = [r.value for r in Role]
    default = Role(t.choice("default", roles))
    switches = []
    for s in t.tables("switch", required=False):
        switches.append(
            RoleSwitch(
                time_s=s.number("time_s", minimum=0.0, maximum=DURATION_MAX_S),
                role=Role(s.choice("role", roles)),
            )
        )
        s.done()
    times = [s.time_s for s in switches]
    if times != sorted(times):
        raise t.error("switch", f"switch times {times} are not in increasing order")
    spec = RoleSpec(
        default=default,
        leader_weight=t.number("leader_weight", 0.5, minimum=0.0, maximum=1.0),
        switches=tuple(switches),
        follower_trigger_force_n=t.number(
            "follower_trigger_force_n", 1.0, positive=True, maximum=HAND_FORCE_MAX_N
        ),
        follower_stop_force_n=t.number(
            "follower_stop_force_n", 1.0, positive=True, maximum=HAND_FORCE_MAX_N
        ),
        follower_stop_delay_s=t.number(
            "follower_stop_delay_s", 0.5, minimum=0.0, maximum=SETTLE_MAX_S
        ),
        leader_max_force_n=t.number(
            "leader_max_force_n", 30.0, positive=True, maximum=HAND_FORCE_MAX_N
        ),
    )
    if spec.follower_stop_force_n > spec.follower_trigger_force_n:
        raise t.error(
            "follower_stop_force_n",
            f"{spec.follower_stop_force_n} exceeds follower_trigger_force_n "
            f"{spec.follower_trigger_force_n}",
        )
    t.done()
    return spec


def _human(t: _Table) -> HumanSpec:
    force_profile = []
    for s in t.tables("force", required=False):
        force_profile.append(
            ForceSegment(
                force_n=s.number("force_n", minimum=-HAND_FORCE_MAX_N, maximum=HAND_FORCE_MAX_N),
                heading_deg=_heading(s),
                duration_s=_segment_duration(s),
            )
        )
        s.done()
    _check_total(t, "force", (f.duration_s for f in force_profile))
    spec = HumanSpec(
        position_m=t.vec2("position_m", ((-WORLD_EXTENT_M, WORLD_EXTENT_M),) * 2),
        heading_deg=_heading(t, default=None),
        path=_path(t, "path", required=True),
        force_profile=tuple(force_profile),
        admittance_mass_kg=t.number(
            "admittance_mass_kg", 5.0, positive=True, maximum=ADMITTANCE_MASS_MAX_KG
        ),
        admittance_damping_n_s_per_m=t.number(
            "admittance_damping_n_s_per_m",
            60.0,
            positive=True,
            maximum=ADMITTANCE_DAMPING_MAX_N_S_PER_M,
        ),
        weight_share=t.number("weight_share", 0.5, minimum=0.0, maximum=1.0),
    )
    t.done()
    return spec


PUSH_MAX_N = 500.0
"""Largest push a scenario may script [N] (the 2026 humanoid push benchmarks' largest)."""


def _push(t: _Table) -> Push:
    duration = _segment_duration(t) if "duration_s" in t.data else None
    push = Push(
        time_s=t.number("time_s", minimum=0.0, maximum=DURATION_MAX_S),
        duration_s=duration,
        force_n=t.number("force_n", minimum=0.0, maximum=PUSH_MAX_N),
        heading_deg=_heading(t),
        ramp_s=t.number("ramp_s", 0.0, minimum=0.0, maximum=SETTLE_MAX_S),
        by=t.choice("by", PUSHERS, "environment"),
    )
    if duration is not None and 2 * push.ramp_s > duration:
        raise t.error("ramp_s", f"{push.ramp_s!r} s: two ramps exceed duration_s {duration!r} s")
    t.done()
    return push


def _settings(t: _Table, prefix: str = "") -> dict[str, float | str]:
    """A ``[gains.*]`` table flattened to dotted names (``impedance.damping_ns_per_m``)
    with number or string values (a boolean as ``"true"`` / ``"false"``); what they name
    is checked where they are applied."""
    flat: dict[str, float | str] = {}
    for name, value in t.data.items():
        if isinstance(value, dict):
            flat.update(_settings(t.table(name), f"{prefix}{name}."))
        elif isinstance(value, str):
            flat[prefix + name] = t.string(name)
        elif isinstance(value, bool):  # a switch, as --set writes it: "true" / "false"
            t.known.append(name)
            flat[prefix + name] = "true" if value else "false"
        else:
            flat[prefix + name] = t.number(name)
    t.done()
    return flat


def _check_human_reach(t: _Table, obj: ObjectSpec, human: HumanSpec) -> None:
    """Refuse a human standing out of arm's reach of the handle it holds.

    The simulated partner holds the object's ``human`` handle
    (:mod:`cocarry.sim.objects`); the declared position only feeds the taxonomy
    check, so it must agree with the object's geometry: within :data:`HUMAN_REACH_M`
    of that handle.
    """
    p_object_handle = get_object(obj.kind).handle("human")
    p_world_handle = obj.T_world_object().act(p_object_handle)
    distance_m = math.dist(human.position_m, p_world_handle[:2])
    if distance_m > HUMAN_REACH_M:
        x, y = p_world_handle[:2]
        raise t.error(
            "position_m",
            f"{list(human.position_m)} is {distance_m:.2f} m from the human's handle of the "
            f"{obj.kind} at [{x:.2f}, {y:.2f}]",
            [f"within {HUMAN_REACH_M:g} m of [{x:.2f}, {y:.2f}] (arm's reach)"],
        )


_DEFAULT_TIMEOUTS_S = {"approach_s": 60.0, "pregrasp_s": 10.0, "release_s": 10.0}
"""Timeouts a scenario does not set [s] (the hands reach over the object along two legs)."""


def _parse(source: str, data: Mapping[str, Any]) -> Scenario:
    top = _Table(source, "", data)
    name = top.string("name")
    if not NAME_PATTERN.fullmatch(name) or ".." in name:
        raise top.error(
            "name",
            f"{_short_repr(name)} is not a plain name (it names the output folder)",
            ["up to 100 letters, digits, '.', '_', '-', starting with a letter or digit, no '..'"],
        )
    description = top.string("description", "")
    robot = top.choice("robot", robot_names())
    obj_t = top.table("object")
    kind = obj_t.choice("kind", OBJECT_KINDS)
    obj = ObjectSpec(
        kind=kind,
        mass_kg=obj_t.number(
            "mass_kg", OBJECT_KINDS[kind].default_mass_kg, positive=True, maximum=MASS_MAX_KG
        ),
        position_m=obj_t.vec3(
            "position_m",
            bounds=(
                (-WORLD_EXTENT_M, WORLD_EXTENT_M),
                (-WORLD_EXTENT_M, WORLD_EXTENT_M),
                (0.0, OBJECT_HEIGHT_MAX_M),
            ),
        ),
        yaw_deg=_heading(obj_t, "yaw_deg"),
        supports=obj_t.choice("supports", SUPPORT_LAYOUTS, "centre"),
        believed_mass_kg=obj_t.number("believed_mass_kg", None, positive=True, maximum=MASS_MAX_KG)
        if "believed_mass_kg" in obj_t.data
        else None,
    )
    obj_t.done()
    grasp = _grasp(top.table("grasp"), robot)
    taxonomy = _taxonomy(top.table("taxonomy"), grasp.type)
    role = _role(top.table("role"))
    human_t = top.table("human")
    human = _human(human_t)
    _check_human_reach(human_t, obj, human)
    check = check_declared_class(taxonomy, AgentPose((0.0, 0.0), 0.0), human.pose())
    if not check.ok:
        raise ScenarioError(
            source,
            "taxonomy",
            "declared class does not match the initial geometry of robot and human: "
            + "; ".join(check.mismatches),
            [
                f"{f}={getattr(check.computed, f)}"
                for f in ("proximity", "robot_view", "human_view")
            ],
        )
    leader_t = top.table("leader", required=role.default != Role.FOLLOWER or bool(role.switches))
    leader_path = _path(leader_t, "path")
    leader_t.done()
    needs_leader = role.default != Role.FOLLOWER or any(
        s.role != Role.FOLLOWER for s in role.switches
    )
    if needs_leader and not leader_path:
        raise leader_t.error(
            "path", "missing field: a leading or blended role needs a reference path"
        )
    approach_t = top.table("approach", required=False)
    approach = _path(approach_t, "path")
    approach_t.done()
    lift = top.number("lift_height_m", positive=True, maximum=0.5)
    pushes = [_push(p) for p in top.tables("pushes", required=False)]
    dur_t = top.table("durations", required=False)
    durations = Durations(
        settle_s=dur_t.number("settle_s", 0.5, minimum=0.0, maximum=SETTLE_MAX_S),
        carry_s=dur_t.number("carry_s", positive=True, maximum=DURATION_MAX_S),
        place_settle_s=dur_t.number("place_settle_s", 0.5, minimum=0.0, maximum=SETTLE_MAX_S),
    )
    dur_t.done()
    for i, push in enumerate(pushes):  # file order, before sorting
        if push.duration_s is None and push.time_s >= durations.carry_s:
            raise ScenarioError(
                source,
                f"pushes[{i}].time_s",
                f"{push.time_s!r} s: a push without duration_s lasts to the end of the carry "
                f"and must start before durations.carry_s = {durations.carry_s!r} s",
            )
    pushes.sort(key=lambda p: p.time_s)
    to_t = top.table("timeouts", required=False)
    timeouts = Timeouts(
        **{
            f.name: to_t.number(
                f.name,
                _DEFAULT_TIMEOUTS_S.get(f.name, 5.0),
                positive=True,
                maximum=DURATION_MAX_S,
            )
            for f in dataclasses.fields(Timeouts)
        }
    )
    to_t.done()
    events = []
    for e in top.tables("events", required=False):
        events.append(
            ScriptedEvent(
                time_s=e.number("time_s", minimum=0.0, maximum=RUN_TIME_MAX_S),
                event=e.choice("event", EVENTS),
            )
        )
        e.done()
    events.sort(key=lambda e: e.time_s)
    world_t = top.table("world", required=False)
    friction = world_t.number("floor_friction", 1.0, minimum=0.05, maximum=3.0)
    world_t.done()
    gains_t = top.table("gains", required=False)
    gains: dict[str, Mapping[str, float | str]] = {}
    for controller in CONTROLLERS:
        gains[controller] = MappingProxyType(_settings(gains_t.table(controller, required=False)))
    gains_t.done()
    short_t = top.table("short", required=False)
    short_scale = short_t.number("time_scale", 0.3, positive=True, maximum=1.0)
    short_t.done()
    top.done()
    return Scenario(
        name=name,
        description=description,
        source=source,
        robot=robot,
        taxonomy=taxonomy,
        object=obj,
        grasp=grasp,
        role=role,
        human=human,
        leader_path=leader_path,
        approach_path=approach,
        lift_height_m=lift,
        durations=durations,
        timeouts=timeouts,
        events=tuple(events),
        pushes=tuple(pushes),
        floor_friction=friction,
        gains=MappingProxyType(gains),
        short_time_scale=short_scale,
    )


# --------------------------------------------------------------------- loading
def _shipped_dir() -> Path:
    return Path(str(resources.files("cocarry.carry") / "scenarios"))


def scenario_names() -> list[str]:
    """Names of the shipped scenarios."""
    return sorted(p.stem for p in _shipped_dir().glob("*.toml"))


def shipped_scenario_path(name: str) -> Path:
    """Path of a shipped scenario file (to copy and edit)."""
    path = _shipped_dir() / f"{name}.toml"
    if name not in scenario_names() or not path.is_file():
        raise ScenarioError(
            name, "", "unknown scenario name (not a shipped name nor a file)", scenario_names()
        )
    return path


def parse_scenario(text: str, source: str = "<string>") -> Scenario:
    """Parse and validate a scenario from TOML text; ``source`` names it in errors."""
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as err:
        raise ScenarioError(source, "", f"not valid TOML: {err}") from None
    except ValueError as err:  # an integer of more digits than Python converts
        raise ScenarioError(source, "", f"not valid TOML: {err}") from None
    except RecursionError:
        raise ScenarioError(source, "", "not valid TOML: nested too deeply") from None
    try:
        return _parse(source, data)
    except RecursionError:
        raise ScenarioError(source, "", "tables nested too deeply") from None


def read_scenario_text(path: Path) -> str:
    """The text of a scenario file: at most :data:`FILE_MAX_BYTES`, strict UTF-8.

    Raises:
        ScenarioError: the file cannot be read, is too large or is not UTF-8 text.
    """
    try:
        with path.open("rb") as stream:
            raw = stream.read(FILE_MAX_BYTES + 1)
    except OSError as err:
        raise ScenarioError(str(path), "", f"cannot read the file: {err.strerror or err}") from None
    if len(raw) > FILE_MAX_BYTES:
        raise ScenarioError(
            str(path), "", "file too large", [f"at most {FILE_MAX_BYTES} bytes of TOML"]
        )
    try:
        return raw.decode("utf-8")
    except UnicodeDecodeError as err:
        raise ScenarioError(
            str(path),
            "",
            f"not UTF-8 text (byte {err.start}: {raw[err.start : err.start + 1]!r})",
            ["a UTF-8 TOML file"],
        ) from None


def _is_file(path: Path) -> bool:
    """``path.is_file()``, False for a name the system refuses (too long, a NUL byte)."""
    try:
        return path.is_file()
    except (OSError, ValueError):
        return False


def _is_dir(path: Path) -> bool:
    """``path.is_dir()``, False for a name the system refuses."""
    try:
        return path.is_dir()
    except (OSError, ValueError):
        return False


def load_scenario(name_or_path: str | Path, *, short: bool = False) -> Scenario:
    """Load a shipped scenario by name, or a user's scenario file by path.

    Args:
        name_or_path: A name from :func:`scenario_names` or a path to a ``.toml`` file.
        short: Return the CI version (:meth:`Scenario.shortened`).
    """
    text = str(name_or_path)
    candidate = Path(name_or_path)
    if not text.strip():
        raise ScenarioError(repr(text), "", "empty scenario name", scenario_names())
    if text in scenario_names() and not _is_file(candidate):
        path = shipped_scenario_path(text)
    elif _is_file(candidate):
        path = candidate
    elif _is_dir(candidate):
        raise ScenarioError(text, "", "a folder, not a scenario file")
    elif candidate.suffix == ".toml" or "/" in text:
        raise ScenarioError(_short_repr(text, 200), "", "no such file")
    else:
        raise ScenarioError(
            _short_repr(text, 200),
            "",
            "unknown scenario name (not a shipped name nor a file)",
            scenario_names(),
        )
    scenario = parse_scenario(read_scenario_text(path), str(path))
    return scenario.shortened() if short else scenario
