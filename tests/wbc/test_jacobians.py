"""Task Jacobians (27) and drift terms (28) against finite differences."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from cocarry.robot import RobotModel
from cocarry.wbc.constraints import HoldConstraint
from cocarry.wbc.kinematics import KinematicState, log3

H = 1e-6  # [s] finite-difference step


def _state(talos: RobotModel, seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    q = pin.integrate(talos.model, talos.q_reference, 0.1 * rng.standard_normal(talos.model.nv))
    v = rng.standard_normal(talos.model.nv)
    return q, v


def _along(talos: RobotModel, q: np.ndarray, v: np.ndarray, t: float) -> np.ndarray:
    """Configuration after time t along qdd = 0 (constant generalised velocity)."""
    return pin.integrate(talos.model, q, v * t)


def _velocity_and_pose(kin: KinematicState, talos, q, v, frame, offset=None):
    kin.update(q, v)
    f = kin.frame(frame) if offset is None else kin.frame(frame).offset(offset)
    return f.velocity, f.T_world_frame


@pytest.mark.parametrize("frame", ["left_sole", "right_grasp", "chest"])
@pytest.mark.parametrize("with_offset", [False, True])
def test_frame_jacobian_and_drift(talos: RobotModel, frame: str, with_offset: bool) -> None:
    q, v = _state(talos)
    offset = pin.SE3(pin.rpy.rpyToMatrix(0.1, -0.2, 0.3), np.array([0.1, -0.05, 0.2]))
    offset = offset if with_offset else None
    kin = KinematicState(talos)
    kin.update(q, v)
    f = kin.frame(frame) if offset is None else kin.frame(frame).offset(offset)
    # Jacobian: velocity of the origin and angular velocity from pose differences.
    _, T_plus = _velocity_and_pose(kin, talos, _along(talos, q, v, H), v, frame, offset)
    _, T_minus = _velocity_and_pose(kin, talos, _along(talos, q, v, -H), v, frame, offset)
    lin = (T_plus.translation - T_minus.translation) / (2 * H)
    ang = pin.log3(T_plus.rotation @ T_minus.rotation.T) / (2 * H)
    assert np.allclose(f.J @ v, np.concatenate([lin, ang]), atol=1e-6)
    assert np.allclose(f.velocity, f.J @ v, atol=1e-10)
    # Drift: derivative of the (world-axes) velocity along qdd = 0.
    vel_plus, _ = _velocity_and_pose(kin, talos, _along(talos, q, v, H), v, frame, offset)
    vel_minus, _ = _velocity_and_pose(kin, talos, _along(talos, q, v, -H), v, frame, offset)
    assert np.allclose(f.drift, (vel_plus - vel_minus) / (2 * H), atol=1e-4)


def test_com_jacobian_and_drift(talos: RobotModel) -> None:
    q, v = _state(talos, 1)
    kin = KinematicState(talos)
    kin.update(q, v)
    com = kin.com()
    coms, vels = [], []
    for t in (H, -H):
        kin.update(_along(talos, q, v, t), v)
        coms.append(kin.com().p_world_com)
        vels.append(kin.com().v_world_com)
    assert np.allclose(com.J @ v, (coms[0] - coms[1]) / (2 * H), atol=1e-6)
    assert np.allclose(com.drift, (vels[0] - vels[1]) / (2 * H), atol=1e-4)


def test_hold_relative_jacobian_and_drift(talos: RobotModel) -> None:
    """The hold rows: relative motion of frame b seen from frame a, world axes."""
    q, v = _state(talos, 2)
    kin = KinematicState(talos)
    a, b = "left_grasp", "right_grasp"

    def rel(qq: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        kin.update(qq, v)
        Ta, Tb = kin.frame(a).T_world_frame, kin.frame(b).T_world_frame
        # Relative velocity of b w.r.t. a in world axes, as the constraint defines it.
        va, vb = kin.frame(a).velocity, kin.frame(b).velocity
        r = Tb.translation - Ta.translation
        v_rel = vb - va
        v_rel[:3] -= np.cross(va[3:], r)
        return Ta.actInv(Tb).translation, Ta.rotation, v_rel

    hold = HoldConstraint(a, b)
    kin.update(q, v)
    from cocarry.wbc.constraints import TickData
    from cocarry.wbc.qp import QpLayout

    layout = QpLayout(talos.model.nv, ())
    hold.T_a_b_ref = kin.frame(a).T_world_frame.actInv(kin.frame(b).T_world_frame)
    block = hold.blocks(TickData.build(kin, layout, 0.005, {}))[0]
    J = block.A[:, : talos.model.nv]
    p_plus, Ra_plus, vrel_plus = rel(_along(talos, q, v, H))
    p_minus, Ra_minus, vrel_minus = rel(_along(talos, q, v, -H))
    _, Ra, v_rel = rel(q)
    # Linear rows: derivative of the relative position in a, rotated to world axes.
    assert np.allclose((J @ v)[:3], Ra @ ((p_plus - p_minus) / (2 * H)), atol=1e-6)
    assert np.allclose(J @ v, v_rel, atol=1e-10)
    # Drift: with qdd = 0, the constraint's rhs (zero error and gains off) is -drift.
    hold_free = HoldConstraint(a, b, stiffness=0.0, damping=0.0)
    kin.update(q, v)
    block = hold_free.blocks(TickData.build(kin, layout, 0.005, {}))[0]
    drift = -block.lb
    # d/dt of (Ra^T v_rel) expressed back in world: Ra d/dt(Ra^T v_rel) = vrel_dot - w_a x v_rel.
    vrel_dot = (vrel_plus - vrel_minus) / (2 * H)
    del Ra_plus, Ra_minus
    assert np.allclose(drift, vrel_dot, atol=1e-4)


@pytest.mark.parametrize("seed", range(3))
def test_frames_match_pinocchio(talos: RobotModel, seed: int) -> None:
    """The compiled frame batch gives Pinocchio's LOCAL_WORLD_ALIGNED J, velocity, drift."""
    q, v = _state(talos, 10 + seed)
    kin = KinematicState(talos)
    names = ["left_sole", "right_grasp", "torso", "chest", "left_grasp"]
    kin.update(q, v)
    first = {n: kin.frame(n) for n in names}  # one by one
    kin.update(q, v)
    batch = {n: kin.frame(n) for n in names}  # in one batch
    model, data = talos.model, talos.model.createData()
    pin.computeJointJacobians(model, data, q)
    pin.forwardKinematics(model, data, q, v, np.zeros(model.nv))
    pin.updateFramePlacements(model, data)
    lwa = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
    for n in names:
        fid = talos.frame_id(n)
        for f in (first[n], batch[n]):
            assert np.allclose(f.J, pin.getFrameJacobian(model, data, fid, lwa), atol=1e-12)
            assert np.allclose(f.velocity, pin.getFrameVelocity(model, data, fid, lwa), atol=1e-12)
            drift = pin.getFrameClassicalAcceleration(model, data, fid, lwa).vector
            assert np.allclose(f.drift, drift, atol=1e-10)
            assert np.allclose(f.p_world_frame, data.oMf[fid].translation, atol=1e-14)
            assert np.allclose(f.R_world_frame, data.oMf[fid].rotation, atol=1e-14)


def test_log3_matches_pinocchio() -> None:
    rng = np.random.default_rng(4)
    for angle in (0.0, 1e-9, 1e-5, 1e-3, 0.5, 2.0, 2.6, 3.0, 3.1, np.pi - 1e-6):
        for _ in range(50):
            axis = rng.standard_normal(3)
            axis /= np.linalg.norm(axis)
            R = pin.exp3(angle * axis)
            assert np.allclose(log3(R), pin.log3(R), atol=1e-9)
            assert np.allclose(log3(R), angle * axis, atol=1e-9)
    R = pin.exp3(np.array([0.0, np.pi, 0.0]))
    assert np.isclose(np.linalg.norm(log3(R)), np.pi) and np.allclose(pin.exp3(log3(R)), R)


def test_upright_task_is_the_yaw_only_reference(talos: RobotModel) -> None:
    """The upright torso task equals an orientation task aimed at the torso's own yaw."""
    from cocarry.wbc.qp import QpLayout
    from cocarry.wbc.tasks import FrameTask, PoseReference, TaskGains

    q, v = _state(talos, 3)
    kin = KinematicState(talos)
    kin.update(q, v)
    gains = TaskGains(stiffness=(1.0, 2.0, 3.0, 40.0, 50.0, 60.0), weight=(0, 0, 0, 10, 10, 1))
    layout = QpLayout(talos.model.nv, ())
    upright = FrameTask("u", "torso", gains, mode="orientation", upright=True).cost(kin, layout)
    R = kin.frame("torso").R_world_frame
    yaw = np.arctan2(R[1, 0], R[0, 0])
    explicit = FrameTask("e", "torso", gains, mode="orientation")
    explicit.set_reference(
        PoseReference(pin.SE3(pin.rpy.rpyToMatrix(0.0, 0.0, yaw), kin.frame("torso").p_world_frame))
    )
    term = explicit.cost(kin, layout)
    assert np.allclose(upright.b, term.b, atol=1e-12) and np.allclose(upright.A, term.A)
    assert np.abs(upright.b).max() > 1e-3  # the state is tilted: the test sees the error


def test_a_heading_task_levels_the_frame_toward_the_reference_yaw() -> None:
    """Upright mode 2 (the pelvis facing the feet): the orientation error is the rotation
    from the frame to the level frame with the reference's yaw."""
    from cocarry.wbc.tasks import UPRIGHT_HEADING, UPRIGHT_OWN_YAW, _pose_residual

    def rz(yaw: float) -> np.ndarray:
        return pin.rpy.rpyToMatrix(0.0, 0.0, yaw)

    R = pin.rpy.rpyToMatrix(0.0, 0.1, 0.3)  # pitched, yawed 0.3 rad
    zeros = np.zeros(6)
    K, B = np.ones(3), np.zeros(3)

    def error(mode: int, R_ref: np.ndarray) -> np.ndarray:
        return _pose_residual(
            np.zeros(3), R_ref, zeros, zeros, np.zeros(3), R, zeros, zeros, K, B, 3, 6, mode
        )

    own = error(UPRIGHT_OWN_YAW, np.eye(3))
    toward = error(UPRIGHT_HEADING, rz(0.5))
    assert abs(own[2]) < 1e-3  # its own yaw: almost no yaw error, the pitch corrected
    assert toward[2] == pytest.approx(0.2, abs=0.02)  # turns 0.2 rad toward the heading
    np.testing.assert_allclose(toward[:2], own[:2], atol=0.03)  # the same levelling
