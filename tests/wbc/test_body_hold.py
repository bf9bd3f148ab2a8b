"""Holds between body-surface frames: the relative position only, when the arm cannot do 6D."""

from __future__ import annotations

import dataclasses
import itertools

import numpy as np
import pinocchio as pin
import pytest

from cocarry.errors import UnknownNameError
from cocarry.robot import RobotModel
from cocarry.wbc import PoseReference, WbcTargets, WholeBodyController
from cocarry.wbc.constraints import HoldConstraint
from cocarry.wbc.states import hold_lift_place

FRAMES = ("left_forearm", "chest", "right_forearm")


def test_position_hold_keeps_the_forearms_against_the_chest_while_the_object_moves(
    talos: RobotModel,
) -> None:
    ctrl = WholeBodyController(talos)
    problem = dataclasses.replace(hold_lift_place(FRAMES), hold_axes="position")
    q0 = talos.q_reference

    def rel(q: np.ndarray, a: str, b: str) -> np.ndarray:
        T_a, T_b = talos.frame_pose(q, a), talos.frame_pose(q, b)
        return T_a.rotation.T @ (T_b.translation - T_a.translation)

    rel0 = {pair: rel(q0, *pair) for pair in itertools.pairwise(FRAMES)}
    ctrl.step(problem, WbcTargets())
    T_obj0 = ctrl._object_task.kinematics(ctrl.kin).T_world_frame  # type: ignore[union-attr]
    target = pin.SE3(T_obj0.rotation, T_obj0.translation + np.array([0.0, 0.0, 0.05]))
    worst = 0.0
    for _ in range(400):
        res = ctrl.step(problem, WbcTargets(object=PoseReference(target)))
        assert not res.fallback
        for pair, r0 in rel0.items():
            worst = max(worst, float(np.linalg.norm(rel(res.q_command, *pair) - r0)))
    assert worst < 1e-3
    # why not 6D: the relative motion of a forearm with respect to the chest has rank 5
    # (the arm's joints up to the forearm shell), one short of a 6D hold
    model, data = talos.model, talos.model.createData()
    pin.computeJointJacobians(model, data, q0)
    pin.updateFramePlacements(model, data)
    a, b = talos.frame_id("chest"), talos.frame_id("left_forearm")
    local = pin.ReferenceFrame.LOCAL
    J_a = pin.getFrameJacobian(model, data, a, local)
    J_b = pin.getFrameJacobian(model, data, b, local)
    J_rel = J_b - data.oMf[b].actInv(data.oMf[a]).toActionMatrix() @ J_a
    assert np.linalg.matrix_rank(J_rel, tol=1e-9) == 5


def test_hold_axes_are_validated() -> None:
    with pytest.raises(UnknownNameError, match="pose"):
        HoldConstraint("chest", "left_forearm", axes="rotation")
