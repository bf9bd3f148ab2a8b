"""Minimum-jerk motions between configurations (the approach to a planned grasp stance)."""

import numpy as np
import pinocchio as pin

from cocarry.control.trajectory import ConfigurationTrajectory
from cocarry.robot import load_robot


def test_path_starts_and_ends_at_rest_on_its_configurations() -> None:
    robot = load_robot("talos")
    model = robot.model
    q0 = robot.q_reference
    q1 = pin.integrate(model, q0, np.r_[0.1, 0.0, -0.02, 0.0, 0.1, 0.0, np.full(model.nv - 6, 0.3)])
    path = ConfigurationTrajectory.between(model, q0, q1, 2.0, joint_speed_rad_s=0.4)
    assert path.duration_s == 1.0  # 0.3 rad at 0.4 rad/s is shorter than the minimum
    q_start, v_start = path.sample(2.0)
    q_end, v_end = path.sample(2.0 + path.duration_s)
    assert np.allclose(pin.difference(model, q_start, q0), 0.0, atol=1e-12)
    assert np.allclose(pin.difference(model, q_end, q1), 0.0, atol=1e-12)
    assert np.allclose(v_start, 0.0) and np.allclose(v_end, 0.0)
    # the velocity is the derivative of the path (central difference at mid-course)
    t, h = 2.0 + 0.4 * path.duration_s, 1e-5
    q_a, _ = path.sample(t - h)
    q_b, _ = path.sample(t + h)
    _, v = path.sample(t)
    assert np.allclose(pin.difference(model, q_a, q_b) / (2 * h), v, atol=1e-6)
    assert path.done(2.0 + path.duration_s) and not path.done(t)
