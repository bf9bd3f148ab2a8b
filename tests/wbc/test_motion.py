"""Closed-form behaviours on the controller's own integrated state (eq. 34)."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from cocarry.robot import RobotModel
from cocarry.robot.model import base_tilt_deg
from cocarry.wbc import PointReference, PoseReference, WbcParams, WbcTargets, WholeBodyController
from cocarry.wbc.states import double_support, grasp, hold_lift_place
from cocarry.wbc.tasks import TaskGains

STEP_Y = 0.03  # [m]


def test_com_set_point_converges_critically_damped_with_feet_still(talos: RobotModel) -> None:
    ctrl = WholeBodyController(talos)
    p0 = talos.com(talos.q_reference)
    target = p0 + np.array([0.0, STEP_Y, 0.0])
    feet0 = {
        s: ctrl.kin.robot.frame_pose(talos.q_reference, f"{s}_sole") for s in ("left", "right")
    }
    ys, foot_acc = [], 0.0
    for _ in range(400):  # 2 s
        res = ctrl.step(double_support(), WbcTargets(com=PointReference(target)))
        assert not res.fallback
        ys.append(ctrl.kin.com().p_world_com[1] - p0[1])
        for s in ("left", "right"):
            f = ctrl.kin.frame(f"{s}_sole")
            # eq. 31-32 with the contact damping: J qdd + Jd qd = -gain * v
            residual = f.J @ res.qdd + f.drift + ctrl.params.contact_damping_1_s * f.velocity
            foot_acc = max(foot_acc, float(np.max(np.abs(residual))))
    ys = np.array(ys)
    overshoot = (ys.max() - STEP_Y) / STEP_Y
    assert overshoot < 0.10
    assert abs(ys[-1] - STEP_Y) < 1e-3
    # Critically damped: after one time constant most of the step is done, and it is monotone.
    assert np.all(np.diff(ys[5:]) > -1e-6)
    assert foot_acc < 1e-7
    # The contact's damping pins the feet up to the integration error of eq. 34.
    for s in ("left", "right"):
        T = talos.frame_pose(ctrl.q_cmd, f"{s}_sole")
        assert np.linalg.norm(T.translation - feet0[s].translation) < 2e-4


@pytest.mark.parametrize("damping", [0.0, 10.0])
def test_contact_damping_stops_a_creeping_foot(talos: RobotModel, damping: float) -> None:
    """A contact made while the integrated model moves keeps that velocity under the
    paper's zero-acceleration contact (31, 32); the damping brings it to rest."""
    ctrl = WholeBodyController(talos, WbcParams(contact_damping_1_s=damping))
    v0 = np.zeros(talos.model.nv)
    v0[2] = -0.01  # the whole model sinking at 1 cm/s, feet included [m/s]
    ctrl.reset(talos.q_reference, v0)
    z0 = talos.frame_pose(talos.q_reference, "left_sole").translation[2]
    target = talos.com(talos.q_reference)
    for _ in range(200):  # 1 s
        assert not ctrl.step(double_support(), WbcTargets(com=PointReference(target))).fallback
    sunk_m = z0 - talos.frame_pose(ctrl.q_cmd, "left_sole").translation[2]
    if damping == 0.0:
        assert sunk_m == pytest.approx(0.01, rel=0.05)  # 1 s at 1 cm/s, never stopped
    else:
        assert 0.0 < sunk_m < 0.0011 + 1e-4  # stopped within about 1 / gain
        foot = ctrl.kin.frame("left_sole")
        assert np.linalg.norm(foot.velocity) < 1e-5


def test_hold_keeps_the_grasp_while_the_object_moves(talos: RobotModel) -> None:
    ctrl = WholeBodyController(talos)
    frames = ("left_grasp", "right_grasp")
    problem = hold_lift_place(frames)
    T_a_b0 = talos.frame_pose(talos.q_reference, frames[0]).actInv(
        talos.frame_pose(talos.q_reference, frames[1])
    )
    res = ctrl.step(problem, WbcTargets())
    T_obj0 = ctrl._object_task.kinematics(ctrl.kin).T_world_frame  # type: ignore[union-attr]
    target = pin.SE3(T_obj0.rotation, T_obj0.translation + np.array([0.0, 0.0, 0.10]))
    worst_p, worst_r = 0.0, 0.0
    for _ in range(500):  # 2.5 s
        res = ctrl.step(problem, WbcTargets(object=PoseReference(target)))
        assert not res.fallback
        T_a = talos.frame_pose(res.q_command, frames[0])
        T_b = talos.frame_pose(res.q_command, frames[1])
        d = T_a_b0.actInv(T_a.actInv(T_b))
        worst_p = max(worst_p, float(np.linalg.norm(d.translation)))
        worst_r = max(worst_r, float(np.linalg.norm(pin.log3(d.rotation))))
    T_obj = ctrl._object_task.kinematics(ctrl.kin).T_world_frame  # type: ignore[union-attr]
    assert worst_p < 1e-3
    assert worst_r < 1e-3
    assert np.linalg.norm(T_obj.translation - target.translation) < 5e-3


def test_joint_commanded_past_its_limit_stops_at_the_limit(talos: RobotModel) -> None:
    ctrl = WholeBodyController(talos)
    joint = "arm_left_4_joint"
    iq = talos.idx_q(joint)
    q_max = talos.model.upperPositionLimit[iq]
    posture = talos.q_reference.copy()
    posture[iq] = q_max + 0.5
    trace = []
    for _ in range(600):
        res = ctrl.step(double_support(), WbcTargets(posture=posture))
        assert not res.fallback
        trace.append(res.q_command[iq])
    assert max(trace) <= q_max + 1e-9
    assert trace[-1] == pytest.approx(q_max, abs=1e-3)


def test_torque_bound_that_binds_is_respected(talos: RobotModel) -> None:
    joint = "leg_left_4_joint"  # knee: carries about half the weight's moment when standing
    free = WholeBodyController(talos).step(double_support())
    iv = talos.idx_v(joint) - 6
    tau_free = abs(free.tau[iv])
    limit = 0.5 * tau_free
    ctrl = WholeBodyController(talos, WbcParams(torque_limits=((joint, limit),)))
    res = ctrl.step(double_support())
    assert not res.fallback
    assert abs(res.tau[iv]) <= limit + 1e-6
    assert abs(res.tau[iv]) == pytest.approx(limit, rel=1e-6)  # it binds
    assert np.max(np.abs(res.tau_floating_base)) < 1e-6


def _reach_tilt(talos: RobotModel, base_weight: float | None) -> tuple[float, float]:
    """Both hands reach 20 cm forward for 3 s, the CoM held: the base's tilt [deg] and
    the hands' largest distance to their targets [m]."""
    params = WbcParams()
    if base_weight is not None:
        w = base_weight
        params = WbcParams(base=TaskGains(stiffness=100.0, weight=(0.0, 0.0, 0.0, w, w, 0.0)))
    ctrl = WholeBodyController(talos, params)
    q = talos.q_reference
    frames = ("left_grasp", "right_grasp")
    goals = {}
    for f in frames:
        T = talos.frame_pose(q, f)
        goals[f] = PoseReference(pin.SE3(T.rotation, T.translation + np.array([0.2, 0.0, 0.0])))
    targets = WbcTargets(com=PointReference(talos.com(q)), frames=goals)
    for _ in range(600):
        assert not ctrl.step(grasp(frames), targets).fallback
    reach = max(
        float(np.linalg.norm(talos.frame_pose(ctrl.q_cmd, f).translation - g.p_world_target))
        for f, g in goals.items()
    )
    return base_tilt_deg(ctrl.q_cmd), reach


def test_base_task_keeps_the_pelvis_level_against_a_reach(talos: RobotModel) -> None:
    """Without the base orientation task the QP reaches forward by tilting the pelvis
    (the torso task keeps only the chest upright); the task trades most of it away for
    a few millimetres of reach, more so as its weight grows."""
    tilt_off, reach_off = _reach_tilt(talos, 0.0)
    tilt_default, reach_default = _reach_tilt(talos, None)
    tilt_stiff, _ = _reach_tilt(talos, 10.0)
    assert tilt_off > 10.0
    assert tilt_default < 0.5 * tilt_off
    assert tilt_stiff < 2.0
    assert reach_default < reach_off + 0.005
