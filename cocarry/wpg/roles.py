"""Roles of the walking MPC: follower (eq. 16-18), leader (eq. 19-22), blend (eq. 47).

A :class:`Role` is data: which objective weights the MPC uses. The leader's
intention is a :class:`LeaderPath`, a sequence of segments of constant speed
(speed, direction of motion, duration, and a turn; a zero speed is a stop) turned
into the reference CoM trajectory ``c_ref(t), cd_ref(t), cdd_ref(t)`` from an anchor
point. A segment's direction of motion is not where the robot faces: it faces where
it faced when the path started, turned by the segments' turns (a carry walks sideways
and backwards without turning; a corner turns both the motion and the facing).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from cocarry.errors import InvalidValueError, require_choice, require_positive
from cocarry.spatial import arc, turned_rad
from cocarry.wpg.model import FloatArray

ROLE_NAMES = ("follower", "leader", "blend")


@dataclass(frozen=True)
class Role:
    """Which objective drives the CoM.

    Attributes:
        name: ``"follower"``, ``"leader"`` or ``"blend"``.
        leader_weight: The role function W of eq. 47 as a share in [0, 1]: the
            leader objective (20) is weighted by it and the follower objective
            (17) by ``1 - leader_weight``. 0 for a follower, 1 for a leader.
    """

    name: str
    leader_weight: float

    def __post_init__(self) -> None:
        require_choice("role", self.name, ROLE_NAMES)
        w = self.leader_weight
        if not (isinstance(w, int | float) and 0.0 <= w <= 1.0):
            raise InvalidValueError("leader_weight", w, "a number in [0, 1]")
        if self.name == "follower" and w != 0.0:
            raise InvalidValueError("leader_weight", w, "0 for the follower role")
        if self.name == "leader" and w != 1.0:
            raise InvalidValueError("leader_weight", w, "1 for the leader role")

    @staticmethod
    def make(name: str, leader_weight: float | None = None) -> Role:
        """``Role.make("follower")``, ``Role.make("leader")``, ``Role.make("blend", 0.3)``."""
        require_choice("role", name, ROLE_NAMES)
        if name == "follower":
            return Role("follower", 0.0)
        if name == "leader":
            return Role("leader", 1.0)
        return Role("blend", 0.5 if leader_weight is None else float(leader_weight))

    @property
    def has_wrench_variables(self) -> bool:
        """Whether the wrench is in the decision vector (eq. 22, 47)."""
        return self.leader_weight > 0.0


@dataclass(frozen=True)
class VelocitySegment:
    """One piece of the leader's intended path.

    Attributes:
        speed_mps: CoM speed along the heading [m/s] (negative walks backwards,
            0 is a stop).
        heading_rad: Direction of motion in the world frame at the segment's start [rad].
        duration_s: How long the segment lasts [s].
        turn_rad: How far the direction of motion and the robot's facing turn over the
            segment, at a constant rate [rad] (an arc; 0: a straight line). A stop may
            turn on the spot.
    """

    speed_mps: float
    heading_rad: float
    duration_s: float
    turn_rad: float = 0.0

    def __post_init__(self) -> None:
        require_positive("duration_s", self.duration_s)
        for name in ("speed_mps", "heading_rad", "turn_rad"):
            if not math.isfinite(getattr(self, name)):
                raise InvalidValueError(name, getattr(self, name), "a finite number")

    @property
    def turn_rate_radps(self) -> float:
        """The constant turning rate [rad/s]."""
        return self.turn_rad / self.duration_s


@dataclass(frozen=True)
class CoMReferenceSamples:
    """Reference CoM samples in the world frame.

    Attributes:
        p_world_com: (n, 2) position [m].
        v_world_com: (n, 2) velocity [m/s].
        a_world_com: (n, 2) acceleration [m/s^2].
    """

    p_world_com: FloatArray
    v_world_com: FloatArray
    a_world_com: FloatArray


@dataclass(frozen=True)
class LeaderPath:
    """The leader's reference: velocity segments, then rest.

    Attributes:
        segments: The segments in order.
    """

    segments: tuple[VelocitySegment, ...]

    @staticmethod
    def straight(speed_mps: float, duration_s: float, heading_rad: float = 0.0) -> LeaderPath:
        """One straight segment."""
        return LeaderPath((VelocitySegment(speed_mps, heading_rad, duration_s),))

    @property
    def duration_s(self) -> float:
        """Total duration [s]."""
        return float(sum(s.duration_s for s in self.segments))

    def _tables(self) -> tuple[FloatArray, FloatArray, FloatArray]:
        """Per segment (one more row: the rest after the path): start times [s], rows of
        ``(speed, heading, turn rate)`` [m/s, rad, rad/s], start positions [m]."""
        segs = self.segments
        starts = np.concatenate([[0.0], np.cumsum([s.duration_s for s in segs])])
        motion = np.array(
            [[s.speed_mps, s.heading_rad, s.turn_rate_radps] for s in segs] + [[0.0, 0.0, 0.0]]
        )
        pos = np.zeros((len(starts), 2))
        for i, seg in enumerate(segs):
            dx, dy, _ = arc(seg.speed_mps, seg.heading_rad, seg.turn_rate_radps, seg.duration_s)
            pos[i + 1] = pos[i] + np.array([float(dx), float(dy)])
        return starts, motion, pos

    def sample(self, t_s: FloatArray, p_world_start: FloatArray) -> CoMReferenceSamples:
        """Reference at times t [s] since the path's start, from ``p_world_start`` (2,) [m]."""
        t = np.asarray(t_s, dtype=float)
        starts, motion, pos = self._tables()
        index = np.clip(np.searchsorted(starts, t, side="right") - 1, 0, len(starts) - 1)
        tau = np.clip(t - starts[index], 0.0, None)
        speed, heading0, rate = (motion[index, k].copy() for k in range(3))
        speed[t < 0] = 0.0
        tau[t < 0] = 0.0
        dx, dy, heading = arc(speed, heading0, rate, tau)
        direction = np.column_stack((np.cos(heading), np.sin(heading)))
        normal = np.column_stack((-np.sin(heading), np.cos(heading)))
        p = np.asarray(p_world_start, dtype=float)[:2] + pos[index] + np.column_stack((dx, dy))
        v = speed[:, None] * direction
        a = (speed * rate)[:, None] * normal
        return CoMReferenceSamples(p, v, a)

    def turned_rad(self, t_s: float) -> float:
        """How far the path has turned the facing at t [s since start] [rad] (0 before
        the start; the whole turn after the end)."""
        return turned_rad(self.segments, t_s)

    def moving_between(self, t0_s: float, t1_s: float) -> bool:
        """Whether the reference moves at some time in [t0, t1] [s since start]."""
        starts, motion, _ = self._tables()
        for i in range(len(self.segments)):
            moving = motion[i, 0] != 0.0 or motion[i, 2] != 0.0
            if starts[i] < t1_s and starts[i + 1] > t0_s and moving:
                return True
        return False

    def direction_at(self, t_s: float) -> FloatArray:
        """Unit-free reference velocity (2,) [m/s] at t (0 at rest)."""
        return self.sample(np.array([t_s]), np.zeros(2)).v_world_com[0]
