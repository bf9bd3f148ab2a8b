"""Trajectories sampled at the control period: the CoM from the MPC jerk and the swing foot.

The CoM is advanced exactly with the MPC's first jerk (:func:`cocarry.wpg.model.integrate`).
The swing foot moves in x, y and yaw along a quintic re-planned at every tick from its
current position, velocity and acceleration to the landing target with zero velocity
and acceleration at touchdown, so it is C2 even while the target is still being
optimised; once the target is frozen (0.15 s before touchdown) the quintic no longer
changes. Its height follows ``z = h 64 s^3 (1 - s)^3`` (s the swing phase in [0, 1]):
apex h at mid-swing, zero height, velocity and acceleration at lift-off and touchdown.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from cocarry.robot.description import Side
from cocarry.wpg.model import FloatArray
from cocarry.wpg.timing import FootPose


@dataclass(frozen=True)
class SwingReference:
    """The swing foot set-point at one tick (sole centre, world frame).

    Attributes:
        side: Which foot swings.
        p_world_foot: (3,) position [m].
        v_world_foot: (3,) velocity [m/s].
        a_world_foot: (3,) acceleration [m/s^2].
        yaw_rad: Yaw [rad].
        yaw_rate_radps: Yaw rate [rad/s].
        phase: Swing progress in [0, 1].
        target: The landing pose aimed at.
        target_frozen: Whether the target is no longer optimised.
    """

    side: Side
    p_world_foot: FloatArray
    v_world_foot: FloatArray
    a_world_foot: FloatArray
    yaw_rad: float
    yaw_rate_radps: float
    phase: float
    target: FootPose
    target_frozen: bool


def quintic_step(
    p0: FloatArray, v0: FloatArray, a0: FloatArray, p1: FloatArray, duration_s: float, dt_s: float
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Follow the quintic from (p0, v0, a0) to (p1, 0, 0) in ``duration_s`` for ``dt_s``.

    Returns position, velocity and acceleration after dt (same units as the inputs
    per second). ``dt_s >= duration_s`` lands exactly on p1 at rest.
    """
    if dt_s >= duration_s - 1e-12:
        return np.array(p1, dtype=float), np.zeros_like(p0), np.zeros_like(p0)
    T = duration_s
    t = dt_s

    def axis(p0: float, v0: float, a0: float, p1: float) -> tuple[float, float, float]:
        d = p1 - p0 - v0 * T - 0.5 * a0 * T * T
        e = -v0 - a0 * T
        g = -a0
        c3 = (10 * d - 4 * e * T + 0.5 * g * T * T) / T**3
        c4 = (-15 * d + 7 * e * T - g * T * T) / T**4
        c5 = (6 * d - 3 * e * T + 0.5 * g * T * T) / T**5
        p = p0 + v0 * t + 0.5 * a0 * t * t + c3 * t**3 + c4 * t**4 + c5 * t**5
        v = v0 + a0 * t + 3 * c3 * t**2 + 4 * c4 * t**3 + 5 * c5 * t**4
        a = a0 + 6 * c3 * t + 12 * c4 * t**2 + 20 * c5 * t**3
        return p, v, a

    # per axis on floats (a few axes: arrays would cost more than the arithmetic)
    inputs = (np.asarray(x, dtype=float).tolist() for x in (p0, v0, a0, p1))
    per_axis = [axis(*values) for values in zip(*inputs, strict=True)]
    p, v, a = (np.array(column) for column in zip(*per_axis, strict=True))
    return p, v, a


def swing_height(phase: float, height_m: float, swing_s: float) -> tuple[float, float, float]:
    """Height [m], vertical velocity [m/s] and acceleration [m/s^2] at a swing phase in [0, 1]."""
    s = min(max(phase, 0.0), 1.0)
    z = 64.0 * height_m * s**3 * (1 - s) ** 3
    dz = 64.0 * height_m * (3 * s**2 * (1 - s) ** 3 - 3 * s**3 * (1 - s) ** 2) / swing_s
    ddz = (
        64.0
        * height_m
        * (6 * s * (1 - s) ** 3 - 18 * s**2 * (1 - s) ** 2 + 6 * s**3 * (1 - s))
        / swing_s**2
    )
    return z, dz, ddz


class SwingFoot:
    """The swing foot's state in x, y, yaw, advanced tick by tick towards its target.

    Args:
        side: Which foot.
        lift_off: Its pose when it leaves the ground.
        swing_s: Swing duration [s].
        height_m: Apex height [m].
    """

    def __init__(self, side: Side, lift_off: FootPose, swing_s: float, height_m: float) -> None:
        self.side = side
        self.swing_s = swing_s
        self.height_m = height_m
        self.elapsed_s = 0.0
        self._p = np.array([lift_off.x_m, lift_off.y_m, lift_off.yaw_rad])
        self._v = np.zeros(3)
        self._a = np.zeros(3)

    def advance(self, target: FootPose, dt_s: float, frozen: bool) -> SwingReference:
        """Move dt [s] towards ``target``; returns the set-point at the new time."""
        remaining = self.swing_s - self.elapsed_s
        goal = np.array([target.x_m, target.y_m, target.yaw_rad])
        self._p, self._v, self._a = quintic_step(self._p, self._v, self._a, goal, remaining, dt_s)
        self.elapsed_s = min(self.elapsed_s + dt_s, self.swing_s)
        phase = self.elapsed_s / self.swing_s
        z, dz, ddz = swing_height(phase, self.height_m, self.swing_s)
        return SwingReference(
            side=self.side,
            p_world_foot=np.array([self._p[0], self._p[1], z]),
            v_world_foot=np.array([self._v[0], self._v[1], dz]),
            a_world_foot=np.array([self._a[0], self._a[1], ddz]),
            yaw_rad=float(self._p[2]),
            yaw_rate_radps=float(self._v[2]),
            phase=phase,
            target=target,
            target_frozen=frozen,
        )
