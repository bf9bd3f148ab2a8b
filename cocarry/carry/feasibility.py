"""Kinematic feasibility of a scenario's grasp postures, checked before any run.

The paper (Sec. V-E) found one of its body grasps (the side grasp of its Fig. 1)
kinematically infeasible on its robot; a run must refuse such a scenario with an
explanation instead of attempting it. For each posture of the grasp --
``pregrasp``, ``squeeze`` and ``lifted`` (the squeeze poses raised by the lift
height) -- :func:`check_feasibility` solves a whole-body IK on the real Pinocchio
model (:func:`cocarry.carry.posture_ik.solve_posture_ik`: feet fixed at their
reference poses, CoM over the support box, joint limits hard, grasp frames soft)
with the object placed where the scenario says, and reports per frame the
residual position and orientation error and the joints at their limits. A
posture is infeasible when a residual exceeds the tolerance.

A posture whose links intersect (:mod:`cocarry.carry.self_collision`) is
infeasible too, and so is one whose arms, torso or head cannot hold it against
gravity (a static torque above an effort limit; in the ``lifted`` posture the
robot also holds its share of the object's weight, :func:`object_load_n`, hung from
its holding frames), and one where a link that is
not meant to touch the object passes through it
(:mod:`cocarry.carry.object_clearance`; the IK keeps those links out, so this
names the links that could not be). The IK keeps the torques under their limits
against gravity alone, so a posture the object's weight overloads is refused, not
searched around. The IK is local: each posture is solved from the previous posture's
solution; if that misses, again from the reference posture and from a few seeded
random upper-body configurations
(:attr:`FeasibilityTolerances.restarts`), and the best solution is kept, so an
"infeasible" verdict means no start reached the targets.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from cocarry.carry.object_clearance import LinkClearance, ObjectClearance, exempt_joints
from cocarry.carry.posture_ik import (
    HAND_FRAMES,
    FrameResidual,
    IkParameters,
    IkResult,
    solve_posture_ik,
    upper_body_joints,
)
from cocarry.carry.scenario import Scenario
from cocarry.carry.self_collision import (
    CollisionPair,
    SelfCollisionChecker,
    self_collision_checker,
)
from cocarry.errors import CocarryError
from cocarry.robot import RobotModel, load_robot
from cocarry.sim.objects import get_object

POSTURES: tuple[str, ...] = ("pregrasp", "squeeze", "lifted")
"""Postures checked, in order."""


@dataclass(frozen=True)
class FeasibilityTolerances:
    """When a posture counts as reached.

    Attributes:
        position_m: Largest residual position error of a grasp frame [m].
        orientation_deg: Largest residual orientation error of a grasp frame [deg].
        restarts: Random restarts tried when the warm and reference starts miss [-].
        restart_spread_rad: Standard deviation of the random joint offsets of a
            restart, applied to the joints outside the legs [rad].
        seed: Seed of the restarts' random generator (the check is deterministic).
        pregrasp_clearance_m: Distance the links that do not grasp keep from the
            object in the pregrasp posture [m].
        squeeze_clearance_m: The same while squeezing and lifted [m]; negative: they
            may press into it as deep as the squeeze poses put the grasp frames
            (a shoulder pad's neighbouring link does).
        clearance_tolerance_m: A link closer than its clearance by more than this
            makes the posture infeasible [m].
    """

    position_m: float = 0.01
    orientation_deg: float = 5.0
    restarts: int = 6
    restart_spread_rad: float = 0.6
    seed: int = 0
    pregrasp_clearance_m: float = 0.01
    squeeze_clearance_m: float = -0.015
    clearance_tolerance_m: float = 0.005


@dataclass(frozen=True)
class PostureCheck:
    """Result for one posture.

    Attributes:
        posture: ``"pregrasp"``, ``"squeeze"`` or ``"lifted"``.
        feasible: All residuals within tolerance, the CoM inside the support box
            and no self-collision.
        residuals: Per grasp frame residual errors.
        joints_at_limits: Joints at a limit (the hand's gripper joints excluded).
        com_margin_m: Distance of the CoM ground projection inside the support box [m].
        self_collisions: Link pairs in collision at ``q``.
        overloaded_joints: ``(joint, static torque / effort limit)`` of the upper-body
            joints that cannot hold the posture against gravity, and in the ``lifted``
            posture the robot's share of the object's weight (ratio above 1).
        object_intrusions: Links that do not grasp but come closer to the object than
            the posture's clearance allows (negative distance: inside it).
        q: The IK configuration (Pinocchio convention) [m, rad].
    """

    posture: str
    feasible: bool
    residuals: tuple[FrameResidual, ...]
    joints_at_limits: tuple[str, ...]
    com_margin_m: float
    self_collisions: tuple[CollisionPair, ...]
    q: np.ndarray
    overloaded_joints: tuple[tuple[str, float], ...] = ()
    object_intrusions: tuple[LinkClearance, ...] = ()

    def worst(self) -> FrameResidual:
        """The residual with the largest position error."""
        return max(self.residuals, key=lambda r: r.position_error_m)


@dataclass(frozen=True)
class FeasibilityReport:
    """Feasibility of every grasp posture of a scenario on its robot.

    Attributes:
        scenario: Scenario name.
        robot: Robot name.
        feasible: All postures feasible.
        postures: One check per posture, in :data:`POSTURES` order.
        tolerances: Tolerances used.
        explanation: Human-readable summary (why it is infeasible, if it is).
    """

    scenario: str
    robot: str
    feasible: bool
    postures: tuple[PostureCheck, ...]
    tolerances: FeasibilityTolerances
    explanation: str


class InfeasibleGraspError(CocarryError):
    """A scenario whose grasp postures the robot cannot reach.

    Attributes:
        report: The feasibility report that explains why.
    """

    def __init__(self, report: FeasibilityReport) -> None:
        self.report = report
        super().__init__(report.explanation)


def _overloaded(result: IkResult) -> tuple[tuple[str, float], ...]:
    return tuple((j, r) for j, r in result.static_torque_ratio.items() if r > 1.0)


def object_load_n(scenario: Scenario) -> float:
    """The robot's share of the object's weight [N]: what the human does not carry
    (``1 - human.weight_share``) of the weight the controller believes."""
    return (1.0 - scenario.human.weight_share) * scenario.object.controller_weight_n


def holding_frames(scenario: Scenario) -> tuple[str, ...]:
    """The grasp frames that carry the object (the press frames only steady it)."""
    return tuple(f for f in scenario.grasp.frames if f not in scenario.grasp.press_frames)


def loaded_torque_ratio(
    robot: RobotModel, q: np.ndarray, frames: tuple[str, ...], load_n: float
) -> dict[str, float]:
    """Upper-body joint -> static torque over its effort limit [-] at ``q``, holding
    ``load_n`` [N] downwards shared equally by ``frames``.

    A downward force ``w`` on a frame needs ``J^T [0, 0, w]`` more torque, on top of
    the generalized gravity ``g(q)``.
    """
    model = robot.model
    data = model.createData()
    tau = pin.computeGeneralizedGravity(model, data, q).copy()
    pin.computeJointJacobians(model, data, q)
    pin.updateFramePlacements(model, data)
    force = np.array([0.0, 0.0, load_n / len(frames)])
    for frame in frames:
        J = pin.getFrameJacobian(
            model, data, robot.frame_id(frame), pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
        )
        tau += J[:3].T @ force
    joints = upper_body_joints(robot)
    iv = np.array([robot.idx_v(j) for j in joints], dtype=int)
    return {j: float(abs(tau[i]) / model.effortLimit[i]) for j, i in zip(joints, iv, strict=True)}


def _reached(result: IkResult, tol: FeasibilityTolerances) -> bool:
    """Residuals within tolerance, the CoM over the feet, the posture holdable."""
    return (
        result.com_margin_m >= 0.0
        and not _overloaded(result)
        and all(
            r.position_error_m <= tol.position_m and r.orientation_error_deg <= tol.orientation_deg
            for r in result.residuals
        )
    )


def _rank(result: IkResult, collides: bool) -> tuple[bool, float]:
    """Order of preference between IK solutions: collision-free first, then smallest miss."""
    worst = max(
        r.position_error_m + np.radians(r.orientation_error_deg) * 0.1 for r in result.residuals
    )
    return (collides, worst)


@dataclass(frozen=True)
class _Collisions:
    """What a configuration runs into: its own links, the object."""

    self_pairs: tuple[CollisionPair, ...]
    intrusions: tuple[LinkClearance, ...]

    def __bool__(self) -> bool:
        return bool(self.self_pairs or self.intrusions)


def _collisions(
    q: np.ndarray,
    robot: RobotModel,
    collider: SelfCollisionChecker,
    clearance: ObjectClearance,
    tol: FeasibilityTolerances,
) -> _Collisions:
    """The self-collisions at ``q`` and the links closer to the object than allowed."""
    limit = clearance.margin_m - tol.clearance_tolerance_m
    return _Collisions(
        collider.colliding_pairs(q),
        tuple(c for c in clearance.clearances(robot.model, q) if c.distance_m < limit),
    )


def check_feasibility(
    scenario: Scenario,
    robot_name: str | None = None,
    tolerances: FeasibilityTolerances | None = None,
    ik: IkParameters | None = None,
) -> FeasibilityReport:
    """Check every grasp posture of ``scenario`` on a robot (the scenario's by default)."""
    tol = tolerances or FeasibilityTolerances()
    robot_name = robot_name or scenario.robot
    robot = load_robot(robot_name)
    grippers = set(robot.description.gripper_joints)
    checks = []
    q_prev = robot.q_reference
    rng = np.random.default_rng(tol.seed)
    free = upper_body_q_indices(robot)
    collider = self_collision_checker(robot_name)
    obj = get_object(scenario.object.kind, scenario.object.mass_kg)
    exempt = exempt_joints(robot, scenario.grasp.frames, HAND_FRAMES)
    load_n = object_load_n(scenario)
    load_frames = holding_frames(scenario)
    for posture in POSTURES:
        which, lift = ("squeeze", scenario.lift_height_m) if posture == "lifted" else (posture, 0.0)
        targets = scenario.grasp_targets(which, lift)
        T_world_object = scenario.object.T_world_object(lift)
        margin = tol.pregrasp_clearance_m if posture == "pregrasp" else tol.squeeze_clearance_m
        clearance = ObjectClearance(robot, obj, T_world_object, exempt, margin)

        starts = [robot.q_reference] if q_prev is not robot.q_reference else []
        starts += [_random_start(robot, free, tol, rng) for _ in range(tol.restarts)]
        result = solve_posture_ik(robot, targets, q_prev, ik, clearance)
        hits = _collisions(result.q, robot, collider, clearance, tol)
        for q_start in starts:
            if _reached(result, tol) and not hits:
                break
            retry = solve_posture_ik(robot, targets, q_start, ik, clearance)
            retry_hits = _collisions(retry.q, robot, collider, clearance, tol)
            if _rank(retry, bool(retry_hits)) < _rank(result, bool(hits)):
                result, hits = retry, retry_hits
        overloaded = _overloaded(result)
        if posture == "lifted":
            ratios = loaded_torque_ratio(robot, result.q, load_frames, load_n)
            overloaded = tuple((j, r) for j, r in ratios.items() if r > 1.0)
        feasible = _reached(result, tol) and not overloaded and not hits
        checks.append(
            PostureCheck(
                posture=posture,
                feasible=feasible,
                residuals=result.residuals,
                joints_at_limits=tuple(
                    j for j in result.joints_at_limits if j.split(" ")[0] not in grippers
                ),
                com_margin_m=result.com_margin_m,
                self_collisions=hits.self_pairs,
                q=result.q,
                overloaded_joints=overloaded,
                object_intrusions=hits.intrusions,
            )
        )
        q_prev = result.q
    feasible = all(c.feasible for c in checks)
    return FeasibilityReport(
        scenario=scenario.name,
        robot=robot_name,
        feasible=feasible,
        postures=tuple(checks),
        tolerances=tol,
        explanation=_explain(scenario.name, robot_name, checks, tol, load_n),
    )


def upper_body_q_indices(robot: RobotModel) -> np.ndarray:
    """Indices in ``q`` of the one-dof joints that do not carry a sole (arms, torso, head)."""
    return np.array([robot.idx_q(j) for j in upper_body_joints(robot)], dtype=int)


def _random_start(
    robot: RobotModel, free: np.ndarray, tol: FeasibilityTolerances, rng: np.random.Generator
) -> np.ndarray:
    q = robot.q_reference.copy()
    lo = robot.model.lowerPositionLimit[free]
    hi = robot.model.upperPositionLimit[free]
    q[free] = np.clip(q[free] + rng.normal(0.0, tol.restart_spread_rad, free.size), lo, hi)
    return q


def _explain(
    name: str,
    robot: str,
    checks: list[PostureCheck],
    tol: FeasibilityTolerances,
    load_n: float,
) -> str:
    bad = [c for c in checks if not c.feasible]
    if not bad:
        worst = max((r.position_error_m for c in checks for r in c.residuals), default=0.0)
        return (
            f"scenario {name!r} is kinematically feasible on {robot}: every grasp posture "
            f"reached within {worst * 1000:.1f} mm (tolerance {tol.position_m * 1000:.0f} mm / "
            f"{tol.orientation_deg:.0f} deg)"
        )
    lines = [
        f"scenario {name!r} is kinematically infeasible on {robot} "
        f"(tolerance {tol.position_m * 1000:.0f} mm / {tol.orientation_deg:.0f} deg, feet fixed, "
        "CoM over the feet, joint position and static torque limits):"
    ]
    for c in bad:
        missed = [
            f"{r.frame} misses its target by {r.position_error_m * 100:.1f} cm / "
            f"{r.orientation_error_deg:.1f} deg"
            for r in c.residuals
            if r.position_error_m > tol.position_m or r.orientation_error_deg > tol.orientation_deg
        ]
        if c.com_margin_m < 0:
            missed.append(f"the CoM leaves the support box by {-c.com_margin_m * 100:.1f} cm")
        if c.overloaded_joints:
            load = f" and {load_n:.0f} N of the object's weight" if c.posture == "lifted" else ""
            shown = ", ".join(
                f"{joint} {ratio * 100:.0f} %" for joint, ratio in c.overloaded_joints
            )
            missed.append(f"torque limits exceeded against gravity{load}: {shown}")
        if c.self_collisions:
            shown = ", ".join(str(p) for p in c.self_collisions[:6])
            more = f" and {len(c.self_collisions) - 6} more" if len(c.self_collisions) > 6 else ""
            missed.append(f"links collide: {shown}{more}")
        if c.object_intrusions:
            shown = ", ".join(
                f"{i.link} ({i.distance_m * 100:+.1f} cm)" for i in c.object_intrusions[:4]
            )
            missed.append(f"links that do not grasp run into the object: {shown}")
        limits = ", ".join(c.joints_at_limits) or "none"
        lines.append(f"  {c.posture}: {'; '.join(missed)}; joints at their limits: {limits}")
    return "\n".join(lines)


def require_feasible(scenario: Scenario, robot_name: str | None = None) -> FeasibilityReport:
    """The feasibility report, or :class:`InfeasibleGraspError` if any posture is unreachable."""
    report = check_feasibility(scenario, robot_name)
    if not report.feasible:
        raise InfeasibleGraspError(report)
    return report
