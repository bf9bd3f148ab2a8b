"""Task Jacobians (27) and drift terms (28) against finite differences."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from cocarry.robot import RobotModel
from cocarry.wbc.constraints import HoldConstraint
from cocarry.wbc.kinematics import KinematicState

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
