"""Per-tick API: validation, state composition, output stage."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from cocarry.errors import InvalidValueError, UnknownNameError
from cocarry.robot import RobotModel
from cocarry.wbc import PoseReference, WbcParams, WbcTargets, WholeBodyController
from cocarry.wbc.states import StateProblem, double_support, grasp, hold_walk, single_support


def test_states_declare_their_parts() -> None:
    ss = single_support("right")
    assert ss.contacts == ("right_foot",)
    assert [f.frame for f in ss.frames] == ["left_sole"]
    hw = hold_walk(("left_forearm", "chest", "right_forearm"), "left")
    assert hw.hold_pairs() == [("left_forearm", "chest"), ("chest", "right_forearm")]
    assert hw.object_task and hw.com == "tracking"
    g = grasp(("left_grasp",), "release")
    assert g.com == "set_point" and g.frames[0].mode == "set_point"
    assert grasp(("chest",), axes="position").frames[0].axes == "position"


def test_grasp_set_point_is_reached(talos: RobotModel) -> None:
    """Pregrasp (43): a grasp frame servoed 5 cm forward gets there, feet still."""
    ctrl = WholeBodyController(talos)
    T0 = talos.frame_pose(talos.q_reference, "right_grasp")
    target = pin.SE3(T0.rotation, T0.translation + np.array([0.05, 0.0, 0.0]))
    problem = grasp(("right_grasp",), "pregrasp", axes="position")
    for _ in range(300):
        res = ctrl.step(problem, WbcTargets(frames={"right_grasp": PoseReference(target)}))
        assert not res.fallback
    T = talos.frame_pose(res.q_command, "right_grasp")
    assert np.linalg.norm(T.translation - target.translation) < 2e-3


def test_bad_names_list_the_valid_ones(talos: RobotModel) -> None:
    with pytest.raises(UnknownNameError, match="left"):
        single_support("middle")  # type: ignore[arg-type]
    with pytest.raises(UnknownNameError, match="squeeze"):
        grasp(("left_grasp",), "grab")
    with pytest.raises(InvalidValueError):
        hold_walk(("left_grasp",), "double")
    with pytest.raises(InvalidValueError):
        WbcParams(dt_s=-1.0)
    ctrl = WholeBodyController(talos)
    with pytest.raises(UnknownNameError, match="left_foot"):
        ctrl.build(StateProblem("x", "set_point", ("nose",)), WbcTargets())


def test_position_set_points_carry_the_sag_feed_forward(talos: RobotModel) -> None:
    ctrl = WholeBodyController(talos)
    res = ctrl.step(double_support())
    kp = np.array([talos.description.gains_for(j).kp for j in talos.joint_names])
    kd = np.array([talos.description.gains_for(j).kd for j in talos.joint_names])
    expected = res.q_command[7:] + (res.tau + kd * res.v_command[6:]) / kp
    assert np.allclose(res.joint_setpoints, expected)
    # Knees bent under the weight: the set-point leads the commanded angle.
    knee = talos.idx_v("leg_left_4_joint") - 6
    assert abs(res.joint_setpoints[knee] - res.q_command[7 + knee]) > 1e-3
    plain = WholeBodyController(talos, WbcParams(sag_feedforward=False)).step(double_support())
    assert np.allclose(plain.joint_setpoints, plain.q_command[7:])


def test_integration_follows_eq_34(talos: RobotModel) -> None:
    ctrl = WholeBodyController(talos)
    q0, v0 = ctrl.q_cmd.copy(), ctrl.v_cmd.copy()
    res = ctrl.step(double_support())
    dt = ctrl.params.dt_s
    assert np.allclose(res.v_command, v0 + res.qdd * dt)
    assert np.allclose(res.q_command[7:], q0[7:] + v0[6:] * dt + 0.5 * res.qdd[6:] * dt**2)
