"""A robot is data: where its model files are, and which frames cocarry needs.

Controllers and the simulator never use a robot's own link names directly: they
use cocarry's *operational frame names* (``left_sole``, ``right_grasp``,
``chest``...), and a :class:`RobotDescription` says where each of them sits on
the robot's URDF links. Porting cocarry to a new humanoid means writing one
description, a TOML file in ``cocarry/robot/descriptions/`` (:mod:`cocarry.robot.files`),
nothing else.

Conventions used everywhere in cocarry:

* Sides are the strings ``"left"`` and ``"right"`` (:data:`SIDES`); code is
  written once with a ``side`` argument, never duplicated per side.
* A sole frame has its origin at the centre of the sole, on the ground plane
  when the foot is flat, z up, x forward.
* A hand grasp frame has its origin at the centre of the hand's hold, its -z axis
  along the hand (from the wrist to the fingers) and, for a hand held forward with the
  palm facing in, its y axis to the left and its x axis up (a hanging hand: x forward).
  Scenarios give grasp orientations in this frame, so one file's poses mean the same
  hold on every robot (Talos's wrist frame is already so; the G1's and Romeo's hand
  links run along their x axis and take a -90 deg pitch). A body-surface frame (chest,
  shoulder, forearm) has its
  origin on the skin and its z axis along the outward surface normal.
"""

from __future__ import annotations

import re
from collections.abc import Mapping
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Literal

from cocarry.errors import InvalidValueError

Side = Literal["left", "right"]
SIDES: tuple[Side, Side] = ("left", "right")


def other_side(side: Side) -> Side:
    """The opposite side: ``"left"`` <-> ``"right"``."""
    return "right" if side == "left" else "left"


@dataclass(frozen=True)
class FrameSpec:
    """An operational frame rigidly attached to a URDF link.

    Attributes:
        parent: Name of the URDF link (or fixed frame) the frame is attached to.
        xyz_m: Position of the frame origin in the parent frame [m].
        rpy_rad: Roll, pitch, yaw of the frame relative to the parent [rad]
            (URDF convention: R = Rz(yaw) Ry(pitch) Rx(roll)).
    """

    parent: str
    xyz_m: tuple[float, float, float] = (0.0, 0.0, 0.0)
    rpy_rad: tuple[float, float, float] = (0.0, 0.0, 0.0)


@dataclass(frozen=True)
class FootSpec:
    """One foot: its sole frame and the rectangle of the sole.

    Attributes:
        sole: The sole frame (origin at the sole centre, on the ground, z up).
        length_m: Sole length along the sole x axis [m].
        width_m: Sole width along the sole y axis [m].
        contact_thickness_m: Thickness of the collision box that stands for the
            foot in the simulator [m] (the box's bottom face is the sole).
        contact_time_constant_s: Time constant of the foot-floor contact's soft
            constraint in the simulator (MuJoCo's ``solref``, damping ratio 1) [s], or
            None for MuJoCo's default (0.02 s). A light robot on narrow soles rolls on a
            soft contact: the G1's foot roll stiffness at 0.02 s is 2.2 times its
            ``m g h``, Talos's 7 times (README, "Every scenario on every robot").
    """

    sole: FrameSpec
    length_m: float
    width_m: float
    contact_thickness_m: float = 0.02
    contact_time_constant_s: float | None = None


@dataclass(frozen=True)
class HandSpec:
    """One hand: its grasp frame and its wrist force/torque sensor.

    Attributes:
        grasp: Grasp frame at the centre of the hand's contact with an object.
        ft_sensor: Frame of the six-axis F/T sensor (measurement frame).
        ft_link: URDF link just beyond the sensor; the sensor measures the
            wrench that the arm applies to the subtree rooted at this link
            (the hand and whatever the hand holds).
    """

    grasp: FrameSpec
    ft_sensor: FrameSpec
    ft_link: str


@dataclass(frozen=True)
class GainRule:
    """Position-servo gains for the joints whose names match a regex.

    Attributes:
        pattern: Python regular expression matched with ``re.search`` on joint names.
        kp: Stiffness [N m/rad].
        kd: Damping [N m s/rad].
    """

    pattern: str
    kp: float
    kd: float


def _frozen(mapping: Mapping) -> Mapping:
    return MappingProxyType(dict(mapping))


@dataclass(frozen=True)
class RobotDescription:
    """Everything cocarry needs to know about one humanoid.

    Attributes:
        name: Registry name (``talos``, ``g1``).
        urdf: URDF path relative to example-robot-data's ``robots`` folder.
        srdf: SRDF path relative to the same folder, or None. Its
            ``disable_collisions`` pairs become self-collision exclusions.
        srdf_reference_state: Name of the SRDF ``group_state`` that holds the
            reference (standing) posture, or None.
        reference_posture_rad: Joint name -> angle [rad]; overrides the SRDF
            state; joints named nowhere are at 0.
        feet: Side -> foot.
        hands: Side -> hand.
        surfaces: Name -> body-surface frame usable for body grasps
            (``chest``, ``left_shoulder``, ``left_forearm``...).
        torso: Frame whose orientation the whole-body controller keeps upright.
        gains: Position-servo gains; the first matching rule wins.
        armature_kg_m2: Rotor inertia reflected at each joint [kg m^2].
        gripper_joints: Joints that open and close a hand (not used for
            balance); may be empty.
        controller_settings: The robot's own walking and whole-body parameters:
            controller (``"wpg"``, ``"wbc"``) -> dotted parameter name -> value, the
            names of a scenario's ``[gains.wpg]`` / ``[gains.wbc]`` tables
            (:mod:`cocarry.run.settings`), e.g. ``{"wpg": {"robot.zmp_margin_y_m": 0.015}}``.
            A run applies them first, then the scenario's; empty: the controllers'
            defaults, which are Talos's.
        hold_object_position_m: Where an object held level in both hands sits in front
            of the robot standing at the world origin (``cocarry demo hold``, ``cocarry
            bench sim``) [m], or None (those commands then refuse the robot).
    """

    name: str
    urdf: str
    srdf: str | None
    srdf_reference_state: str | None
    reference_posture_rad: Mapping[str, float]
    feet: Mapping[Side, FootSpec]
    hands: Mapping[Side, HandSpec]
    surfaces: Mapping[str, FrameSpec]
    torso: FrameSpec
    gains: tuple[GainRule, ...]
    armature_kg_m2: float
    gripper_joints: tuple[str, ...] = ()
    controller_settings: Mapping[str, Mapping[str, float | str]] = field(default_factory=dict)
    hold_object_position_m: tuple[float, float, float] | None = None
    notes: str = field(default="", compare=False)

    def __post_init__(self) -> None:
        for key in ("reference_posture_rad", "feet", "hands", "surfaces"):
            object.__setattr__(self, key, _frozen(getattr(self, key)))
        object.__setattr__(
            self,
            "controller_settings",
            _frozen({c: _frozen(v) for c, v in self.controller_settings.items()}),
        )
        for key, part in (("feet", self.feet), ("hands", self.hands)):
            if set(part) != set(SIDES):
                raise InvalidValueError(
                    f"{self.name}.{key}", sorted(part), "keys 'left' and 'right'"
                )
        for side, foot in self.feet.items():
            for dim in ("length_m", "width_m", "contact_thickness_m"):
                if not getattr(foot, dim) > 0:
                    raise InvalidValueError(
                        f"{self.name}.feet.{side}.{dim}", getattr(foot, dim), "> 0"
                    )
            tc = foot.contact_time_constant_s
            if tc is not None and not 0.002 <= tc <= 0.1:
                raise InvalidValueError(
                    f"{self.name}.feet.{side}.contact_time_constant_s",
                    tc,
                    "0.002-0.1 s (at least twice the 1 ms physics step)",
                )
        if self.armature_kg_m2 < 0:
            raise InvalidValueError(f"{self.name}.armature_kg_m2", self.armature_kg_m2, ">= 0")

    def gains_for(self, joint: str) -> GainRule:
        """The servo gains of one joint (first matching :class:`GainRule`)."""
        for rule in self.gains:
            if re.search(rule.pattern, joint):
                return rule
        raise InvalidValueError(
            f"{self.name}.gains",
            joint,
            f"a joint matched by one of {[r.pattern for r in self.gains]}",
        )

    def operational_frames(self) -> dict[str, FrameSpec]:
        """Every cocarry frame name -> its spec: soles, grasps, F/T sensors, surfaces, torso."""
        frames: dict[str, FrameSpec] = {"torso": self.torso}
        for side in SIDES:
            frames[f"{side}_sole"] = self.feet[side].sole
            frames[f"{side}_grasp"] = self.hands[side].grasp
            frames[f"{side}_wrist_ft"] = self.hands[side].ft_sensor
        frames.update(self.surfaces)
        return frames
