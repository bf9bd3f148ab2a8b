"""Inverse kinematics on the Pinocchio model: damped least squares on chosen joints.

Used to compute static postures (a holding posture before a run, grasp
postures for feasibility checks). Not a controller: the whole-body QP
(:mod:`cocarry.wbc`) does the control.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from cocarry.robot.model import RobotModel


@dataclass(frozen=True)
class IkResult:
    """Outcome of :func:`solve_ik`.

    Attributes:
        q: Final configuration.
        position_error_m: Frame name -> remaining position error [m].
        rotation_error_rad: Frame name -> remaining orientation error [rad] (0 when not asked).
        at_limit: Joints that end within 1e-3 rad of a position limit.
        iterations: Iterations used.
    """

    q: np.ndarray
    position_error_m: dict[str, float]
    rotation_error_rad: dict[str, float]
    at_limit: tuple[str, ...]
    iterations: int

    def converged(self, position_tol_m: float = 1e-3, rotation_tol_rad: float = 1e-2) -> bool:
        """Whether every target is met within the tolerances."""
        return all(e <= position_tol_m for e in self.position_error_m.values()) and all(
            e <= rotation_tol_rad for e in self.rotation_error_rad.values()
        )


def solve_ik(
    robot: RobotModel,
    q_start: np.ndarray,
    targets: Mapping[str, pin.SE3],
    joints: Sequence[str],
    orientation: Mapping[str, bool] | None = None,
    iterations: int = 200,
    damping: float = 1e-3,
    step: float = 0.8,
) -> IkResult:
    """Move ``joints`` so that each frame in ``targets`` reaches its world pose.

    The floating base and every other joint stay at ``q_start``; joint limits are
    enforced by clipping each iterate.

    Args:
        robot: The robot model.
        q_start: Starting configuration (Pinocchio convention).
        targets: Frame name -> desired world pose.
        joints: Names of the joints allowed to move.
        orientation: Frame name -> whether its orientation is constrained (default: yes).
        iterations: Maximum number of iterations.
        damping: Levenberg-Marquardt damping [-].
        step: Step length per iteration [-].
    """
    model, data = robot.model, robot.model.createData()
    cols = np.array([robot.idx_v(j) for j in joints])
    qcols = np.array([robot.idx_q(j) for j in joints])
    lower, upper = model.lowerPositionLimit[qcols], model.upperPositionLimit[qcols]
    orientation = orientation or {}
    q = q_start.copy()
    frames = {name: robot.frame_id(name) for name in targets}
    it = 0
    for it in range(1, iterations + 1):  # noqa: B007 (the count is reported)
        pin.computeJointJacobians(model, data, q)
        pin.updateFramePlacements(model, data)
        rows_J, rows_e = [], []
        for name, fid in frames.items():
            err = pin.log6(data.oMf[fid].actInv(targets[name])).vector  # local frame error
            J = pin.getFrameJacobian(model, data, fid, pin.ReferenceFrame.LOCAL)[:, cols]
            sel = slice(0, 6) if orientation.get(name, True) else slice(0, 3)
            rows_J.append(J[sel])
            rows_e.append(err[sel])
        J_all, e_all = np.vstack(rows_J), np.concatenate(rows_e)
        if np.linalg.norm(e_all) < 1e-6:
            break
        dq = J_all.T @ np.linalg.solve(J_all @ J_all.T + damping * np.eye(len(e_all)), e_all)
        q[qcols] = np.clip(q[qcols] + step * dq, lower, upper)
    pin.framesForwardKinematics(model, data, q)
    pos_err, rot_err = {}, {}
    for name, fid in frames.items():
        diff = data.oMf[fid].actInv(targets[name])
        pos_err[name] = float(np.linalg.norm(targets[name].translation - data.oMf[fid].translation))
        rot_err[name] = (
            float(np.linalg.norm(pin.log3(diff.rotation))) if orientation.get(name, True) else 0.0
        )
    at_limit = tuple(
        j
        for j, qi, lo, hi in zip(joints, q[qcols], lower, upper, strict=True)
        if min(qi - lo, hi - qi) < 1e-3
    )
    return IkResult(
        q=q, position_error_m=pos_err, rotation_error_rad=rot_err, at_limit=at_limit, iterations=it
    )
