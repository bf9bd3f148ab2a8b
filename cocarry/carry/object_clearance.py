"""Clearance between the robot's links and the object it grasps (posture IK, feasibility).

A grasp posture may put the grasp frames on their targets while another link
passes through the object: on Talos, a front-wrap stance whose forearms reach the
box's sides pushes the upper arms 7 cm into its near corners, and in simulation
the box is then shoved away before the chest touches it. The grasp plan must not
contain such a stance.

:class:`ObjectClearance` measures signed distances (coal, GJK / EPA; negative
inside) between the convex hulls of the robot's collision meshes (MuJoCo collides
the same hulls) and the object's parts (boxes, cylinders) at a given object pose,
and turns each nearby pair into a linear row for the posture IK's step ``dq``::

    d + (-n)^T J_p dq >= margin          (the link's nearest point p moves away)

with ``n`` the unit normal from the link toward the object and ``J_p`` the
Jacobian of ``p`` as a point of the link's joint (LOCAL_WORLD_ALIGNED). The links
that are meant to touch the object are exempt: the link of each grasp frame, and
for a hand frame the whole hand beyond it (fingers, wrist sensor).
"""

from __future__ import annotations

import functools
from collections.abc import Iterable
from dataclasses import dataclass

import coal
import numpy as np
import pinocchio as pin

from cocarry.robot import RobotModel, load_robot
from cocarry.sim.objects import ObjectSpec


@dataclass(frozen=True)
class _Hull:
    """A robot collision geometry as coal needs it: its joint, placement and convex shape."""

    link: str
    joint: int
    T_joint_geom: pin.SE3
    shape: coal.CollisionGeometry


@dataclass(frozen=True)
class LinkClearance:
    """The smallest signed distance between one link and the object.

    Attributes:
        link: Link name (URDF).
        distance_m: Signed distance [m] (negative: the link is inside the object).
    """

    link: str
    distance_m: float


@functools.cache
def _robot_hulls(robot_name: str) -> tuple[_Hull, ...]:
    """Convex hulls of a registered robot's collision geometries (built once per process)."""
    return _hulls(load_robot(robot_name))


def _hulls(robot: RobotModel) -> tuple[_Hull, ...]:
    geom = robot.collision_geometry()
    hulls = []
    for obj in geom.geometryObjects:
        shape = obj.geometry
        if isinstance(shape, coal.BVHModelBase):
            shape.buildConvexRepresentation(False)
            shape = shape.convex
        link = robot.model.frames[obj.parentFrame].name
        hulls.append(_Hull(link, int(obj.parentJoint), obj.placement.copy(), shape))
    return tuple(hulls)


def _object_shapes(obj: ObjectSpec) -> tuple[tuple[pin.SE3, coal.CollisionGeometry], ...]:
    """The object's parts as coal shapes with their poses in the object frame."""
    shapes = []
    for part in obj.parts:
        shape: coal.CollisionGeometry = (
            coal.Box(*part.size_m)
            if part.shape == "box"
            else coal.Cylinder(part.size_m[0], part.size_m[2])
        )
        T_object_part = pin.SE3(part.R_object_part, np.asarray(part.xyz_m, dtype=float))
        shapes.append((T_object_part, shape))
    return tuple(shapes)


def exempt_joints(robot: RobotModel, frames: Iterable[str], hand_frames: Iterable[str]) -> set[int]:
    """Joints whose links may touch the object: each grasp frame's, and a hand frame's subtree."""
    model = robot.model
    hands = set(hand_frames)
    joints: set[int] = set()
    for frame in frames:
        joint = model.frames[robot.frame_id(frame)].parentJoint
        joints.add(joint)
        if frame in hands:
            joints.update(model.subtrees[joint])
    return joints


class ObjectClearance:
    """Signed distances and IK rows between a robot's links and an object at one pose.

    Args:
        robot: The robot (registered by name; its hulls are built once per process).
        obj: The object; its parts are the obstacles.
        T_world_object: Object pose in the world [m, -].
        exempt: Joints whose links may touch the object (:func:`exempt_joints`).
        margin_m: Distance the other links keep from the object [m].
        activation_m: Pairs farther than this get no row [m].
    """

    def __init__(
        self,
        robot: RobotModel,
        obj: ObjectSpec,
        T_world_object: pin.SE3,
        exempt: set[int],
        margin_m: float = 0.0,
        activation_m: float = 0.05,
    ) -> None:
        self.margin_m = float(margin_m)
        self.activation_m = float(activation_m)
        self._hulls = tuple(
            h for h in _robot_hulls(robot.description.name) if h.joint not in exempt
        )
        self._obstacles = tuple((T_world_object * T, shape) for T, shape in _object_shapes(obj))

    def _pairs(self, data: pin.Data):
        """``(hull, distance, robot point, normal)`` per hull and object part (placed)."""
        request = coal.DistanceRequest()
        for hull in self._hulls:
            T = data.oMi[hull.joint] * hull.T_joint_geom
            T_hull = coal.Transform3s(T.rotation, T.translation)
            for T_part, shape in self._obstacles:
                result = coal.DistanceResult()
                distance = coal.distance(
                    hull.shape,
                    T_hull,
                    shape,
                    coal.Transform3s(T_part.rotation, T_part.translation),
                    request,
                    result,
                )
                yield (
                    hull,
                    float(distance),
                    np.array(result.getNearestPoint1()),
                    np.array(result.normal),
                )

    def rows(self, model: pin.Model, data: pin.Data) -> tuple[np.ndarray, np.ndarray]:
        """``(A, lower)`` with ``A dq >= lower`` for every pair closer than the activation.

        ``data`` must hold the joint placements and Jacobians of the current ``q``
        (``pin.computeJointJacobians``). A violated row asks for at most 2 cm of
        recovery per IK step, so the step stays feasible.
        """
        A, lower = [], []
        for hull, distance, p, normal in self._pairs(data):
            if distance > self.activation_m:
                continue
            J = pin.getJointJacobian(
                model, data, hull.joint, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
            )
            r = p - data.oMi[hull.joint].translation
            J_point = J[:3] - pin.skew(r) @ J[3:]
            A.append(-normal @ J_point)
            lower.append(min(self.margin_m - distance, 0.02))
        if not A:
            return np.zeros((0, model.nv)), np.zeros(0)
        return np.array(A), np.array(lower)

    def clearances(self, model: pin.Model, q: np.ndarray) -> tuple[LinkClearance, ...]:
        """Each non-exempt link's smallest signed distance to the object, nearest first."""
        data = model.createData()
        pin.forwardKinematics(model, data, q)
        nearest: dict[str, float] = {}
        for hull, distance, _, _ in self._pairs(data):
            nearest[hull.link] = min(distance, nearest.get(hull.link, np.inf))
        return tuple(
            LinkClearance(link, d) for link, d in sorted(nearest.items(), key=lambda kv: kv[1])
        )
