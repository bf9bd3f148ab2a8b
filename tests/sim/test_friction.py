"""The feet's friction holds a torque well inside its limit: no creep (WorldConfig.friction_*)."""

import numpy as np
import pinocchio as pin
import pytest

from cocarry.control.posture import PostureHoldController
from cocarry.errors import InvalidValueError, UnknownNameError
from cocarry.robot import SIDES, load_robot
from cocarry.sim.world import World, WorldConfig

YAW_TORQUE_NM = 30.0
"""On the pelvis, standing: about what a single stance foot takes when the partner pushes
a stretcher's far end sideways by 20 N, well inside the friction limit of the soles (mu 1,
0.2 x 0.11 m, under Talos's 90 kg: of the order of 50 N m a foot)."""


def _sole_yaw_change_deg(config: WorldConfig, seconds: float = 3.0) -> float:
    robot = load_robot(config.robot)
    world = World(config)
    controller = PostureHoldController(robot, robot.q_reference)
    base = world.model.body(world.elements.base_body).id

    def yaws() -> np.ndarray:
        q = world.read().q
        return np.array(
            [pin.rpy.matrixToRpy(robot.frame_pose(q, f"{s}_sole").rotation)[2] for s in SIDES]
        )

    for _ in range(round(0.5 / config.control_period_s)):  # settle
        world.send(controller.command())
        world.step()
    before = yaws()
    world.data.xfrc_applied[base, 5] = YAW_TORQUE_NM
    for _ in range(round(seconds / config.control_period_s)):
        world.send(controller.command())
        world.step()
    assert world.robot_floor_contacts() == []
    return float(np.degrees(np.max(np.abs(yaws() - before))))


def test_the_soles_hold_a_yaw_torque_without_creeping() -> None:
    assert WorldConfig().friction_cone == "elliptic"
    assert _sole_yaw_change_deg(WorldConfig(robot="talos")) < 1.0  # 0.47 deg measured


def test_mujocos_default_soft_friction_creeps_under_the_same_torque() -> None:
    # the setting the simulation used before: the soles turn on the floor
    config = WorldConfig(robot="talos", friction_cone="pyramidal", friction_impratio=1.0)
    assert _sole_yaw_change_deg(config) > 3.0  # 7.7 deg measured


def test_bad_friction_settings_are_refused() -> None:
    with pytest.raises(UnknownNameError, match="valid friction cones: elliptic, pyramidal"):
        WorldConfig(friction_cone="round")
    with pytest.raises(InvalidValueError, match=r"friction_impratio = 0\.5"):
        WorldConfig(friction_impratio=0.5)
