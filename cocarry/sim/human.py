"""A simulated human partner holding the far end of the carried object.

The human is part of the environment: its hands may be driven kinematically,
and what it does to the object is a force at its grip, applied to the object
body every physics step. The model has two layers:

* **Body admittance** (intention + compliance). The human's body moves in the
  horizontal plane with velocity ``v_body`` following
  ``M_h dv_body/dt + B_h (v_body - v_intent(t)) = -f_xy``, where ``v_intent``
  is its intention (a path of segments of speed, heading and duration; speed 0
  is a stop) and ``f`` the force it applies to the object (so ``-f`` is the
  object's reaction on the human). With ``v_intent = 0`` the human follows
  whatever the object does (the robot leads); with a path it leads, slowed
  down by the robot's resistance. At steady state ``f_xy = B_h (v_intent - v_body)``.
* **Hand impedance**. The hand is a point fixed to the body at the grip's
  initial horizontal offset; the force on the object is
  ``f = K_h (p_hand - p_grip) + D_h (v_hand - v_grip) + [0, 0, share m g]``.
  Once the intention has started, the hand height follows a vertical
  admittance ``B_z dz_hand/dt = share m g - f_z``: the human carries its share
  of the weight and goes along when the robot raises or lowers its end (before,
  the hand holds its height: the object rests, the robot squeezes and lifts).

* **A deliberate push** (optional, :attr:`HumanPartner.push_n`): the hand adds a
  force to its grip force while the legs take its reaction (the body's admittance
  does not feel it): the human pushes sideways and keeps its course.

* **Turning with the load.** A human who follows (no intention of its own: a path
  segment of speed 0 that does not turn) turns with the object it holds, as a person
  holding the end of a table turns with it: once the object's yaw is more than
  :attr:`HumanParams.follow_turn_deadband_rad` away from the facing it had against the
  object when it last led (or at the start), the body turns back to that relative
  facing at up to :attr:`HumanParams.follow_turn_rate_radps`, about the hand (which
  stays where it is). A human who leads turns only where its path turns.

* **Steered** (optional, :meth:`HumanPartner.steer`): an outside source -- a person at
  the keyboard of the live viewer (:mod:`cocarry.live`) -- sets the intended velocity,
  which then replaces the path. A mouse dragging the hand moves it away from its place on
  the body (:attr:`HumanPartner.hand_drag_m`): the hand spring pulls the object after it.

* **Force mode** (optional). With a force profile (segments ramping a
  horizontal force, for sustained pushes and pulls) the human applies that
  force exactly: its hand follows the grip (no horizontal spring) and the
  profile's force is added.

The intention and the force profile start when :meth:`HumanPartner.start` is
called (the runner starts them with the carry) or after ``start_delay_s``.

Sign convention: ``force_on_object_n`` is the force the human applies to the
object, world frame [N]; a human ahead of the robot (+x) pulling the robot
forward applies +x.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from cocarry.errors import InvalidValueError
from cocarry.spatial import turned_rad, xyz

GRAVITY_M_S2 = 9.81


@dataclass(frozen=True)
class PathSegment:
    """One piece of a walking intention.

    Attributes:
        speed_mps: Walking speed [m/s] (0 for a stop).
        heading_rad: Walking direction in the world frame at the segment's start [rad]
            (0 = +x).
        duration_s: Duration of the segment [s].
        turn_rad: How far the walking direction and the human's facing turn over the
            segment, at a constant rate [rad] (an arc; with speed 0, on the spot).
    """

    speed_mps: float
    heading_rad: float
    duration_s: float
    turn_rad: float = 0.0

    def __post_init__(self) -> None:
        if not self.duration_s > 0:
            raise InvalidValueError("PathSegment.duration_s", self.duration_s, "> 0 [s]")
        if not self.speed_mps >= 0:
            raise InvalidValueError("PathSegment.speed_mps", self.speed_mps, ">= 0 [m/s]")


@dataclass(frozen=True)
class ForceRamp:
    """One piece of a force profile: ramp linearly to ``force_n`` over ``duration_s``.

    Attributes:
        force_n: Horizontal force at the end of the segment [N] (along ``heading_rad``).
        heading_rad: Direction of the force in the world frame [rad].
        duration_s: Ramp (or hold) duration [s].
    """

    force_n: float
    heading_rad: float
    duration_s: float

    def __post_init__(self) -> None:
        if not self.duration_s > 0:
            raise InvalidValueError("ForceRamp.duration_s", self.duration_s, "> 0 [s]")

    def force_xy_n(self) -> tuple[float, float]:
        """The horizontal force at the segment's end, world frame (x, y) [N]."""
        return (
            float(self.force_n * np.cos(self.heading_rad)),
            float(self.force_n * np.sin(self.heading_rad)),
        )


def profile_force(profile: tuple[ForceRamp, ...], t_s: float) -> np.ndarray:
    """Horizontal force of a profile at ``t_s`` [N] (0 before, last value held after)."""
    if t_s < 0 or not profile:
        return np.zeros(2)
    start, previous = 0.0, None
    for seg in profile:
        if t_s < start + seg.duration_s:
            alpha = (t_s - start) / seg.duration_s
            px, py = previous.force_xy_n() if previous is not None else (0.0, 0.0)
            tx, ty = seg.force_xy_n()
            return np.array([(1 - alpha) * px + alpha * tx, (1 - alpha) * py + alpha * ty])
        start += seg.duration_s
        previous = seg
    return np.array(profile[-1].force_xy_n())


def segment_at(path: tuple[PathSegment, ...], t_s: float) -> tuple[PathSegment, float] | None:
    """The segment walked at ``t_s`` [s] from the path's start and the time it started
    [s]; None before the start and after the end."""
    start = 0.0
    for seg in path:
        if start <= t_s < start + seg.duration_s:
            return seg, start
        start += seg.duration_s
    return None


def path_velocity(path: tuple[PathSegment, ...], t_s: float) -> np.ndarray:
    """Intended horizontal velocity at time ``t_s`` [m/s] (zero after the path ends)."""
    found = segment_at(path, t_s)
    if found is None:
        return np.zeros(2)
    seg, start = found
    h = seg.heading_rad + seg.turn_rad * (t_s - start) / seg.duration_s
    return np.array([seg.speed_mps * np.cos(h), seg.speed_mps * np.sin(h)])


@dataclass(frozen=True)
class HumanParams:
    """Compliance of the simulated human.

    Attributes:
        admittance_mass_kg: Virtual mass of the body admittance M_h [kg].
        admittance_damping_n_s_per_m: Damping of the body admittance B_h [N s/m].
        hand_stiffness_n_per_m: Hand spring K_h, per world axis [N/m].
        hand_damping_n_s_per_m: Hand damper D_h, per world axis [N s/m].
        weight_share: Fraction of the object's weight the human supports [-].
        max_force_n: Force norm the human never exceeds [N].
        start_delay_s: Time before the intention starts [s].
        vertical_damping_n_s_per_m: Damping of the hand-height admittance B_z [N s/m].
        follow_turn_deadband_rad: A following human turns with the object once its
            facing is this far from its facing relative to the object when it last led [rad]
            (it turns until within a tenth of that); None: it never does.
        follow_turn_rate_radps: How fast it turns then [rad/s].
    """

    admittance_mass_kg: float = 10.0
    admittance_damping_n_s_per_m: float = 100.0
    hand_stiffness_n_per_m: tuple[float, float, float] = (800.0, 800.0, 800.0)
    hand_damping_n_s_per_m: tuple[float, float, float] = (60.0, 60.0, 60.0)
    weight_share: float = 0.5
    max_force_n: float = 200.0
    start_delay_s: float = 0.0
    vertical_damping_n_s_per_m: float = 150.0
    follow_turn_deadband_rad: float | None = math.radians(5.0)
    follow_turn_rate_radps: float = math.radians(30.0)

    def __post_init__(self) -> None:
        for name in (
            "admittance_mass_kg",
            "admittance_damping_n_s_per_m",
            "max_force_n",
            "vertical_damping_n_s_per_m",
            "follow_turn_rate_radps",
        ):
            if not getattr(self, name) > 0:
                raise InvalidValueError(f"HumanParams.{name}", getattr(self, name), "> 0")
        if not 0.0 <= self.weight_share <= 1.0:
            raise InvalidValueError("HumanParams.weight_share", self.weight_share, "in [0, 1]")
        band = self.follow_turn_deadband_rad
        if band is not None and not 0.0 < band < math.pi:
            raise InvalidValueError(
                "HumanParams.follow_turn_deadband_rad", band, "in (0, pi) [rad], or None"
            )


@dataclass
class HumanLog:
    """What the human did, one row per physics step (lists of arrays, appended)."""

    time_s: list[float] = field(default_factory=list)
    p_world_body_m: list[np.ndarray] = field(default_factory=list)
    v_world_body_mps: list[np.ndarray] = field(default_factory=list)
    v_intent_mps: list[np.ndarray] = field(default_factory=list)
    p_world_hand_m: list[np.ndarray] = field(default_factory=list)
    force_on_object_n: list[np.ndarray] = field(default_factory=list)

    def arrays(self) -> dict[str, np.ndarray]:
        """The log as arrays, one row per sample."""
        return {k: np.array(v) for k, v in self.__dict__.items()}


class HumanPartner:
    """The human's state and its force on the object (see the module docstring)."""

    def __init__(
        self,
        params: HumanParams,
        path: tuple[PathSegment, ...],
        p_world_grip_m: np.ndarray,
        heading_rad: float,
        object_mass_kg: float,
        body_offset_m: float = 0.35,
        log_every: int = 5,
        force_profile: tuple[ForceRamp, ...] = (),
    ) -> None:
        """Place the human ``body_offset_m`` behind its grip along ``heading_rad``.

        Args:
            params: Compliance parameters.
            path: Intention (segments start after ``params.start_delay_s``).
            p_world_grip_m: Initial grip position on the object, world frame [m].
            heading_rad: Direction the human faces [rad] (pi when facing the robot
                at -x from a grip on the +x end).
            object_mass_kg: Mass of the carried object [kg].
            body_offset_m: Horizontal distance from the body centre to the hand [m].
            log_every: Log one sample every this many physics steps.
            force_profile: Horizontal force to apply (force mode), or empty.
        """
        self.params = params
        self.path = path
        self.force_profile = force_profile
        self.start_s = params.start_delay_s
        self.heading_rad = heading_rad
        """The direction the human faces now [rad]: the start's, turned by the path."""
        self._heading_start_rad = heading_rad
        self._follow_turn_rad = 0.0  # how far following the object has turned it [rad]
        self._facing_on_object_rad: float | None = None  # facing - object yaw at the start
        self._turning_with_object = False
        self._body_offset_m = body_offset_m
        self.object_mass_kg = object_mass_kg
        facing = np.array([np.cos(heading_rad), np.sin(heading_rad)])
        self.p_world_body_m = np.asarray(p_world_grip_m[:2], dtype=float) - body_offset_m * facing
        self.v_world_body_mps = np.zeros(2)
        self.hand_offset_m = np.append(body_offset_m * facing, 0.0)
        self.hand_height_m = float(p_world_grip_m[2])
        self.force_on_object_n = np.zeros(3)
        self.push_n = np.zeros(3)
        """A deliberate push the hand adds to its grip force, world frame [N]; the legs
        take its reaction, so the body keeps its course (set by the world)."""
        self.steered_mps: np.ndarray | None = None
        """The intended velocity set by :meth:`steer`, world frame [m/s], or None (the path)."""
        self.hand_drag_m = np.zeros(3)
        """How far someone has pulled the hand from its place on the body, world frame [m]
        (a mouse drag in the live viewer); the hand spring pulls the object after it."""
        self.log = HumanLog()
        self._stiffness = xyz(params.hand_stiffness_n_per_m)
        self._damping = xyz(params.hand_damping_n_s_per_m)
        self._support_n = params.weight_share * object_mass_kg * GRAVITY_M_S2
        self._log_every = log_every
        self._steps = 0

    @property
    def p_world_hand_m(self) -> np.ndarray:
        """Hand position, world frame [m]: its place on the body, moved by a drag."""
        bx, by = self.p_world_body_m.tolist()
        return np.array(self._hand_at(bx, by))

    def _hand_at(self, bx: float, by: float) -> tuple[float, float, float]:
        """The hand's position for the body's centre at ``(bx, by)``, world frame [m]: its
        place on the body, moved by a drag, at its height."""
        (ox, oy, oz), (dx, dy, dz) = self.hand_offset_m.tolist(), self.hand_drag_m.tolist()
        return ox + dx + bx, oy + dy + by, oz + dz + self.hand_height_m

    def _face(self, heading_rad: float) -> None:
        """Turn the body to face ``heading_rad`` [rad]; the hand turns with it about the
        body's centre."""
        if heading_rad == self.heading_rad:
            return
        self.heading_rad = heading_rad
        facing = np.array([np.cos(heading_rad), np.sin(heading_rad)])
        self.hand_offset_m = np.append(self._body_offset_m * facing, 0.0)

    def _turn_with_object(self, t_s: float, dt_s: float, object_yaw_rad: float) -> None:
        """Turn a following human back toward its starting facing relative to the object
        (see the module docstring), about its hand: the body moves so that the hand stays
        where it is."""
        band = self.params.follow_turn_deadband_rad
        if band is None:
            return
        if self._facing_on_object_rad is None or self.force_profile or self._leading(t_s):
            # leading, it faces where its path goes; it keeps that facing on the object
            self._facing_on_object_rad = self.heading_rad - object_yaw_rad
            self._turning_with_object = False
            return
        error = math.remainder(
            object_yaw_rad + self._facing_on_object_rad - self.heading_rad, math.tau
        )
        if abs(error) > band:
            self._turning_with_object = True
        elif abs(error) < 0.1 * band:
            self._turning_with_object = False
        if not self._turning_with_object:
            return
        step = self.params.follow_turn_rate_radps * dt_s
        turn = min(max(error, -step), step)
        self._follow_turn_rad += turn
        # about the hand: the body swings round it as the hand offset turns
        (ox, oy, _), c, s = self.hand_offset_m.tolist(), math.cos(turn), math.sin(turn)
        bx, by = self.p_world_body_m.tolist()
        self.p_world_body_m = np.array([bx + ox - (c * ox - s * oy), by + oy - (s * ox + c * oy)])
        self._face(self.heading_rad + turn)

    def _leading(self, t_s: float) -> bool:
        """Whether the human has an intention of its own at ``t_s`` [s]: its path moves or
        turns there."""
        found = segment_at(self.path, t_s - self.start_s)
        return found is not None and (found[0].speed_mps > 0.0 or found[0].turn_rad != 0.0)

    def start(self, t_s: float) -> None:
        """Start the intention (and force profile) at time ``t_s`` [s]."""
        self.start_s = t_s

    def steer(self, v_world_mps: np.ndarray | tuple[float, float]) -> None:
        """Set the intended horizontal velocity from outside, world frame [m/s]: it
        replaces the path from now on, and takes effect once the intention has started
        (:meth:`start`; before it, the human holds still as with a path).

        Raises:
            InvalidValueError: not two finite numbers.
        """
        v = np.asarray(v_world_mps, dtype=float)
        if v.shape != (2,) or not np.all(np.isfinite(v)):
            raise InvalidValueError("HumanPartner.steer v_world_mps", v_world_mps, "2 finite [m/s]")
        self.steered_mps = v.copy()

    def intent(self, t_s: float) -> np.ndarray:
        """Intended horizontal velocity [m/s]."""
        if self.steered_mps is not None:
            return self.steered_mps.copy() if t_s >= self.start_s else np.zeros(2)
        return path_velocity(self.path, t_s - self.start_s)

    def step(
        self, t_s: float, dt_s: float, p_world_grip_m: np.ndarray, v_world_grip_mps: np.ndarray
    ) -> np.ndarray:
        """Advance the human by ``dt_s`` and return its force on the object, world frame [N]."""
        self.advance(
            t_s,
            dt_s,
            np.asarray(p_world_grip_m, dtype=float).tolist(),
            np.asarray(v_world_grip_mps, dtype=float).tolist(),
        )
        return self.force_on_object_n

    def advance(
        self,
        t_s: float,
        dt_s: float,
        p_world_grip_m: Sequence[float],
        v_world_grip_mps: Sequence[float],
        object_yaw_rad: float | None = None,
    ) -> tuple[float, float, float]:
        """:meth:`step` on plain floats, the world's call at every physics step: the grip's
        position [m] and velocity [m/s], world frame, in; the force on the object (x, y, z),
        world frame [N], out (also in :attr:`force_on_object_n`).

        The state stays in the public arrays (``p_world_body_m``...), written anew at the
        end; the arithmetic is done on Python floats, element by element in the order of
        the vector expressions of the module docstring (a few tiny numpy arrays per
        physics step cost more than the physics of the human itself). ``object_yaw_rad``
        [rad], when given, is the held object's yaw, which a following human turns with
        (about its hand: that turn moves the body, not the hand).
        """
        p = self.params
        gx, gy, gz = p_world_grip_m
        vgx, vgy, vgz = v_world_grip_mps
        if self.steered_mps is None and t_s >= self.start_s and object_yaw_rad is not None:
            self._turn_with_object(t_s, dt_s, object_yaw_rad)
        facing_before = self.heading_rad
        if self.steered_mps is None and t_s >= self.start_s:
            self._face(
                self._heading_start_rad
                + turned_rad(self.path, t_s - self.start_s)
                + self._follow_turn_rad
            )
        turn_rate = float(self.heading_rad - facing_before) / dt_s  # [rad/s]
        ox, oy, _ = self.hand_offset_m.tolist()
        if self.force_profile:
            # force mode: the hand rides on the grip and pushes with the profile
            bx, by = gx - ox, gy - oy
            vbx, vby = vgx, vgy
        else:
            bx, by = self.p_world_body_m.tolist()
            vbx, vby = self.v_world_body_mps.tolist()
        # the hand: on the body (moved by a drag), with its velocity, a turning body
        # carrying it round its centre
        hx, hy, hz = self._hand_at(bx, by)
        vhx, vhy, vhz = vbx - turn_rate * oy, vby + turn_rate * ox, 0.0
        # f = K_h (p_hand - p_grip) + D_h (v_hand - v_grip) + [0, 0, share m g] + push
        (kx, ky, kz), (cx, cy, cz) = self._stiffness, self._damping
        px, py, pz = self.push_n.tolist()
        fx = kx * (hx - gx) + cx * (vhx - vgx) + px
        fy = ky * (hy - gy) + cy * (vhy - vgy) + py
        fz = kz * (hz - gz) + cz * (vhz - vgz) + self._support_n + pz
        if self.force_profile:
            fx, fy = profile_force(self.force_profile, t_s - self.start_s).tolist()
        force = np.array([fx, fy, fz])
        norm = math.sqrt(force @ force)
        if norm > p.max_force_n:
            force *= p.max_force_n / norm
            fx, fy, fz = force.tolist()
        self.force_on_object_n = force
        # in force mode the body goes along with the grip, as it intends
        v_intent = np.array([vbx, vby]) if self.force_profile else self.intent(t_s)
        vix, viy = v_intent.tolist()
        # the reaction of the grip force moves the body, but for the deliberate push
        b, m = p.admittance_damping_n_s_per_m, p.admittance_mass_kg
        vbx += (b * (vix - vbx) - (fx - px)) / m * dt_s
        vby += (b * (viy - vby) - (fy - py)) / m * dt_s
        self.v_world_body_mps = np.array([vbx, vby])
        self.p_world_body_m = np.array([bx + vbx * dt_s, by + vby * dt_s])
        if t_s >= self.start_s:
            self.hand_height_m += (self._support_n - fz) / p.vertical_damping_n_s_per_m * dt_s
        if self._steps % self._log_every == 0:
            log = self.log
            log.time_s.append(t_s)
            log.p_world_body_m.append(self.p_world_body_m.copy())
            log.v_world_body_mps.append(self.v_world_body_mps.copy())
            log.v_intent_mps.append(v_intent)
            log.p_world_hand_m.append(self.p_world_hand_m)
            log.force_on_object_n.append(force.copy())
        self._steps += 1
        return fx, fy, fz
