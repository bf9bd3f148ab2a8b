"""The walking state machine: step timing and which support holds the ZMP when.

Time is counted in control ticks (integers) so that every event falls on a tick.
The machine decides *when* feet lift and land; the MPC decides *where* they land.

Timeline while walking (P = transition + single support)::

    standing | initial DS (box) | ZMP on foot 0 ... | foot 1 lands, ZMP on foot 1 | ...
             t0                 a0                  a0 + P                        a0 + 2P

Support foot i holds the ZMP on ``(a0 + i P, a0 + (i+1) P]``: first a transition
of ``transition_s`` with both feet down, then single support while the other
foot swings to land at ``a0 + (i+1) P``. A stop makes one step land beside its
preceding foot (feet side by side at the nominal distance), after which the ZMP
is in the box around both feet again. Future steps turn towards ``heading_rad``
(set by the generator from the leader's path) by at most
``max_turn_per_step_rad`` per step; their yaw is fixed here, never optimised, so
the MPC stays a QP.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from cocarry.robot.description import Side, other_side
from cocarry.wpg.model import FloatArray
from cocarry.wpg.params import RobotParams, TimingParams

MODES = ("standing", "walking", "stopping")


@dataclass(frozen=True)
class FootPose:
    """A foot on the ground: sole centre and yaw in the world frame.

    Attributes:
        x_m: Sole centre x [m].
        y_m: Sole centre y [m].
        yaw_rad: Sole yaw [rad].
    """

    x_m: float
    y_m: float
    yaw_rad: float = 0.0

    @property
    def p_world_foot(self) -> FloatArray:
        """Sole centre (2,) [m]."""
        return np.array([self.x_m, self.y_m])

    def local(self, p_world: FloatArray | tuple[float, float]) -> tuple[float, float]:
        """A world point (2,) [m] in this foot's frame: (forward, lateral) from the sole
        centre [m]."""
        c, s = math.cos(self.yaw_rad), math.sin(self.yaw_rad)
        dx, dy = p_world[0] - self.x_m, p_world[1] - self.y_m
        return c * dx + s * dy, -s * dx + c * dy

    def offset(self, dx_m: float, dy_m: float) -> FootPose:
        """The pose displaced by (dx, dy) [m] in this foot's frame, same yaw."""
        c, s = math.cos(self.yaw_rad), math.sin(self.yaw_rad)
        return FootPose(
            self.x_m + c * dx_m - s * dy_m, self.y_m + s * dx_m + c * dy_m, self.yaw_rad
        )


def within_step_bounds(
    stance: FootPose, landing: FootPose, side: Side, robot: RobotParams
) -> FootPose:
    """``landing`` of the ``side`` foot moved into the step box of the ``stance`` foot (its
    frame: step length and lateral feet distance bounds), same yaw."""
    c, s = math.cos(stance.yaw_rad), math.sin(stance.yaw_rad)
    forward, lateral = stance.local((landing.x_m, landing.y_m))
    sign = 1.0 if side == "left" else -1.0
    forward = min(max(forward, robot.step_length_min_m), robot.step_length_max_m)
    lateral = sign * min(max(sign * lateral, robot.feet_distance_min_m), robot.feet_distance_max_m)
    return FootPose(
        stance.x_m + c * forward - s * lateral,
        stance.y_m + s * forward + c * lateral,
        landing.yaw_rad,
    )


def step_captures(
    p_world_dcm: FloatArray,
    stance: FootPose,
    swing: Side,
    robot: RobotParams,
    duration_s: float,
    omega_1_s: float,
) -> bool:
    """Whether a step of ``swing`` that lifts now can land under the DCM.

    With the ZMP held at ``z`` in the stance foot's ZMP box for ``duration_s`` (the
    swing), the DCM ``xi`` goes to ``z + (xi - z) exp(omega T)``
    (LIPM). The step captures it if, for some ``z`` of the box, that point falls where
    the ZMP can go once the foot is down: between the stance foot's box and the box of
    a landing within the step length bounds (eq. 14) and at most the nominal feet
    distance sideways, per axis of the stance foot. The nominal width, not the widest
    step (eq. 15), keeps the rest of the step bounds for a wrench that grows during the
    swing and for the steps after it (a sideways push ramping to 30 N lifted the foot
    with the DCM 5.9 cm from the stance foot, capturable by the widest step, and the
    walk diverged; a forward start lifts at 4.2 cm). A DCM midway between the feet is
    not captured (a lift-off then falls toward the swing side). ``p_world_dcm`` is the
    DCM shifted by the external wrench's ZMP offset (eq. 3): the point the ZMP must
    reach to hold it still [m].
    """
    r = np.array(stance.local(p_world_dcm))
    half = np.array([robot.zmp_half_length_m, robot.zmp_half_width_m])
    grow = math.exp(omega_1_s * duration_s)
    reach_lo, reach_hi = grow * r - (grow - 1.0) * half, grow * r + (grow - 1.0) * half
    # the stance box, the nominal landing's box and all between (the step bounds hold 0)
    width = robot.feet_distance_m
    lateral = (0.0, width) if swing == "left" else (-width, 0.0)
    land_lo = np.array([robot.step_length_min_m, lateral[0]]) - half
    land_hi = np.array([robot.step_length_max_m, lateral[1]]) + half
    return bool(np.all(reach_hi >= land_lo) and np.all(reach_lo <= land_hi))


@dataclass(frozen=True)
class SupportBox:
    """A ZMP box: centre, yaw and half extents (margins already removed).

    Attributes:
        p_world_centre: (2,) centre [m].
        yaw_rad: Box orientation [rad].
        half_x_m: Half length along the box x axis [m].
        half_y_m: Half width along the box y axis [m].
    """

    p_world_centre: FloatArray
    yaw_rad: float
    half_x_m: float
    half_y_m: float

    def local(self, p_world: FloatArray | tuple[float, float]) -> tuple[float, float]:
        """A world point (2,) [m] in the box's frame: (along x, along y) from its centre [m]."""
        c, s = math.cos(self.yaw_rad), math.sin(self.yaw_rad)
        p_x, p_y = np.asarray(p_world, dtype=float)[:2].tolist()
        d_x, d_y = p_x - self.p_world_centre[0], p_y - self.p_world_centre[1]
        return c * d_x + s * d_y, -s * d_x + c * d_y

    def violation_m(self, p_world_zmp: FloatArray) -> float:
        """How far a point (2,) [m] is outside the box (0 inside) [m]."""
        local = self.local(p_world_zmp)
        return float(max(abs(local[0]) - self.half_x_m, abs(local[1]) - self.half_y_m, 0.0))


def double_support_box(feet: dict[Side, FootPose], robot: RobotParams) -> SupportBox:
    """The box around both soles (the feet are assumed nearly parallel)."""
    left, right = feet["left"], feet["right"]
    yaw = math.atan2(
        math.sin(left.yaw_rad) + math.sin(right.yaw_rad),
        math.cos(left.yaw_rad) + math.cos(right.yaw_rad),
    )
    # on floats (called a few times per control tick)
    centre = np.array([0.5 * (left.x_m + right.x_m), 0.5 * (left.y_m + right.y_m)])
    c, s = math.cos(yaw), math.sin(yaw)
    d_x, d_y = left.x_m - right.x_m, left.y_m - right.y_m
    half_x = robot.zmp_half_length_m + 0.5 * abs(c * d_x + s * d_y)
    half_y = robot.zmp_half_width_m + 0.5 * abs(-s * d_x + c * d_y)
    return SupportBox(centre, yaw, half_x, half_y)


def recovery_swing(
    feet: dict[Side, FootPose], p_world_point: FloatArray, robot: RobotParams
) -> Side:
    """The foot a standing robot's recovery step lifts, for a point (the DCM under the
    wrench) that has left the box around both feet (2,) [m].

    Sideways (in the frame of the box around both feet) beyond a sole's outer edge, that
    foot steps out:
    the other cannot cross over it. Anywhere else (ahead, behind, between the feet, or
    over a sole beyond its ZMP margin), the foot nearer the point stays as the stance:
    the ZMP can then sit closest to the point while the other foot swings, and the
    point runs away least before the landing. (A G1 whose walk stopped with its DCM
    2 cm left of its left sole's centre, 1 mm beyond the ZMP margin of its 7 cm sole,
    lifted its left foot; the ZMP went to the right sole, 24 cm from the DCM, and the
    plan ran away within 0.6 s.)
    """
    box = double_support_box(feet, robot)
    d = box.local(p_world_point)[1]
    left_y = box.local(feet["left"].p_world_foot)[1]  # +half the feet distance
    if abs(d) > abs(left_y) + 0.5 * robot.sole_width_m:
        return "left" if d * left_y > 0 else "right"
    return "right" if d * left_y >= 0 else "left"


def support_hull(feet: list[FootPose], robot: RobotParams) -> FloatArray:
    """Convex hull (K, 2) [m], counter-clockwise, of the soles' ZMP boxes (margins removed)."""
    hx, hy = robot.zmp_half_length_m, robot.zmp_half_width_m
    corners = []
    for foot in feet:
        for dx, dy in ((hx, hy), (-hx, hy), (-hx, -hy), (hx, -hy)):
            p = foot.offset(dx, dy)
            corners.append((p.x_m, p.y_m))
    points = sorted(set(corners))

    def cross(o: tuple, a: tuple, b: tuple) -> float:
        return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])

    lower: list[tuple] = []
    upper: list[tuple] = []
    for pt in points:
        while len(lower) >= 2 and cross(lower[-2], lower[-1], pt) <= 0:
            lower.pop()
        lower.append(pt)
    for pt in reversed(points):
        while len(upper) >= 2 and cross(upper[-2], upper[-1], pt) <= 0:
            upper.pop()
        upper.append(pt)
    return np.array(lower[:-1] + upper[:-1])


def hull_violation_m(hull: FloatArray, p_world_zmp: FloatArray) -> float:
    """Distance [m] of a point (2,) outside a counter-clockwise convex polygon (0 inside)."""
    p = np.asarray(p_world_zmp)[:2]
    a, b = hull, np.roll(hull, -1, axis=0)
    edge = b - a
    outward = (edge[:, 0] * (p[1] - a[:, 1]) - edge[:, 1] * (p[0] - a[:, 0])) < 0
    if not np.any(outward):
        return 0.0
    t = np.clip(np.einsum("ij,ij->i", p - a, edge) / np.einsum("ij,ij->i", edge, edge), 0, 1)
    return float(np.min(np.linalg.norm(a + t[:, None] * edge - p, axis=1)))


def foot_box(foot: FootPose, robot: RobotParams) -> SupportBox:
    """The ZMP box of one sole."""
    return SupportBox(
        foot.p_world_foot, foot.yaw_rad, robot.zmp_half_length_m, robot.zmp_half_width_m
    )


@dataclass(frozen=True)
class StepSlot:
    """A support foot of the preview.

    Attributes:
        index: 0 for the current support foot, 1 for the next landing...
        side: Which foot.
        t_land_s: Landing time [s] (the current support's start for index 0).
        pose: The pose if fixed (on the ground, frozen, or a stop step), else None
            (the MPC chooses its position; yaw is ``yaw_rad``).
        yaw_rad: The foot's yaw [rad].
        is_stop: Whether it is the step that brings the feet side by side.
    """

    index: int
    side: Side
    t_land_s: float
    pose: FootPose | None
    yaw_rad: float
    is_stop: bool = False


@dataclass(frozen=True)
class SupportSchedule:
    """Which support holds the ZMP at each preview sample.

    Attributes:
        steps: The support feet appearing in the preview, by index (may be empty
            when standing).
        sample_step: (N,) index into ``steps`` for each sample, or -1 for the
            double-support box.
        box: The double-support box (used where ``sample_step == -1``), or None.
    """

    steps: tuple[StepSlot, ...]
    sample_step: np.ndarray
    box: SupportBox | None


class WalkingStateMachine:
    """Decides step timing: standing, walking, stopping; lift-offs and touchdowns.

    Args:
        robot: Robot figures (feet distance for stops and boxes).
        timing: Periods and phase durations.
        feet: Initial poses of both feet (on the ground).
    """

    def __init__(
        self, robot: RobotParams, timing: TimingParams, feet: dict[Side, FootPose]
    ) -> None:
        self.robot = robot
        self.timing = timing
        self.feet: dict[Side, FootPose] = dict(feet)
        self.mode = "standing"
        self.tick = 0
        self._tps = timing.ticks_per_sample
        self._P = timing.ticks(timing.step_period_s)
        self._tr = timing.ticks(timing.transition_s)
        self._freeze = timing.ticks(timing.freeze_before_touchdown_s)
        self.support_side: Side = "right"
        self.support_start = 0  # a0 [tick]
        self.walk_start = 0  # t0 [tick]
        self.steps_landed = 0
        self._steps_at_start = 0  # steps landed when the current walk started
        self.frozen_target: FootPose | None = None
        self.landing_shift_m = np.zeros(2)
        """A world shift (2,) of the stop step's landing [m]: the generator's capture
        adjustment (:meth:`WalkingPatternGenerator.update` ``dcm_error_m``)."""
        self.stop_centre_m: tuple[float, float] | None = None
        """The point the stop step's final feet centre on along their heading, world frame
        [m] (the generator's model DCM), within ``stop_centre_deadband_m``; None: the stop
        step lands beside the foot before it."""
        self.stop_centre_deadband_m = 0.0
        """How far the final feet's midpoint may stay from :attr:`stop_centre_m` [m]."""
        self.stop_capture_m: tuple[float, float] | None = None
        """Where the model's DCM will be once the stop step has landed, world frame [m]
        (the generator's forecast); the stop step lands sideways far enough out for its
        ZMP box to hold it, within the feet distance's bounds. None: at the nominal
        distance."""
        self.stop_index: int | None = None  # index of the stop step relative to support
        # yaw [rad] the future steps turn towards, at most max_turn_per_step_rad a step
        self.heading_rad = feet[self.support_side].yaw_rad

    # ----- queries -------------------------------------------------------------
    def t_s(self, tick: int | None = None) -> float:
        """Time of a tick (the current one by default) [s]."""
        return (self.tick if tick is None else tick) * self.timing.control_period_s

    @property
    def swing_side(self) -> Side | None:
        """The foot in the air now, or None."""
        if self.mode == "standing" or not self._in_single_support(self.tick):
            return None
        return other_side(self.support_side)

    def _in_single_support(self, tick: int) -> bool:
        return tick > self.support_start + self._tr and tick <= self.support_start + self._P

    @property
    def lift_off_tick(self) -> int:
        """Tick at which the current swing started (or starts)."""
        return self.support_start + self._tr

    @property
    def touchdown_tick(self) -> int:
        """Tick at which the next foot lands."""
        return self.support_start + self._P

    def phase(self) -> str:
        """``"double"`` or the stance side."""
        side = self.swing_side
        return "double" if side is None else other_side(side)

    @property
    def target_frozen(self) -> bool:
        """Whether the next landing position is no longer optimised."""
        return self.frozen_target is not None

    def needs_freeze(self) -> bool:
        """Whether the next landing must be frozen at this tick."""
        return (
            self.mode != "standing"
            and self.frozen_target is None
            and self.stop_index != 1
            and self.tick >= self.touchdown_tick - self._freeze
            and self.tick > self.lift_off_tick
        )

    # ----- commands ------------------------------------------------------------
    def start(self, first_swing: Side) -> None:
        """Begin walking at the next sample boundary; ``first_swing`` lifts first."""
        if self.mode != "standing":
            return
        self.walk_start = -(-self.tick // self._tps) * self._tps
        self.support_side = other_side(first_swing)
        self.support_start = (
            self.walk_start + self.timing.ticks(self.timing.initial_double_support_s) - self._tr
        )
        self.frozen_target = None
        self.stop_index = None
        self.mode = "walking"
        self._steps_at_start = self.steps_landed

    def stop(self) -> None:
        """Stop with the feet side by side as soon as the timing allows."""
        if self.mode != "walking":
            return
        if self.steps_landed == self._steps_at_start and self.tick <= self.lift_off_tick:
            self.mode = "standing"  # no foot of this walk has left the ground yet
            return
        self.stop_index = 2 if self.frozen_target is not None else 1
        self.mode = "stopping"

    @property
    def landed_this_walk(self) -> int:
        """How many steps of the current walk have landed."""
        return self.steps_landed - self._steps_at_start

    @property
    def before_first_lift_off(self) -> bool:
        """Whether the walk's first foot has not left the ground yet."""
        return (
            self.mode == "walking"
            and self.steps_landed == self._steps_at_start
            and self.tick < self.lift_off_tick
        )

    def postpone_first_lift_off(self) -> int:
        """Keep the ZMP free around both feet until the next sample end at least,
        before a walk's first step.

        Only before the first lift-off of a walk (in the initial double support or its
        last transition, whose ZMP box around the stance foot opens again around both
        feet). The whole step sequence moves by whole samples (so that every event
        still falls on a sample boundary): by one, or more if the transition is longer
        than a sample. Returns the delay [ticks] (0: not before the first lift-off).
        """
        if not self.before_first_lift_off:
            return 0
        tps = self._tps
        next_end = -(-(self.tick + 1) // tps) * tps  # the next sample end after this tick
        start = max(self.support_start + tps, next_end)
        delay = start - self.support_start
        self.support_start = start
        return delay

    def freeze(self, target: FootPose) -> None:
        """Stop optimising the next landing: it will be ``target``."""
        self.frozen_target = target

    def anchor(self, side: Side, pose: FootPose) -> None:
        """Replace a grounded foot's pose by a measured one."""
        self.feet[side] = pose

    def advance(self, landing: FootPose | None) -> Side | None:
        """Move one tick forward; returns the side that touched down at the new tick.

        Args:
            landing: Where the swing foot lands if it lands now (the frozen target
                or the stop step is used when set).
        """
        self.tick += 1
        if self.mode == "standing" or self.tick != self.touchdown_tick:
            return None
        side = other_side(self.support_side)
        if self.stop_index == 1:
            target = self.stop_pose(self.feet[self.support_side], side)
        elif self.frozen_target is not None:
            target = self.frozen_target
        else:
            target = landing if landing is not None else self.feet[side]
        self.feet[side] = target
        self.support_side = side
        self.support_start += self._P
        self.frozen_target = None
        self.steps_landed += 1
        if self.stop_index is not None:
            self.stop_index -= 1
            if self.stop_index == 0:
                self.mode = "standing"
                self.stop_index = None
        return side

    def _turn(self, yaw_rad: float) -> float:
        """The next step's yaw [rad]: towards ``heading_rad``, by at most the turn limit."""
        error = math.remainder(self.heading_rad - yaw_rad, 2.0 * math.pi)
        limit = self.robot.max_turn_per_step_rad
        return yaw_rad + min(max(error, -limit), limit)

    def stop_pose(self, preceding: FootPose, side: Side) -> FootPose:
        """Where a stop step of ``side`` lands: beside ``preceding`` at the nominal distance,
        moved along ``preceding``'s heading until the feet's midpoint is within the dead
        band of :attr:`stop_centre_m` (when set), and by :attr:`landing_shift_m`, within
        the step bounds (eq. 14)."""
        sign = 1.0 if side == "left" else -1.0
        out = sign * self._stop_width_m(preceding, sign)
        pose = preceding.offset(0.0, out)
        ahead = self._stop_centring_m(preceding, pose)
        if ahead != 0.0 or out != sign * self.robot.feet_distance_m:
            pose = within_step_bounds(
                preceding, preceding.offset(2.0 * ahead, out), side, self.robot
            )
        if not np.any(self.landing_shift_m):
            return pose
        shifted = FootPose(
            pose.x_m + float(self.landing_shift_m[0]),
            pose.y_m + float(self.landing_shift_m[1]),
            pose.yaw_rad,
        )
        return within_step_bounds(preceding, shifted, side, self.robot)

    def _stop_width_m(self, preceding: FootPose, sign: float) -> float:
        """How far sideways from ``preceding`` the stop step lands [m]: the nominal feet
        distance, or far enough out for the landed sole's ZMP box to reach the DCM
        forecast once it has landed (:attr:`stop_capture_m`), at most the largest feet
        distance. (A G1 whose walk stopped with its sideways sway at its fastest,
        0.41 m/s, landed its stop step beside the stance foot; its DCM ran 2 cm past that
        foot's ZMP bound while the ZMP moved onto it, and it fell.)"""
        nominal = self.robot.feet_distance_m
        if self.stop_capture_m is None:
            return nominal
        lateral = sign * preceding.local(self.stop_capture_m)[1]
        needed = lateral - self.robot.zmp_half_width_m
        return min(max(nominal, needed), self.robot.feet_distance_max_m)

    def _stop_centring_m(self, preceding: FootPose, beside: FootPose) -> float:
        """How far the midpoint of ``preceding`` and the stop step ``beside`` it must move
        along ``preceding``'s heading [m] to come within the dead band of
        :attr:`stop_centre_m` (0 when unset or already within)."""
        if self.stop_centre_m is None:
            return 0.0
        cx, cy = self.stop_centre_m
        mx, my = 0.5 * (preceding.x_m + beside.x_m), 0.5 * (preceding.y_m + beside.y_m)
        along = (cx - mx) * math.cos(preceding.yaw_rad) + (cy - my) * math.sin(preceding.yaw_rad)
        excess = abs(along) - self.stop_centre_deadband_m
        return math.copysign(excess, along) if excess > 0.0 else 0.0

    def physical_support(self, tick: int, landing: FootPose | None) -> SupportBox:
        """The ZMP box of the feet on the ground at ``tick`` (this tick or later in the
        current step): the stance sole in single support, else the box around both
        soles (with the swing foot at ``landing`` at its touchdown tick)."""
        a0 = self.support_start
        if self.mode != "standing" and a0 + self._tr < tick < a0 + self._P:
            return foot_box(self.feet[self.support_side], self.robot)
        feet = dict(self.feet)
        if self.mode != "standing" and tick >= a0 + self._P:
            side = other_side(self.support_side)
            if self.stop_index == 1:
                feet[side] = self.stop_pose(self.feet[self.support_side], side)
            elif self.frozen_target is not None:
                feet[side] = self.frozen_target
            elif landing is not None:
                feet[side] = landing
        return double_support_box(feet, self.robot)

    # ----- the preview ---------------------------------------------------------
    def schedule(self, sample_ticks: np.ndarray) -> SupportSchedule:
        """The support at each preview sample end (ticks, increasing)."""
        n = len(sample_ticks)
        robot = self.robot
        if self.mode == "standing":
            return SupportSchedule((), np.full(n, -1), double_support_box(self.feet, robot))
        a0, P = self.support_start, self._P
        index = np.where(sample_ticks <= a0, -1, (sample_ticks - a0 + P - 1) // P - 1)
        last = int(index.max())
        steps: list[StepSlot] = []
        side = self.support_side
        fixed: FootPose = self.feet[side]  # the latest fixed foot (a stop step follows one)
        yaw = fixed.yaw_rad
        stop_feet: dict[Side, FootPose] = {}
        box = double_support_box(self.feet, robot) if index.min() < 0 else None
        for i in range(0, max(last, 0) + 1):
            t_land = self.t_s(a0 + i * P)
            is_stop = self.stop_index is not None and i == self.stop_index
            pose: FootPose | None = None
            if i == 0:
                pose = self.feet[side]
            elif is_stop:
                pose = self.stop_pose(fixed, side)
                stop_feet = {other_side(side): fixed, side: pose}
            elif i == 1 and self.frozen_target is not None:
                pose = self.frozen_target
            if pose is not None:
                fixed = pose
                yaw = pose.yaw_rad
            else:
                yaw = self._turn(yaw)
            steps.append(StepSlot(i, side, t_land, pose, yaw, is_stop))
            if is_stop:
                break
            side = other_side(side)
        if self.stop_index is not None and stop_feet:
            after = index >= self.stop_index
            box = double_support_box(stop_feet, robot)
            index = np.where(after, -1, index)
        return SupportSchedule(tuple(steps), index.astype(int), box)
