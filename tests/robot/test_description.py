"""Robot descriptions and the Pinocchio model built from them."""

import numpy as np
import pinocchio as pin
import pytest

from cocarry.errors import UnknownNameError
from cocarry.robot import SIDES, get_description, load_robot, robot_names


@pytest.mark.parametrize("name", robot_names())
def test_reference_posture_puts_soles_on_the_ground(name: str) -> None:
    robot = load_robot(name)
    for side in SIDES:
        pose = robot.frame_pose(robot.q_reference, f"{side}_sole")
        assert abs(pose.translation[2]) < 1e-9
        # soles are flat: their z axis is the world's
        assert pose.rotation[2, 2] > np.cos(np.radians(1.0))
    com = robot.com(robot.q_reference)
    left = robot.frame_pose(robot.q_reference, "left_sole").translation
    right = robot.frame_pose(robot.q_reference, "right_sole").translation
    # the CoM projects between the feet, within 5 cm of their midpoint
    assert np.linalg.norm(com[:2] - 0.5 * (left + right)[:2]) < 0.05
    assert com[2] > 0.4


@pytest.mark.parametrize("name", robot_names())
def test_base_frame_is_the_floating_base_pose(name: str) -> None:
    robot = load_robot(name)
    q = robot.q_reference.copy()
    q[:3] = (0.3, -0.2, 0.9)
    q[3:7] = pin.Quaternion(pin.rpy.rpyToMatrix(0.1, -0.2, 0.7)).coeffs()
    T = robot.frame_pose(q, "base")
    assert np.allclose(T.translation, q[:3])
    assert np.allclose(T.rotation, pin.Quaternion(q[3:7]).toRotationMatrix())


def test_talos_mass_matches_the_urdf() -> None:
    assert load_robot("talos").mass_kg == pytest.approx(90.272192, abs=1e-6)


def test_unknown_robot_names_the_valid_ones() -> None:
    with pytest.raises(UnknownNameError) as err:
        get_description("hrp4")
    assert "hrp4" in str(err.value) and "talos" in str(err.value) and "g1" in str(err.value)


def test_missing_frame_names_the_valid_ones() -> None:
    robot = load_robot("talos")
    with pytest.raises(UnknownNameError) as err:
        robot.frame_id("left_elbow_pad")
    assert "left_elbow_pad" in str(err.value) and "left_grasp" in str(err.value)


def test_description_with_a_missing_link_names_it() -> None:
    import dataclasses

    from cocarry.robot import FrameSpec, RobotModel

    broken = dataclasses.replace(get_description("talos"), torso=FrameSpec("torso_3_link"))
    with pytest.raises(UnknownNameError) as err:
        RobotModel(broken)
    assert "torso_3_link" in str(err.value) and "torso_2_link" in str(err.value)


def test_gains_for_an_unmatched_joint_is_an_error() -> None:
    from cocarry.errors import InvalidValueError

    with pytest.raises(InvalidValueError, match="wheel_joint"):
        get_description("talos").gains_for("wheel_joint")


@pytest.mark.parametrize("name", robot_names())
def test_a_grasp_frame_points_its_minus_z_along_the_hand(name: str) -> None:
    # the convention that lets one scenario's grasp orientations mean the same hold on
    # every robot: -z runs from the wrist joint that moves the hand to the grasp point
    robot = load_robot(name)
    model = robot.model
    data = model.createData()
    pin.framesForwardKinematics(model, data, robot.q_reference)
    for side in SIDES:
        frame = robot.frame_id(f"{side}_grasp")
        grasp = data.oMf[frame]
        wrist = data.oMi[model.frames[frame].parentJoint].translation
        along = (grasp.translation - wrist) / np.linalg.norm(grasp.translation - wrist)
        angle_deg = np.degrees(np.arccos(np.clip(-grasp.rotation[:, 2] @ along, -1.0, 1.0)))
        assert angle_deg < 15.0, f"{name} {side}: -z is {angle_deg:.1f} deg off the hand"
