"""Static whole-body inverse kinematics for grasp postures (pregrasp, squeeze, lift).

Used before a run to decide whether a scenario's grasp postures are reachable on
a robot (:mod:`cocarry.carry.feasibility`); it is not a controller. It answers:
is there a configuration with both feet at their reference poses, the centre of
mass over the support polygon and every joint inside its limits, where each grasp
frame sits at its target?

Method: sequential QP (one QP per iteration, solved with daqp) on the real
Pinocchio model. Each iteration linearises the frame errors around the current
configuration ``q`` and solves for a tangent step ``dq`` [rad, m]::

    min_dq   sum_i w_i |J_i dq - e_i|^2 + w_post |S (dq - (q_post - q))|^2
             + w_com |J_com_xy dq - (c_centre - c_xy)|^2
             + w_up sum_{base, torso} |J_xy,ang dq - tilt_xy|^2
             + w_z |J_base,z dq - (z_ref - z_base)|^2 + mu |dq|^2
    s.t.     J_foot dq = e_foot                      (each foot stays at its reference)
             c_lo - c_xy <= J_com_xy dq <= c_hi - c_xy   (CoM over the support box)
             q_lo - q <= dq_joints <= q_hi - q          (joint limits)
             |g_u(q) + dg_u/dq dq| <= r tau_max_u       (static torques of the upper body)
             d_k + (-n_k)^T J_k dq >= margin            (links clear of the object, optional)
             |dq| <= step_max                           (trust region)

The static torque rows keep the arms, torso and head joints able to hold the
posture against gravity with a margin (``r = IkParameters.torque_ratio``): a
stance that puts the arms out sideways may be reachable but not holdable (on
Talos the shoulder roll joint holds only 22 N m). They would also block paths
that pass through heavy intermediate configurations, so the IK first runs
without them and adds them only if its answer cannot be held, starting from
it. In double support the legs' torques depend on how the weight splits
between the feet, so they are not constrained here; the object's load is not
included either.

The clearance rows (:class:`~cocarry.carry.object_clearance.ObjectClearance`) keep
the links that are not meant to touch the object out of it.

The ``w_up`` terms keep the pelvis and the torso upright (their tilt from the
vertical, as a world axis-angle, in x and y): the whole-body controller keeps the
torso upright too, and a position-controlled humanoid bent 20 deg over a low
handle stands badly. The ``w_z`` term keeps the pelvis near its reference height,
at which the walking controller holds the CoM (straight knees cannot walk).

Grasp targets are soft (a least-squares compromise), feet, CoM and limits hard,
so an unreachable target shows up as a residual error, and the joints that stop
it as joints at their limits. Frames and Jacobians are in the
LOCAL_WORLD_ALIGNED convention: linear rows are the frame origin's velocity in
the world frame, angular rows the world angular velocity.

Orientation targets: a hand frame (``*_grasp``) is constrained in full
orientation; a body-surface frame (chest, shoulder, forearm) only in the
direction of its outward normal (its z axis), since a flat contact does not fix
the rotation about the normal.
"""

from __future__ import annotations

import logging
from collections.abc import Mapping
from dataclasses import dataclass, replace

import daqp
import numpy as np
import pinocchio as pin

from cocarry.carry.object_clearance import ObjectClearance
from cocarry.robot import SIDES, RobotModel

logger = logging.getLogger(__name__)

HAND_FRAMES: tuple[str, ...] = ("left_grasp", "right_grasp")
"""Grasp frames constrained in full orientation."""

BODY_FRAMES: tuple[str, ...] = (
    "chest",
    "left_shoulder",
    "right_shoulder",
    "left_forearm",
    "right_forearm",
)
"""Body-surface frames, constrained only in the direction of their outward normal (z)."""

GRASP_FRAMES: tuple[str, ...] = HAND_FRAMES + BODY_FRAMES
"""Every operational frame a scenario may use to grasp an object."""

_INF = 1e30


@dataclass(frozen=True)
class IkParameters:
    """Tuning of the posture IK.

    Attributes:
        max_iterations: Upper bound on sequential-QP iterations [-].
        step_max: Trust region on each component of ``dq`` per iteration [rad or m].
        weight_position: Weight of a grasp frame's position error [1/m^2].
        weight_orientation: Weight of a grasp frame's orientation error [1/rad^2].
        weight_posture: Weight pulling the joints toward the reference posture [1/rad^2].
        weight_com: Weight pulling the CoM's ground projection toward the centre
            of the support box, as the CoM set-point of (43) [1/m^2].
        weight_upright: Weight keeping the pelvis and the torso upright [1/rad^2].
        weight_base_height: Weight keeping the pelvis at its reference height [1/m^2].
        damping: Levenberg-Marquardt damping on ``|dq|^2`` [1/rad^2].
        com_margin_m: Margin kept between the CoM's ground projection and the
            edges of the box around both soles [m].
        converged_step: Stop when ``|dq|_inf`` falls below this [rad or m].
        limit_tolerance_rad: A joint within this distance of a limit is reported
            as at its limit [rad] (or [m] for a prismatic joint).
        torque_ratio: Fraction of its effort limit an upper-body joint may use to
            hold the posture against gravity [-]; None: no static torque rows.
    """

    max_iterations: int = 150
    step_max: float = 0.15
    weight_position: float = 1.0
    weight_orientation: float = 0.1
    weight_posture: float = 1e-5
    weight_com: float = 0.05
    weight_upright: float = 0.05
    weight_base_height: float = 0.05
    damping: float = 1e-6
    com_margin_m: float = 0.02
    converged_step: float = 1e-6
    limit_tolerance_rad: float = 1e-3
    torque_ratio: float | None = 0.8


@dataclass(frozen=True)
class FrameResidual:
    """How far a grasp frame ended from its target.

    Attributes:
        frame: Operational frame name.
        position_error_m: Distance between the frame origin and its target [m].
        orientation_error_deg: Angle between the frame's and the target's
            orientation [deg] (between normals for a body-surface frame).
    """

    frame: str
    position_error_m: float
    orientation_error_deg: float


@dataclass(frozen=True)
class IkResult:
    """Outcome of one posture IK.

    Attributes:
        q: Final configuration (Pinocchio convention) [m, rad].
        residuals: One entry per grasp frame target.
        joints_at_limits: Actuated joints within the limit tolerance of a bound,
            as ``"name (lower)"`` or ``"name (upper)"``.
        p_world_com: Final centre of mass in the world frame [m].
        static_torque_ratio: Upper-body joint -> its static gravity torque at ``q``
            over its effort limit [-] (above 1: the posture cannot be held).
        com_margin_m: Smallest distance from the CoM's ground projection to the
            edge of the box around both soles [m] (negative: outside).
        iterations: Sequential-QP iterations used [-].
        qp_failures: Iterations where the QP solver did not report optimality [-].
    """

    q: np.ndarray
    residuals: tuple[FrameResidual, ...]
    joints_at_limits: tuple[str, ...]
    p_world_com: np.ndarray
    static_torque_ratio: Mapping[str, float]
    com_margin_m: float
    iterations: int
    qp_failures: int


def _orientation_rows(frame: str, R_world_frame: np.ndarray, R_world_target: np.ndarray):
    """Angular error rows (selection ``S`` applied to world angular velocity) and error [rad]."""
    if frame in HAND_FRAMES:
        return np.eye(3), pin.log3(R_world_target @ R_world_frame.T)
    z_frame = R_world_frame[:, 2]
    z_target = R_world_target[:, 2]
    # two directions orthogonal to the current normal: rotations about them tilt it
    helper = np.array([1.0, 0.0, 0.0]) if abs(z_frame[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    t1 = np.cross(z_frame, helper)
    t1 /= np.linalg.norm(t1)
    t2 = np.cross(z_frame, t1)
    S = np.vstack((t1, t2))
    axis = np.cross(z_frame, z_target)
    sin_angle = np.linalg.norm(axis)
    angle = np.arctan2(sin_angle, float(z_frame @ z_target))
    omega = axis / sin_angle * angle if sin_angle > 1e-12 else np.zeros(3)
    return S, S @ omega


def orientation_error_deg(
    frame: str, R_world_frame: np.ndarray, R_world_target: np.ndarray
) -> float:
    """Orientation error of a grasp frame [deg].

    Full rotation angle for a hand frame, tilt of the normal for a body surface.
    """
    if frame in HAND_FRAMES:
        return float(np.degrees(np.linalg.norm(pin.log3(R_world_target @ R_world_frame.T))))
    cos_angle = float(np.clip(R_world_frame[:, 2] @ R_world_target[:, 2], -1.0, 1.0))
    return float(np.degrees(np.arccos(cos_angle)))


def support_box(robot: RobotModel, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Axis-aligned box around both soles' rectangles at ``q``: (lower xy, upper xy) [m]."""
    corners = []
    for side in SIDES:
        foot = robot.description.feet[side]
        pose = robot.frame_pose(q, f"{side}_sole")
        for sx in (-0.5, 0.5):
            for sy in (-0.5, 0.5):
                local = np.array([sx * foot.length_m, sy * foot.width_m, 0.0])
                corners.append(pose.act(local)[:2])
    pts = np.array(corners)
    return pts.min(axis=0), pts.max(axis=0)


def _upright_bodies(model: pin.Model, data: pin.Data, torso_id: int):
    """Angular Jacobian rows (world axes) and world rotation of the pelvis and the torso."""
    frame_local = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
    yield pin.getJointJacobian(model, data, 1, frame_local)[3:], data.oMi[1].rotation
    yield pin.getFrameJacobian(model, data, torso_id, frame_local)[3:], data.oMf[torso_id].rotation


def upper_body_joints(robot: RobotModel) -> tuple[str, ...]:
    """The one-dof joints that do not carry a sole (arms, torso, head), by name."""
    model = robot.model
    legs: set[int] = set()
    for side in SIDES:
        joint = model.frames[robot.frame_id(f"{side}_sole")].parentJoint
        while joint > 1:
            legs.add(joint)
            joint = model.parents[joint]
    return tuple(model.names[j] for j in range(2, model.njoints) if j not in legs)


def solve_posture_ik(
    robot: RobotModel,
    targets: Mapping[str, pin.SE3],
    q_init: np.ndarray | None = None,
    params: IkParameters | None = None,
    clearance: ObjectClearance | None = None,
) -> IkResult:
    """Solve for a standing configuration that puts grasp frames at their targets.

    Args:
        robot: Robot model (read-only; a private ``pin.Data`` is used).
        targets: Grasp frame name -> target pose in the world frame [m, rad].
        q_init: Starting configuration; defaults to ``robot.q_reference``.
        params: IK tuning; defaults to :class:`IkParameters`.
        clearance: The object the other links keep clear of; None: not checked.

    Returns:
        An :class:`IkResult` with the final configuration and per-frame residuals.
    """
    params = params or IkParameters()
    if params.torque_ratio is not None:
        free = solve_posture_ik(
            robot, targets, q_init, replace(params, torque_ratio=None), clearance
        )
        if max(free.static_torque_ratio.values(), default=0.0) <= 1.0:
            return free
        return _solve(robot, targets, free.q, params, params.torque_ratio, clearance)
    return _solve(robot, targets, q_init, params, None, clearance)


def _solve(
    robot: RobotModel,
    targets: Mapping[str, pin.SE3],
    q_init: np.ndarray | None,
    params: IkParameters,
    torque_ratio: float | None,
    clearance: ObjectClearance | None,
) -> IkResult:
    """The sequential QP, with static torque rows when ``torque_ratio`` is given."""
    model = robot.model
    data = model.createData()
    q_ref = robot.q_reference
    q = (q_ref if q_init is None else q_init).copy()
    nv = model.nv
    frame_ids = {name: robot.frame_id(name) for name in targets}
    foot_ids = {side: robot.frame_id(f"{side}_sole") for side in SIDES}
    torso_id = robot.frame_id("torso")
    foot_refs = {side: robot.frame_pose(q_ref, f"{side}_sole") for side in SIDES}
    box_lo, box_hi = support_box(robot, q_ref)
    box_lo = box_lo + params.com_margin_m
    box_hi = box_hi - params.com_margin_m
    # one-dof joints (every joint of the shipped robots): their q and v indices
    iq = np.array([robot.idx_q(j) for j in robot.joint_names], dtype=int)
    iv = np.array([robot.idx_v(j) for j in robot.joint_names], dtype=int)
    q_lo = model.lowerPositionLimit[iq]
    q_hi = model.upperPositionLimit[iq]
    posture_sel = np.zeros(nv)
    posture_sel[6:] = 1.0
    upper_joints = upper_body_joints(robot)
    iv_upper = np.array([robot.idx_v(j) for j in upper_joints], dtype=int)
    tau_hold = (torque_ratio or 0.0) * model.effortLimit[iv_upper]
    frame_local = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
    iterations = 0
    qp_failures = 0
    for iterations in range(1, params.max_iterations + 1):
        pin.computeJointJacobians(model, data, q)
        pin.updateFramePlacements(model, data)
        H = params.damping * np.eye(nv) + params.weight_posture * np.diag(posture_sel)
        dq_post = pin.difference(model, q, q_ref)
        f = -params.weight_posture * posture_sel * dq_post
        for name, target in targets.items():
            fid = frame_ids[name]
            pose = data.oMf[fid]
            J = pin.getFrameJacobian(model, data, fid, frame_local)
            e_lin = target.translation - pose.translation
            S, e_ang = _orientation_rows(name, pose.rotation, target.rotation)
            J_ang = S @ J[3:]
            H += params.weight_position * J[:3].T @ J[:3]
            f -= params.weight_position * J[:3].T @ e_lin
            H += params.weight_orientation * J_ang.T @ J_ang
            f -= params.weight_orientation * J_ang.T @ e_ang
        for J_ang, R in _upright_bodies(model, data, torso_id):
            tilt = np.cross(R[:, 2], np.array([0.0, 0.0, 1.0]))[:2]
            H += params.weight_upright * J_ang[:2].T @ J_ang[:2]
            f -= params.weight_upright * J_ang[:2].T @ tilt
        J_base_z = pin.getJointJacobian(model, data, 1, frame_local)[2]
        H += params.weight_base_height * np.outer(J_base_z, J_base_z)
        f -= params.weight_base_height * J_base_z * (q_ref[2] - data.oMi[1].translation[2])
        rows = []
        upper = []
        lower = []
        sense = []
        for side in SIDES:
            fid = foot_ids[side]
            pose = data.oMf[fid]
            J = pin.getFrameJacobian(model, data, fid, frame_local)
            err = np.concatenate(
                (
                    foot_refs[side].translation - pose.translation,
                    pin.log3(foot_refs[side].rotation @ pose.rotation.T),
                )
            )
            rows.append(J)
            upper.append(err)
            lower.append(err)
            sense += [5] * 6
        p_world_com = pin.centerOfMass(model, data, q)
        J_com = pin.jacobianCenterOfMass(model, data, q)
        e_com = 0.5 * (box_lo + box_hi) - p_world_com[:2]
        H += params.weight_com * J_com[:2].T @ J_com[:2]
        f -= params.weight_com * J_com[:2].T @ e_com
        rows.append(J_com[:2])
        upper.append(box_hi - p_world_com[:2])
        lower.append(box_lo - p_world_com[:2])
        sense += [0, 0]
        if torque_ratio is not None:
            g = pin.computeGeneralizedGravity(model, data, q)[iv_upper]
            dg = pin.computeGeneralizedGravityDerivatives(model, data, q)[iv_upper]
            # a violated row asks for at most a tenth of the limit per iteration (feasible)
            relax = 0.1 * tau_hold
            rows.append(dg)
            upper.append(np.maximum(tau_hold - g, -relax))
            lower.append(np.minimum(-tau_hold - g, relax))
            sense += [0] * iv_upper.size
        if clearance is not None:
            A_clear, lower_clear = clearance.rows(model, data)
            rows.append(A_clear)
            upper.append(np.full(lower_clear.size, _INF))
            lower.append(lower_clear)
            sense += [0] * lower_clear.size
        # simple bounds on dq first (daqp convention), then general rows
        # the trust region shrinks over the second half of the iterations: the clearance
        # rows switch on and off as the links' nearest points move over their hulls, and
        # a sequence that keeps stepping would end with the feet off by the last step's
        # linearisation error
        late = max(0, iterations - params.max_iterations // 2) if clearance is not None else 0
        b_hi = np.full(nv, params.step_max * max(0.95**late, 0.01))
        b_lo = -b_hi
        b_hi[iv] = np.minimum(b_hi[iv], q_hi - q[iq])
        b_lo[iv] = np.maximum(b_lo[iv], q_lo - q[iq])
        b_lo = np.minimum(b_lo, b_hi)  # a joint outside its range is pulled back in
        A = np.vstack(rows)
        bu = np.concatenate([b_hi, *upper])
        bl = np.concatenate([b_lo, *lower])
        sense_arr = np.array([0] * nv + sense, dtype=np.int32)
        dq, _, exitflag, _ = daqp.solve(
            H, f, A, bu.astype(np.float64), bl.astype(np.float64), sense_arr
        )
        if exitflag != 1:
            qp_failures += 1
            logger.warning("posture IK: daqp exit flag %d at iteration %d", exitflag, iterations)
            break
        q = pin.integrate(model, q, np.asarray(dq))
        # the QP's limit rows hold to the solver's tolerance; clip its round-off
        q[7:] = np.clip(q[7:], model.lowerPositionLimit[7:], model.upperPositionLimit[7:])
        if np.max(np.abs(dq)) < params.converged_step:
            break
    pin.framesForwardKinematics(model, data, q)
    residuals = tuple(
        FrameResidual(
            frame=name,
            position_error_m=float(
                np.linalg.norm(target.translation - data.oMf[frame_ids[name]].translation)
            ),
            orientation_error_deg=orientation_error_deg(
                name, data.oMf[frame_ids[name]].rotation, target.rotation
            ),
        )
        for name, target in targets.items()
    )
    at_limits = []
    for i, joint in enumerate(robot.joint_names):
        value = q[iq[i]]
        if value - q_lo[i] < params.limit_tolerance_rad:
            at_limits.append(f"{joint} (lower)")
        elif q_hi[i] - value < params.limit_tolerance_rad:
            at_limits.append(f"{joint} (upper)")
    p_world_com = np.array(pin.centerOfMass(model, data, q))
    g = pin.computeGeneralizedGravity(model, data, q)[iv_upper]
    static_ratio = {
        j: float(abs(g[i]) / model.effortLimit[iv_upper[i]]) for i, j in enumerate(upper_joints)
    }
    margin = float(
        min(
            np.min(p_world_com[:2] - (box_lo - params.com_margin_m)),
            np.min((box_hi + params.com_margin_m) - p_world_com[:2]),
        )
    )
    return IkResult(
        q=q,
        residuals=residuals,
        joints_at_limits=tuple(at_limits),
        p_world_com=p_world_com,
        static_torque_ratio=static_ratio,
        com_margin_m=margin,
        iterations=iterations,
        qp_failures=qp_failures,
    )
