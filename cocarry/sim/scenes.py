"""Ready-made initial situations: the robot holding an object in front of it.

A scene gives a robot configuration and an object pose such that the robot's
grasp frames sit on the object's handles; the holds are then established by
:meth:`cocarry.sim.world.World.grasp`. Postures come from inverse kinematics
on the Pinocchio model (arm joints only, feet and base at the reference).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from cocarry.errors import CocarryError
from cocarry.robot.ik import solve_ik
from cocarry.robot.model import RobotModel
from cocarry.sim.objects import ObjectSpec


@dataclass(frozen=True)
class HoldingScene:
    """A robot posture with its grasp frames on an object's handles.

    Attributes:
        q: Robot configuration (Pinocchio convention).
        T_world_object: Object pose.
        grasps: Robot grasp frames that hold the object.
    """

    q: np.ndarray
    T_world_object: pin.SE3
    grasps: tuple[str, ...]


def hold_position_m(robot: RobotModel) -> tuple[float, float, float]:
    """Where ``robot`` holds an object in both hands (its description's
    ``hold_object_position_m``) [m]; a description without one is refused."""
    position = robot.description.hold_object_position_m
    if position is None:
        raise CocarryError(
            f"robot {robot.description.name!r} gives no hold_object_position_m in its "
            "description: where an object held in both hands sits in front of it"
        )
    return position


def two_hand_hold(
    robot: RobotModel,
    obj: ObjectSpec,
    p_world_object_m: tuple[float, float, float] = (0.55, 0.0, 0.95),
    clearance_m: float = 0.0,
) -> HoldingScene:
    """The object level in front of the robot, its ``robot_left`` / ``robot_right``
    handles in the left / right grasp frames (positions only).

    With ``clearance_m`` > 0 each grasp frame stays that far above its handle (a
    pregrasp posture: the hands then come down onto the handles).
    """
    T_world_object = pin.SE3(np.eye(3), np.array(p_world_object_m))
    targets = {}
    for side in ("left", "right"):
        p_handle = T_world_object.act(obj.handle(f"robot_{side}"))
        targets[f"{side}_grasp"] = pin.SE3(np.eye(3), p_handle + np.array([0.0, 0.0, clearance_m]))
    arm_joints = [j for side in ("left", "right") for j in arm_chain(robot, f"{side}_grasp")]
    result = solve_ik(
        robot, robot.q_reference, targets, arm_joints, orientation={k: False for k in targets}
    )
    if not result.converged(position_tol_m=2e-3):
        raise CocarryError(
            f"{robot.description.name} cannot reach the {obj.name}'s handles "
            f"at {p_world_object_m} m: "
            f"residuals {result.position_error_m} m, joints at limits {result.at_limit}"
        )
    return HoldingScene(q=result.q, T_world_object=T_world_object, grasps=tuple(targets))


def _ancestors(robot: RobotModel, frame: str) -> list[int]:
    """Joint ids from a frame's joint up to (excluding) the free flyer."""
    model = robot.model
    j = model.frames[robot.frame_id(frame)].parentJoint
    chain = []
    while j > 1:
        chain.append(int(j))
        j = model.parents[j]
    return chain


def arm_chain(robot: RobotModel, grasp_frame: str) -> list[str]:
    """Joints that move a hand grasp frame but not the other hand (its arm)."""
    sides = ("left", "right")
    own = _ancestors(robot, grasp_frame)
    other = {
        j
        for side in sides
        if f"{side}_grasp" != grasp_frame
        for j in _ancestors(robot, f"{side}_grasp")
    }
    return [robot.model.names[j] for j in reversed(own) if j not in other]
