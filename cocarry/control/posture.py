"""Hold a joint posture under position control, with a static feed-forward.

Position set-points alone sag under gravity and loads (the servo needs an
error of ``tau / kp`` to produce ``tau``). This controller sends the posture
as set-points plus the static torques of :func:`cocarry.robot.statics.static_torques`
as feed-forward: gravity with the feet carrying the weight, and the measured
external wrenches on the hands. It is what the simulation-world demos and
tests stand on; walking and carrying use the whole-body QP.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np

from cocarry.interface import JointCommand
from cocarry.robot.model import RobotModel
from cocarry.robot.statics import static_torques


class PostureHoldController:
    """Joint set-points at a fixed posture plus static torque feed-forward."""

    def __init__(
        self,
        robot: RobotModel,
        q_posture: np.ndarray,
        contact_frames: Sequence[str] = ("left_sole", "right_sole"),
    ) -> None:
        """
        Args:
            robot: The robot model.
            q_posture: Posture to hold (Pinocchio configuration; its base part only
                serves the static computation).
            contact_frames: Frames carrying the robot's weight.
        """
        self.robot = robot
        self.q_posture = np.asarray(q_posture, dtype=float).copy()
        self.contact_frames = tuple(contact_frames)
        self._data = robot.model.createData()

    def command(self, external_wrenches: Mapping[str, np.ndarray] | None = None) -> JointCommand:
        """Set-points for this tick.

        Args:
            external_wrenches: Frame -> wrench on the robot, world-aligned at the frame
                origin [N, N m] (e.g. the processed wrist wrenches at ``*_wrist_ft``).
        """
        statics = static_torques(
            self.robot, self.q_posture, self.contact_frames, external_wrenches, self._data
        )
        return JointCommand(q_set_rad=self.q_posture[7:].copy(), tau_ff_nm=statics.tau_nm)
