"""The registry of robot descriptions shipped with cocarry.

Adding a robot: write a function returning a :class:`RobotDescription` and add
it to ``_REGISTRY``. Frame offsets were read off each URDF at the all-zero
configuration, where every link used here is aligned with the base frame.
"""

from __future__ import annotations

import math
from collections.abc import Callable

from cocarry.errors import UnknownNameError
from cocarry.robot.description import (
    SIDES,
    FootSpec,
    FrameSpec,
    GainRule,
    HandSpec,
    RobotDescription,
    Side,
)

HALF_PI = 0.5 * math.pi
HAND_ALONG_X = (0.0, -HALF_PI, 0.0)
"""The grasp frame's rotation on a hand link whose x axis runs from the wrist to the
fingers (the G1's, Romeo's): the frame's -z then points along the hand, its x along the
link's z, as the grasp-frame convention asks (:mod:`cocarry.robot.description`)."""


def _mirror_y(side: Side, y: float) -> float:
    """A lateral offset given for the left side, mirrored for the right [m]."""
    return y if side == "left" else -y


def talos() -> RobotDescription:
    """PAL Robotics Talos (the default robot), from example-robot-data's reduced model."""
    feet = {
        side: FootSpec(sole=FrameSpec(f"{side}_sole_link"), length_m=0.22, width_m=0.13)
        for side in SIDES
    }
    hands = {
        side: HandSpec(
            grasp=FrameSpec(f"arm_{side}_7_link", xyz_m=(0.0, 0.0, -0.17)),
            ft_sensor=FrameSpec(f"wrist_{side}_ft_link"),
            ft_link=f"wrist_{side}_ft_tool_link",
        )
        for side in SIDES
    }
    surfaces: dict[str, FrameSpec] = {
        # on the front of the chest's collision hull (the visual shell stands 6 cm further out)
        "chest": FrameSpec("torso_2_link", xyz_m=(0.09, 0.0, 0.28), rpy_rad=(0.0, HALF_PI, 0.0)),
    }
    for side in SIDES:
        sign = 1.0 if side == "left" else -1.0
        # on top of the shoulder cap's collision hull (arm_*_1: the link that touches what
        # rests on the shoulder), normal up
        surfaces[f"{side}_shoulder"] = FrameSpec(
            f"arm_{side}_1_link", xyz_m=(0.005, _mirror_y(side, 0.126), 0.106)
        )
        # on the forearm shell, which is the wrist-yaw link's geometry (arm_*_5), so that
        # the frame's contacts and its grasp weld belong to the link that touches
        surfaces[f"{side}_forearm"] = FrameSpec(
            f"arm_{side}_5_link",
            xyz_m=(0.04, _mirror_y(side, -0.05), 0.134),
            rpy_rad=(sign * HALF_PI, 0.0, 0.0),
        )
    return RobotDescription(
        name="talos",
        urdf="talos_data/robots/talos_reduced.urdf",
        srdf="talos_data/srdf/talos.srdf",
        srdf_reference_state="half_sitting",
        reference_posture_rad={},
        feet=feet,
        hands=hands,
        surfaces=surfaces,
        torso=FrameSpec("torso_2_link"),
        gains=(
            GainRule(r"^(leg|torso)_", kp=4000.0, kd=40.0),
            GainRule(r"^(arm|head|gripper)_", kp=500.0, kd=10.0),
        ),
        armature_kg_m2=0.1,
        gripper_joints=("gripper_left_joint", "gripper_right_joint"),
        notes="Armature from the SRDF rotor parameters (1e-5 kg x 100^2).",
    )


def g1() -> RobotDescription:
    """Unitree G1 (29 DoF), from example-robot-data."""
    feet = {
        side: FootSpec(
            sole=FrameSpec(f"{side}_ankle_roll_link", xyz_m=(0.035, 0.0, -0.035)),
            length_m=0.18,
            width_m=0.07,
        )
        for side in SIDES
    }
    hands = {
        side: HandSpec(
            # the hand points along the link's x: the grasp frame's -z (description.py)
            grasp=FrameSpec(f"{side}_rubber_hand", xyz_m=(0.05, 0.0, 0.0), rpy_rad=HAND_ALONG_X),
            ft_sensor=FrameSpec(f"{side}_rubber_hand"),
            ft_link=f"{side}_rubber_hand",
        )
        for side in SIDES
    }
    surfaces: dict[str, FrameSpec] = {
        "chest": FrameSpec("torso_link", xyz_m=(0.10, 0.0, 0.22), rpy_rad=(0.0, HALF_PI, 0.0)),
    }
    posture: dict[str, float] = {}
    for side in SIDES:
        sign = 1.0 if side == "left" else -1.0
        surfaces[f"{side}_shoulder"] = FrameSpec(
            f"{side}_shoulder_roll_link", xyz_m=(0.0, 0.0, 0.05)
        )
        surfaces[f"{side}_forearm"] = FrameSpec(
            f"{side}_elbow_link",
            xyz_m=(0.10, _mirror_y(side, -0.03), 0.0),
            rpy_rad=(sign * HALF_PI, 0.0, 0.0),
        )
        posture.update(
            {
                f"{side}_hip_pitch_joint": -0.312,
                f"{side}_knee_joint": 0.669,
                f"{side}_ankle_pitch_joint": -0.363,
                f"{side}_shoulder_pitch_joint": 0.2,
                f"{side}_shoulder_roll_joint": sign * 0.2,
                f"{side}_elbow_joint": 0.6,
            }
        )
    return RobotDescription(
        name="g1",
        urdf="g1_description/urdf/g1_29dof_rev_1_0.urdf",
        srdf=None,
        srdf_reference_state=None,
        reference_posture_rad=posture,
        feet=feet,
        hands=hands,
        surfaces=surfaces,
        torso=FrameSpec("torso_link"),
        gains=(
            GainRule(r"_(hip|knee|ankle)_|^waist_", kp=400.0, kd=10.0),
            GainRule(r"_(shoulder|elbow|wrist)_", kp=100.0, kd=4.0),
        ),
        armature_kg_m2=0.01,
        # the walking MPC's defaults are Talos's (a 13 cm sole, legs for a 0.88 m CoM):
        # on the G1's 7 cm sole Talos's 3 cm margins would leave the ZMP a 1 cm band, and
        # its steps are scaled to the G1's CoM height (0.67 m: x 0.76)
        controller_settings={
            "wpg": {
                "robot.zmp_margin_x_m": 0.025,
                "robot.zmp_margin_y_m": 0.015,
                "robot.step_length_max_m": 0.19,
                "robot.step_length_min_m": -0.11,
                "robot.step_height_m": 0.05,
                "robot.max_lean_m": 0.19,
            }
        },
        notes="No F/T sensor in the URDF: a virtual one sits at the wrist-to-hand joint.",
    )


def romeo() -> RobotDescription:
    """Aldebaran Romeo (40.5 kg, 31 DoF), from example-robot-data's model without fingers.

    Its meshes are COLLADA files (read through coal, :mod:`cocarry.sim.meshes`); its URDF
    names a side with a letter (``LHipPitch``, ``l_sole``). Frame offsets were read off
    the collision meshes at the all-zero configuration."""
    feet = {
        side: FootSpec(
            # the foot's collision shell spans x -0.089..0.155 m about the ankle
            sole=FrameSpec(f"{side[0]}_sole", xyz_m=(0.033, 0.0, 0.0)),
            length_m=0.22,
            width_m=0.11,
        )
        for side in SIDES
    }
    hands = {
        side: HandSpec(
            # the URDF's own gripper point; the hand points along the link's x
            grasp=FrameSpec(f"{side[0]}_wrist", xyz_m=(0.09, 0.0, -0.02), rpy_rad=HAND_ALONG_X),
            ft_sensor=FrameSpec(f"{side[0]}_wrist"),
            ft_link=f"{side[0]}_wrist",
        )
        for side in SIDES
    }
    surfaces: dict[str, FrameSpec] = {
        # the front of the torso's shell (x up to 0.135 m), at the sternum
        "chest": FrameSpec("torso", xyz_m=(0.135, 0.0, -0.10), rpy_rad=(0.0, HALF_PI, 0.0)),
    }
    for side in SIDES:
        sign = 1.0 if side == "left" else -1.0
        letter = side[0].upper()
        # the first arm joint pitches, so the shoulder's top is taken on the torso's shell
        surfaces[f"{side}_shoulder"] = FrameSpec("torso", xyz_m=(0.0, _mirror_y(side, 0.17), 0.09))
        # the inner face of the forearm shell (ElbowYaw link: x 0..0.163 m, radius 0.045 m)
        surfaces[f"{side}_forearm"] = FrameSpec(
            f"{letter}ElbowYawLink",
            xyz_m=(0.08, _mirror_y(side, -0.045), 0.0),
            rpy_rad=(sign * HALF_PI, 0.0, 0.0),
        )
    return RobotDescription(
        name="romeo",
        urdf="romeo_description/urdf/romeo_small.urdf",
        srdf="romeo_description/srdf/romeo_small.srdf",
        srdf_reference_state="half_sitting",
        reference_posture_rad={},
        feet=feet,
        hands=hands,
        surfaces=surfaces,
        torso=FrameSpec("torso"),
        gains=(
            GainRule(r"(Hip|Knee|Ankle|Toe)|^TrunkYaw$", kp=800.0, kd=16.0),
            GainRule(r"(Shoulder|Elbow|Wrist|Neck|Head)", kp=100.0, kd=4.0),
        ),
        armature_kg_m2=0.01,
        # a G1-sized robot (CoM 0.66 m above the soles, 11 cm soles): the G1's walking
        # settings, its margins widened to the wider sole
        controller_settings={
            "wpg": {
                "robot.zmp_margin_x_m": 0.03,
                "robot.zmp_margin_y_m": 0.02,
                "robot.step_length_max_m": 0.19,
                "robot.step_length_min_m": -0.11,
                "robot.step_height_m": 0.05,
                "robot.max_lean_m": 0.19,
            }
        },
        notes="No F/T sensor in the URDF: a virtual one sits at the wrist pitch joint.",
    )


_REGISTRY: dict[str, Callable[[], RobotDescription]] = {"talos": talos, "g1": g1, "romeo": romeo}
DEFAULT_ROBOT = "talos"


def robot_names() -> list[str]:
    """Names of every registered robot."""
    return sorted(_REGISTRY)


def get_description(name: str) -> RobotDescription:
    """The description of a registered robot; an unknown name lists the valid ones."""
    try:
        factory = _REGISTRY[name]
    except KeyError:
        raise UnknownNameError("robot", name, _REGISTRY) from None
    return factory()
