"""Smooth point-to-point motions for set-points (grasp frames, the held object).

A set-point that jumps makes the whole-body QP accelerate as hard as its
gains allow, which a position-controlled humanoid does not survive. The FSM
states' targets are therefore reached along minimum-jerk paths: position
``p(s) = p0 + (p1 - p0) (10 s^3 - 15 s^4 + 6 s^5)`` and orientation along the
geodesic with the same timing law, ``s = t / T``.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from cocarry.errors import require_positive


def min_jerk(s: float) -> tuple[float, float, float]:
    """Minimum-jerk timing law and its first two derivatives in ``s`` in [0, 1]."""
    s = min(max(s, 0.0), 1.0)
    return (
        10 * s**3 - 15 * s**4 + 6 * s**5,
        30 * s**2 - 60 * s**3 + 30 * s**4,
        60 * s - 180 * s**2 + 120 * s**3,
    )


class _Timed:
    """The timing shared by the minimum-jerk motions: their dataclasses declare
    ``t_start_s`` (start time [s]) and ``duration_s`` (duration [s], > 0)."""

    t_start_s: float
    duration_s: float

    def __post_init__(self) -> None:
        require_positive("duration_s", self.duration_s)

    def _timing(self, t_s: float) -> tuple[float, float, float]:
        """The minimum-jerk law at ``t_s`` and its time derivatives [-, 1/s, 1/s^2]; at
        rest before the start and after the end."""
        s, ds, dds = min_jerk((t_s - self.t_start_s) / self.duration_s)
        if t_s - self.t_start_s >= self.duration_s:
            return s, 0.0, 0.0
        return s, ds / self.duration_s, dds / self.duration_s**2

    def done(self, t_s: float) -> bool:
        """Whether the motion is over at ``t_s``."""
        return t_s >= self.t_start_s + self.duration_s


@dataclass(frozen=True)
class PoseTrajectory(_Timed):
    """A minimum-jerk motion between two world poses.

    Attributes:
        T_start: Pose at ``t_start_s``.
        T_end: Pose at ``t_start_s + duration_s``.
        t_start_s: Start time [s].
        duration_s: Duration [s].
    """

    T_start: pin.SE3
    T_end: pin.SE3
    t_start_s: float
    duration_s: float

    @staticmethod
    def between(
        T_start: pin.SE3,
        T_end: pin.SE3,
        t_start_s: float,
        speed_mps: float = 0.15,
        angular_speed_rad_s: float = 0.6,
        min_duration_s: float = 0.8,
    ) -> PoseTrajectory:
        """A motion whose duration follows from average linear and angular speeds [m/s, rad/s]."""
        distance = float(np.linalg.norm(T_end.translation - T_start.translation))
        angle = float(np.linalg.norm(pin.log3(T_start.rotation.T @ T_end.rotation)))
        duration = max(min_duration_s, distance / speed_mps, angle / angular_speed_rad_s)
        return PoseTrajectory(T_start, T_end, t_start_s, duration)

    def sample(self, t_s: float) -> tuple[pin.SE3, np.ndarray, np.ndarray]:
        """Pose, velocity ``[v; omega]`` and acceleration ``[a; alpha]`` (world axes) at ``t_s``."""
        s, ds, dds = self._timing(t_s)
        dp, axis_angle, omega_world = self._displacement
        R = self.T_start.rotation @ pin.exp3(s * axis_angle)
        pose = pin.SE3(R, self.T_start.translation + s * dp)
        return (
            pose,
            np.concatenate((ds * dp, ds * omega_world)),
            np.concatenate((dds * dp, dds * omega_world)),
        )

    @functools.cached_property
    def _displacement(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The whole motion: translation [m], rotation vector in the start frame and in
        world axes [rad] (computed once; the poses are fixed)."""
        dp = self.T_end.translation - self.T_start.translation
        axis_angle = pin.log3(self.T_start.rotation.T @ self.T_end.rotation)
        return dp, axis_angle, self.T_start.rotation @ axis_angle


@dataclass(frozen=True)
class ConfigurationTrajectory(_Timed):
    """A minimum-jerk motion between two configurations, along ``pin.interpolate``.

    Attributes:
        model: The Pinocchio model the configurations belong to.
        q_start: Configuration at ``t_start_s`` [m, -, rad].
        q_end: Configuration at ``t_start_s + duration_s`` [m, -, rad].
        t_start_s: Start time [s].
        duration_s: Duration [s].
    """

    model: pin.Model
    q_start: np.ndarray
    q_end: np.ndarray
    t_start_s: float
    duration_s: float

    @staticmethod
    def between(
        model: pin.Model,
        q_start: np.ndarray,
        q_end: np.ndarray,
        t_start_s: float,
        joint_speed_rad_s: float = 0.4,
        min_duration_s: float = 1.0,
    ) -> ConfigurationTrajectory:
        """A motion whose duration follows from the largest joint's average speed [rad/s]."""
        dq = pin.difference(model, q_start, q_end)
        duration = max(min_duration_s, float(np.max(np.abs(dq[6:]))) / joint_speed_rad_s)
        return ConfigurationTrajectory(model, q_start.copy(), q_end.copy(), t_start_s, duration)

    def sample(self, t_s: float) -> tuple[np.ndarray, np.ndarray]:
        """Configuration [m, -, rad] and generalised velocity [m/s, rad/s] at ``t_s``."""
        s, ds, _ = self._timing(t_s)
        return pin.interpolate(self.model, self.q_start, self.q_end, s), ds * self._dq

    @functools.cached_property
    def _dq(self) -> np.ndarray:
        """The whole motion as a generalised displacement [m, rad] (computed once)."""
        return pin.difference(self.model, self.q_start, self.q_end)
