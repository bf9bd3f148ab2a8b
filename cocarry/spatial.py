"""Small 3-vector algebra for the control loop's hot paths.

``np.cross`` validates and moves axes on every call, about 20 us on a 3-vector; these
take 1-2 us. Plain numpy arrays in and out.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from typing import Protocol

import numpy as np


def cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Cross product ``a x b`` of two 3-vectors."""
    ax, ay, az = a.tolist()
    bx, by, bz = b.tolist()
    return np.array([ay * bz - az * by, az * bx - ax * bz, ax * by - ay * bx])


def xyz(values: Sequence[float] | np.ndarray) -> tuple[float, float, float]:
    """The first three values (x, y, z) as plain floats."""
    return float(values[0]), float(values[1]), float(values[2])


def quat_yaw_rad(
    x: np.ndarray | float, y: np.ndarray | float, z: np.ndarray | float, w: np.ndarray | float
) -> np.ndarray:
    """Yaw [rad] (rotation about the world's z, in (-pi, pi]) of unit quaternions given by
    their components (arrays or floats), whatever the library's component order."""
    return np.arctan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))


def skew(p: np.ndarray) -> np.ndarray:
    """Cross-product matrix: ``skew(p) @ u == cross(p, u)``."""
    x, y, z = p.tolist()
    return np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])


def arc(
    speed_mps: np.ndarray | float,
    heading_rad: np.ndarray | float,
    turn_rate_radps: np.ndarray | float,
    tau_s: np.ndarray | float,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A planar walk at constant speed whose direction of motion turns at a constant rate.

    Starting along ``heading_rad`` and turning at ``turn_rate_radps`` (a straight line
    at 0, a circle of radius ``speed / rate`` otherwise), after ``tau_s`` [s] it has
    moved by ``(dx, dy)`` [m] and heads along ``heading + rate tau`` [rad]. Element-wise
    on arrays.

    Returns:
        ``(dx, dy, heading)``.
    """
    v, h0, w, t = (
        np.asarray(a, dtype=float) for a in (speed_mps, heading_rad, turn_rate_radps, tau_s)
    )
    h = h0 + w * t
    straight = np.abs(w) < 1e-9
    w_safe = np.where(straight, 1.0, w)
    dx = np.where(straight, v * t * np.cos(h0), v / w_safe * (np.sin(h) - np.sin(h0)))
    dy = np.where(straight, v * t * np.sin(h0), v / w_safe * (np.cos(h0) - np.cos(h)))
    return dx, dy, h


class TurningSegment(Protocol):
    """A piece of a path that lasts ``duration_s`` [s] and turns by ``turn_rad`` [rad]."""

    @property
    def duration_s(self) -> float: ...

    @property
    def turn_rad(self) -> float: ...


def turned_rad(segments: Iterable[TurningSegment], t_s: float) -> float:
    """How far a path of segments, each turning at a constant rate, has turned at ``t_s``
    [s] from its start [rad]: 0 before it starts, the whole turn after its end."""
    turned, start = 0.0, 0.0
    for seg in segments:
        if t_s < start + seg.duration_s:
            return turned + seg.turn_rad * max(0.0, t_s - start) / seg.duration_s
        turned += seg.turn_rad
        start += seg.duration_s
    return turned
