"""Static joint torques: gravity and known external wrenches, the weight carried by contacts.

Used for the gravity-sag feed-forward of position-controlled joints
(``set-point += tau / kp``, see ``notes/walking-facts.md``) when no whole-body
QP provides torques.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from cocarry.robot.model import RobotModel


@dataclass(frozen=True)
class StaticTorques:
    """Result of :func:`static_torques`.

    Attributes:
        tau_nm: Actuated joint torques, Pinocchio order [N m].
        contact_wrenches: Contact frame -> wrench the ground applies, world-aligned
            at the frame origin, ``[f (N), n (N m)]``.
    """

    tau_nm: np.ndarray
    contact_wrenches: dict[str, np.ndarray]


def static_torques(
    robot: RobotModel,
    q: np.ndarray,
    contact_frames: Sequence[str],
    external_wrenches: Mapping[str, np.ndarray] | None = None,
    data: pin.Data | None = None,
) -> StaticTorques:
    """Joint torques holding configuration ``q`` still.

    Solves ``g(q) = J_c^T w_c + J_e^T w_e + [0; tau]`` (Pinocchio's generalized
    gravity, contact wrenches ``w_c`` at ``contact_frames``, known external
    wrenches ``w_e``): the six floating-base rows fix ``w_c`` (minimum-norm
    solution when several contacts share the load), the others give ``tau``.

    Args:
        robot: The robot model.
        q: Configuration.
        contact_frames: Frames in contact with the ground (soles).
        external_wrenches: Frame -> wrench applied *on the robot*, world-aligned at
            the frame origin [N, N m].
        data: Scratch Pinocchio data (a new one if None).
    """
    model = robot.model
    data = data or model.createData()
    tau = pin.computeGeneralizedGravity(model, data, q).copy()
    pin.computeJointJacobians(model, data, q)
    pin.updateFramePlacements(model, data)
    frame = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
    for name, wrench in (external_wrenches or {}).items():
        tau -= pin.getFrameJacobian(model, data, robot.frame_id(name), frame).T @ np.asarray(wrench)
    Jc = np.vstack(
        [pin.getFrameJacobian(model, data, robot.frame_id(f), frame) for f in contact_frames]
    )
    w = np.linalg.lstsq(Jc[:, :6].T, tau[:6], rcond=None)[0]
    tau_joints = tau[6:] - Jc[:, 6:].T @ w
    return StaticTorques(
        tau_nm=tau_joints,
        contact_wrenches={f: w[6 * i : 6 * i + 6] for i, f in enumerate(contact_frames)},
    )
