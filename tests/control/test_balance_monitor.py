"""The balance monitor tells a tilt from a turn."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from cocarry.control.balance_monitor import (
    BalanceMonitor,
    heading_divergence_deg,
    tilt_divergence_deg,
)
from cocarry.errors import InvalidValueError


def _q(roll_deg: float = 0.0, pitch_deg: float = 0.0, yaw_deg: float = 0.0) -> np.ndarray:
    R = pin.rpy.rpyToMatrix(*np.radians([roll_deg, pitch_deg, yaw_deg]))
    q = np.zeros(8)
    q[2] = 1.0
    q[3:7] = pin.Quaternion(R).coeffs()
    return q


def test_a_turn_is_no_tilt() -> None:
    assert tilt_divergence_deg(_q(yaw_deg=25.0), _q()) == pytest.approx(0.0, abs=1e-6)
    assert heading_divergence_deg(_q(yaw_deg=25.0), _q()) == pytest.approx(25.0)


def test_a_tilt_is_measured_whatever_the_heading() -> None:
    # pitch 10 deg on a base turned by 40 deg, against a level base facing 0
    assert tilt_divergence_deg(_q(pitch_deg=10.0, yaw_deg=40.0), _q()) == pytest.approx(10.0)
    assert tilt_divergence_deg(_q(roll_deg=-6.0), _q(roll_deg=3.0)) == pytest.approx(9.0)


def test_heading_wraps_around() -> None:
    assert heading_divergence_deg(_q(yaw_deg=175.0), _q(yaw_deg=-175.0)) == pytest.approx(10.0)


def test_fall_risk_from_tilt_not_from_a_small_turn() -> None:
    monitor = BalanceMonitor()
    assert not monitor.fall_risk(_q(yaw_deg=12.0), _q())  # the old single angle flagged it
    assert monitor.fall_risk(_q(pitch_deg=9.0), _q())
    assert not monitor.fall_risk(_q(pitch_deg=7.0, yaw_deg=10.0), _q())
    assert monitor.fall_risk(_q(yaw_deg=35.0), _q())  # the model lost the heading


def test_bad_limits_are_refused() -> None:
    with pytest.raises(InvalidValueError, match="tilt_limit_deg"):
        BalanceMonitor(tilt_limit_deg=0.0)
    with pytest.raises(InvalidValueError, match="heading_limit_deg"):
        BalanceMonitor(heading_limit_deg=float("nan"))
