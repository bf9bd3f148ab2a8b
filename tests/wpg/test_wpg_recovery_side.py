"""Which foot a standing robot's recovery step lifts (:func:`cocarry.wpg.timing.recovery_swing`)."""

import math

import numpy as np
import pytest

from cocarry.wpg.params import RobotParams
from cocarry.wpg.timing import FootPose, recovery_swing

SOLE_WIDTH_M = 0.07
ROBOT = RobotParams(sole_width_m=SOLE_WIDTH_M)


def _feet(yaw_rad: float = 0.0, half_distance_m: float = 0.12) -> dict[str, FootPose]:
    """Two feet side by side about the origin, facing ``yaw_rad``."""
    left_dir = np.array([-math.sin(yaw_rad), math.cos(yaw_rad)])
    left = half_distance_m * left_dir
    return {
        "left": FootPose(float(left[0]), float(left[1]), yaw_rad),
        "right": FootPose(float(-left[0]), float(-left[1]), yaw_rad),
    }


def _point(forward_m: float, lateral_m: float, yaw_rad: float = 0.0) -> np.ndarray:
    c, s = math.cos(yaw_rad), math.sin(yaw_rad)
    return np.array([c * forward_m - s * lateral_m, s * forward_m + c * lateral_m])


@pytest.mark.parametrize("yaw_deg", [0.0, 90.0, -135.0])
def test_beyond_a_soles_outer_edge_that_foot_steps_out(yaw_deg: float) -> None:
    yaw = math.radians(yaw_deg)
    feet = _feet(yaw)
    # 0.12 m to each foot's centre, the sole's edge 3.5 cm further out
    assert recovery_swing(feet, _point(0.0, 0.17, yaw), ROBOT) == "left"
    assert recovery_swing(feet, _point(0.05, -0.17, yaw), ROBOT) == "right"


@pytest.mark.parametrize("yaw_deg", [0.0, 90.0, -135.0])
def test_ahead_or_over_a_sole_the_nearer_foot_stays_the_stance(yaw_deg: float) -> None:
    yaw = math.radians(yaw_deg)
    feet = _feet(yaw)
    # ahead of the feet, a little to the left: the left foot holds, the right steps
    assert recovery_swing(feet, _point(0.15, 0.03, yaw), ROBOT) == "right"
    assert recovery_swing(feet, _point(-0.12, -0.03, yaw), ROBOT) == "left"
    # over the left sole, 2 cm out from its centre (beyond a ZMP margin, not its edge)
    assert recovery_swing(feet, _point(0.0, 0.14, yaw), ROBOT) == "right"
    assert recovery_swing(feet, _point(0.0, -0.14, yaw), ROBOT) == "left"
