"""The balance monitor: a fall risk from the measured base orientation against the commanded one.

The whole-body controller integrates its own model (``feedback="integrated"``) and a
position-controlled robot follows it; when the real base tilts away from the model's,
the joints no longer hold the robot where the controller believes it is, and it is
about to fall. Only the *tilt* says that: the angle between the two bases' vertical
axes. A difference in *heading* (a stance foot that turned on the floor under a yaw
moment) leaves the robot upright; the monitor used to count it in one angle with the
tilt, and 5 of 95 failed campaign variants (``docs/campaign-envelope``) stood upright in
the safe state for the rest of their run, their feet turned 8 deg, their tilt under
1 deg. The heading has its own, larger bound: beyond it the controller's model has lost
where the robot faces.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from cocarry.errors import require_positive


def _base_rotation(q: np.ndarray) -> np.ndarray:
    return pin.Quaternion(np.asarray(q[3:7], dtype=float)).toRotationMatrix()


def tilt_divergence_deg(q_measured: np.ndarray, q_model: np.ndarray) -> float:
    """Angle between the base's vertical axes of two configurations [deg] (heading ignored)."""
    return _tilt_deg(_base_rotation(q_measured), _base_rotation(q_model))


def heading_divergence_deg(q_measured: np.ndarray, q_model: np.ndarray) -> float:
    """Difference of the bases' headings (yaw of their x axes on the floor) [deg], in [0, 180]."""
    return _heading_deg(_base_rotation(q_measured), _base_rotation(q_model))


def _tilt_deg(R_a: np.ndarray, R_b: np.ndarray) -> float:
    """Angle between the z axes of two rotations [deg]."""
    z_a, z_b = R_a[:, 2], R_b[:, 2]
    return math.degrees(math.acos(float(np.clip(z_a @ z_b, -1.0, 1.0))))


def _heading_deg(R_a: np.ndarray, R_b: np.ndarray) -> float:
    """Difference of the yaws of two rotations' x axes on the floor [deg], in [0, 180]."""
    x_a, x_b = R_a[:, 0], R_b[:, 0]
    yaw_a, yaw_b = math.atan2(x_a[1], x_a[0]), math.atan2(x_b[1], x_b[0])
    return abs(math.degrees(math.remainder(yaw_a - yaw_b, 2.0 * math.pi)))


@dataclass(frozen=True)
class BalanceMonitor:
    """Flags a fall risk from the measured and the commanded base orientations.

    Attributes:
        tilt_limit_deg: Largest tilt divergence before a fall risk [deg].
        heading_limit_deg: Largest heading divergence before the model is lost [deg].
    """

    tilt_limit_deg: float = 8.0
    heading_limit_deg: float = 30.0

    def __post_init__(self) -> None:
        require_positive("tilt_limit_deg", self.tilt_limit_deg)
        require_positive("heading_limit_deg", self.heading_limit_deg)

    def fall_risk(self, q_measured: np.ndarray, q_model: np.ndarray) -> bool:
        """Whether the measured base has tilted, or turned, too far from the model's."""
        R_measured, R_model = _base_rotation(q_measured), _base_rotation(q_model)
        return (
            _tilt_deg(R_measured, R_model) > self.tilt_limit_deg
            or _heading_deg(R_measured, R_model) > self.heading_limit_deg
        )
