"""Robot descriptions (data) and the controllers' Pinocchio model. Knows no simulator."""

from cocarry.robot.description import SIDES, FootSpec, FrameSpec, HandSpec, RobotDescription, Side
from cocarry.robot.model import RobotModel, load_robot
from cocarry.robot.robots import DEFAULT_ROBOT, get_description, robot_names

__all__ = [
    "DEFAULT_ROBOT",
    "SIDES",
    "FootSpec",
    "FrameSpec",
    "HandSpec",
    "RobotDescription",
    "RobotModel",
    "Side",
    "get_description",
    "load_robot",
    "robot_names",
]
