"""Swing foot (quintic x, y, yaw; height with apex at the step height) and its freezing."""

import numpy as np
import pytest

from cocarry.wpg.timing import FootPose
from cocarry.wpg.trajectories import SwingFoot, quintic_step, swing_height


def test_quintic_reaches_the_target_at_rest_from_any_state() -> None:
    rng = np.random.default_rng(1)
    for _ in range(20):
        p0, v0, a0, p1 = rng.normal(size=(4, 3))
        T = rng.uniform(0.1, 1.0)
        p, v, a = quintic_step(p0, v0, a0, p1, T, T - 1e-9)
        np.testing.assert_allclose(p, p1, atol=1e-6)
        np.testing.assert_allclose(v, 0.0, atol=1e-5)
        np.testing.assert_allclose(a, 0.0, atol=1e-4)
        # the derivatives it returns are those of its positions (finite differences)
        h = 1e-6
        pa, va, _ = quintic_step(p0, v0, a0, p1, T, 0.3 * T)
        pb, vb, _ = quintic_step(p0, v0, a0, p1, T, 0.3 * T + h)
        np.testing.assert_allclose((pb - pa) / h, va, rtol=1e-4, atol=1e-4)
        assert np.all(np.isfinite(vb))


def test_swing_height_has_its_apex_at_mid_swing_and_lands_softly() -> None:
    z, dz, ddz = swing_height(0.5, 0.07, 0.7)
    assert z == pytest.approx(0.07) and dz == pytest.approx(0.0, abs=1e-12)
    assert ddz < 0.0  # a maximum
    for s in (0.0, 1.0):
        assert swing_height(s, 0.07, 0.7) == pytest.approx((0.0, 0.0, 0.0), abs=1e-12)


def test_swing_foot_is_smooth_while_its_target_moves_and_lands_on_the_frozen_target() -> None:
    dt, swing = 0.005, 0.7
    foot = SwingFoot("left", FootPose(0.0, 0.085), swing, 0.07)
    refs = []
    for k in range(round(swing / dt)):
        t = (k + 1) * dt
        frozen = swing - t < 0.15
        target = FootPose(0.2, 0.085) if frozen else FootPose(0.15 + 0.05 * t / swing, 0.085)
        refs.append(foot.advance(target, dt, frozen))
    p = np.array([r.p_world_foot for r in refs])
    v = np.array([r.v_world_foot for r in refs])
    np.testing.assert_allclose(p[-1], [0.2, 0.085, 0.0], atol=1e-9)
    np.testing.assert_allclose(v[-1], 0.0, atol=1e-9)
    # velocity is the derivative of position, and does not jump
    np.testing.assert_allclose(np.diff(p, axis=0) / dt, 0.5 * (v[1:] + v[:-1]), atol=2e-3)
    assert np.abs(np.diff(v, axis=0)).max() < 0.05


def test_support_hull_of_two_offset_soles() -> None:
    from cocarry.wpg.params import RobotParams
    from cocarry.wpg.timing import hull_violation_m, support_hull

    robot = RobotParams()
    hx, hy = robot.zmp_half_length_m, robot.zmp_half_width_m
    hull = support_hull([FootPose(0.0, 0.085), FootPose(0.2, -0.085)], robot)
    assert len(hull) == 6  # two boxes offset diagonally: a hexagon
    assert hull_violation_m(hull, np.array([0.1, 0.0])) == 0.0  # between the feet
    assert hull_violation_m(hull, np.array([0.0, 0.085 + hy + 0.01])) == pytest.approx(0.01)
    # the bounding box corner next to the left foot's front is outside the hull
    corner = np.array([0.2 + hx, 0.085 + hy])
    assert hull_violation_m(hull, corner) > 0.05
