"""Parameters of the walking pattern generator: robot, timing, weights, roles.

Every parameter set is a frozen dataclass validated at construction; a bad
value raises :class:`cocarry.errors.InvalidValueError` naming the field and its
valid range. Defaults suit Talos (90.27 kg, CoM at about 0.87 m, soles
0.22 x 0.13 m, feet 0.17 m apart); nothing in the generator assumes Talos:
pass your robot's figures.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from cocarry.errors import InvalidValueError, require_positive

GRAVITY_MPS2 = 9.81
"""Magnitude of gravity [m/s^2]."""

STEP_LENGTH_LIMIT_M = 1.0
"""Largest step length, forward or backward, a step bound may allow [m]."""


def _require_nonnegative(name: str, value: float) -> float:
    if not (isinstance(value, int | float) and math.isfinite(value) and value >= 0):
        raise InvalidValueError(name, value, "a finite number >= 0")
    return float(value)


def _require_ordered(name_lo: str, lo: float, name_hi: str, hi: float) -> None:
    if not lo <= hi:
        raise InvalidValueError(name_lo, lo, f"<= {name_hi} = {hi!r} (lower bound above upper)")


def _require_multiple(name: str, value: float, of_name: str, of: float) -> int:
    ratio = value / of
    count = round(ratio)
    if count < 1 or abs(ratio - count) > 1e-9:
        raise InvalidValueError(name, value, f"a positive integer multiple of {of_name} = {of!r}")
    return int(count)


@dataclass(frozen=True)
class RobotParams:
    """What the reduced model knows of the robot.

    Attributes:
        mass_kg: Total robot mass m [kg].
        com_height_m: Constant CoM height c_z above the ground [m].
        sole_length_m: Sole length along the foot x axis [m].
        sole_width_m: Sole width along the foot y axis [m].
        zmp_margin_x_m: Safety margin between the ZMP bound and the sole edge,
            along the foot x axis [m] (walking-facts: at least 0.025-0.03).
        zmp_margin_y_m: Same along the foot y axis [m].
        feet_distance_m: Nominal lateral distance between the sole centres when
            standing [m].
        feet_distance_min_m: Smallest lateral distance between the feet centres
            in a step, in the frame of the preceding foot [m].
        feet_distance_max_m: Largest lateral distance [m].
        step_length_min_m: Smallest (most backward) step displacement along the
            preceding foot's x axis [m] (negative = backwards).
        step_length_max_m: Largest forward step displacement [m].
        step_height_m: Apex height of the swing foot [m] (paper: 0.07).
        max_lean_m: Largest horizontal CoM-ZMP offset the robot can hold
            against a steady wrench [m]; a wrench that needs more is reported
            as not balanceable (eq. 3: offset = (c_z |f| + |n|)/(m g - f_z)).
        max_turn_per_step_rad: Largest yaw change of a foot relative to the
            preceding one [rad] when the feet turn towards a new heading.
    """

    mass_kg: float = 90.27
    com_height_m: float = 0.87
    sole_length_m: float = 0.22
    sole_width_m: float = 0.13
    zmp_margin_x_m: float = 0.03
    zmp_margin_y_m: float = 0.03
    feet_distance_m: float = 0.17
    feet_distance_min_m: float = 0.16
    feet_distance_max_m: float = 0.30
    step_length_min_m: float = -0.15
    step_length_max_m: float = 0.25
    step_height_m: float = 0.07
    max_lean_m: float = 0.25
    max_turn_per_step_rad: float = 0.3

    def __post_init__(self) -> None:
        for name in ("mass_kg", "com_height_m", "sole_length_m", "sole_width_m", "max_lean_m"):
            require_positive(name, getattr(self, name))
        for name in ("zmp_margin_x_m", "zmp_margin_y_m", "step_height_m", "max_turn_per_step_rad"):
            _require_nonnegative(name, getattr(self, name))
        if 2 * self.zmp_margin_x_m >= self.sole_length_m:
            raise InvalidValueError(
                "zmp_margin_x_m",
                self.zmp_margin_x_m,
                f"< sole_length_m / 2 = {self.sole_length_m / 2}",
            )
        if 2 * self.zmp_margin_y_m >= self.sole_width_m:
            raise InvalidValueError(
                "zmp_margin_y_m",
                self.zmp_margin_y_m,
                f"< sole_width_m / 2 = {self.sole_width_m / 2}",
            )
        require_positive("feet_distance_min_m", self.feet_distance_min_m)
        _require_ordered(
            "feet_distance_min_m",
            self.feet_distance_min_m,
            "feet_distance_max_m",
            self.feet_distance_max_m,
        )
        if not self.feet_distance_min_m <= self.feet_distance_m <= self.feet_distance_max_m:
            raise InvalidValueError(
                "feet_distance_m",
                self.feet_distance_m,
                f"in [feet_distance_min_m, feet_distance_max_m] = "
                f"[{self.feet_distance_min_m}, {self.feet_distance_max_m}]",
            )
        _require_ordered(
            "step_length_min_m", self.step_length_min_m, "step_length_max_m", self.step_length_max_m
        )
        for name in ("step_length_min_m", "step_length_max_m"):
            if not -STEP_LENGTH_LIMIT_M <= getattr(self, name) <= STEP_LENGTH_LIMIT_M:
                raise InvalidValueError(
                    name,
                    getattr(self, name),
                    f"in [-{STEP_LENGTH_LIMIT_M}, {STEP_LENGTH_LIMIT_M}] m (a human-sized stride)",
                )
        if not self.step_length_min_m <= 0.0 <= self.step_length_max_m:
            raise InvalidValueError(
                "step_length_min_m..step_length_max_m",
                (self.step_length_min_m, self.step_length_max_m),
                "an interval that contains 0 (the robot must be able to stop)",
            )

    def max_speeds_mps(self, step_period_s: float) -> tuple[float, float, float]:
        """Fastest steady walk the step bounds allow: forward, backward, sideways [m/s]."""
        lateral = 0.5 * (self.feet_distance_max_m - self.feet_distance_min_m)
        return (
            self.step_length_max_m / step_period_s,
            -self.step_length_min_m / step_period_s,
            lateral / step_period_s,
        )

    @property
    def zmp_half_length_m(self) -> float:
        """Half-length of the ZMP box in the sole frame, margins removed [m]."""
        return 0.5 * self.sole_length_m - self.zmp_margin_x_m

    @property
    def zmp_half_width_m(self) -> float:
        """Half-width of the ZMP box in the sole frame, margins removed [m]."""
        return 0.5 * self.sole_width_m - self.zmp_margin_y_m


@dataclass(frozen=True)
class TimingParams:
    """Sampling of the MPC and timing of the steps.

    All phase durations are integer multiples of the sample period, which is an
    integer multiple of the control period, so that every event falls on a tick.

    Attributes:
        control_period_s: Period of the online update (whole-body control) [s].
        sample_period_s: MPC sample period T [s] (paper's code: 0.1).
        horizon_samples: Number N of preview samples (paper's code: 16).
        single_support_s: Swing duration [s] (paper: 0.7).
        transition_s: Double-support transition after each touchdown [s]; the
            ZMP is already bound to the new foot (paper's code: 0.1).
        initial_double_support_s: Double support before the first lift-off [s]
            (paper's code: 0.3); its last ``transition_s`` binds the ZMP to the
            first stance foot.
        freeze_before_touchdown_s: The landing target stops being optimised this
            long before touchdown [s] (DESIGN.md: about 0.15).
        solve_period_s: The MPC is solved this often [s] (a multiple of the control
            period, at most the sample period; the paper: faster than 10 Hz), and at
            once when a walk starts or stops, a foot lands, or the role, the path or
            the equilibrium changes. In between, the last plan is sampled: the CoM
            follows the planned jerk of the interval that holds the tick. Every tick by
            default: at 40 Hz (0.025) the shipped ``blend --short`` falls.
        first_step_delay_max_s: A walk's first lift-off waits, a sample at a time, while
            that step could not capture the DCM under the wrench
            (:func:`cocarry.wpg.timing.step_captures`): the initial double support grows
            by at most this much [s] (a multiple of the sample period); 0: never waits
            (the paper's fixed timing).
    """

    control_period_s: float = 0.005
    sample_period_s: float = 0.1
    horizon_samples: int = 16
    single_support_s: float = 0.7
    transition_s: float = 0.1
    initial_double_support_s: float = 0.3
    freeze_before_touchdown_s: float = 0.15
    solve_period_s: float = 0.005
    first_step_delay_max_s: float = 1.0

    def __post_init__(self) -> None:
        require_positive("control_period_s", self.control_period_s)
        require_positive("sample_period_s", self.sample_period_s)
        if not (isinstance(self.horizon_samples, int) and self.horizon_samples >= 2):
            raise InvalidValueError("horizon_samples", self.horizon_samples, "an integer >= 2")
        _require_multiple(
            "sample_period_s", self.sample_period_s, "control_period_s", self.control_period_s
        )
        for name in ("single_support_s", "transition_s", "initial_double_support_s"):
            _require_multiple(name, getattr(self, name), "sample_period_s", self.sample_period_s)
        if self.initial_double_support_s < self.transition_s + self.sample_period_s - 1e-12:
            raise InvalidValueError(
                "initial_double_support_s",
                self.initial_double_support_s,
                f">= transition_s + sample_period_s = {self.transition_s + self.sample_period_s}",
            )
        _require_multiple(
            "solve_period_s", self.solve_period_s, "control_period_s", self.control_period_s
        )
        if self.solve_period_s > self.sample_period_s + 1e-12:
            raise InvalidValueError(
                "solve_period_s",
                self.solve_period_s,
                f"<= sample_period_s = {self.sample_period_s}",
            )
        _require_nonnegative("freeze_before_touchdown_s", self.freeze_before_touchdown_s)
        if self.first_step_delay_max_s != 0.0:
            _require_multiple(
                "first_step_delay_max_s",
                self.first_step_delay_max_s,
                "sample_period_s",
                self.sample_period_s,
            )
        if self.freeze_before_touchdown_s >= self.single_support_s:
            raise InvalidValueError(
                "freeze_before_touchdown_s",
                self.freeze_before_touchdown_s,
                f"< single_support_s = {self.single_support_s}",
            )

    def ticks(self, duration_s: float) -> int:
        """A duration [s] as a whole number of control periods."""
        return round(duration_s / self.control_period_s)

    @property
    def solve_period_ticks(self) -> int:
        """Control periods between two MPC solves."""
        return self.ticks(self.solve_period_s)

    @property
    def ticks_per_sample(self) -> int:
        """Control periods per MPC sample."""
        return self.ticks(self.sample_period_s)

    @property
    def step_period_s(self) -> float:
        """Duration of one step cycle (transition + swing) [s]."""
        return self.transition_s + self.single_support_s


@dataclass(frozen=True)
class Impedance:
    """Follower impedance (eq. 16), the same on x and y.

    ``f = M cdd + B cd + K (c - c_eq)``: K pulls towards the equilibrium point
    c_eq (the CoM position when the follower role was taken, or one given by
    the caller), never towards the world origin. With K = 0 a constant force f
    gives the steady velocity f / B.

    Attributes:
        mass_kg: Virtual mass M [kg].
        damping_ns_per_m: Virtual damping B [N s/m].
        stiffness_n_per_m: Virtual stiffness K [N/m].
        braking_damping_ns_per_m: The damping on an axis where the force opposes the
            impedance's velocity (``f_i v_i < 0``: the partner brakes) [N s/m], if
            above B; 0: B always. A variable damping, as admittance-controlled carriers use: light
            when the partner leads (little effort), dissipative when it slows down,
            so that the virtual mass stops with the partner instead of overshooting
            and swinging about it.
    """

    mass_kg: float = 0.0
    damping_ns_per_m: float = 100.0
    stiffness_n_per_m: float = 0.0
    braking_damping_ns_per_m: float = 0.0

    def __post_init__(self) -> None:
        _require_nonnegative("mass_kg", self.mass_kg)
        require_positive("damping_ns_per_m", self.damping_ns_per_m)
        _require_nonnegative("stiffness_n_per_m", self.stiffness_n_per_m)
        _require_nonnegative("braking_damping_ns_per_m", self.braking_damping_ns_per_m)

    def damping_per_axis(self, f_n: np.ndarray, v_mps: np.ndarray) -> np.ndarray:
        """The damping on each axis of velocity ``v_mps`` under force ``f_n`` [N s/m]:
        the braking damping on an axis where the force opposes the velocity."""
        braking = max(self.damping_ns_per_m, self.braking_damping_ns_per_m)
        return np.where(np.asarray(f_n) * np.asarray(v_mps) < 0.0, braking, self.damping_ns_per_m)

    def steady_velocity_mps(self, force_n: float) -> float:
        """Steady CoM velocity under a constant force when K = 0 [m/s]."""
        return force_n / self.damping_ns_per_m


@dataclass(frozen=True)
class PartnerStiffness:
    """How the partner's force changes with the robot's own motion (an extension of eq. 3).

    Eq. 3 takes the interaction force as given, whatever the CoM does. A partner's grip
    is a spring, though: when the robot's CoM sways sideways with its steps, the hands
    move the object against the partner's hand, and the force swings with the sway
    (+-15 N at the stepping rate for a shoulder-carried box, with the simulated partner's
    800 N/m hand). That force pulls the CoM back towards the middle, as a spring beside
    the pendulum's gravity (``m g / c_z``, about 1010 N/m on Talos), and a plan that
    ignores it under-shoots every sway: in single support the CoM stays between the
    feet, the CoP on the stance foot's inner edge. The model here is
    ``f(c) = f_mean - K (c - c_mean)``: the measured (gait-averaged) force ``f_mean``
    holds at the gait-cycle mean ``c_mean`` of the model's CoM, and ``K`` (per axis of
    the feet's heading) is the partner's stiffness as the robot feels it at the stepping
    rate. The ZMP of eq. 3 then reads ``z = (I - psi_f K) c - alpha cdd + psi_f (f_mean +
    K c_mean) + psi_n [n_y, -n_x]``: the MPC's ZMP rows change, nothing else. 0 (the
    default) is the paper's eq. 3.

    Attributes:
        forward_n_per_m: Stiffness along the feet's heading [N/m].
        lateral_n_per_m: Stiffness across it [N/m].
    """

    forward_n_per_m: float = 0.0
    lateral_n_per_m: float = 0.0

    def __post_init__(self) -> None:
        _require_nonnegative("forward_n_per_m", self.forward_n_per_m)
        _require_nonnegative("lateral_n_per_m", self.lateral_n_per_m)

    @property
    def enabled(self) -> bool:
        """Whether the model has a partner spring at all."""
        return self.forward_n_per_m > 0.0 or self.lateral_n_per_m > 0.0

    def world_matrix(self, yaw_rad: float) -> np.ndarray:
        """``K`` (2, 2) in world axes for feet heading ``yaw_rad`` [N/m]."""
        c, s = math.cos(yaw_rad), math.sin(yaw_rad)
        R = np.array([[c, -s], [s, c]])
        return R @ np.diag([self.forward_n_per_m, self.lateral_n_per_m]) @ R.T


@dataclass(frozen=True)
class YawImpedance:
    """The follower's turning: an impedance about the vertical, the yaw analogue of eq. 16.

    ``I psi_dd + B psi_d = n_z``, with ``n_z`` the vertical torque of the interaction
    wrench at the CoM (eq. 3 carries it; the paper's follower leaves it out). ``psi`` is
    the heading the footsteps turn towards (at most ``RobotParams.max_turn_per_step_rad``
    a step), the object turning with the robot about its CoM. A partner who pushes the
    far end of a stretcher sideways, or turns a corner ahead of it, would turn the robot
    instead of loading its arms with the moment (20 N at the end of a 1.5 m pole is
    30 N m).

    Attributes:
        inertia_kg_m2: Virtual inertia I [kg m^2].
        damping_nms_per_rad: Virtual damping B [N m s/rad]; 0 (the default) turns the
            follower's turning off: its feet keep their heading. In closed loop it does
            not help yet: a stretcher pushed sideways at its far end by 20-30 N fell
            with B = 60 and 150 and completes without it (the object turns about the
            robot's CoM while the partner's grip holds its far end). Behind a partner
            turning a 90 deg corner, heavy and lightly damped (I = 100, B = 15, at most
            0.05 rad/s^2) it turns the stretcher smoothly with a few newtons at the
            hands, but the robot falls before it has turned 30 deg
            (``docs/turning/README.md``).
        deadzone_nm: The torque magnitude under this is ignored [N m] (the robot's own
            sway and the sensors' bias make a few N m).
        max_rate_radps: Largest turning rate [rad/s].
        max_accel_radps2: Largest turning acceleration [rad/s^2] (the yaw analogue of
            ``WalkingParams.follower_accel_max_mps2``: the robot's own sway, a few N m
            at the stepping rate, then turns it by a fraction of a degree).
    """

    inertia_kg_m2: float = 20.0
    damping_nms_per_rad: float = 0.0
    deadzone_nm: float = 3.0
    max_rate_radps: float = 0.3
    max_accel_radps2: float = 1.0

    def __post_init__(self) -> None:
        require_positive("inertia_kg_m2", self.inertia_kg_m2)
        _require_nonnegative("damping_nms_per_rad", self.damping_nms_per_rad)
        _require_nonnegative("deadzone_nm", self.deadzone_nm)
        require_positive("max_rate_radps", self.max_rate_radps)
        require_positive("max_accel_radps2", self.max_accel_radps2)

    @property
    def enabled(self) -> bool:
        """Whether the follower turns at all."""
        return self.damping_nms_per_rad > 0.0


@dataclass(frozen=True)
class TrackingGains:
    """Leader tracking law (eq. 19): ``cdd = cdd_ref + B (cd_ref - cd) + K (c_ref - c)``.

    Attributes:
        damping_per_s: B [1/s].
        stiffness_per_s2: K [1/s^2].
    """

    damping_per_s: float = 4.0
    stiffness_per_s2: float = 4.0

    def __post_init__(self) -> None:
        require_positive("damping_per_s", self.damping_per_s)
        require_positive("stiffness_per_s2", self.stiffness_per_s2)


@dataclass(frozen=True)
class WrenchBounds:
    """Bounds of the leader's wrench variables (eq. 22), symmetric about 0.

    While the robot braces (:attr:`WalkingPatternGenerator.braced`), each sample's bound
    is widened to the predicted wrench where that is larger: the bound limits what a
    leader plans to apply beyond what it feels, not what its partner applies. Capped at
    the bound, a standing leader pulled by 130 N planned its ZMP with 40 N, 9 cm from the
    measured CoP; its model's CoM ran away backwards and it fell (``sustained-force``
    ramped up, 2026-12-22). Widened, it held 150 N.

    Attributes:
        force_n: Largest |f_x|, |f_y| the leader may plan with [N].
        torque_nm: Largest |n_x|, |n_y| [N m].
    """

    force_n: float = 40.0
    torque_nm: float = 10.0

    def __post_init__(self) -> None:
        _require_nonnegative("force_n", self.force_n)
        _require_nonnegative("torque_nm", self.torque_nm)


@dataclass(frozen=True)
class MpcWeights:
    """Weights of the MPC objectives (eq. 18, 22, 47).

    Attributes:
        jerk: w_com on ||CoM jerk||^2 (eq. 10) [1/(m/s^3)^2].
        zmp: w_zmp on ||ZMP - support centre||^2 (eq. 11) [1/m^2]; keep it
            moderate (walking-facts: a large one doubled the sway).
        follower: w_fol on the impedance residual (eq. 17) [1/N^2].
        leader: w_lea on the tracking residual (eq. 20) [1/(m/s^2)^2].
        wrench: w_for on the leader's wrench deviation (eq. 21) [1/N^2].
        stand: weight of the standing objective (CoM at rest over the support,
            used when not walking) [1/(m/s^2)^2].
        follower_track: weight of the follower's tracking of its own impedance
            trajectory (eq. 19-20 on the admittance's integrated position and
            velocity) [1/(m/s^2)^2]. Eq. 17 alone weighs each sample's velocity:
            sideways, the sway a step needs costs more than the motion gains, and
            the MPC kept the feet together under a steady lateral pull (0 m/s
            sideways at 3 N against B = 4 N s/m); tracking the position the
            impedance reaches walks it sideways. 0 disables it.
    """

    jerk: float = 1e-4
    zmp: float = 1.0
    follower: float = 1.0
    leader: float = 50.0
    wrench: float = 10.0
    stand: float = 50.0
    follower_track: float = 0.0

    def __post_init__(self) -> None:
        require_positive("jerk", self.jerk)
        for name in ("zmp", "follower", "leader", "wrench", "stand", "follower_track"):
            _require_nonnegative(name, getattr(self, name))


@dataclass(frozen=True)
class WalkingParams:
    """Everything the walking pattern generator is configured with.

    Attributes:
        robot: Robot figures (mass, CoM height, soles, step bounds).
        timing: Sampling and step timing.
        weights: Objective weights.
        impedance: Follower impedance (eq. 16).
        tracking: Leader tracking gains (eq. 19).
        wrench_bounds: Leader wrench variable bounds (eq. 22).
        start_force_n: The follower starts walking when the horizontal force
            exceeds this [N] (paper: 1).
        stop_delay_s: The follower stops once the force stayed under
            ``start_force_n`` this long [s] (filters sensor noise).
        leader_wrench_reference: ``"predicted"``: eq. 21 penalises the distance
            of the wrench variables to the predicted (measured) wrench, so the
            model keeps the partner's real wrench while it is within bounds;
            ``"zero"``: the paper's literal ||f||^2.
        follower_speed_fraction: The force fed to the follower impedance (eq. 17)
            is saturated so that ``f / B`` stays under this fraction of the
            fastest walk the step bounds allow (forward, backward, sideways); the
            ZMP model (eq. 3) always gets the full wrench. Without it a large
            pull asks for a speed no footstep can follow and the CoM diverges.
        stop_capture_fraction: A walk stops (feet side by side) only once the CoM's
            forward capture offset ``|c_dot| / omega`` is within this fraction of the
            ZMP box's half-length [-] (the whole offset before a step of the walk has
            landed), and its DCM lies sideways between the feet; otherwise it keeps
            stepping while it slows down
            (:meth:`~cocarry.wpg.generator.WalkingPatternGenerator._capturable`).
        stop_centre_deadband_m: A stop step lands beside the foot before it, moved
            along that foot's heading so that the final feet's midpoint comes within
            this distance of the model's DCM (``c + c_dot / omega``) [m], within the step
            bounds (:meth:`~cocarry.wpg.timing.WalkingStateMachine.stop_pose`); None:
            beside it, wherever the DCM is. A follower that stops while turning, its
            feet shuffling under a CoM the partner holds ahead of them, otherwise
            stands with its CoM 7-10 cm ahead of the feet's midpoint, on the front of
            its soles.
        predictor: How the wrench is predicted over the horizon
            (:mod:`cocarry.wpg.predictors`): ``"constant"``, the paper's last
            measurement held, or ``"linear"``, a faded linear extrapolation.
            With a virtual mass (``impedance.mass_kg > 0``) the bound is on the
            acceleration instead (see ``follower_accel_max_mps2``).
        follower_accel_max_mps2: With a virtual mass M > 0, the force fed to the
            impedance (eq. 16-17) is kept within ``B v + M a`` for ``|a|`` up to
            this [m/s^2], ``a`` also bringing the follower's velocity ``v`` back
            under the speed bound above within ``follower_speed_time_s``: a
            light damper then walks at the partner's pace without asking for
            jumps in speed or for a speed no footstep can follow.
        follower_speed_time_s: Time constant of that return under the speed
            bound [s].
        follower_deadzone_n: The force norm under this is ignored by the
            impedance (the remainder keeps its direction) [N]: with a light
            damper, a sensor bias of a few tenths of a newton would otherwise
            walk the robot away from a partner standing still.
        follower_moving_mps: The follower keeps walking while the speed of its
            impedance (eq. 16, integrated without the robot's sway) is above
            this [m/s], even when the force is under ``start_force_n``: in step
            with its partner, a light damper needs little force.
        step_adjustment_gain: Capture-point step adjustment [-]: the swing foot's
            landing moves by this times the measured DCM error projected to touchdown
            (``WalkingPatternGenerator._capture_shift``); 0: off, the plan's landing.
        step_adjustment_deadband_m: The DCM error under this is ignored [m] (the
            model and the robot differ by a few millimetres while walking well).
        step_adjustment_max_m: Largest shift of a landing [m].
        yaw_impedance: The follower's turning under the vertical torque (:class:`YawImpedance`).
        partner_stiffness: The partner's spring in the ZMP model (:class:`PartnerStiffness`),
            used while :attr:`~cocarry.wpg.generator.WalkingPatternGenerator.partner_coupled`.
    """

    robot: RobotParams = field(default_factory=RobotParams)
    timing: TimingParams = field(default_factory=TimingParams)
    weights: MpcWeights = field(default_factory=MpcWeights)
    impedance: Impedance = field(default_factory=Impedance)
    tracking: TrackingGains = field(default_factory=TrackingGains)
    wrench_bounds: WrenchBounds = field(default_factory=WrenchBounds)
    start_force_n: float = 1.0
    stop_delay_s: float = 0.3
    leader_wrench_reference: str = "predicted"
    follower_speed_fraction: float = 0.8
    stop_capture_fraction: float = 0.5
    stop_centre_deadband_m: float | None = 0.03
    predictor: str = "constant"
    follower_accel_max_mps2: float = 0.3
    follower_speed_time_s: float = 0.5
    follower_deadzone_n: float = 0.0
    follower_moving_mps: float = 0.02
    step_adjustment_gain: float = 0.0
    step_adjustment_deadband_m: float = 0.01
    step_adjustment_max_m: float = 0.10
    yaw_impedance: YawImpedance = field(default_factory=YawImpedance)
    partner_stiffness: PartnerStiffness = field(default_factory=PartnerStiffness)

    def __post_init__(self) -> None:
        require_positive("start_force_n", self.start_force_n)
        require_positive("follower_accel_max_mps2", self.follower_accel_max_mps2)
        require_positive("follower_speed_time_s", self.follower_speed_time_s)
        _require_nonnegative("follower_deadzone_n", self.follower_deadzone_n)
        _require_nonnegative("follower_moving_mps", self.follower_moving_mps)
        _require_nonnegative("step_adjustment_gain", self.step_adjustment_gain)
        _require_nonnegative("step_adjustment_deadband_m", self.step_adjustment_deadband_m)
        _require_nonnegative("step_adjustment_max_m", self.step_adjustment_max_m)
        _require_nonnegative("stop_delay_s", self.stop_delay_s)
        require_positive("follower_speed_fraction", self.follower_speed_fraction)
        require_positive("stop_capture_fraction", self.stop_capture_fraction)
        if self.stop_centre_deadband_m is not None:
            _require_nonnegative("stop_centre_deadband_m", self.stop_centre_deadband_m)
        # the generator lets f_z reach half the weight, where psi_f = 2 c_z / (m g): at
        # K = m g / (2 c_z) the CoM's coefficient I - psi_f K of eq. 3 would vanish
        spring_max = 0.5 * self.robot.mass_kg * GRAVITY_MPS2 / self.robot.com_height_m
        for axis in ("forward", "lateral"):
            k = getattr(self.partner_stiffness, f"{axis}_n_per_m")
            if k > spring_max:
                raise InvalidValueError(
                    f"partner_stiffness.{axis}_n_per_m",
                    k,
                    f"<= half of m g / c_z = {spring_max:.0f} N/m for this robot",
                )
        from cocarry.wpg.predictors import PREDICTORS  # predictors -> model -> params

        if self.predictor not in PREDICTORS:
            raise InvalidValueError("predictor", self.predictor, f"one of {PREDICTORS}")
        if self.leader_wrench_reference not in ("predicted", "zero"):
            raise InvalidValueError(
                "leader_wrench_reference",
                self.leader_wrench_reference,
                "one of 'predicted', 'zero'",
            )
