"""Shared helpers for the walking pattern generator tests."""

import math

import numpy as np

from cocarry.wpg.params import RobotParams
from cocarry.wpg.standalone import SimulationLog


def step_displacements(log: SimulationLog) -> list[tuple[str, float, float]]:
    """(side, dx, dy) of each landing in the frame of the preceding support foot."""
    feet = dict(log.initial_feet)
    out = []
    for _, side, pose in log.touchdowns:
        prev = feet["right" if side == "left" else "left"]
        c, s = math.cos(prev.yaw_rad), math.sin(prev.yaw_rad)
        dx, dy = pose.x_m - prev.x_m, pose.y_m - prev.y_m
        out.append((side, c * dx + s * dy, -s * dx + c * dy))
        feet[side] = pose
    return out


def assert_steps_in_bounds(log: SimulationLog, robot: RobotParams, tol: float = 1e-6) -> None:
    """Every landing inside the step box, sides alternating within a walk."""
    pairs = zip(log.touchdowns, log.touchdowns[1:], strict=False)
    for (t0, a, _), (t1, b, _) in pairs:
        if t1 - t0 < 0.8 + 1e-6:  # consecutive steps of one walk
            assert a != b, (t0, a, t1, b)
    for side, dx, dy in step_displacements(log):
        assert robot.step_length_min_m - tol <= dx <= robot.step_length_max_m + tol, (side, dx)
        lateral = dy if side == "left" else -dy
        assert robot.feet_distance_min_m - tol <= lateral <= robot.feet_distance_max_m + tol, (
            side,
            dy,
        )


def max_jump(values: np.ndarray) -> float:
    """Largest tick-to-tick change of a (K, d) signal."""
    return float(np.abs(np.diff(values, axis=0)).max())
