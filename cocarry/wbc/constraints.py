"""Constraints of the whole-body QP (paper eq. 31, 32, 36-40 and 44-46).

Each constraint is a small object whose :meth:`Constraint.blocks` returns named
blocks for the tick. The name is what the infeasibility diagnostic reports:
``contact:<name>``, ``hold:<a>-<b>``, ``dynamics:floating_base``,
``torque_limits``, ``joint_velocity_limits``, ``joint_position_limits``,
``friction_cone``.
"""

from __future__ import annotations

import abc
import functools
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from cocarry.errors import require_choice
from cocarry.wbc.contacts import SurfaceContact
from cocarry.wbc.kinematics import KinematicState, cross, skew
from cocarry.wbc.qp import BoundBlock, ConstraintBlock, QpLayout


@dataclass
class TickData:
    """What every constraint reads at one tick.

    Attributes:
        kin: The robot's kinematics and dynamics at the tick.
        layout: Layout of ``x``.
        dt_s: Control period of eq. 34 [s].
        tau_ext: Generalised force of the known external wrenches (carried object
            and partner) on the robot, ``sum_e J_e^T w_e`` (nv,) [N, N m].
        JtG: Contact name -> ``J_frame^T G`` (nv x 4m): generalised force per unit
            generator weight (eq. 38's ``J_con^T K_fc``).
        G: Contact name -> wrench at the contact frame per unit generator weight
            (6 x 4m, world axes).
    """

    kin: KinematicState
    layout: QpLayout
    dt_s: float
    tau_ext: np.ndarray
    JtG: dict[str, np.ndarray]
    G: dict[str, np.ndarray]

    @classmethod
    def build(
        cls,
        kin: KinematicState,
        layout: QpLayout,
        dt_s: float,
        wrenches: dict[str, np.ndarray],
    ) -> TickData:
        """Compute the contact terms and the external generalised force."""
        G, JtG = {}, {}
        for contact in layout.contacts:
            frame = kin.frame(contact.frame)
            G[contact.name] = contact.wrench_matrix(frame.R_world_frame)
            JtG[contact.name] = frame.J.T @ G[contact.name]
        tau_ext = np.zeros(layout.nv)
        for name, wrench in wrenches.items():
            tau_ext += kin.frame(name).J.T @ np.asarray(wrench, dtype=float)
        return cls(kin, layout, dt_s, tau_ext, JtG, G)

    @functools.cached_property
    def contact_torque_matrix(self) -> np.ndarray:
        """``J_con^T K_fc`` of eq. 38 over all contacts (nv x n_lambda)."""
        if not self.JtG:
            return np.zeros((self.layout.nv, 0))
        return np.hstack([self.JtG[c.name] for c in self.layout.contacts])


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
        rhs = -frame.drift - self.velocity_gain * frame.velocity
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
        a, b = kin.frame(self.frame_a), kin.frame(self.frame_b)
        if self.T_a_b_ref is None:
            return np.zeros(6)
        Ra = a.R_world_frame
        err = np.empty(6)
        err[:3] = b.p_world_frame - a.p_world_frame - Ra @ self._p_ref
        err[3:] = pin.log3(b.R_world_frame @ (Ra @ self._R_ref).T)
        return err

    @property
    def T_a_b_ref(self) -> pin.SE3 | None:
        """Pose of frame b in frame a that the hold keeps (None: taken at the next tick)."""
        return self._T_a_b_ref

    @T_a_b_ref.setter
    def T_a_b_ref(self, value: pin.SE3 | None) -> None:
        self._T_a_b_ref = value
        if value is not None:
            self._p_ref, self._R_ref = value.translation, value.rotation

    def blocks(self, tick: TickData) -> list[ConstraintBlock | BoundBlock]:
        kin = tick.kin
        a, b = kin.frame(self.frame_a), kin.frame(self.frame_b)
        if self.T_a_b_ref is None:
            self.T_a_b_ref = a.T_world_frame.actInv(b.T_world_frame)
        r = b.p_world_frame - a.p_world_frame
        omega_a = a.velocity[3:]
        J = b.J - a.J
        J[:3] += skew(r) @ a.J[3:]
        dv = b.velocity - a.velocity
        v_rel = dv.copy()
        v_rel[:3] -= cross(omega_a, r)
        drift = b.drift - a.drift
        drift[:3] += cross(r, a.drift[3:]) - cross(omega_a, dv[:3])
        rhs = (-self.K * self.relative_error(kin) - self.B * v_rel - drift)[self.rows]
        return [ConstraintBlock(self.name, J[self.rows], rhs, rhs, equality=True)]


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
        kin = tick.kin
        A = np.hstack([kin.H, -tick.contact_torque_matrix])
        offset = kin.nle - tick.tau_ext
        base = ConstraintBlock(
            "dynamics:floating_base", A[:6], -offset[:6], -offset[:6], equality=True
        )
        torque = ConstraintBlock(
            "torque_limits", A[6:], -self.tau_max - offset[6:], self.tau_max - offset[6:]
        )
        return [base, torque]


class JointVelocityLimit(Constraint):
    """Joint velocity bounds through the integration (40a): ``qd + qdd dt`` within limits."""

    name = "joint_velocity_limits"

    def __init__(self, v_max: np.ndarray) -> None:
        self.v_max = np.asarray(v_max, dtype=float)

    def blocks(self, tick: TickData) -> list[ConstraintBlock | BoundBlock]:
        v = tick.kin.v[6:]
        idx = np.arange(6, tick.layout.nv)
        dt = tick.dt_s
        return [BoundBlock(self.name, idx, (-self.v_max - v) / dt, (self.v_max - v) / dt)]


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
        lo, hi = self.q_min - q, self.q_max - q
        lb = np.maximum(2.0 / dt**2 * (lo - v * dt), 2.0 / h**2 * (lo - v * h))
        ub = np.minimum(2.0 / dt**2 * (hi - v * dt), 2.0 / h**2 * (hi - v * h))
        return [BoundBlock(self.name, self._idx, lb, ub)]


class FrictionConeConstraint(Constraint):
    """``lambda >= 0`` (36a, 37): every contact force inside its linearised friction cone."""

    name = "friction_cone"

    def blocks(self, tick: TickData) -> list[ConstraintBlock | BoundBlock]:
        layout = tick.layout
        idx = np.arange(layout.nv, layout.n_x)
        return [BoundBlock(self.name, idx, np.zeros(idx.size), np.full(idx.size, np.inf))]
