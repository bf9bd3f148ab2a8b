"""The whole-body controller: per-tick API for the carrying FSM (paper Sec. V).

One :class:`WholeBodyController` per robot. Every 5 ms the FSM calls
:meth:`WholeBodyController.step` with the active state's
:class:`~cocarry.wbc.states.StateProblem` and the tick's :class:`WbcTargets`;
the controller composes the QP (eq. 25) from its reusable tasks and
constraints, solves it, integrates ``qdd`` with eq. 34 into joint set-points
and computes the torques of eq. 38. It never raises: a failed solve returns a
flagged fallback (hold the last feasible posture, velocities damped) with the
conflicting constraint blocks named.

With ``WbcParams.fast``, a tick whose problem structure has been solved
before runs through that structure's plan (:mod:`cocarry.wbc.plan`): the same
numbers as :meth:`WholeBodyController.build` filled and solved in compiled
code, checked like every fast answer; when the check fails, the tick is built
and solved as usual (the reduced path's cold solve, then the plain path).

State used by the QP: by default the controller's own integrated state
``(q_cmd, v_cmd)`` (the paper's position-controlled HRP-4: set-points are the
integral of the QP's accelerations, the servos track them). With
``measured=`` given to :meth:`step` and ``WbcParams.feedback == "measured"``,
the QP runs at the measured state instead (torque control, or closing the loop
on the estimator); with ``"integrated"`` the measured state is not used, and
:meth:`WholeBodyController.reset` re-anchors the integrated state on a measured
one (start-up, after a fallback). Balance feedback under position control (a
DCM term on the CoM target, notes/walking-facts.md) belongs to the caller, which
owns the walking MPC's plan; the sag feed-forward of the output stage is here.

The carried load enters the dynamics as known external wrenches at the grasp
frames (``WbcTargets.wrenches``): the wrist F/T sensors measure the object's
weight and the partner's force together, so no object inertia model is needed
and the same path serves the partner's pull, a bucket and a table.
"""

from __future__ import annotations

import itertools
import logging
from collections.abc import Mapping
from dataclasses import dataclass, field, replace
from typing import Literal

import numpy as np
import pinocchio as pin

from cocarry.errors import (
    InvalidValueError,
    UnknownNameError,
    require_choice,
    require_positive,
    reraise_interrupt,
)
from cocarry.robot import SIDES, RobotModel
from cocarry.robot.model import BASE_FRAME
from cocarry.spatial import quat_yaw_rad
from cocarry.wbc import states
from cocarry.wbc.arm_load import carried_shares
from cocarry.wbc.constraints import (
    Constraint,
    ContactConstraint,
    DynamicsConstraint,
    FrictionConeConstraint,
    HoldConstraint,
    JointPositionLimit,
    JointVelocityLimit,
    TickData,
)
from cocarry.wbc.contacts import FrictionParams, SurfaceContact
from cocarry.wbc.kinematics import KinematicState
from cocarry.wbc.outputs import outputs
from cocarry.wbc.plan import TickPlan
from cocarry.wbc.qp import (
    BoundBlock,
    ConstraintBlock,
    CostTerm,
    QpLayout,
    QpProblem,
)
from cocarry.wbc.reduced import ReducedSolver
from cocarry.wbc.solver import BlockResidual, QpSolution, SolveStatus, solve_qp
from cocarry.wbc.states import StateProblem
from cocarry.wbc.tasks import (
    ComTask,
    ForceRegularisationTask,
    FrameTask,
    PointReference,
    PoseReference,
    PostureTask,
    Task,
    TaskGains,
)

log = logging.getLogger(__name__)

Feedback = Literal["integrated", "measured"]


@dataclass(frozen=True)
class WbcParams:
    """Parameters of the whole-body controller.

    Attributes:
        dt_s: Control period of eq. 34 [s] (5 ms, as on the HRP-4).
        friction: Friction cone of every foot corner (mu, generators).
        com: CoM task gains [1/s^2, 1/s] and weight [-].
        swing_foot: Swing-foot task gains and weight.
        grasp: Grasp-frame set-point task gains and weight.
        object: Object-frame set-point task gains and weight.
        posture: Posture task (33) gains and weight (low: a default posture).
        torso: Torso orientation task (a base objective next to the posture): keeps
            the torso upright, its yaw free to follow the feet; weights per world
            axis (six entries, the last three for roll, pitch, yaw). Without it the
            QP reaches for far grasp targets by pitching the whole upper body, which
            a position-controlled humanoid does not survive. Zero weights switch it off.
        base: Base orientation task on the floating base (the pelvis): level, facing
            ``WbcTargets.heading_rad`` (weights per world axis, as ``torso``; the yaw
            weight 0 by default: the yaw row then only follows the integrated yaw, and
            at 1 the full stretcher fell at 27 s). The torso task
            alone leaves the pelvis to weak posture terms, and the QP tilts it to help
            the other tasks: 37 deg while reaching down for the stretcher's handles,
            20 deg while releasing a hugged box. Weak (1): the stretcher's low handles
            need a hip hinge (at 3 the hands no longer get the stretcher down onto its
            trestle); at 1 the tilts are 18 and 7 deg, and at most 4 deg while
            walking. Zero weights switch it off.
        force_weight: Weight of ``||lambda||^2`` (35) [1/N^2].
        hold_stiffness: Stabilising stiffness of the hold constraints [1/s^2].
        contact_damping_1_s: Velocity gain of the contact constraints (31, 32)
            [1/s]: the contact frames' desired acceleration is ``-gain * velocity``
            instead of zero. Under ``feedback="integrated"`` the paper's form keeps
            whatever velocity a contact frame had when the contact was made, and the
            integrated model's feet creep (4-5 cm down in 10 s of a shoulder carry,
            the real feet being on the floor); damping pins them. 0 is the paper's form.
        regularisation: Added to the QP Hessian's diagonal [-].
        feedback: QP state: ``"integrated"`` (own state) or ``"measured"``.
        sag_feedforward: Add ``(tau + kv qd_cmd) / kp`` to the joint set-points
            (position-controlled joints, notes/walking-facts.md).
        fallback_damping_1_s: Velocity damping of the fallback command [1/s].
        fast: Use the reduced (equality-eliminated) QP path, checked by KKT.
        torque_limits: ``(joint, limit)`` pairs overriding the model's effort
            limits [N m] (e.g. a derated actuator).
        arm_load_margin: Fraction of the torque limits the static torques of an
            external wrench may use in the arm and torso joints that carry it; the
            model gets the share of a larger wrench that fits (:mod:`cocarry.wbc.arm_load`:
            the arm yields). None: every wrench as measured [-]. Tried at 0.6 (sixth
            session), leaving 40 % of those limits to the motion: four of ten failing
            hand-grasp variants then completed and, of the first 100 drawn variants of the
            envelope campaign, 4 hand-grasp ones gained against 2 lost, but over the 500
            (with the partner's spring under body grasps) the hand grasps gained 25 and
            lost 26; 0.9 stays.
    """

    dt_s: float = 0.005
    friction: FrictionParams = field(default_factory=lambda: FrictionParams())
    com: TaskGains = field(default_factory=lambda: TaskGains(stiffness=100.0, weight=100.0))
    swing_foot: TaskGains = field(default_factory=lambda: TaskGains(stiffness=400.0, weight=100.0))
    grasp: TaskGains = field(default_factory=lambda: TaskGains(stiffness=100.0, weight=100.0))
    object: TaskGains = field(default_factory=lambda: TaskGains(stiffness=100.0, weight=100.0))
    posture: TaskGains = field(default_factory=lambda: TaskGains(stiffness=10.0, weight=0.1))
    torso: TaskGains = field(
        default_factory=lambda: TaskGains(stiffness=100.0, weight=(0.0, 0.0, 0.0, 10.0, 10.0, 1.0))
    )
    base: TaskGains = field(
        default_factory=lambda: TaskGains(stiffness=100.0, weight=(0.0, 0.0, 0.0, 1.0, 1.0, 0.0))
    )
    force_weight: float = 1e-6
    hold_stiffness: float = 400.0
    contact_damping_1_s: float = 10.0
    regularisation: float = 1e-9
    feedback: Feedback = "integrated"
    sag_feedforward: bool = True
    fallback_damping_1_s: float = 20.0
    fast: bool = True
    torque_limits: tuple[tuple[str, float], ...] = ()
    arm_load_margin: float | None = 0.9

    def __post_init__(self) -> None:
        require_positive("dt_s", self.dt_s)
        require_choice("feedback", self.feedback, ("integrated", "measured"))
        for name in (
            "force_weight",
            "hold_stiffness",
            "contact_damping_1_s",
            "regularisation",
            "fallback_damping_1_s",
        ):
            value = getattr(self, name)
            if not (isinstance(value, int | float) and 0 <= value < float("inf")):
                raise InvalidValueError(name, value, "a finite number >= 0")
        for joint, limit in self.torque_limits:
            require_positive(f"torque_limits[{joint!r}]", limit)
        margin = self.arm_load_margin
        if margin is not None and (
            isinstance(margin, bool) or not (isinstance(margin, int | float) and 0 < margin <= 1)
        ):
            raise InvalidValueError("arm_load_margin", margin, "None or a number in (0, 1]")


@dataclass(frozen=True)
class WbcTargets:
    """References for one tick, as the FSM gets them from the MPC and the plan.

    Every field may be left at None: the task then keeps its last reference
    (the value at the tick it first ran, if it never had one).

    Attributes:
        com: CoM position [m], velocity [m/s], acceleration [m/s^2].
        swing_foot: Swing sole pose trajectory (single support).
        frames: Frame name -> set-point (pregrasp / squeeze poses).
        object: Object-frame set-point while holding.
        object_in_grasp: Pose of the object frame in the first grasp frame,
            read when a hold starts (default: midpoint of the grasp frames,
            orientation of the first) [m, -].
        posture: Desired configuration (full q; base ignored) [rad].
        wrenches: Frame name -> measured wrench applied *to the robot* by the
            object and partner, world axes at the frame origin ``[f; n]`` [N, N m].
        hold_references: ``(frame_a, frame_b)`` -> pose of ``b`` in ``a`` that a
            hold keeps, read when the hold starts (default: as found then).
        heading_rad: Yaw the pelvis faces (the base task, ``WbcParams.base``) [rad];
            None: its own integrated yaw (the base task's yaw row then only damps).
    """

    com: PointReference | None = None
    swing_foot: PoseReference | None = None
    frames: Mapping[str, PoseReference] = field(default_factory=dict)
    object: PoseReference | None = None
    object_in_grasp: pin.SE3 | None = None
    posture: np.ndarray | None = None
    wrenches: Mapping[str, np.ndarray] = field(default_factory=dict)
    hold_references: Mapping[tuple[str, str], pin.SE3] = field(default_factory=dict)
    heading_rad: float | None = None


@dataclass(frozen=True)
class MeasuredState:
    """Measured robot state.

    Attributes:
        q: Configuration [m, -, rad].
        v: Generalised velocity [m/s, rad/s].
    """

    q: np.ndarray
    v: np.ndarray


@dataclass(frozen=True)
class WbcResult:
    """Output of one control tick.

    Attributes:
        state: Name of the state problem that ran.
        status: Status of the QP solve.
        fallback: True when the command is the safe fallback, not a QP answer.
        qdd: Generalised accelerations [m/s^2, rad/s^2] (nv).
        tau: Actuated joint torques of eq. 38 [N m] (nv - 6).
        tau_floating_base: The six floating-base rows of eq. 38, zero up to the
            solver's tolerance [N, N m].
        contact_wrenches: Contact name -> wrench on the robot at the contact
            frame origin, world axes ``[f; n]`` [N, N m].
        contact_forces: Contact name -> corner forces ``K_fc lambda`` (eq. 24),
            one row per corner (4 x 3), world axes [N].
        q_command: Integrated configuration (34) [m, -, rad].
        v_command: Integrated velocity (34) [m/s, rad/s].
        joint_setpoints: Position set-points of the actuated joints [rad]
            (``q_command``, plus the sag feed-forward when enabled).
        conflicts: Per-block residuals when the QP was infeasible.
        solution: The raw QP solution (path, KKT residual, iterations).
        message: Human-readable note on a fallback.
    """

    state: str
    status: SolveStatus
    fallback: bool
    qdd: np.ndarray
    tau: np.ndarray
    tau_floating_base: np.ndarray
    contact_wrenches: dict[str, np.ndarray]
    contact_forces: dict[str, np.ndarray]
    q_command: np.ndarray
    v_command: np.ndarray
    joint_setpoints: np.ndarray
    conflicts: tuple[BlockResidual, ...] = ()
    solution: QpSolution | None = None
    message: str = ""


class WholeBodyController:
    """Weighted whole-body QP over ``[qdd; lambda]`` for one robot (paper Sec. V).

    Args:
        robot: The robot model (frames by cocarry names).
        params: Controller parameters.
    """

    _tick: TickData  # the last build()'s tick data, read by the output stage

    # The per-state problem factories, re-exported for the FSM's convenience.
    double_support = staticmethod(states.double_support)
    single_support = staticmethod(states.single_support)
    grasp = staticmethod(states.grasp)
    hold_lift_place = staticmethod(states.hold_lift_place)
    hold_walk = staticmethod(states.hold_walk)

    def __init__(self, robot: RobotModel, params: WbcParams | None = None) -> None:
        self.robot = robot
        self.params = params = params or WbcParams()
        model = robot.model
        self.kin = KinematicState(robot)
        self.contacts: dict[str, SurfaceContact] = {}
        self._contact_constraints: dict[str, ContactConstraint] = {}
        self._constraints: dict[StateProblem, list[Constraint]] = {}  # per state, once
        self._layouts: dict[tuple[str, ...], QpLayout] = {}
        self._epoch = 0  # counts the contacts' registrations (part of the QP's structure)
        for side in SIDES:
            foot = robot.description.feet[side]
            self.add_contact(
                SurfaceContact(
                    states.foot_contact(side),
                    states.sole_frame(side),
                    foot.length_m,
                    foot.width_m,
                    params.friction,
                )
            )
        self.com_task = ComTask(params.com)
        self._com_source: PointReference | None = None  # the last set-point's source
        self._com_set_point = PointReference(np.zeros(3))
        # the base task's last reference, keyed on the yaw's bits (-0.0 is not 0.0)
        self._heading: tuple[str, PoseReference] | None = None
        self.posture_task = PostureTask(params.posture, model.nv, robot.q_reference)
        self.force_task = ForceRegularisationTask(params.force_weight)
        self.torso_task = FrameTask(
            "torso_upright", "torso", params.torso, mode="orientation", upright=True
        )
        self.base_task = FrameTask(
            "base_upright", BASE_FRAME, params.base, mode="orientation", heading=True
        )
        self._upright_tasks = [
            task
            for task, gains in ((self.torso_task, params.torso), (self.base_task, params.base))
            if np.any(np.asarray(gains.weight) > 0)
        ]
        self._frame_tasks: dict[tuple[str, str, str], FrameTask] = {}
        self._object_task: FrameTask | None = None
        # one hold per frame pair and kind (pose or position), made once: the per-state
        # constraint lists keep them
        self._holds: dict[tuple[str, str, str], HoldConstraint] = {}
        self._active_holds: tuple[str, ...] = ()
        tau_max = model.effortLimit[6:].copy()
        for joint, limit in params.torque_limits:
            tau_max[robot.idx_v(joint) - 6] = require_positive(f"torque limit of {joint}", limit)
        self._base_constraints: list[Constraint] = [
            DynamicsConstraint(tau_max),
            JointVelocityLimit(model.velocityLimit[6:]),
            JointPositionLimit(model.lowerPositionLimit[7:], model.upperPositionLimit[7:]),
            FrictionConeConstraint(),
        ]
        gains = [robot.description.gains_for(j) for j in robot.joint_names]
        self._tau_max = tau_max
        self._kp = np.array([g.kp for g in gains])
        self._kd = np.array([g.kd for g in gains])
        self.q_cmd = robot.q_reference.copy()
        self.v_cmd = np.zeros(model.nv)
        self._last_feasible: WbcResult | None = None
        self._fast = ReducedSolver() if params.fast else None
        # The fast tick's plans, per (state problem, external wrenches' frames).
        self._plans: dict[tuple, TickPlan | None] = {}
        self._built: tuple[tuple[Task, ...], list[Constraint]] = ((), [])
        # The last tick's share of each external wrench the model took (cocarry.wbc.arm_load).
        self.wrench_shares: dict[str, float] = {}

    # ------------------------------------------------------------ set-up
    def add_contact(self, contact: SurfaceContact) -> None:
        """Register a contact (switched on by the states that name it)."""
        self.robot.frame_id(contact.frame)  # fails early, listing the valid frames
        self.contacts[contact.name] = contact
        self._epoch += 1  # a new structure for every problem
        self._plans = {}
        self._layouts = {}
        self._constraints = {}

    def reset(self, q: np.ndarray, v: np.ndarray | None = None) -> None:
        """Set the integrated state (e.g. to the measured state at start-up)."""
        self.q_cmd = np.array(q, dtype=float)
        self.v_cmd = np.zeros(self.robot.model.nv) if v is None else np.array(v, dtype=float)
        self._last_feasible = None

    # ------------------------------------------------------------ building
    def _frame_task(self, servo: states.FrameServo) -> FrameTask:
        key = (servo.frame, servo.role, servo.axes)
        task = self._frame_tasks.get(key)
        if task is None:
            gains = self.params.swing_foot if servo.role == "swing" else self.params.grasp
            task = FrameTask(f"frame:{servo.frame}", servo.frame, gains, servo.axes)
            self._frame_tasks[key] = task
        return task

    def _hold(self, pair: tuple[str, str], axes: str) -> HoldConstraint:
        """The hold constraint (44-46) between a pair of frames, of a kind (pose or position)."""
        key = (*pair, axes)
        hold = self._holds.get(key)
        if hold is None:
            hold = self._holds[key] = HoldConstraint(*pair, self.params.hold_stiffness, axes=axes)
        return hold

    def _start_hold(self, problem: StateProblem, targets: WbcTargets) -> None:
        """Record the grasp's relative poses and attach the object frame (start of a hold)."""
        frames = problem.holds
        for pair in itertools.pairwise(frames):
            self._hold(pair, problem.hold_axes).T_a_b_ref = targets.hold_references.get(pair)
        T_first = self.kin.frame(frames[0]).T_world_frame
        T_in_grasp = targets.object_in_grasp
        if T_in_grasp is None:
            mid = np.mean([self.kin.frame(f).T_world_frame.translation for f in frames], axis=0)
            T_in_grasp = pin.SE3(np.eye(3), T_first.rotation.T @ (mid - T_first.translation))
        self._object_task = FrameTask(
            "object", frames[0], self.params.object, T_frame_point=T_in_grasp
        )
        self._active_holds = frames

    def _tasks(self, problem: StateProblem, targets: WbcTargets) -> list[Task]:
        com = targets.com
        if com is not None:
            if problem.com == "set_point" and com is not self._com_source:
                self._com_source, self._com_set_point = com, com.as_set_point()
            self.com_task.set_reference(com if problem.com == "tracking" else self._com_set_point)
        elif self.com_task.reference is None:
            self.com_task.set_reference(PointReference(self.kin.com().p_world_com))
        self.posture_task.set_reference(
            self.robot.q_reference if targets.posture is None else targets.posture
        )
        # the pelvis level, facing the given heading (else its own integrated yaw)
        yaw = targets.heading_rad
        if yaw is None:
            x, y, z, w = self.q_cmd[3:7]
            yaw = float(quat_yaw_rad(x, y, z, w))
        key = float(yaw).hex()
        if self._heading is None or self._heading[0] != key:
            c, s = np.cos(yaw), np.sin(yaw)
            R_heading = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
            self._heading = key, PoseReference(pin.SE3(R_heading, np.zeros(3)))
        self.base_task.set_reference(self._heading[1])
        tasks: list[Task] = [self.com_task, self.posture_task, self.force_task]
        tasks += self._upright_tasks
        for servo in problem.frames:
            task = self._frame_task(servo)
            ref = targets.swing_foot if servo.role == "swing" else targets.frames.get(servo.frame)
            if ref is not None:
                task.set_reference(ref if servo.mode == "tracking" else ref.as_set_point())
            elif task.reference is None:
                task.set_reference(PoseReference(self.kin.frame(servo.frame).T_world_frame))
            tasks.append(task)
        if problem.object_task and self._object_task is not None:
            task = self._object_task
            if targets.object is not None:
                task.set_reference(targets.object.as_set_point())
            elif task.reference is None:
                task.set_reference(PoseReference(task.kinematics(self.kin).T_world_frame))
            tasks.append(task)
        return tasks

    def build(self, problem: StateProblem, targets: WbcTargets) -> QpProblem:
        """Assemble the QP of ``problem`` at the current kinematic state (inspectable)."""
        for name in problem.contacts:
            if name not in self.contacts:
                raise UnknownNameError("contact", name, self.contacts)
        if problem.holds != self._active_holds:
            if problem.holds:
                self._start_hold(problem, targets)
            else:
                self._active_holds, self._object_task = (), None
        layout = self._layouts.get(problem.contacts)
        if layout is None:
            contacts = tuple(self.contacts[c] for c in problem.contacts)
            layout = self._layouts[problem.contacts] = QpLayout(self.robot.model.nv, contacts)
        tasks = self._tasks(problem, targets)
        costs: list[CostTerm] = [t.cost(self.kin, layout) for t in tasks]
        tick = TickData.build(self.kin, layout, self.params.dt_s, targets.wrenches)
        constraints = self._constraints.get(problem)
        if constraints is None:
            constraints = [self._contact_constraint(c) for c in problem.contacts]
            constraints += [self._hold(pair, problem.hold_axes) for pair in problem.hold_pairs()]
            constraints += self._base_constraints
            self._constraints[problem] = constraints
        blocks: list[ConstraintBlock] = []
        bounds: list[BoundBlock] = []
        for constraint in constraints:
            for block in constraint.blocks(tick):
                if isinstance(block, BoundBlock):
                    bounds.append(block)
                else:
                    blocks.append(block)
        self._tick = tick
        self._built = (tuple(tasks), constraints)
        # The structure is fixed by the state problem, the contacts' registry and
        # whether the object task runs (the upright tasks are on or off for good).
        structure = ("controller", self._epoch, problem, len(costs))
        return QpProblem(layout, costs, blocks, bounds, self.params.regularisation, structure)

    def _contact_constraint(self, name: str) -> ContactConstraint:
        constraint = self._contact_constraints.get(name)
        if constraint is None or constraint.contact is not self.contacts[name]:
            constraint = self._contact_constraints[name] = ContactConstraint(
                self.contacts[name], self.params.contact_damping_1_s
            )
        return constraint

    # ------------------------------------------------------------ the tick
    def step(
        self,
        problem: StateProblem,
        targets: WbcTargets | None = None,
        measured: MeasuredState | None = None,
    ) -> WbcResult:
        """One control tick: build, solve, integrate (34), torques (38). Never raises."""
        targets = targets or WbcTargets()
        self.wrench_shares = {}
        try:
            if measured is not None and self.params.feedback == "measured":
                q, v = np.asarray(measured.q, dtype=float), np.asarray(measured.v, dtype=float)
            else:
                q, v = self.q_cmd, self.v_cmd
            plan = self._plans.get((problem, tuple(targets.wrenches))) if self._fast else None
            if plan is not None and problem.holds == self._active_holds:
                self.kin.update_dynamics(q, v)
                targets = self._carried(targets)
                result = self._planned(plan, problem, targets)
                if result is not None:
                    return result
            else:
                self.kin.update(q, v)
                targets = self._carried(targets)
            qp = self.build(problem, targets)
            solution = solve_qp(qp, self._fast)
            if self._fast is not None and solution.ok and solution.path == "reduced":
                self._make_plan(problem, targets, qp)
        except Exception as exc:  # a control loop must survive any failure
            reraise_interrupt(exc)
            log.exception("whole-body tick failed in state %s", problem.name)
            return self._fallback(problem, None, f"tick failed: {exc!r}")
        if not solution.ok:
            names = ", ".join(c.name for c in solution.conflicts) or "unknown"
            return self._fallback(
                problem, solution, f"QP {solution.status.value}; conflicts: {names}"
            )
        return self._command(problem, qp, solution)

    def _carried(self, targets: WbcTargets) -> WbcTargets:
        """The targets with each external wrench cut to the share its arm carries."""
        margin = self.params.arm_load_margin
        if margin is None or not targets.wrenches:
            return targets
        shares = carried_shares(self.kin, targets.wrenches, self._tau_max, margin)
        self.wrench_shares = shares
        if all(share >= 1.0 for share in shares.values()):
            return targets
        wrenches = {n: shares[n] * np.asarray(w, dtype=float) for n, w in targets.wrenches.items()}
        return replace(targets, wrenches=wrenches)

    def _make_plan(self, problem: StateProblem, targets: WbcTargets, qp: QpProblem) -> None:
        """The fast tick's plan of this problem's structure, from the tick just built."""
        assert self._fast is not None and qp.structure is not None
        key = (problem, tuple(targets.wrenches))
        tasks, constraints = self._built
        if key in self._plans:
            plan = self._plans[key]
            if plan is None or plan.matches(tasks, constraints):
                return  # (None: the plan does not cover this structure)
        if len(self._plans) > 64:  # (a long run through many states: start again)
            self._plans = {}
        self._plans[key] = TickPlan.create(
            self.kin,
            qp,
            tasks,
            constraints,
            self._fast.structures.get(qp.structure),
            key[1],
        )

    def _planned(
        self, plan: TickPlan, problem: StateProblem, targets: WbcTargets
    ) -> WbcResult | None:
        """One tick through the plan (:mod:`cocarry.wbc.plan`); None: build() must answer."""
        tasks = tuple(self._tasks(problem, targets))
        constraints = self._constraints.get(problem)
        st, fast = plan.structure, self._fast
        if (
            fast is None
            or st.w_bound is None
            or constraints is None
            or not plan.matches(tasks, constraints)
        ):
            return None
        layout = self._layouts[problem.contacts]
        x = np.empty(layout.n_x)
        wrenches = targets.wrenches
        try:
            status, res, tau_full, v_next, dq, wrenches_c, forces_c = plan.tick(
                wrenches, self.params.dt_s, fast.tol, x
            )
        except Exception as exc:  # e.g. a malformed reference: build() answers, and reports
            reraise_interrupt(exc)
            log.debug("fast tick plan failed; built path", exc_info=True)
            return None
        if status != 0 or not res <= 1e-6:
            return None
        st.warm_hits += 1
        plan.hits += 1
        solution = QpSolution(SolveStatus.OPTIMAL, x, "reduced", 1, 0, float(res))
        return self._result(problem, layout, solution, tau_full, v_next, dq, wrenches_c, forces_c)

    def _command(self, problem: StateProblem, qp: QpProblem, solution: QpSolution) -> WbcResult:
        kin, layout, dt = self.kin, qp.layout, self.params.dt_s
        x = solution.x
        tick = self._tick
        _, K_local, widths, starts = layout.contact_stack
        tau_full, v_next, dq, wrenches_c, forces_c = outputs(
            tick.dynamics_matrix,
            tick.dynamics_offset,
            x,
            kin.v,
            dt,
            tick.wrench_stack,
            K_local,
            tick.rotations,
            widths,
            starts,
        )
        return self._result(problem, layout, solution, tau_full, v_next, dq, wrenches_c, forces_c)

    def _result(
        self,
        problem: StateProblem,
        layout: QpLayout,
        solution: QpSolution,
        tau_full: np.ndarray,
        v_next: np.ndarray,
        dq: np.ndarray,
        wrenches_c: np.ndarray,
        forces_c: np.ndarray,
    ) -> WbcResult:
        """The tick's result from the output stage's numbers (eq. 34, 38, 24); integrates."""
        kin = self.kin
        qdd = solution.x[: layout.nv]
        wrenches, forces = {}, {}
        for i, contact in enumerate(layout.contacts):
            wrenches[contact.name] = wrenches_c[i]
            forces[contact.name] = forces_c[i]
        q_next = pin.integrate(kin.model, kin.q, dq)
        self.q_cmd, self.v_cmd = q_next, v_next
        result = WbcResult(
            state=problem.name,
            status=solution.status,
            fallback=False,
            qdd=qdd,
            tau=tau_full[6:],
            tau_floating_base=tau_full[:6],
            contact_wrenches=wrenches,
            contact_forces=forces,
            q_command=q_next,
            v_command=v_next,
            joint_setpoints=self.joint_setpoints(q_next, v_next, tau_full[6:]),
            solution=solution,
        )
        self._last_feasible = result
        return result

    def joint_setpoints(self, q: np.ndarray, v: np.ndarray, tau: np.ndarray) -> np.ndarray:
        """Position set-points of the actuated joints [rad].

        ``q_des + (tau_des + kv qd_des) / kp`` with the sag feed-forward (gains
        from the description), else ``q_des``.
        """
        q_joints = q[7:]
        if not self.params.sag_feedforward:
            return q_joints.copy()
        return q_joints + (tau + self._kd * v[6:]) / self._kp

    def _fallback(
        self, problem: StateProblem, solution: QpSolution | None, message: str
    ) -> WbcResult:
        """Hold the last feasible posture, joint velocities damped; flagged."""
        log.warning("whole-body fallback in state %s: %s", problem.name, message)
        self.wrench_shares = {}  # the fallback uses no wrench
        nv, dt = self.robot.model.nv, self.params.dt_s
        last = self._last_feasible
        q_hold = self.q_cmd if last is None else last.q_command
        tau = np.zeros(nv - 6) if last is None else last.tau
        v_next = self.v_cmd * max(0.0, 1.0 - self.params.fallback_damping_1_s * dt)
        q_next = pin.integrate(self.robot.model, q_hold, v_next * dt)
        qdd = (v_next - self.v_cmd) / dt
        self.q_cmd, self.v_cmd = q_next, v_next
        return WbcResult(
            state=problem.name,
            status=SolveStatus.FAILED if solution is None else solution.status,
            fallback=True,
            qdd=qdd,
            tau=tau,
            tau_floating_base=np.zeros(6),
            contact_wrenches={},
            contact_forces={},
            q_command=q_next,
            v_command=v_next,
            joint_setpoints=self.joint_setpoints(q_next, v_next, tau),
            conflicts=() if solution is None else solution.conflicts,
            solution=solution,
            message=message,
        )
