"""Constraints of the whole-body QP (paper eq. 31, 32, 36-40 and 44-46).

Each constraint is a small object whose :meth:`Constraint.blocks` returns named
blocks for the tick. The name is what the infeasibility diagnostic reports:
``contact:<name>``, ``hold:<a>-<b>``, ``dynamics:floating_base``,
``torque_limits``, ``joint_velocity_limits``, ``joint_position_limits``,
``friction_cone``.
"""

from __future__ import annotations

import abc
from collections.abc import Mapping
from dataclasses import dataclass, field

import numba
import numpy as np
import pinocchio as pin

from cocarry.errors import require_choice
from cocarry.wbc.contacts import SurfaceContact
from cocarry.wbc.kinematics import KinematicState, log3
from cocarry.wbc.qp import BoundBlock, ConstraintBlock, QpLayout

_NO_WRENCH = np.zeros((6, 0))
_NO_ROTATION = np.eye(3)


@dataclass
class TickData:
    """What every constraint reads at one tick.

    Attributes:
        kin: The robot's kinematics and dynamics at the tick.
        layout: Layout of ``x``.
        dt_s: Control period of eq. 34 [s].
        tau_ext: Generalised force of the known external wrenches (carried object
            and partner) on the robot, ``sum_e J_e^T w_e`` (nv,) [N, N m].
        G: Contact name -> wrench at the contact frame per unit generator weight
            (6 x 4m, world axes).
        dynamics_matrix: The rows of eq. 38 over ``x``, ``[H, -J_con^T K_fc]`` (nv x n_x),
            built once per tick: ``tau = dynamics_matrix @ x + dynamics_offset``.
        dynamics_offset: ``C qd + tau_g - tau_ext`` (nv,) [N, N m].
        wrench_stack: Every contact's ``G``, stacked (k x 6 x w, zero-padded; k and w
            as :attr:`QpLayout.contact_stack`), for the output stage (eq. 38).
        rotations: Every contact frame's orientation, padded with the identity
            (k entries), for the corner forces of eq. 24.
    """

    kin: KinematicState
    layout: QpLayout
    dt_s: float
    tau_ext: np.ndarray
    G: dict[str, np.ndarray]
    dynamics_matrix: np.ndarray
    dynamics_offset: np.ndarray
    wrench_stack: np.ndarray = field(default_factory=lambda: np.zeros((0, 6, 0)))
    rotations: tuple = ()

    @classmethod
    def build(
        cls,
        kin: KinematicState,
        layout: QpLayout,
        dt_s: float,
        wrenches: Mapping[str, np.ndarray],
    ) -> TickData:
        """Compute the contact terms, the rows of eq. 38 and the external generalised force."""
        local_wrenches, _, widths, starts = layout.contact_stack
        size = widths.size  # padded: one compilation of the kernels
        Js, Rs = [_NO_WRENCH] * size, [_NO_ROTATION] * size
        for i, contact in enumerate(layout.contacts):
            frame = kin.frame(contact.frame)
            Js[i], Rs[i] = frame.J, frame.R_world_frame
        rotations = tuple(Rs)
        # J_con^T K_fc = J_frame^T G per contact (contacts.py), in layout order.
        A, Gs = _dynamics_matrix(kin.H, tuple(Js), rotations, local_wrenches, widths, starts)
        G = {c.name: Gs[i, :, : widths[i]] for i, c in enumerate(layout.contacts)}
        if wrenches:
            tau_ext = np.zeros(layout.nv)
            for name, wrench in wrenches.items():
                tau_ext += kin.frame(name).J.T @ np.asarray(wrench, dtype=float)
            offset = kin.nle - tau_ext
        else:
            tau_ext, offset = np.zeros(layout.nv), kin.nle.copy()
        return cls(kin, layout, dt_s, tau_ext, G, A, offset, Gs, rotations)

    @property
    def contact_torque_matrix(self) -> np.ndarray:
        """``J_con^T K_fc`` of eq. 38 over all contacts (nv x n_lambda)."""
        return -self.dynamics_matrix[:, self.layout.nv :]


@numba.njit(cache=True)
def _dynamics_matrix(H, Js, Rs, local_wrenches, widths, starts):  # pragma: no cover
    """The rows of eq. 38 over ``x``, ``[H, -J_1^T G_1, -J_2^T G_2, ...]`` (nv x n_x), and the G's.

    Per contact ``c``: ``G_c = diag(R_c, R_c) G_c,local`` (the wrench at the frame
    origin per unit generator weight, world axes; contacts.py), then its columns
    ``-J_c^T G_c`` of eq. 38. Returns ``(A, G)``, ``G`` stacked like ``local_wrenches``.
    """
    nv = H.shape[0]
    k, w = widths.size, local_wrenches.shape[2]
    n_x = nv
    for t in range(k):
        n_x += widths[t]
    A = np.empty((nv, n_x))
    A[:, :nv] = H
    G = np.zeros((k, 6, w))
    for t in range(k):
        J, R, Gl = Js[t], Rs[t], local_wrenches[t]
        width, start = widths[t], starts[t]
        for c in range(width):
            for h in range(2):
                for i in range(3):
                    G[t, 3 * h + i, c] = (
                        R[i, 0] * Gl[3 * h, c]
                        + R[i, 1] * Gl[3 * h + 1, c]
                        + R[i, 2] * Gl[3 * h + 2, c]
                    )
        for i in range(nv):
            for c in range(width):
                acc = 0.0
                for r in range(6):
                    acc += J[r, i] * G[t, r, c]
                A[i, start + c] = -acc
    return A, G


@numba.njit(cache=True)
def _relative_error(pa, pb, Ra, Rb, p_ref, R_ref):  # pragma: no cover
    """Relative pose error ``[p_b - p_a - R_a p_ref; log3(R_b (R_a R_ref)^T)]`` [m, rad]."""
    err = np.empty(6)
    Rt = np.empty((3, 3))  # R_a R_ref, the pose frame b should have
    for i in range(3):
        err[i] = pb[i] - pa[i] - (Ra[i, 0] * p_ref[0] + Ra[i, 1] * p_ref[1] + Ra[i, 2] * p_ref[2])
        for j in range(3):
            Rt[i, j] = Ra[i, 0] * R_ref[0, j] + Ra[i, 1] * R_ref[1, j] + Ra[i, 2] * R_ref[2, j]
    E = np.empty((3, 3))
    for i in range(3):
        for j in range(3):
            E[i, j] = Rb[i, 0] * Rt[j, 0] + Rb[i, 1] * Rt[j, 1] + Rb[i, 2] * Rt[j, 2]
    err[3:] = log3(E)
    return err


@numba.njit(cache=True)
def _relative_rows(Ja, Jb, pa, pb, Ra, Rb, va, vb, da, db, p_ref, R_ref, K, B):  # pragma: no cover
    """Rows and right-hand side of a hold (44-46) from the two frames' kinematics.

    ``J = J_b - J_a + [r x omega-rows of J_a; 0]`` (``r = p_b - p_a``) maps ``qd`` to
    the relative velocity ``v_rel = dv - [omega_a x r; 0]`` (``dv = v_b - v_a``);
    ``rhs = -K err - B v_rel - drift`` with the relative pose error
    (:func:`_relative_error`) and the relative drift
    ``drift = d_b - d_a + [r x alpha_a - omega_a x dv_lin; 0]``.
    """
    nv = Ja.shape[1]
    r0, r1, r2 = pb[0] - pa[0], pb[1] - pa[1], pb[2] - pa[2]
    J = Jb - Ja
    for c in range(nv):
        wx, wy, wz = Ja[3, c], Ja[4, c], Ja[5, c]
        J[0, c] += r1 * wz - r2 * wy
        J[1, c] += r2 * wx - r0 * wz
        J[2, c] += r0 * wy - r1 * wx
    err = _relative_error(pa, pb, Ra, Rb, p_ref, R_ref)
    rhs = np.empty(6)
    for i in range(6):
        rhs[i] = -K * err[i] - B * (vb[i] - va[i]) - db[i] + da[i]
    ox, oy, oz = va[3], va[4], va[5]
    ax, ay, az = da[3], da[4], da[5]
    dx, dy, dz = vb[0] - va[0], vb[1] - va[1], vb[2] - va[2]
    # + B (omega_a x r) - (r x alpha_a) + omega_a x dv_lin
    rhs[0] += B * (oy * r2 - oz * r1) - (r1 * az - r2 * ay) + (oy * dz - oz * dy)
    rhs[1] += B * (oz * r0 - ox * r2) - (r2 * ax - r0 * az) + (oz * dx - ox * dz)
    rhs[2] += B * (ox * r1 - oy * r0) - (r0 * ay - r1 * ax) + (ox * dy - oy * dx)
    return J, rhs


@numba.njit(cache=True)
def _position_bounds(q, v, q_min, q_max, dt, h):  # pragma: no cover
    """Bounds of (40b) on ``qdd``: ``2 / t^2 (lim - q - v t)``, the tighter of ``t = dt, h``."""
    n = q.size
    lb = np.empty(n)
    ub = np.empty(n)
    c_dt, c_h = 2.0 / (dt * dt), 2.0 / (h * h)
    for i in range(n):
        lo, hi = q_min[i] - q[i], q_max[i] - q[i]
        lb[i] = max(c_dt * (lo - v[i] * dt), c_h * (lo - v[i] * h))
        ub[i] = min(c_dt * (hi - v[i] * dt), c_h * (hi - v[i] * h))
    return lb, ub


class Constraint(abc.ABC):
    """A constraint contributing named blocks to the QP."""

    name: str

    @abc.abstractmethod
    def blocks(self, tick: TickData) -> list[ConstraintBlock | BoundBlock]:
        """The constraint's blocks at the current tick."""


class ContactConstraint(Constraint):
    """Contact (31, 32): zero acceleration of the contact frame, ``J qdd = -Jd qd``.

    ``velocity_gain`` [1/s] optionally adds ``-gain * velocity`` to the desired
    acceleration (0, the paper's form, by default).
    """

    def __init__(self, contact: SurfaceContact, velocity_gain: float = 0.0) -> None:
        self.contact = contact
        self.name = f"contact:{contact.name}"
        self.velocity_gain = velocity_gain

    def blocks(self, tick: TickData) -> list[ConstraintBlock | BoundBlock]:
        frame = tick.kin.frame(self.contact.frame)
        rhs = -frame.drift
        if self.velocity_gain:
            rhs -= self.velocity_gain * frame.velocity
        return [ConstraintBlock(self.name, frame.J, rhs, rhs, equality=True)]


class HoldConstraint(Constraint):
    """Hold (44-46): no relative motion between two consecutive grasp frames.

    The paper writes ``pdd_gr,i - pdd_gr,i+1 = 0``. We constrain the motion of
    frame ``b`` relative to frame ``a`` (so the grasp may rotate as one rigid
    cage) and add a stabilising term on the relative pose recorded when the hold
    is switched on (``T_a_b_ref``), so numerical drift does not open the grasp:

        a_rel = -K e_rel - B v_rel,   e_rel = relative pose error [m, rad].

    With ``axes="position"`` only the three translation rows are kept (the frames
    may turn relative to each other).
    """

    def __init__(
        self,
        frame_a: str,
        frame_b: str,
        stiffness: float = 100.0,
        damping: float | None = None,
        axes: str = "pose",
    ) -> None:
        require_choice("hold axes", axes, ("pose", "position"))
        self.frame_a = frame_a
        self.frame_b = frame_b
        self.rows = slice(0, 6 if axes == "pose" else 3)
        self.name = f"hold:{frame_a}-{frame_b}"
        self.K = float(stiffness)
        self.B = 2.0 * np.sqrt(self.K) if damping is None else float(damping)
        self._T_a_b_ref: pin.SE3 | None = None
        self._p_ref, self._R_ref = np.zeros(3), np.eye(3)

    def relative_error(self, kin: KinematicState) -> np.ndarray:
        """``[p_err; rot_err]`` of the relative pose, world axes [m, rad] (zero when held)."""
        if self.T_a_b_ref is None:
            return np.zeros(6)
        a, b = kin.frame(self.frame_a), kin.frame(self.frame_b)
        return _relative_error(
            a.p_world_frame,
            b.p_world_frame,
            a.R_world_frame,
            b.R_world_frame,
            self._p_ref,
            self._R_ref,
        )

    @property
    def T_a_b_ref(self) -> pin.SE3 | None:
        """Pose of frame b in frame a that the hold keeps (None: taken at the next tick)."""
        return self._T_a_b_ref

    @T_a_b_ref.setter
    def T_a_b_ref(self, value: pin.SE3 | None) -> None:
        self._T_a_b_ref = value
        if value is not None:
            # (C order, as the plan's: one compilation of the hold's kernels.)
            self._p_ref = value.translation
            self._R_ref = np.ascontiguousarray(value.rotation)

    def blocks(self, tick: TickData) -> list[ConstraintBlock | BoundBlock]:
        kin = tick.kin
        a, b = kin.frame(self.frame_a), kin.frame(self.frame_b)
        if self.T_a_b_ref is None:
            self.T_a_b_ref = a.T_world_frame.actInv(b.T_world_frame)
        J, rhs = _relative_rows(
            a.J,
            b.J,
            a.p_world_frame,
            b.p_world_frame,
            a.R_world_frame,
            b.R_world_frame,
            a.velocity,
            b.velocity,
            a.drift,
            b.drift,
            self._p_ref,
            self._R_ref,
            self.K,
            self.B,
        )
        rows = self.rows
        return [ConstraintBlock(self.name, J[rows], rhs[rows], rhs[rows], equality=True)]


class DynamicsConstraint(Constraint):
    """Dynamics (38, 39): zero floating-base torque (equality) and actuated torque bounds.

    ``tau = H qdd + C qd + tau_g - J_con^T K_fc lambda - sum_e J_e^T w_e``: the six
    floating-base rows must be zero, the actuated rows lie within the model's
    effort limits [N m].
    """

    name = "dynamics"

    def __init__(self, tau_max: np.ndarray) -> None:
        self.tau_max = np.asarray(tau_max, dtype=float)

    def blocks(self, tick: TickData) -> list[ConstraintBlock | BoundBlock]:
        A, offset = tick.dynamics_matrix, tick.dynamics_offset
        rhs = -offset[:6]
        base = ConstraintBlock("dynamics:floating_base", A[:6], rhs, rhs, equality=True)
        tau_off = offset[6:]
        torque = ConstraintBlock(
            "torque_limits", A[6:], -self.tau_max - tau_off, self.tau_max - tau_off
        )
        return [base, torque]


class JointVelocityLimit(Constraint):
    """Joint velocity bounds through the integration (40a): ``qd + qdd dt`` within limits."""

    name = "joint_velocity_limits"

    def __init__(self, v_max: np.ndarray) -> None:
        self.v_max = np.asarray(v_max, dtype=float)
        self._idx = np.arange(6, 6 + self.v_max.size)

    def blocks(self, tick: TickData) -> list[ConstraintBlock | BoundBlock]:
        v = tick.kin.v[6:]
        dt = tick.dt_s
        return [BoundBlock(self.name, self._idx, (-self.v_max - v) / dt, (self.v_max - v) / dt)]


class JointPositionLimit(Constraint):
    """Joint position bounds through the integration (40b), over the tick and a braking horizon.

    (40b) bounds ``q + qd dt + qdd dt^2 / 2`` for one tick only: a joint that
    reaches its limit fast then needs more deceleration than the torques allow
    and the QP becomes infeasible at the limit. The same bound is also applied
    over ``horizon_s`` [s] (``q + qd h + qdd h^2 / 2`` within limits), which
    makes a joint brake early; the tighter of the two bounds is used.
    """

    name = "joint_position_limits"

    def __init__(self, q_min: np.ndarray, q_max: np.ndarray, horizon_s: float = 0.1) -> None:
        self.q_min = np.asarray(q_min, dtype=float)
        self.q_max = np.asarray(q_max, dtype=float)
        self.horizon_s = float(horizon_s)
        self._idx = np.arange(6, 6 + self.q_min.size)

    def blocks(self, tick: TickData) -> list[ConstraintBlock | BoundBlock]:
        q, v = tick.kin.q[7:], tick.kin.v[6:]
        dt, h = tick.dt_s, max(self.horizon_s, tick.dt_s)
        lb, ub = _position_bounds(q, v, self.q_min, self.q_max, dt, h)
        return [BoundBlock(self.name, self._idx, lb, ub)]


class FrictionConeConstraint(Constraint):
    """``lambda >= 0`` (36a, 37): every contact force inside its linearised friction cone."""

    name = "friction_cone"

    def __init__(self) -> None:
        self._blocks: dict[tuple[int, int], list[ConstraintBlock | BoundBlock]] = {}

    def blocks(self, tick: TickData) -> list[ConstraintBlock | BoundBlock]:
        layout = tick.layout
        key = (layout.nv, layout.n_x)
        blocks = self._blocks.get(key)
        if blocks is None:  # depends on the sizes only: built once per layout
            idx = np.arange(layout.nv, layout.n_x)
            lb, ub = np.zeros(idx.size), np.full(idx.size, np.inf)
            blocks = self._blocks[key] = [BoundBlock(self.name, idx, lb, ub)]
        return blocks
