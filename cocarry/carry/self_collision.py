"""Self-collision test of a configuration, on the robot's collision meshes (Pinocchio + coal).

Used by the grasp feasibility check: a posture whose arms pass through the
torso is not a posture. Pairs are all pairs of collision geometries minus the
SRDF's ``disable_collisions`` pairs (adjacent or never-colliding links), minus
the pairs on the same or on adjacent joints (for robots without an SRDF), and
minus the pairs already in contact at the reference posture (their hulls overlap
by construction). Collisions with the carried object are not tested.
"""

from __future__ import annotations

import functools
import re
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from cocarry.robot import RobotModel, assets, load_robot


@dataclass(frozen=True)
class CollisionPair:
    """Two robot links whose collision geometries intersect.

    Attributes:
        first: Link name (URDF) of the first geometry.
        second: Link name (URDF) of the second geometry.
    """

    first: str
    second: str

    def __str__(self) -> str:
        return f"{self.first} / {self.second}"


def _link(name: str) -> str:
    return re.sub(r"_\d+$", "", name)


class SelfCollisionChecker:
    """Collision geometry of one robot, built once.

    Attributes:
        robot: The robot model whose kinematics place the geometries.
        pair_count: Number of geometry pairs tested [-].
    """

    def __init__(self, robot: RobotModel) -> None:
        self.robot = robot
        desc = robot.description
        self._geom = robot.collision_geometry()
        self._geom.addAllCollisionPairs()
        if desc.srdf is not None:
            pin.removeCollisionPairs(robot.model, self._geom, str(assets.robot_file(desc.srdf)))
        # pairs are copied out as index tuples first: the bound collisionPairs elements
        # are references into a vector that removal shifts
        parents = robot.model.parents
        objects = self._geom.geometryObjects
        adjacent = []
        for pair in self._geom.collisionPairs:
            j1, j2 = objects[pair.first].parentJoint, objects[pair.second].parentJoint
            if j1 == j2 or parents[j1] == j2 or parents[j2] == j1:
                adjacent.append((pair.first, pair.second))
        self._remove(adjacent)
        self._data = robot.model.createData()
        self._geom_data = pin.GeometryData(self._geom)
        in_contact = [
            (self._geom.collisionPairs[k].first, self._geom.collisionPairs[k].second)
            for k in self._colliding_indices(robot.q_reference)
        ]
        self._remove(in_contact)
        self._geom_data = pin.GeometryData(self._geom)
        self.pair_count = len(self._geom.collisionPairs)

    def _remove(self, pairs: list[tuple[int, int]]) -> None:
        for first, second in pairs:
            self._geom.removeCollisionPair(pin.CollisionPair(first, second))

    def _colliding_indices(self, q: np.ndarray) -> list[int]:
        pin.computeCollisions(self.robot.model, self._data, self._geom, self._geom_data, q, False)
        return [
            k
            for k in range(len(self._geom.collisionPairs))
            if self._geom_data.collisionResults[k].isCollision()
        ]

    def colliding_pairs(self, q: np.ndarray) -> tuple[CollisionPair, ...]:
        """Distinct link pairs in collision at configuration ``q`` (empty when none)."""
        pairs: list[CollisionPair] = []
        for k in self._colliding_indices(q):
            cp = self._geom.collisionPairs[k]
            pair = CollisionPair(
                _link(self._geom.geometryObjects[cp.first].name),
                _link(self._geom.geometryObjects[cp.second].name),
            )
            if pair not in pairs:
                pairs.append(pair)
        return tuple(pairs)


@functools.cache
def self_collision_checker(robot_name: str) -> SelfCollisionChecker:
    """The checker of a registered robot (built once per process, about 0.15 s for Talos)."""
    return SelfCollisionChecker(load_robot(robot_name))
