"""The dangerous-force monitor: when the partner's force is more than a walk can hold.

The paper names an automatic switch to a safer behaviour as future work. Under a steady
wrench ``h`` at the CoM the ZMP of eq. 3 sits ``offset(h)`` away from the CoM's ground
point (:func:`cocarry.wpg.model.zmp_offset_m`: ``c_z f / (m g)`` and the moments' share).
A walk puts that ZMP inside one sole for each single support: the offset uses up part
of the sole's ZMP band (the sole's half-size less its margin, per axis of the feet's
heading), and what is left is all the gait has to move the ZMP from foot to foot and to
correct the sway. On Talos a sideways force of 35 N leaves no band at all; the envelope
campaigns (``docs/campaign-envelope``) lost most of their hand-grasp carries under
sideways pushes of 20-30 N, all of them while stepping. Standing, the same force moves
the ZMP by the same few centimetres inside a support as wide as the stance, which holds
it with room to spare.

So the monitor compares the offset with the single-support band: its *load* is the
larger ratio of the two axes (1: the ZMP at the band's edge before any gait motion).
Above :attr:`ForceMonitorParams.brace_load` for :attr:`ForceMonitorParams.confirm_s`,
the robot *braces*: it stops walking and stands, leaning against the force (eq. 3 in the
standing ZMP model; a leader's path waits), whatever its role; below
:attr:`ForceMonitorParams.release_load` for :attr:`ForceMonitorParams.release_s`, it
takes up its role again. The two thresholds and the delays make a hysteresis, so that a
force about the bound does not make it start and stop at the stepping rate. A force the
stance cannot hold either is the walking generator's business: a braced robot is a
standing leader, which steps when its stance cannot hold its DCM
(``WalkingPatternGenerator._outside_stance``).

A leader has a second bound: the force it may exchange with its partner (eq. 21's,
the scenario's ``leader_max_force_n``). A partner who pushes or pulls harder than that
for :attr:`ForceMonitorParams.yield_s` disagrees with where the robot leads; the monitor
says so (:attr:`ForceAssessment.over_bound`) and the carrying FSM makes a leader yield:
it follows.

The monitor reads the gait-averaged wrench the walking decisions read (the robot's own
sway, at the stepping rate, averaged out), so that it judges the partner's force, not
the robot's rocking.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from cocarry.errors import InvalidValueError, require_positive
from cocarry.wpg.model import zmp_offset_m
from cocarry.wpg.params import RobotParams


@dataclass(frozen=True)
class ForceMonitorParams:
    """When the monitor braces and when it lets go.

    Attributes:
        enabled: Whether the monitor acts (False: it only reports the load).
        brace_load: Load (offset over the single-support ZMP band, larger axis) above
            which the robot braces [-], in (0, 1].
        release_load: Load below which a braced robot takes up its role again [-], below
            ``brace_load``.
        confirm_s: How long the load must stay above ``brace_load`` before bracing [s].
        release_s: How long it must stay below ``release_load`` before letting go [s].
        yield_s: How long the horizontal force must exceed the leader's bound before
            the monitor reports it [s].
    """

    enabled: bool = True
    brace_load: float = 0.6
    release_load: float = 0.35
    confirm_s: float = 0.2
    release_s: float = 1.5
    yield_s: float = 0.5

    def __post_init__(self) -> None:
        if not 0.0 < self.brace_load <= 1.0:
            raise InvalidValueError("brace_load", self.brace_load, "in (0, 1]")
        if not 0.0 < self.release_load < self.brace_load:
            raise InvalidValueError(
                "release_load", self.release_load, f"in (0, brace_load = {self.brace_load})"
            )
        require_positive("confirm_s", self.confirm_s)
        require_positive("release_s", self.release_s)
        require_positive("yield_s", self.yield_s)


@dataclass(frozen=True)
class ForceAssessment:
    """One tick's judgement of the partner's force.

    Attributes:
        load: Offset of eq. 3 over the single-support ZMP band, larger axis [-].
        offset_feet_m: That offset in the feet's heading frame (forward, left) [m].
        brace: Whether the robot must brace now.
        cause: Why it started or stopped bracing on this tick, with the numbers; None
            when nothing changed.
        over_bound: Whether the horizontal force has exceeded the leader's bound for
            ``yield_s`` (a leader must yield).
        over_bound_cause: Why, with the numbers, while ``over_bound``; else None.
    """

    load: float
    offset_feet_m: tuple[float, float]
    brace: bool
    cause: str | None
    over_bound: bool = False
    over_bound_cause: str | None = None


class _Persistence:
    """How long a condition has held without a break."""

    def __init__(self) -> None:
        self._since_s: float | None = None

    def lasted(self, t_s: float, holds: bool, duration_s: float) -> bool:
        """Whether the condition, ``holds`` at ``t_s`` [s], has held for ``duration_s`` [s]."""
        if not holds:
            self._since_s = None
            return False
        if self._since_s is None:
            self._since_s = t_s
        return t_s - self._since_s >= duration_s - 1e-9


class ForceMonitor:
    """Judges the partner's wrench against what a single support holds (module docstring).

    Usage per control tick: ``a = monitor.update(t_s, h_world_com, feet_heading_rad)``.
    """

    def __init__(
        self,
        robot: RobotParams,
        params: ForceMonitorParams | None = None,
        leader_bound_n: float = math.inf,
    ) -> None:
        self.robot = robot
        self.params = params or ForceMonitorParams()
        if not leader_bound_n > 0.0:  # (inf: no bound)
            raise InvalidValueError("leader_bound_n", leader_bound_n, "a number > 0 [N]")
        self.leader_bound_n = leader_bound_n
        """The horizontal force a leader may exchange with its partner (eq. 21) [N]."""
        self.band_m = (robot.zmp_half_length_m, robot.zmp_half_width_m)
        """The single-support ZMP band's half-size, forward and sideways [m] (the sole's
        ZMP box, which :class:`RobotParams` keeps positive)."""
        self.bracing = False
        self._above = _Persistence()
        self._below = _Persistence()
        self._over = _Persistence()

    def load(
        self, h_world_com: np.ndarray, feet_heading_rad: float
    ) -> tuple[float, tuple[float, float]]:
        """The load of a wrench (6,) at the CoM (world axes) and its offset in the feet's
        frame (forward, left) [m]."""
        off = zmp_offset_m(
            np.asarray(h_world_com, dtype=float), self.robot.mass_kg, self.robot.com_height_m
        )
        c, s = math.cos(feet_heading_rad), math.sin(feet_heading_rad)
        fwd = c * float(off[0]) + s * float(off[1])
        left = -s * float(off[0]) + c * float(off[1])
        return max(abs(fwd) / self.band_m[0], abs(left) / self.band_m[1]), (fwd, left)

    def update(
        self, t_s: float, h_world_com: np.ndarray, feet_heading_rad: float
    ) -> ForceAssessment:
        """One tick: the load of ``h_world_com`` and whether to brace (with hysteresis)."""
        load, offset = self.load(h_world_com, feet_heading_rad)
        p = self.params
        cause = None
        above = self._above.lasted(t_s, load > p.brace_load, p.confirm_s)
        below = self._below.lasted(t_s, load < p.release_load, p.release_s)
        force = math.hypot(float(h_world_com[0]), float(h_world_com[1]))
        over = self._over.lasted(t_s, p.enabled and force > self.leader_bound_n, p.yield_s)
        text = (
            f"eq. 3 ZMP offset ({offset[0] * 100:+.1f}, {offset[1] * 100:+.1f}) cm in the feet's "
            f"frame, {load:.2f} of the single-support band ({self.band_m[0] * 100:.1f}, "
            f"{self.band_m[1] * 100:.1f}) cm"
        )
        if not self.bracing and p.enabled and above:
            self.bracing = True
            cause = f"force monitor: brace, {text} > {p.brace_load:.2f} for {p.confirm_s:.2f} s"
        elif self.bracing and below:
            self.bracing = False
            cause = f"force monitor: release, {text} < {p.release_load:.2f} for {p.release_s:.2f} s"
        over_cause = (
            f"force monitor: yield, interaction force {force:.1f} N > the leader's bound "
            f"{self.leader_bound_n:.1f} N for {p.yield_s:.2f} s"
            if over
            else None
        )
        return ForceAssessment(load, offset, self.bracing, cause, over, over_cause)
