"""The online walking pattern generator: one call per control period.

:class:`WalkingPatternGenerator` owns the MPC's own CoM state (never reset from a
measured CoM, walking-facts), the walking state machine, the wrench predictor and
the swing foot. Each :meth:`~WalkingPatternGenerator.update` takes the measured
wrench at the CoM, re-solves the MPC over the preview, advances one control
period and returns a :class:`WalkingReference` for the whole-body controller.

It never raises once constructed: a failed QP or an unusable wrench gives a
flagged reference (``qp.fallback``) built from the previous plan, and a log
record saying why.
"""

from __future__ import annotations

import dataclasses
import logging
import math
import time
from collections import deque
from collections.abc import Mapping
from dataclasses import dataclass
from types import MappingProxyType

import numpy as np

from cocarry.errors import CocarryError, InvalidValueError, reraise_interrupt
from cocarry.robot.description import SIDES, Side, other_side
from cocarry.wpg.model import (
    FloatArray,
    integrate,
    zmp_coefficients,
    zmp_from_wrench,
    zmp_offset_m,
)
from cocarry.wpg.mpc import MpcObjective, MpcSolution, PlannedStep, WalkingMpc
from cocarry.wpg.params import GRAVITY_MPS2, WalkingParams
from cocarry.wpg.predictors import WrenchPredictor, make_predictor
from cocarry.wpg.roles import CoMReferenceSamples, LeaderPath, Role
from cocarry.wpg.timing import (
    FootPose,
    SupportBox,
    WalkingStateMachine,
    double_support_box,
    recovery_swing,
    step_captures,
    within_step_bounds,
)
from cocarry.wpg.trajectories import SwingFoot, SwingReference

log = logging.getLogger(__name__)

STANDING_RECOVERY_MARGIN_M = 0.015
"""How far inside its ZMP bounds :meth:`WalkingPatternGenerator.move_standing_com` puts
a standing CoM [m]. On a bound the MPC's ZMP cannot get ahead of the CoM to bring it
back, and the slightest velocity outward runs away (a front-wrap stance with its CoM
on the front bound walked off within 1 s of lifting); 1.5 cm inside, the ZMP can pull
it back at ``g / h * 0.015`` (0.17 m/s^2)."""


FOLLOWER_LEAD_M = 0.03
"""How far the follower impedance's integrated position (the point its tracking term,
``MpcWeights.follower_track``, pulls the CoM to) may lead the CoM beyond the lag of the
tracking law at the impedance's speed (``v B / K`` per axis, eq. 19) [m]: enough to
walk, not a lead a robot that cannot keep up (sideways at 0.1 m/s against its 0.06 m/s)
would wind up and then run to (a 0.3 m lead sent the CoM sideways at 0.4 m/s)."""


def _norm(x: float, y: float) -> float:
    """``|(x, y)|`` on floats: the operations of ``np.linalg.norm`` on a (2,) array (and
    on the rows of an (N, 2) one), ``sqrt(x x + y y)``, so the same number."""
    return math.sqrt(x * x + y * y)


@dataclass(frozen=True)
class QpReport:
    """How the MPC iteration went.

    Attributes:
        ok: The QP was solved to optimality and its plan is used.
        status: ``"optimal"`` or the solver's failure.
        fallback: The reference comes from the previous plan (QP failed or the
            wrench was unusable).
        reason: Why a fallback or a wrench correction happened ("" if none).
        solve_ms: MPC build + solve time [ms] (0 on a tick that samples the plan).
        n_variables: Size of the QP's decision vector (0 on a sampling tick).
        solved: This tick solved the MPC; False: it sampled the last plan (status
            ``"sampled"``, between solves: ``TimingParams.solve_period_s``).
    """

    ok: bool
    status: str
    fallback: bool
    reason: str
    solve_ms: float
    n_variables: int
    solved: bool = True


@dataclass(frozen=True)
class _SolveContext:
    """When the last MPC solve was made, and on which premises."""

    tick: int
    mode: str
    support_side: str | None
    ok: bool


@dataclass(frozen=True)
class WalkingReference:
    """What the whole-body controller tracks at the next control tick.

    Attributes:
        t_s: Time of this reference [s].
        p_world_com: (3,) CoM position [m] (z constant).
        v_world_com: (3,) CoM velocity [m/s].
        a_world_com: (3,) CoM acceleration [m/s^2].
        p_world_zmp: (2,) model ZMP (eq. 3) with the predicted wrench (the
            planned wrench variables for a leader), and the partner's spring while
            coupled (:attr:`WalkingPatternGenerator.partner_coupled`) [m].
        zmp_bounds: The box the ZMP is constrained to now.
        support: ``"double"``, or the stance side ``"left"`` / ``"right"``.
        feet: Side -> pose of each foot on the ground (the swing foot's is its
            lift-off pose).
        swing: The swing foot set-point in single support, else None.
        footsteps: The planned future footsteps.
        touchdown: The side that just landed at this tick, or None.
        leader_wrench: (4,) planned ``[n_y, f_x, n_x, f_y]`` [N m, N] of the
            next sample (leader and blend), else None.
        walking: Whether a walk is in progress (walking or stopping).
        mode: ``"standing"``, ``"walking"`` or ``"stopping"``.
        role: The active role's name.
        qp: Solver report.
        heading_rad: The body's heading [rad], which the pelvis and the held object turn
            with: the mean yaw of the stance foot and the swing foot where it is now (of
            both feet in double support), continuous through lift-off and touchdown; on a
            path that turns, or for a follower that turns (``YawImpedance``), the
            smooth heading of :meth:`WalkingPatternGenerator._turning_heading`.
        heading_rate_radps: Its rate [rad/s].
    """

    t_s: float
    p_world_com: FloatArray
    v_world_com: FloatArray
    a_world_com: FloatArray
    p_world_zmp: FloatArray
    zmp_bounds: SupportBox
    support: str
    feet: Mapping[Side, FootPose]
    swing: SwingReference | None
    footsteps: tuple[PlannedStep, ...]
    touchdown: Side | None
    leader_wrench: FloatArray | None
    walking: bool
    mode: str
    role: str
    qp: QpReport
    heading_rad: float = 0.0
    heading_rate_radps: float = 0.0


def feet_side_by_side(
    p_world_mid: FloatArray, distance_m: float, yaw_rad: float = 0.0
) -> dict[Side, FootPose]:
    """Both feet at ``distance_m`` [m] apart around ``p_world_mid`` (2,) [m], yaw [rad]."""
    mid = FootPose(float(p_world_mid[0]), float(p_world_mid[1]), yaw_rad)
    return {"left": mid.offset(0.0, 0.5 * distance_m), "right": mid.offset(0.0, -0.5 * distance_m)}


class WalkingPatternGenerator:
    """Force-aware walking MPC with its step timing, per-tick online API.

    Args:
        params: All parameters (robot, timing, weights, impedance, gains).
        feet: Initial foot poses; default side by side around the origin at the
            nominal distance.
        role: Initial role (``"follower"``, ``"leader"``, ``"blend"``).
        leader_weight: Leader share for ``"blend"`` in [0, 1].
        path: Leader reference path (required before leading).
        predictor: Wrench predictor object; default: the one ``params.predictor`` names.

    Raises:
        InvalidValueError, UnknownNameError: bad setup (never during updates).
    """

    def __init__(
        self,
        params: WalkingParams | None = None,
        feet: Mapping[Side, FootPose] | None = None,
        role: str = "follower",
        leader_weight: float | None = None,
        path: LeaderPath | None = None,
        predictor: str | WrenchPredictor | None = None,
    ) -> None:
        self.params = params if params is not None else WalkingParams()
        p = self.params
        if feet is None:
            feet = feet_side_by_side(np.zeros(2), p.robot.feet_distance_m)
        missing = [s for s in SIDES if s not in feet]
        if missing:
            raise InvalidValueError("feet", sorted(feet), "a pose for both 'left' and 'right'")
        self.machine = WalkingStateMachine(p.robot, p.timing, dict(feet))
        self.mpc = WalkingMpc(p)
        if predictor is None:
            predictor = p.predictor
        self.predictor = make_predictor(predictor) if isinstance(predictor, str) else predictor
        mid = 0.5 * (feet["left"].p_world_foot + feet["right"].p_world_foot)
        self._state = np.zeros((3, 2))
        self._state[0] = mid
        self._path: LeaderPath | None = None
        self._path_anchor = np.zeros(2)
        self._path_facing = 0.0  # the facing when the path started [rad]
        self._path_t0 = 0.0
        self._equilibrium = mid.copy()
        self._role = Role.make("follower")
        self._last: MpcSolution | None = None
        self._last_t = 0.0
        self._solved: _SolveContext | None = None  # the last solve's tick and premises
        self._replan = True  # something changed that the last plan did not know
        self._swing: SwingFoot | None = None
        self._quiet_since: float | None = None
        self._halted_at: float | None = None
        self._last_wrench = np.zeros(6)
        self._recovering = False  # walking because the stance could not hold the DCM
        self._first_step_waited_s = 0.0  # how long the first lift-off has waited [s]
        self._recovery_walk = False  # the walk started as a recovery step (never waits)
        self._v_follower = np.zeros(2)
        self._p_follower = mid.copy()
        self._yaw_follower = self.machine.heading_rad  # the yaw impedance's heading [rad]
        self._yaw_rate_follower = 0.0  # and its rate [rad/s]
        self._heading_out = self._body_heading(None)[0]  # the turning body's heading [rad]
        self._partner_coupled = False
        cycle = round(2 * p.timing.step_period_s / p.timing.control_period_s)
        self._com_window: deque[FloatArray] = deque(maxlen=max(1, cycle))
        self._com_sum = np.zeros(2)
        self.set_role(role, leader_weight=leader_weight, path=path)

    # ----- configuration (any tick) -----------------------------------------
    @property
    def partner_coupled(self) -> bool:
        """Whether a partner holds the other end, so that the ZMP model has its spring
        (``params.partner_stiffness``, :class:`~cocarry.wpg.params.PartnerStiffness`).
        A change of it starts the CoM's gait-cycle mean again from the CoM now."""
        return self._partner_coupled

    @partner_coupled.setter
    def partner_coupled(self, coupled: bool) -> None:
        if bool(coupled) != self._partner_coupled:
            self._com_window.clear()
            self._com_sum = np.zeros(2)
        self._partner_coupled = bool(coupled)

    def _partner_spring(self) -> tuple[FloatArray, FloatArray] | None:
        """``(K, c_mean)`` of the partner's spring for this tick, or None: K (2, 2) world
        axes for the feet's heading [N/m], c_mean (2,) the model CoM's mean over the last
        gait cycle (two steps, the window of the force's own average) [m]."""
        stiffness = self.params.partner_stiffness
        if not (self._partner_coupled and stiffness.enabled):
            return None
        c = self._state[0].copy()
        if len(self._com_window) == self._com_window.maxlen:
            self._com_sum -= self._com_window[0]
        self._com_window.append(c)
        self._com_sum += c
        c_mean = self._com_sum / len(self._com_window)
        return stiffness.world_matrix(self.feet_heading_rad), c_mean

    @property
    def t_s(self) -> float:
        """Current time of the generator [s]."""
        return self.machine.t_s()

    @property
    def role(self) -> Role:
        """The active role."""
        return self._role

    @property
    def state(self) -> FloatArray:
        """(3, 2) the MPC's own CoM state ``[c, cd, cdd]`` per axis [m, m/s, m/s^2]."""
        return self._state.copy()

    def set_role(
        self, name: str, leader_weight: float | None = None, path: LeaderPath | None = None
    ) -> None:
        """Switch role now; the CoM state carries over, so its reference stays continuous.

        A new ``path`` is anchored at the current CoM position and time. The
        follower's impedance equilibrium is reset to the current CoM.

        Raises:
            UnknownNameError: unknown role. InvalidValueError: weight outside
            [0, 1], or a leader share without any path.
        """
        role = Role.make(name, leader_weight)
        if path is not None:
            self.set_leader_path(path)
        if role.leader_weight > 0.0 and self._path is None:
            raise InvalidValueError("path", None, f"a LeaderPath for the {role.name} role")
        self._role = role
        self._equilibrium = self._state[0].copy()
        self._replan = True

    def set_leader_path(self, path: LeaderPath) -> None:
        """Use ``path`` as the leader's reference, starting now from the current CoM
        (at :meth:`resume` if the generator is halted)."""
        self._path = path
        self._path_anchor = self._state[0].copy()
        self._path_facing = self.feet_heading_rad
        self._path_t0 = self.t_s if self._halted_at is None else self._halted_at
        self._replan = True

    @property
    def braced(self) -> bool:
        """Whether the robot braces against a force it cannot walk under (the carrying
        FSM's force monitor): the leader's wrench bounds (eq. 22) then hold the measured
        wrench (:class:`~cocarry.wpg.params.WrenchBounds`), so that the standing model
        leans against the whole force, as a follower's model does. That needs the wrench
        variables drawn toward the prediction (``leader_wrench_reference = "predicted"``,
        the default); with ``"zero"`` the wider bounds change nothing."""
        return self.mpc.bounds_hold_prediction

    @braced.setter
    def braced(self, value: bool) -> None:
        if bool(value) != self.mpc.bounds_hold_prediction:
            self.mpc.bounds_hold_prediction = bool(value)
            self._replan = True

    @property
    def halted(self) -> bool:
        """Whether :meth:`halt` holds the generator standing."""
        return self._halted_at is not None

    def halt(self) -> None:
        """Stop walking as soon as the step timing allows and stand, whatever the role,
        until :meth:`resume` (the carrying FSM's safe state).

        The leader's path waits: its clock stops, and its reference holds still where
        it was at the halt (zero velocity), so a leader does not keep stepping toward a
        reference that runs on. The follower's objective is unchanged; a caller that
        halts it also stops feeding it the partner's force. Idempotent.
        """
        if self._halted_at is None:
            self._halted_at = self.t_s
            self._replan = True
            log.info("t=%.3f s: walking halted", self._halted_at)

    def resume(self) -> None:
        """Undo :meth:`halt`: the leader's path goes on from where its clock stopped.
        Idempotent."""
        if self._halted_at is None:
            return
        self._path_t0 += self.t_s - self._halted_at
        self._halted_at = None
        self._replan = True
        log.info("t=%.3f s: walking resumed", self.t_s)

    def _path_time(self, t_s: FloatArray) -> FloatArray:
        """Time along the leader's path at generator times ``t_s`` [s]: the path's clock
        stands still from the halt on."""
        if self._halted_at is not None:
            t_s = np.minimum(t_s, self._halted_at)
        return t_s - self._path_t0

    @property
    def v_world_follower(self) -> FloatArray:
        """(2,) velocity of the follower's impedance (eq. 16) driven by the force it is fed,
        integrated without the robot's sway [m/s]; zero while standing."""
        return self._v_follower.copy()

    def set_equilibrium(self, p_world_equilibrium: FloatArray) -> None:
        """Set the follower impedance equilibrium point c_eq (2,) [m] (eq. 16)."""
        value = np.asarray(p_world_equilibrium, dtype=float)
        if value.shape != (2,) or not np.all(np.isfinite(value)):
            raise InvalidValueError("p_world_equilibrium", value.tolist(), "two finite numbers [m]")
        self._equilibrium = value.copy()
        self._replan = True

    def move_standing_com(self, p_world_com: FloatArray, v_world_com: FloatArray) -> None:
        """While standing, put the CoM state at ``p_world_com`` (2,) [m] with velocity
        ``v_world_com`` (2,) [m/s] and no acceleration.

        For a quasi-static motion the caller plans itself, such as reaching a planned
        grasp stance whose CoM is not over the feet's centre: the MPC then holds the
        CoM where the stance puts it instead of pulling it back. The point must lie
        over the support (checked); one closer to the soles' edges than
        ``STANDING_RECOVERY_MARGIN_M`` inside the ZMP bounds is moved to that margin.

        Raises:
            InvalidValueError: while walking, or a point outside the feet's bounding box.
        """
        if self.machine.mode != "standing":
            raise InvalidValueError("walking mode", self.machine.mode, "'standing'")
        p = np.asarray(p_world_com, dtype=float)
        feet = [self.machine.feet[s].p_world_foot for s in SIDES]
        half = 0.5 * np.array([self.params.robot.sole_length_m, self.params.robot.sole_width_m])
        lo, hi = np.min(feet, axis=0) - half, np.max(feet, axis=0) + half
        if p.shape != (2,) or not np.all(np.isfinite(p)) or np.any(p < lo) or np.any(p > hi):
            raise InvalidValueError(
                "p_world_com", np.asarray(p).tolist(), f"a point in the support box {lo} - {hi}"
            )
        # the MPC must be able to hold it: a CoM on or beyond the ZMP bounds (the soles
        # shrunk by the ZMP margins) is a state its own pendulum cannot recover from (a
        # front-wrap stance put it 1 cm past the front bound and it ran away)
        margin = np.array([self.params.robot.zmp_margin_x_m, self.params.robot.zmp_margin_y_m])
        margin = margin + STANDING_RECOVERY_MARGIN_M
        p = np.clip(p, lo + margin, hi - margin)
        self._state[0] = p
        self._state[1] = np.asarray(v_world_com, dtype=float)
        self._state[2] = 0.0
        self._equilibrium = p.copy()
        self._replan = True

    def anchor_foot(self, side: Side, pose: FootPose) -> None:
        """Re-anchor the plan on a measured foot pose (walking-facts warning 1).

        Call it at touchdown with the measured stance foot; the swing foot's
        pose is ignored while it is in the air.
        """
        if side != self.machine.swing_side:
            self.machine.anchor(side, pose)
            self._replan = True

    # ----- the per-tick update --------------------------------------------
    def update(
        self,
        h_world_com: FloatArray,
        anchor: Mapping[Side, FootPose] | None = None,
        f_world_pull: FloatArray | None = None,
        f_world_follower: FloatArray | None = None,
        dcm_error_m: FloatArray | None = None,
        n_follower_z_nm: float | None = None,
    ) -> WalkingReference:
        """Advance one control period with the measured wrench at the CoM.

        Args:
            h_world_com: (6,) ``[f; n]`` at the CoM in a world-aligned frame [N, N m]:
                the ZMP model (eq. 3) and the follower impedance (eq. 17) use it.
            anchor: Optional measured poses of feet on the ground (typically the
                stance foot right after a touchdown); the plan is re-anchored on
                them before solving (see :meth:`anchor_foot`).
            f_world_pull: (2,) horizontal force the decisions to start and stop
                walking are taken on [N] (e.g. a filtered pull, or zero where the
                caller does not allow walking); default the force of ``h_world_com``.
            f_world_follower: (2,) horizontal force the follower impedance (eq. 17)
                is fed over the preview [N]; default the predicted force of
                ``h_world_com``.
            dcm_error_m: (2,) the measured DCM minus the model's, ``xi = c + c_dot /
                omega`` [m], or None. With ``step_adjustment_gain`` > 0 the landing of
                the swing foot moves with it (:meth:`_capture_shift`); the model's own
                state is left as it is.
            n_follower_z_nm: The vertical torque the follower's yaw impedance
                (:class:`~cocarry.wpg.params.YawImpedance`) is fed [N m] (e.g. averaged
                over a gait cycle); default the torque of ``h_world_com``.

        Returns:
            The reference at the next tick (``t_s + control_period``).
        """
        p = self.params
        timing, robot, machine = p.timing, p.robot, self.machine
        reasons: list[str] = []
        for side, pose in (anchor or {}).items():
            self.anchor_foot(side, pose)
        h = self._usable_wrench(h_world_com, reasons)
        t_now = self.t_s
        self.predictor.update(t_now, h)
        pull = h[:2] if f_world_pull is None else np.asarray(f_world_pull, dtype=float)[:2]
        if not np.isfinite(pull).all():
            pull = np.zeros(2)
        n_z = float(h[5]) if n_follower_z_nm is None else float(n_follower_z_nm)
        self._advance_follower_yaw(n_z if math.isfinite(n_z) else 0.0, timing.control_period_s)
        self._decide_walking(pull, t_now)
        self._gate_first_step(t_now)
        self._centre_stop()

        tps = timing.ticks_per_sample
        dt = timing.control_period_s
        solve = self._solve_due(bool(anchor))
        solution: MpcSolution | None = None
        if solve:
            first = machine.tick + (tps - machine.tick % tps)
            sample_ticks = first + tps * np.arange(timing.horizon_samples)
            first_dt = (first - machine.tick) * dt
            sample_t = (sample_ticks * dt).astype(np.float64)
            schedule = machine.schedule(sample_ticks)
            wrench = self.predictor.predict(np.append(sample_t, t_now + dt))
        else:  # between solves: the prediction at the next tick only
            wrench = self.predictor.predict(np.array([t_now + dt]))
        # a predictor may extrapolate f_z past what eq. 3 can use: keep it under half the weight
        np.minimum(wrench[:, 2], 0.5 * robot.mass_kg * GRAVITY_MPS2, out=wrench[:, 2])
        rows = timing.horizon_samples if solve else 1
        if f_world_follower is not None and np.isfinite(f_world_follower).all():
            # one force fed over the whole preview: saturate it once
            fed = np.asarray(f_world_follower, dtype=float)[None, :2]
            wrench_objective = np.repeat(self._saturate_follower_force(fed), rows, axis=0)
        else:
            wrench_objective = self._saturate_follower_force(wrench[:rows])
        partner = self._partner_spring()
        started = time.perf_counter()
        if solve:
            objective = self._objective(sample_t, wrench[-2], schedule.box)
            prev_next = (
                self._last.steps[0].pose if self._last is not None and self._last.steps else None
            )
            tick_box = machine.physical_support(machine.tick + 1, prev_next)
            try:
                solution = self.mpc.solve(
                    self._state,
                    first_dt,
                    dt,
                    wrench[:-1],
                    wrench[-1],
                    schedule,
                    objective,
                    tick_box,
                    follower_force=wrench_objective,
                    partner=partner,
                )
                status = solution.status
            except (CocarryError, ValueError, np.linalg.LinAlgError) as err:  # never raise mid-walk
                reraise_interrupt(err)
                status = f"mpc error: {err}"
            ok = solution is not None and solution.ok
            self._solved = _SolveContext(machine.tick, machine.mode, machine.support_side, ok)
        else:
            status, ok = "sampled", True
        solve_ms = (
            solution.solve_ms
            if solution is not None
            else (1e3 * (time.perf_counter() - started) if solve else 0.0)
        )
        n_variables = solution.n_variables if solution is not None else 0
        self._advance_follower(wrench_objective[0], dt)
        if ok and solution is not None:
            self._last, self._last_t = solution, t_now
        plan: MpcSolution | None = self._last
        if not ok:
            reasons.append(status)
            log.warning("walking MPC at t = %.3f s: %s; using the previous plan", t_now, status)
        # the plan's jerk over this control period: its first interval right after a solve,
        # the interval that holds this tick between solves (and after a failed solve)
        k = self._plan_interval(t_now)
        jerk = plan.jerk[k].copy() if plan is not None and k is not None else None
        if jerk is None:
            jerk = -self._state[2] / timing.sample_period_s
        steps = plan.steps if plan is not None else ()
        swing_next = other_side(machine.support_side)
        upcoming = [s for s in steps if s.t_land_s > t_now + 1e-9]
        next_step = upcoming[0].pose if upcoming and upcoming[0].side == swing_next else None

        shift = self._capture_shift(dcm_error_m)
        machine.landing_shift_m = shift
        if next_step is not None and np.any(shift):
            moved = FootPose(next_step.x_m + shift[0], next_step.y_m + shift[1], next_step.yaw_rad)
            stance = machine.feet[machine.support_side]
            next_step = within_step_bounds(stance, moved, swing_next, p.robot)
        if machine.needs_freeze() and next_step is not None:
            machine.freeze(next_step)
        bounds = machine.physical_support(machine.tick + 1, next_step)
        self._state = integrate(self._state, jerk, dt)
        swing_side_before = machine.swing_side
        touchdown = machine.advance(next_step)
        swing_ref = self._advance_swing(next_step, swing_side_before)

        leader_wrench = None
        h_zmp = wrench[-1].copy()
        if (
            plan is not None
            and plan.wrench is not None
            and k is not None
            and self._role.has_wrench_variables
        ):
            leader_wrench = plan.wrench[k].copy()
            h_zmp[4], h_zmp[0], h_zmp[3], h_zmp[1] = leader_wrench
        p_zmp = zmp_from_wrench(
            self._state[0], self._state[2], h_zmp, robot.mass_kg, robot.com_height_m
        )
        if partner is not None:  # the partner's spring at this CoM (PartnerStiffness)
            K, c_mean = partner
            _, _, psi_f = zmp_coefficients(robot.mass_kg, robot.com_height_m, float(h_zmp[2]))
            p_zmp = p_zmp - psi_f * (K @ (self._state[0] - c_mean))
        z = robot.com_height_m
        heading, heading_rate = self._body_heading(swing_ref)
        if self.params.yaw_impedance.enabled or self._path_turns:
            heading, heading_rate = self._turning_heading(heading)
        else:
            self._heading_out = heading  # where a turning heading would start from
        return WalkingReference(
            t_s=self.t_s,
            p_world_com=np.array([self._state[0, 0], self._state[0, 1], z]),
            v_world_com=np.array([self._state[1, 0], self._state[1, 1], 0.0]),
            a_world_com=np.array([self._state[2, 0], self._state[2, 1], 0.0]),
            p_world_zmp=p_zmp,
            zmp_bounds=bounds,
            support=machine.phase(),
            feet=MappingProxyType(dict(machine.feet)),
            swing=swing_ref,
            footsteps=tuple(s for s in upcoming if s.t_land_s > self.t_s + 1e-9),
            touchdown=touchdown,
            leader_wrench=leader_wrench,
            walking=machine.mode != "standing",
            mode=machine.mode,
            role=self._role.name,
            qp=QpReport(
                ok=ok,
                status=status,
                fallback=not ok,
                reason="; ".join(reasons),
                solve_ms=solve_ms,
                n_variables=n_variables,
                solved=solve,
            ),
            heading_rad=heading,
            heading_rate_radps=heading_rate,
        )

    @property
    def feet_heading_rad(self) -> float:
        """The feet's mean yaw [rad] (where the body faces standing)."""
        return self._body_heading(None)[0]

    def _body_heading(self, swing: SwingReference | None) -> tuple[float, float]:
        """The body's heading and its rate [rad, rad/s] (:attr:`WalkingReference.heading_rad`)."""
        machine = self.machine
        if swing is None:
            yaws = [machine.feet[s].yaw_rad for s in SIDES]
            rate = 0.0
        else:
            yaws = [machine.feet[other_side(swing.side)].yaw_rad, swing.yaw_rad]
            rate = 0.5 * swing.yaw_rate_radps
        half = 0.5 * math.remainder(yaws[1] - yaws[0], 2.0 * math.pi)
        return yaws[0] + half, rate

    @property
    def _path_turns(self) -> bool:
        """Whether the leader's reference path turns anywhere."""
        return self._path is not None and any(s.turn_rad != 0.0 for s in self._path.segments)

    def _path_facing_at(self, tau_s: float) -> float:
        """Where the leader's path faces ``tau_s`` [s] into it [rad]: the facing when it
        started, turned by its segments' turns."""
        assert self._path is not None
        return self._path_facing + self._path.turned_rad(tau_s)

    def _turning_heading(self, feet_heading_rad: float) -> tuple[float, float]:
        """The body's heading and rate [rad, rad/s] of a robot that turns as it walks,
        smooth where the feet turn a step at a time: a walking follower's is its yaw
        impedance's heading (:class:`~cocarry.wpg.params.YawImpedance`), a walking
        leader's the facing its path has reached now; standing, the feet's
        (``feet_heading_rad``). It moves by at most the yaw impedance's rate limit a
        tick (unless the feet turn faster), and stays within a step's turn
        (``RobotParams.max_turn_per_step_rad``) of the feet, so a walk that stops, a role
        that changes or feet that lag a fast path do not twist the body off them."""
        imp, dt = self.params.yaw_impedance, self.params.timing.control_period_s
        walking = self.machine.mode != "standing"
        target = feet_heading_rad
        if walking and self._role.leader_weight == 0.0 and imp.enabled:
            target = self._yaw_follower
        elif walking and self._role.leader_weight > 0.0 and self._path is not None:
            tau = float(self._path_time(np.asarray(self.t_s)))
            target = self._path_facing_at(tau)
        reach = self.params.robot.max_turn_per_step_rad
        ahead = math.remainder(target - feet_heading_rad, math.tau)
        target = feet_heading_rad + min(max(ahead, -reach), reach)
        step = imp.max_rate_radps * dt
        before = self._heading_out
        error = math.remainder(target - before, math.tau)
        heading = before + min(max(error, -step), step)
        # feet that turn faster than the rate limit take the body with them
        behind = math.remainder(heading - feet_heading_rad, math.tau)
        self._heading_out = feet_heading_rad + min(max(behind, -reach), reach)
        return self._heading_out, math.remainder(self._heading_out - before, math.tau) / dt

    def _solve_due(self, anchored: bool) -> bool:
        """Whether this tick solves the MPC (else it samples the last plan): every
        ``timing.solve_period_s``, and at once after anything that changes the plan's
        premises (the start or stop of a walk, a touchdown or a re-anchored foot, a new
        role, path or equilibrium, a halt, a failed solve)."""
        done, machine = self._solved, self.machine
        if done is None or self._last is None or not done.ok or self._replan or anchored:
            self._replan = False
            return True
        return (
            machine.tick - done.tick >= self.params.timing.solve_period_ticks
            or machine.mode != done.mode
            or machine.support_side != done.support_side
        )

    def _capture_shift(self, dcm_error_m: FloatArray | None) -> FloatArray:
        """Where the swing foot's landing moves to capture a measured DCM error [m] (2,).

        Under a ZMP held at the planned one, a DCM error ``e`` grows as
        ``e exp(omega t)``: at touchdown, ``t_rem`` from now, it is ``e exp(omega t_rem)``,
        and the foot that lands there captures it (capture-point step adjustment). The
        shift is ``gain exp(omega t_rem)`` times the error beyond the dead band, at most
        ``step_adjustment_max_m``; zero in double support, once the landing is frozen,
        and without an error. The step bounds are kept by the caller.
        """
        p, machine = self.params, self.machine
        gain = p.step_adjustment_gain
        none = np.zeros(2)
        if gain <= 0.0 or dcm_error_m is None or machine.swing_side is None:
            return none
        if machine.target_frozen:
            return none
        error = np.asarray(dcm_error_m, dtype=float)[:2]
        size = float(np.hypot(error[0], error[1]))
        if not np.isfinite(size) or size <= p.step_adjustment_deadband_m:
            return none
        error = error * (size - p.step_adjustment_deadband_m) / size
        omega = self._omega_1_s
        t_rem = (machine.touchdown_tick - machine.tick) * p.timing.control_period_s
        shift = gain * math.exp(omega * max(t_rem, 0.0)) * error
        length = float(np.hypot(shift[0], shift[1]))
        if length > p.step_adjustment_max_m:
            shift *= p.step_adjustment_max_m / length
        return shift

    def _plan_interval(self, t_now: float) -> int | None:
        """Index of the last plan's interval that holds ``t_now``, or None past its end."""
        plan = self._last
        if plan is None:
            return None
        # the first interval whose end (the plan's time plus the cumulated lengths) is
        # after t_now; a loop on floats, usually over one interval
        elapsed = 0.0
        for k, dt_s in enumerate(plan.dt_s.tolist()):
            elapsed += dt_s
            if self._last_t + elapsed > t_now + 1e-12:
                return k
        return None

    # ----- internals ---------------------------------------------------------
    def _usable_wrench(self, h_world_com: FloatArray, reasons: list[str]) -> FloatArray:
        """The wrench the model can use; flags and corrects an unusable one."""
        robot = self.params.robot
        raw = np.asarray(h_world_com, dtype=float).ravel()
        if raw.shape != (6,) or not np.isfinite(raw).all():
            reasons.append(f"unusable wrench {raw.tolist()}: previous one held")
            log.warning("walking MPC: unusable wrench %s, holding the previous one", raw.tolist())
            return self._last_wrench.copy()
        h = raw.copy()
        weight = robot.mass_kg * GRAVITY_MPS2
        if h[2] > 0.5 * weight:
            reasons.append(f"f_z = {h[2]:.1f} N lifts the robot (m g = {weight:.1f} N): clipped")
            log.warning("walking MPC: f_z = %.1f N clipped to half the weight", h[2])
            h[2] = 0.5 * weight
        lean_x, lean_y = zmp_offset_m(h, robot.mass_kg, robot.com_height_m).tolist()
        lean = _norm(lean_x, lean_y)
        if lean > robot.max_lean_m:
            scale = robot.max_lean_m / lean
            h[[0, 1, 3, 4]] *= scale
            reasons.append(
                f"wrench needs a {lean:.3f} m lean > max_lean_m = {robot.max_lean_m} m: "
                f"not balanceable, scaled by {scale:.2f}"
            )
            log.warning("walking MPC: wrench beyond balance (lean %.3f m), scaled", lean)
        self._last_wrench = h.copy()
        return h

    def _saturate_follower_force(self, wrench: FloatArray) -> FloatArray:
        """(N, 2) horizontal force for the impedance objective (eq. 17) [N].

        The force norm is first reduced by ``follower_deadzone_n`` (its direction
        kept). Without a virtual mass (M = 0) it is then saturated so that ``f / B``
        stays within ``follower_speed_fraction`` of the fastest walk. With M > 0 it
        is kept within ``B v + M a`` around the impedance's own velocity ``v``
        (:attr:`v_world_follower`), ``|a| <= follower_accel_max_mps2``, with ``a``
        turning back any velocity beyond that speed bound: a bounded acceleration
        and a bounded speed, per axis of the support foot.
        """
        p = self.params
        imp = p.impedance
        fwd, back, side = p.robot.max_speeds_mps(p.timing.step_period_s)
        fraction = p.follower_speed_fraction
        deadzone = p.follower_deadzone_n
        yaw = self.machine.feet[self.machine.support_side].yaw_rad
        c, s = math.cos(yaw), math.sin(yaw)
        # the bounds in the support foot's frame (x: forward, y: sideways), the same for
        # every row; on floats, row by row (the same operations as on arrays)
        v_lo = (-fraction * back, -fraction * side)
        v_hi = (fraction * fwd, fraction * side)
        if imp.mass_kg > 0.0:
            v_x, v_y = self._v_follower.tolist()
            v_local = (c * v_x + s * v_y, -s * v_x + c * v_y)
            a_max = p.follower_accel_max_mps2
            tau = p.follower_speed_time_s
            f_lo, f_hi = [], []
            for v, lo, hi in zip(v_local, v_lo, v_hi, strict=True):
                a_hi = min(max((hi - v) / tau, -a_max), a_max)
                a_lo = min(max((lo - v) / tau, -a_max), a_max)
                f_lo.append(imp.damping_ns_per_m * v + imp.mass_kg * a_lo)
                f_hi.append(imp.damping_ns_per_m * v + imp.mass_kg * a_hi)
        else:
            f_lo = [imp.damping_ns_per_m * v for v in v_lo]
            f_hi = [imp.damping_ns_per_m * v for v in v_hi]
        forces = wrench[:, :2].tolist()
        out = np.empty((len(forces), 2))
        for i, (f_x, f_y) in enumerate(forces):
            if deadzone > 0.0:
                keep = max(0.0, 1.0 - deadzone / max(_norm(f_x, f_y), 1e-12))
                f_x, f_y = f_x * keep, f_y * keep
            local_x = min(max(c * f_x + s * f_y, f_lo[0]), f_hi[0])
            local_y = min(max(-s * f_x + c * f_y, f_lo[1]), f_hi[1])
            out[i] = (c * local_x - s * local_y, s * local_x + c * local_y)
        return out

    def _outside_stance(self) -> FloatArray | None:
        """The direction (2,) of a step the model needs to stand, or None.

        The standing CoM can be held only while the ZMP that holds its DCM still,
        ``xi + offset(h)`` (``xi = c + c_dot / omega``, the wrench's offset of eq. 3),
        stays inside the ZMP box of the feet. A steady wrench is held by leaning (the
        standing CoM moves to the centre minus that offset); a sudden one moves the
        point out of the box faster than a lean can follow, and the robot must step
        (the paper's footstep variables, standing). Returns the point's offset from
        the box's centre."""
        p = self.params
        xi = self._dcm_under_wrench()
        box = double_support_box(self.machine.feet, p.robot)
        if box.violation_m(xi) <= 0.0:
            return None
        return xi - box.p_world_centre

    @property
    def _omega_1_s(self) -> float:
        """The pendulum's natural frequency ``omega = sqrt(g / c_z)`` [1/s]."""
        return math.sqrt(GRAVITY_MPS2 / self.params.robot.com_height_m)

    def _model_dcm_m(self) -> FloatArray:
        """The model's DCM ``xi = c + c_dot / omega`` (2,), world frame [m]."""
        return self._state[0] + self._state[1] / self._omega_1_s

    def _dcm_under_wrench(self) -> FloatArray:
        """Where the ZMP must be to hold the model's DCM still under the wrench (2,) [m]:
        ``xi + offset(h)``, ``xi = c + c_dot / omega`` (eq. 3)."""
        p = self.params
        return self._model_dcm_m() + zmp_offset_m(
            self._last_wrench, p.robot.mass_kg, p.robot.com_height_m
        )

    def _advance_follower(self, f_world: FloatArray, dt_s: float) -> None:
        """Integrate the impedance (eq. 16, K = 0) under the force it is fed for one
        control period: the follower's sway-free velocity (zero while standing)."""
        if self.machine.mode == "standing" or self._role.leader_weight >= 1.0:
            self._v_follower = np.zeros(2)
            self._p_follower = self._state[0].copy()
            return
        imp = self.params.impedance
        if imp.mass_kg > 0.0 and imp.braking_damping_ns_per_m <= imp.damping_ns_per_m:
            accel = (f_world - imp.damping_ns_per_m * self._v_follower) / imp.mass_kg
            self._v_follower = self._v_follower + dt_s * accel
        elif imp.mass_kg > 0.0:
            # per axis of the support foot, as the force's bounds (a braking damping
            # acts where the force opposes the velocity)
            yaw = self.machine.feet[self.machine.support_side].yaw_rad
            c, s = math.cos(yaw), math.sin(yaw)
            R = np.array([[c, -s], [s, c]])
            f_local, v_local = R.T @ f_world, R.T @ self._v_follower
            damping = imp.damping_per_axis(f_local, v_local)
            accel_local = (f_local - damping * v_local) / imp.mass_kg
            self._v_follower = self._v_follower + dt_s * (R @ accel_local)
        else:
            self._v_follower = np.asarray(f_world, dtype=float) / imp.damping_ns_per_m
        # the impedance's position, leading the CoM by at most what the tracking law
        # lags at this speed, plus FOLLOWER_LEAD_M
        gains = self.params.tracking
        allowed = np.abs(self._v_follower) * gains.damping_per_s / gains.stiffness_per_s2
        allowed += FOLLOWER_LEAD_M
        lead = self._p_follower + dt_s * self._v_follower - self._state[0]
        self._p_follower = self._state[0] + np.clip(lead, -allowed, allowed)

    def _advance_follower_yaw(self, n_z_nm: float, dt_s: float) -> None:
        """Integrate the follower's yaw impedance (:class:`~cocarry.wpg.params.YawImpedance`)
        under the vertical torque ``n_z_nm`` [N m] for one control period, and turn the
        future footsteps towards where it will be a step from now. With the turning off it
        does nothing; standing or leading, it rests on the feet's mean heading, where a
        standing follower's footsteps aim too (a walk that starts again does not turn on
        a lead left from the last one)."""
        imp, machine = self.params.yaw_impedance, self.machine
        if not imp.enabled:
            return
        if machine.mode == "standing" or self._role.leader_weight > 0.0:
            self._yaw_follower = self.feet_heading_rad
            self._yaw_rate_follower = 0.0
            if self._role.leader_weight == 0.0:
                machine.heading_rad = self._yaw_follower
            return
        size = abs(n_z_nm)
        torque = math.copysign(max(0.0, size - imp.deadzone_nm), n_z_nm)
        accel = (torque - imp.damping_nms_per_rad * self._yaw_rate_follower) / imp.inertia_kg_m2
        accel = min(max(accel, -imp.max_accel_radps2), imp.max_accel_radps2)
        rate = self._yaw_rate_follower + dt_s * accel
        self._yaw_rate_follower = min(max(rate, -imp.max_rate_radps), imp.max_rate_radps)
        # leading the body by at most a step's turn: a torque the feet cannot keep up
        # with winds up no heading to run to afterwards (FOLLOWER_LEAD_M's reason)
        body = self.feet_heading_rad
        limit = self.params.robot.max_turn_per_step_rad
        lead = math.remainder(self._yaw_follower + dt_s * self._yaw_rate_follower - body, math.tau)
        self._yaw_follower = body + min(max(lead, -limit), limit)
        ahead = self.params.timing.step_period_s * self._yaw_rate_follower
        machine.heading_rad = self._yaw_follower + ahead

    def _decide_walking(self, pull: FloatArray, t_now: float) -> None:
        p, machine = self.params, self.machine
        rho = self._role.leader_weight
        force = float(math.hypot(pull[0], pull[1]))
        pulled = force > p.start_force_n
        if pulled:
            self._quiet_since = None
        elif self._quiet_since is None:
            self._quiet_since = t_now
        moving = _norm(*self._v_follower.tolist()) > p.follower_moving_mps
        follower_wants = (
            pulled
            or moving
            or (self._quiet_since is not None and t_now - self._quiet_since < p.stop_delay_s)
        )
        horizon_s = p.timing.horizon_samples * p.timing.sample_period_s
        tau = float(self._path_time(np.asarray(t_now)))
        leader_wants = self._path is not None and self._path.moving_between(tau, tau + horizon_s)
        if self.halted:
            wants = False
        elif rho == 0.0:
            wants = follower_wants
        elif rho == 1.0:
            wants = leader_wants
        else:
            wants = follower_wants or leader_wants
        outside = self._outside_stance()
        if self._recovering and machine.mode != "standing" and outside is None:
            self._recovering = False  # the feet now hold it: the walk may stop
        wants = wants or self._recovering
        if machine.mode == "standing" and outside is not None and not self.halted:
            self._recovering = self._recovery_walk = True
            first_swing = recovery_swing(machine.feet, self._dcm_under_wrench(), p.robot)
            machine.start(first_swing)
            log.info(
                "walking MPC at t = %.3f s: recovery step (DCM outside the stance), %s foot first",
                t_now,
                first_swing,
            )
        elif machine.mode == "standing" and wants and (rho > 0.0 or pulled):
            direction = pull[:2]
            if rho > 0.0 and leader_wants and self._path is not None:
                direction = self._path.direction_at(tau + horizon_s / 2)
            lateral = direction[1]
            first: Side = "left" if lateral >= -0.5 * abs(direction[0]) else "right"
            if abs(lateral) > 0.5 * abs(direction[0]):
                first = "left" if lateral > 0 else "right"
            machine.start(first)
        elif machine.mode == "walking" and not wants and self._may_stop():
            machine.stop()
        if rho > 0.0 and self._path is not None:  # the feet turn with the leader's path
            ahead = tau + p.timing.step_period_s
            machine.heading_rad = self._path_facing_at(ahead)

    def _centre_stop(self) -> None:
        """Give the step timing the model's DCM, where a stop step centres the final feet
        (``WalkingParams.stop_centre_deadband_m``; the DCM is where the CoM can come to
        rest over them)."""
        band = self.params.stop_centre_deadband_m
        if band is None:
            return
        x, y = self._model_dcm_m().tolist()
        self.machine.stop_centre_m = (x, y)
        self.machine.stop_centre_deadband_m = band
        self.machine.stop_capture_m = self._dcm_after_landing()

    def _dcm_after_landing(self) -> tuple[float, float] | None:
        """The model's DCM under the wrench (eq. 3) forecast at the end of the transition
        after the coming touchdown (world, [m]), the ZMP held at the stance sole's centre
        until then: ``z + (xi - z) exp(omega t)``. The ZMP moves onto the landed foot
        over the transition, so this overestimates how far the DCM runs; None in double
        support."""
        machine, timing = self.machine, self.params.timing
        if machine.swing_side is None:
            return None
        t_rem = (machine.touchdown_tick - machine.tick) * timing.control_period_s
        t_rem += timing.transition_s
        z = machine.feet[machine.support_side].p_world_foot
        xi = self._dcm_under_wrench()
        x, y = (z + (xi - z) * math.exp(self._omega_1_s * max(t_rem, 0.0))).tolist()
        return (x, y)

    def _gate_first_step(self, t_now: float) -> None:
        """Postpone a walk's first lift-off while that step could not capture the DCM.

        At the last tick before the first foot lifts, the model's DCM under the wrench
        (``xi + offset(h)``, eq. 3) is checked against what a step over the swing time
        can reach (:func:`~cocarry.wpg.timing.step_captures`). A partner's sideways force
        that leans the robot toward the swing side leaves it outside: lifting then
        commits the stance foot to a DCM it cannot hold, and the plan runs away with it
        (a stretcher pushed sideways at 28 N fell 0.7 s after such a lift-off). The
        ZMP is then free around both feet again for one more sample (the transition
        starts again after it), the MPC's preview of the coming stance shifting the
        CoM toward it, for at most ``timing.first_step_delay_max_s`` in all. A
        recovery step never waits, nor a walk whose DCM has left the box around both
        feet (only a step holds it then)."""
        machine, p = self.machine, self.params
        if machine.mode != "walking":
            self._first_step_waited_s, self._recovery_walk = 0.0, False
            return
        if self._recovery_walk or machine.tick != machine.lift_off_tick - 1:
            return
        if not machine.before_first_lift_off:
            return
        if self._first_step_waited_s + p.timing.sample_period_s > (
            p.timing.first_step_delay_max_s + 1e-9
        ):
            return
        omega = self._omega_1_s
        xi = self._dcm_under_wrench()
        stance = machine.feet[machine.support_side]
        swing = other_side(machine.support_side)
        if step_captures(xi, stance, swing, p.robot, p.timing.single_support_s, omega):
            return
        if self._outside_stance() is not None:
            return  # beyond both feet: waiting cannot bring it back, the step must go
        delay = machine.postpone_first_lift_off()
        if delay:
            self._first_step_waited_s += delay * p.timing.control_period_s
            self._replan = True
            log.info(
                "walking MPC at t = %.3f s: first lift-off postponed by %.1f s (the %s step "
                "could not capture the DCM)",
                t_now,
                self._first_step_waited_s,
                swing,
            )

    def _may_stop(self) -> bool:
        """Whether a walk may stop now: capturable, and not in the second half of a swing
        (a foot that far through its swing lands where the plan puts it, and the stop
        step is the next one; earlier, the swing becomes the stop step).

        Stopping late in flight made the swinging foot the stop step, beside the stance
        foot: a front-wrap leader stopping at 0.115 m/s had its swing foot's landing moved
        back by 15 cm in the last 50 ms of the swing, its DCM 12 cm ahead of both feet
        and beyond their toes; it fell forward."""
        machine, timing = self.machine, self.params.timing
        if machine.swing_side is not None and not machine.target_frozen:
            remaining_s = (machine.touchdown_tick - machine.tick) * timing.control_period_s
            if remaining_s < 0.5 * timing.single_support_s:
                return False
        return self._capturable()

    def _capturable(self) -> bool:
        """Whether the walk may stop now.

        Forward (along the feet's heading), the CoM's capture offset ``|c_dot| / omega``
        (the DCM's lead on the CoM, omega = sqrt(g / c_z)) must be within
        ``stop_capture_fraction`` of the ZMP box's half-length: a faster CoM cannot be
        brought to rest over a stance of feet side by side, so the walk keeps stepping,
        its footsteps free, while the objective slows it down (a leader stopping from
        0.18 m/s after one step tipped forward over its final stance). Sideways, the
        point that holds the model's DCM still under the wrench (``xi + offset(h)``,
        eq. 3) must lie within the ZMP box around both feet, where the final stance can
        hold it. The sideways sway runs between the feet at
        every step; judged on the speed's norm, as before, it let a walk on a wide
        stance and narrow soles stop only at the turns of its sway (a G1: up to
        0.44 m/s sideways; its stretcher follower stopped, took a recovery step 30 ms
        later and fell). Before a step of the walk has landed there is no sway, and the
        whole capture offset counts, as before."""
        p = self.params
        omega = self._omega_1_s
        bound_m = p.stop_capture_fraction * p.robot.zmp_half_length_m
        v = self._state[1]
        if self.machine.landed_this_walk == 0:
            # no step has landed: a sideways motion is a lean or a push, not a gait's
            # sway, and counts in full (a standing leader pushed sideways at 200 N would
            # otherwise end its recovery walk before lifting a foot)
            return float(np.hypot(*v)) / omega <= bound_m
        yaw = self.feet_heading_rad
        forward_mps = math.cos(yaw) * float(v[0]) + math.sin(yaw) * float(v[1])
        if abs(forward_mps) / omega > bound_m:
            return False
        box = double_support_box(self.machine.feet, p.robot)
        return abs(box.local(self._dcm_under_wrench())[1]) <= box.half_y_m

    def _objective(
        self, sample_t: FloatArray, h_last: FloatArray, box: SupportBox | None
    ) -> MpcObjective:
        p = self.params
        standing = self.machine.mode == "standing"
        stand = self._state[0].copy()
        if box is not None:
            stand = box.p_world_centre - zmp_offset_m(h_last, p.robot.mass_kg, p.robot.com_height_m)
        reference = None
        if self._path is not None and self._role.leader_weight > 0.0:
            reference = self._path.sample(self._path_time(sample_t), self._path_anchor)
            if self.halted:  # held still where the path was at the halt
                still = np.zeros_like(reference.v_world_com)
                reference = dataclasses.replace(reference, v_world_com=still, a_world_com=still)
        track = None
        if self.params.weights.follower_track > 0.0 and self._role.leader_weight < 1.0:
            ahead = (sample_t - self.t_s)[:, None]
            track = CoMReferenceSamples(
                self._p_follower[None, :] + ahead * self._v_follower[None, :],
                np.repeat(self._v_follower[None, :], len(sample_t), axis=0),
                np.zeros((len(sample_t), 2)),
            )
        return MpcObjective(
            leader_weight=self._role.leader_weight,
            standing=standing,
            p_world_equilibrium=self._equilibrium,
            reference=reference,
            p_world_stand=stand,
            follower_track=track,
        )

    def _advance_swing(
        self, target: FootPose | None, swing_before: Side | None
    ) -> SwingReference | None:
        machine, p = self.machine, self.params
        side = machine.swing_side
        if side is None:
            self._swing = None
            return None
        if self._swing is None or self._swing.side != side or swing_before is None:
            self._swing = SwingFoot(
                side, machine.feet[side], p.timing.single_support_s, p.robot.step_height_m
            )
        if machine.stop_index == 1:
            goal = machine.stop_pose(machine.feet[other_side(side)], side)
        elif machine.frozen_target is not None:
            goal = machine.frozen_target
        else:
            goal = target if target is not None else machine.feet[side]
        return self._swing.advance(goal, p.timing.control_period_s, machine.target_frozen)
