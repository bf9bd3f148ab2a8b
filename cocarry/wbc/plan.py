"""The fast tick's plan: one problem structure's numbers refreshed and solved in compiled code.

:meth:`WholeBodyController.build <cocarry.wbc.controller.WholeBodyController.build>`
composes the QP from the tasks' cost terms and the constraints' blocks, as
Python objects (the reference formulation, kept for inspection, diagnostics
and the plain path). Per tick, that costs about thirty small calls. A
:class:`TickPlan` is made once per problem structure from such a built
problem: for every cost term, block and bound it records *where its numbers
come from* (which frame, which rows, which gains and which references) and
*where they go* (one flat buffer holding every term's matrix and vectors, laid
out as the reduced solver's kernels read them). A tick is then one Pinocchio
pass (:meth:`KinematicState.update_dynamics
<cocarry.wbc.kinematics.KinematicState.update_dynamics>`), the references
copied into a parameter vector, and two compiled calls
(:func:`_plan_fill`, :func:`_plan_solve`; one kernel would compile several
times slower) that

* place the frames (Jacobians 27, velocities, drifts 28; offset frames such as
  the held object's),
* fill the cost terms of eq. 29, 30 and 33 (CoM, frames, torso upright,
  posture; ``||lambda||^2`` of eq. 35 is constant), the contacts (31, 32), the
  holds (44-46), the rows of eq. 38 with the contacts' ``G`` (eq. 24) and the
  known external wrenches, the torque bounds (39) and the joint bounds (40),
* solve the reduced QP on the last active set and checks it in full
  (:func:`cocarry.wbc.reduced._fast_tick`: the same check as the reduced
  path), and
* compute the output stage (eq. 34, 38, 24).

Every formula is the one of the task or constraint it stands for (the same
compiled helpers where they exist); tests compare the plan's numbers with
:meth:`build`'s and its answers with the plain formulation's. When the check
fails, the controller runs the tick through ``build()`` and the solver's cold
path (which also refreshes the active set the plan reads). Structures the
plan does not cover (a task or constraint type it does not know, more than
four contacts, joints with more than one coordinate) keep the built path.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numba
import numpy as np
import pinocchio as pin

from cocarry.wbc.constraints import (
    Constraint,
    ContactConstraint,
    DynamicsConstraint,
    FrictionConeConstraint,
    HoldConstraint,
    JointPositionLimit,
    JointVelocityLimit,
    _dynamics_matrix,
    _position_bounds,
    _relative_rows,
)
from cocarry.wbc.kinematics import KinematicState, _frames_world
from cocarry.wbc.outputs import outputs
from cocarry.wbc.qp import QpProblem
from cocarry.wbc.reduced import _fast_tick, _Structure
from cocarry.wbc.tasks import (
    ComTask,
    ForceRegularisationTask,
    FrameTask,
    PostureTask,
    Task,
    _point_residual,
    _pose_residual,
    _scalar_joints,
)

# Operation kinds (column 0 of the plan's ``ops``).
_COM, _POSTURE, _FRAME, _CONTACT, _HOLD, _BASE, _TORQUE, _VELOCITY, _POSITION, _WRENCH = range(10)
_WIDTH = 12  # columns of ``ops``
_SLOTS = (8, 8, 4)  # the reduced solver's tuple lengths the plan's views are made for


# ----------------------------------------------------------------- views of the buffer


@numba.njit(cache=True)
def _mat(F, d):  # pragma: no cover
    """The matrix ``F[o : o + r c]`` as (r x c), ``d = (o, r, c)``."""
    return F[d[0] : d[0] + d[1] * d[2]].reshape((d[1], d[2]))


@numba.njit(cache=True)
def _mats(F, D):  # pragma: no cover
    """Eight matrices of the buffer (the reduced solver's cost and block tuples)."""
    return (
        _mat(F, D[0]),
        _mat(F, D[1]),
        _mat(F, D[2]),
        _mat(F, D[3]),
        _mat(F, D[4]),
        _mat(F, D[5]),
        _mat(F, D[6]),
        _mat(F, D[7]),
    )


@numba.njit(cache=True)
def _vecs(F, D):  # pragma: no cover
    """Eight vectors ``F[o : o + n]``, ``D[t] = (o, n)``."""
    return (
        F[D[0, 0] : D[0, 0] + D[0, 1]],
        F[D[1, 0] : D[1, 0] + D[1, 1]],
        F[D[2, 0] : D[2, 0] + D[2, 1]],
        F[D[3, 0] : D[3, 0] + D[3, 1]],
        F[D[4, 0] : D[4, 0] + D[4, 1]],
        F[D[5, 0] : D[5, 0] + D[5, 1]],
        F[D[6, 0] : D[6, 0] + D[6, 1]],
        F[D[7, 0] : D[7, 0] + D[7, 1]],
    )


@numba.njit(cache=True)
def _vecs4(F, D):  # pragma: no cover
    """Four vectors ``F[o : o + n]`` (the bound tuples; ``F`` may hold integers)."""
    return (
        F[D[0, 0] : D[0, 0] + D[0, 1]],
        F[D[1, 0] : D[1, 0] + D[1, 1]],
        F[D[2, 0] : D[2, 0] + D[2, 1]],
        F[D[3, 0] : D[3, 0] + D[3, 1]],
    )


# ----------------------------------------------------------------- the compiled tick


@numba.njit(cache=True)
def _offset_frame(J, vel, drift, p, R, r_local, R_local):  # pragma: no cover
    """Kinematics of a frame rigidly attached to another (``FrameKinematics.offset``), in place.

    ``r = R r_local``: ``J_lin -= r x J_ang`` (i.e. ``- skew(r) J_ang``), ``v_lin +=
    omega x r``, ``drift_lin += alpha x r + omega x (omega x r)``, ``p += r``,
    ``R <- R R_local``.
    """
    r = np.empty(3)
    for i in range(3):
        r[i] = R[i, 0] * r_local[0] + R[i, 1] * r_local[1] + R[i, 2] * r_local[2]
    rx, ry, rz = r[0], r[1], r[2]
    for c in range(J.shape[1]):
        wx, wy, wz = J[3, c], J[4, c], J[5, c]
        J[0, c] -= ry * wz - rz * wy
        J[1, c] -= rz * wx - rx * wz
        J[2, c] -= rx * wy - ry * wx
    ox, oy, oz = vel[3], vel[4], vel[5]
    ax, ay, az = drift[3], drift[4], drift[5]
    cx, cy, cz = oy * rz - oz * ry, oz * rx - ox * rz, ox * ry - oy * rx  # omega x r
    vel[0] += cx
    vel[1] += cy
    vel[2] += cz
    drift[0] += (ay * rz - az * ry) + (oy * cz - oz * cy)
    drift[1] += (az * rx - ax * rz) + (oz * cx - ox * cz)
    drift[2] += (ax * ry - ay * rx) + (ox * cy - oy * cx)
    Rn = np.empty((3, 3))
    for i in range(3):
        p[i] += r[i]
        for j in range(3):
            Rn[i, j] = R[i, 0] * R_local[0, j] + R[i, 1] * R_local[1, j] + R[i, 2] * R_local[2, j]
    R[:, :] = Rn


@numba.njit(cache=True)
def _plan_fill(
    F,
    ops,
    C,
    P,
    H,
    nle,
    J0,
    dJ0,
    q,
    v,
    Jcom,
    com,
    frame_poses,
    masks,
    contact_frames,
    local_wrenches,
    widths,
    starts,
    dt,
):  # pragma: no cover
    """Fill a :class:`TickPlan`'s buffer ``F`` for the tick (every cost term, block and bound).

    ``ops`` says what to compute where, from the constants ``C`` and the tick's
    references ``P``; ``com`` is ``[p; v; drift]`` of the CoM; ``frame_poses``
    and ``masks`` the plan's frames (as :func:`~cocarry.wbc.kinematics._frames_world`),
    ``contact_frames`` which of them the contacts are (layout order, padded).
    Returns the rows of eq. 38 ``(A, offset)``, the contacts' ``G`` stacked and
    the frames' orientations, for the output stage.
    """
    nv = v.size
    J, vel, drift, Pf, Rf = _frames_world(J0, dJ0, v, frame_poses, masks)
    # Offset frames (the held object's) first: they are separate entries of the batch.
    for k in range(ops.shape[0]):
        op = ops[k]
        if op[0] == _FRAME and op[9] >= 0:
            f, o = op[3], op[9]
            R_local = C[o + 3 : o + 12].reshape((3, 3))
            _offset_frame(J[f], vel[f], drift[f], Pf[f], Rf[f], C[o : o + 3], R_local)
    # eq. 38: [H, -J_c^T G_c] and C qd + tau_g - sum_e J_e^T w_e.
    c0, c1, c2, c3 = contact_frames[0], contact_frames[1], contact_frames[2], contact_frames[3]
    Rs = (Rf[c0], Rf[c1], Rf[c2], Rf[c3])
    A_dyn, G = _dynamics_matrix(H, (J[c0], J[c1], J[c2], J[c3]), Rs, local_wrenches, widths, starts)
    offset = nle.copy()
    for k in range(ops.shape[0]):
        op = ops[k]
        if op[0] == _WRENCH:
            f, o = op[1], op[2]
            for i in range(nv):
                acc = 0.0
                for r in range(6):
                    acc += J[f, r, i] * P[o + r]
                offset[i] -= acc
    for k in range(ops.shape[0]):
        op = ops[k]
        kind = op[0]
        if kind == _COM:
            oA, ob, oK, oB, o = op[1], op[2], op[3], op[4], op[5]
            A = F[oA : oA + 3 * nv].reshape((3, nv))
            A[:, :] = Jcom
            F[ob : ob + 3] = _point_residual(
                C[oK : oK + 3],
                C[oB : oB + 3],
                P[o : o + 3],
                P[o + 3 : o + 6],
                P[o + 6 : o + 9],
                com[0:3],
                com[3:6],
                com[6:9],
            )
        elif kind == _POSTURE:
            ob, oK, oB, o, n = op[1], op[2], op[3], op[4], op[5]
            for i in range(n):
                err = P[o + 7 + i] - q[7 + i]
                F[ob + i] = C[oK + i] * err - C[oB + i] * v[6 + i]
        elif kind == _FRAME:
            oA, ob, f, lo, hi, oK, oB = op[1], op[2], op[3], op[4], op[5], op[6], op[7]
            upright, o = op[8], op[10]
            rows = hi - lo
            A = F[oA : oA + rows * nv].reshape((rows, nv))
            A[:, :] = J[f, lo:hi]
            F[ob : ob + rows] = _pose_residual(
                P[o : o + 3],
                P[o + 3 : o + 12].reshape((3, 3)),
                P[o + 12 : o + 18],
                P[o + 18 : o + 24],
                Pf[f],
                Rf[f],
                vel[f],
                drift[f],
                C[oK : oK + rows],
                C[oB : oB + rows],
                lo,
                hi,
                upright,
            )
        elif kind == _CONTACT:
            oA, olb, oub, f, og = op[1], op[2], op[3], op[4], op[5]
            A = F[oA : oA + 6 * nv].reshape((6, nv))
            A[:, :] = J[f]
            gain = C[og]
            for i in range(6):
                rhs = -drift[f, i]
                if gain != 0.0:
                    rhs -= gain * vel[f, i]
                F[olb + i] = rhs
                F[oub + i] = rhs
        elif kind == _HOLD:
            oA, olb, oub, fa, fb, rows, o, oK = (
                op[1],
                op[2],
                op[3],
                op[4],
                op[5],
                op[6],
                op[7],
                op[8],
            )
            Jh, rhs = _relative_rows(
                J[fa],
                J[fb],
                Pf[fa],
                Pf[fb],
                Rf[fa],
                Rf[fb],
                vel[fa],
                vel[fb],
                drift[fa],
                drift[fb],
                P[o : o + 3],
                P[o + 3 : o + 12].reshape((3, 3)),
                C[oK],
                C[oK + 1],
            )
            A = F[oA : oA + rows * nv].reshape((rows, nv))
            A[:, :] = Jh[:rows]
            F[olb : olb + rows] = rhs[:rows]
            F[oub : oub + rows] = rhs[:rows]
        elif kind == _BASE:
            oA, olb, oub = op[1], op[2], op[3]
            n_x = A_dyn.shape[1]
            A = F[oA : oA + 6 * n_x].reshape((6, n_x))
            A[:, :] = A_dyn[:6]
            for i in range(6):
                F[olb + i] = -offset[i]
                F[oub + i] = -offset[i]
        elif kind == _TORQUE:
            oA, olb, oub, ot = op[1], op[2], op[3], op[4]
            n_x, n = A_dyn.shape[1], nv - 6
            A = F[oA : oA + n * n_x].reshape((n, n_x))
            A[:, :] = A_dyn[6:]
            for i in range(n):
                F[olb + i] = -C[ot + i] - offset[6 + i]
                F[oub + i] = C[ot + i] - offset[6 + i]
        elif kind == _VELOCITY:
            olb, oub, ov, n = op[1], op[2], op[3], op[4]
            for i in range(n):
                F[olb + i] = (-C[ov + i] - v[6 + i]) / dt
                F[oub + i] = (C[ov + i] - v[6 + i]) / dt
        elif kind == _POSITION:
            olb, oub, olo, ohi, n, oh = op[1], op[2], op[3], op[4], op[5], op[6]
            lb, ub = _position_bounds(
                q[7 : 7 + n], v[6 : 6 + n], C[olo : olo + n], C[ohi : ohi + n], dt, max(C[oh], dt)
            )
            F[olb : olb + n] = lb
            F[oub : oub + n] = ub
    return A_dyn, offset, G, Rf


@numba.njit(cache=True)
def _plan_solve(
    F,
    I,
    D,
    cstart,
    cdiag,
    reg,
    eqs,
    pos_b,
    pos_n,
    B,
    N,
    w_bound,
    w_row,
    tol,
    x,
    A_dyn,
    offset,
    v,
    dt,
    G,
    local_forces,
    Rf,
    contact_frames,
    widths,
    starts,
):  # pragma: no cover
    """Solve and check the filled plan on the last active set, then the output stage.

    ``D`` (9 x 8 x 3) holds the views of ``F`` (floats) and ``I`` (bound indices)
    in the reduced solver's order (cost A, b, w; block A, lb, ub; bound indices,
    lb, ub); the rest is :func:`~cocarry.wbc.reduced._fast_tick`'s and
    :func:`~cocarry.wbc.outputs.outputs`' (a separate kernel from
    :func:`_plan_fill`: compiled together they take several times longer).
    Returns ``(status, residual, tau, v_next, dq, wrenches, forces)``.
    """
    status, res = _fast_tick(
        _mats(F, D[0]),
        _vecs(F, D[1]),
        _vecs(F, D[2]),
        cstart,
        cdiag,
        reg,
        v.size,
        _mats(F, D[3]),
        _vecs(F, D[4]),
        _vecs(F, D[5]),
        eqs,
        _vecs4(I, D[6]),
        _vecs4(F, D[7]),
        _vecs4(F, D[8]),
        pos_b,
        pos_n,
        B,
        N,
        w_bound,
        w_row,
        tol,
        x,
    )
    c0, c1, c2, c3 = contact_frames[0], contact_frames[1], contact_frames[2], contact_frames[3]
    Rs = (Rf[c0], Rf[c1], Rf[c2], Rf[c3])
    tau, v_next, dq, wrenches, forces = outputs(
        A_dyn, offset, x, v, dt, G, local_forces, Rs, widths, starts
    )
    return status, res, tau, v_next, dq, wrenches, forces


# ----------------------------------------------------------------- the plan


_NO_VIEW = (0, 0, 0)


@dataclass
class _Params:
    """Where one task's or constraint's references go in ``P`` (refreshed every tick)."""

    kind: int
    source: Any
    offset: int


class TickPlan:
    """One problem structure's buffer layout and operations (see the module docs).

    Made by :meth:`create` from a problem built at some tick, with the tasks and
    constraints that built it, and the reduced solver's structure of it (its
    eliminated columns and last active set, which the plan reads every tick).

    Attributes:
        tasks: The tasks, in the order of the problem's cost terms.
        constraints: The constraints, in the order that gave its blocks and bounds.
        structure: The reduced solver's data of this structure.
        wrench_frames: Frames of the known external wrenches, in order.
        hits: Ticks the controller answered through the plan.
    """

    def __init__(
        self,
        kin: KinematicState,
        qp: QpProblem,
        tasks: tuple[Task, ...],
        constraints: list[Constraint],
        structure: _Structure,
        wrench_frames: tuple[str, ...],
    ) -> None:
        self.tasks = tasks
        self.constraints = constraints
        self.structure = structure
        self.wrench_frames = wrench_frames
        self.hits = 0
        self._kin = kin
        self._entries: list[tuple[str, Any]] = []  # (frame, offset pose or None)
        floats: list[np.ndarray] = []
        ints: list[np.ndarray] = []
        self._size = 0
        self._isize = 0
        consts: list[float] = []
        self._params: list[_Params] = []
        self._psize = 0
        ops: list[list[int]] = []
        D = np.zeros((9, 8, 3), dtype=np.int64)

        def put(a: np.ndarray) -> int:
            o = self._size
            floats.append(np.asarray(a, dtype=float).ravel())
            self._size += floats[-1].size
            return o

        def const(values: Any) -> int:
            o = len(consts)
            consts.extend(np.atleast_1d(np.asarray(values, dtype=float)).ravel().tolist())
            return o

        def param(kind: int, source: Any, n: int) -> int:
            o = self._psize
            self._params.append(_Params(kind, source, o))
            self._psize += n
            return o

        def entry(frame: str, offset: Any = None) -> int:
            key = (frame, offset)
            for i, e in enumerate(self._entries):
                if e[0] == key[0] and e[1] is key[1]:
                    return i
            self._entries.append(key)
            return len(self._entries) - 1

        for t, (task, term) in enumerate(zip(tasks, qp.costs, strict=True)):
            if term.name != task.name:
                raise ValueError("tasks and cost terms out of order")
            oA, ob, ow = put(term.A), put(term.b), put(term.weight)
            D[0, t] = (oA, *term.A.shape)
            D[1, t] = (ob, term.b.size, 0)
            D[2, t] = (ow, term.weight.size, 0)
            if isinstance(task, ComTask):
                o = param(_COM, task, 9)
                ops.append([_COM, oA, ob, const(task.K), const(task.B), o])
            elif isinstance(task, PostureTask):
                if not _scalar_joints(kin.model):
                    raise ValueError("posture task on non-scalar joints")
                o = param(_POSTURE, task, kin.model.nq)
                n = term.b.size
                ops.append([_POSTURE, ob, const(task.K), const(task.B), o, n])
            elif isinstance(task, FrameTask):
                T = task.T_frame_point
                f = entry(task.frame, T)
                o_off = -1
                if T is not None:
                    o_off = const(np.concatenate([T.translation, T.rotation.ravel()]))
                rows = task._rows
                o = param(_FRAME, task, 24)
                K, B = const(task._K), const(task._B)
                ops.append([_FRAME, oA, ob, f, rows.start, rows.stop, K, B, task.upright, o_off, o])
            elif not isinstance(task, ForceRegularisationTask):  # (constant)
                raise ValueError(f"no plan for task {task.name}")
        blocks, bounds = iter(enumerate(qp.blocks)), iter(enumerate(qp.bounds))
        for constraint in constraints:
            if isinstance(constraint, ContactConstraint):
                t, block = next(blocks)
                oA, olb, oub = self._block(D, t, block, put)
                f = entry(constraint.contact.frame)
                ops.append([_CONTACT, oA, olb, oub, f, const(constraint.velocity_gain)])
            elif isinstance(constraint, HoldConstraint):
                t, block = next(blocks)
                oA, olb, oub = self._block(D, t, block, put)
                fa, fb = entry(constraint.frame_a), entry(constraint.frame_b)
                o = param(_HOLD, constraint, 12)
                oK = const([constraint.K, constraint.B])
                ops.append([_HOLD, oA, olb, oub, fa, fb, block.A.shape[0], o, oK])
            elif isinstance(constraint, DynamicsConstraint):
                t, block = next(blocks)
                ops.append([_BASE, *self._block(D, t, block, put)])
                t, block = next(blocks)
                ops.append([_TORQUE, *self._block(D, t, block, put), const(constraint.tau_max)])
            elif isinstance(constraint, JointVelocityLimit):
                t, bound = next(bounds)
                olb, oub = self._bound(D, t, bound, put, ints)
                ops.append([_VELOCITY, olb, oub, const(constraint.v_max), bound.lb.size])
            elif isinstance(constraint, JointPositionLimit):
                t, bound = next(bounds)
                olb, oub = self._bound(D, t, bound, put, ints)
                h = const(constraint.horizon_s)
                lo, hi = const(constraint.q_min), const(constraint.q_max)
                ops.append([_POSITION, olb, oub, lo, hi, bound.lb.size, h])
            elif isinstance(constraint, FrictionConeConstraint):
                t, bound = next(bounds)
                self._bound(D, t, bound, put, ints)  # constant
            else:
                raise ValueError(f"no plan for constraint {constraint.name}")
        if next(blocks, None) is not None or next(bounds, None) is not None:
            raise ValueError("constraints and blocks out of order")
        for name in wrench_frames:
            ops.append([_WRENCH, entry(name), param(_WRENCH, name, 6)])
        contacts = qp.layout.contacts
        if not 1 <= len(contacts) <= 4:
            raise ValueError("no plan for more than four contacts")
        self._contact_frames = np.zeros(4, dtype=np.int64)
        for i, contact in enumerate(contacts):
            self._contact_frames[i] = entry(contact.frame)
        self.F = np.concatenate(floats)
        self.I = np.concatenate(ints) if ints else np.zeros(0, dtype=np.int64)
        self.D = D
        self.C = np.array(consts)
        self.P = np.zeros(self._psize)
        self.ops = np.array([op + [0] * (_WIDTH - len(op)) for op in ops], dtype=np.int64)
        size = 8
        while size < len(self._entries):
            size *= 2
        self._poses = np.tile(np.eye(4), (size, 1, 1))
        self._masks = np.array([kin.support_mask(name) for name, _ in self._entries])
        self._ids = [kin.frame_id(name) for name, _ in self._entries]
        self._layout = qp.layout
        self._reg = float(qp.regularisation)
        self._com = np.empty(9)

    @staticmethod
    def _block(D: np.ndarray, t: int, block: Any, put: Any) -> tuple[int, int, int]:
        oA, olb, oub = put(block.A), put(block.lb), put(block.ub)
        D[3, t] = (oA, *block.A.shape)
        D[4, t] = (olb, block.lb.size, 0)
        D[5, t] = (oub, block.ub.size, 0)
        return oA, olb, oub

    def _bound(
        self, D: np.ndarray, t: int, bound: Any, put: Any, ints: list[np.ndarray]
    ) -> tuple[int, int]:
        D[6, t] = (self._isize, bound.indices.size, 0)
        ints.append(np.asarray(bound.indices, dtype=np.int64))
        self._isize += bound.indices.size
        olb, oub = put(bound.lb), put(bound.ub)
        D[7, t] = (olb, bound.lb.size, 0)
        D[8, t] = (oub, bound.ub.size, 0)
        return olb, oub

    @classmethod
    def create(
        cls,
        kin: KinematicState,
        qp: QpProblem,
        tasks: tuple[Task, ...],
        constraints: list[Constraint],
        structure: _Structure | None,
        wrench_frames: tuple[str, ...],
    ) -> TickPlan | None:
        """The plan of ``qp``'s structure, or None when the plan does not cover it."""
        if structure is None or structure.convert or structure.slots != _SLOTS:
            return None
        try:
            return cls(kin, qp, tasks, constraints, structure, wrench_frames)
        except (ValueError, StopIteration):
            return None

    def matches(self, tasks: tuple[Task, ...], constraints: list[Constraint]) -> bool:
        """True when the tick's tasks and constraints are the ones the plan was made for."""
        if constraints is not self.constraints or tasks != self.tasks:
            return False
        return all(p.source.T_a_b_ref is not None for p in self._params if p.kind == _HOLD)

    def views(self) -> tuple[tuple[np.ndarray, ...], ...]:
        """The buffer as the reduced solver's tuples (cost A, b, w; block A, lb, ub; bounds)."""
        out = []
        for k in range(9):
            src = self.I if k == 6 else self.F
            items = []
            for o, r, c in self.D[k]:
                if k in (0, 3):
                    items.append(src[o : o + r * c].reshape(r, c))
                else:
                    items.append(src[o : o + r])
            out.append(tuple(items))
        return tuple(out)

    def _refresh(self, wrenches: Any) -> None:
        P = self.P
        for p in self._params:
            o, src = p.offset, p.source
            if p.kind == _FRAME:
                ref = src.reference
                if ref is None:
                    ref = src._still
                P[o : o + 3] = ref.p_world_target
                P[o + 3 : o + 12] = ref.R_world_target.ravel()
                P[o + 12 : o + 18] = ref.velocity
                P[o + 18 : o + 24] = ref.acceleration
            elif p.kind == _COM:
                ref = src.reference
                P[o : o + 3] = ref.position
                P[o + 3 : o + 6] = ref.velocity
                P[o + 6 : o + 9] = ref.acceleration
            elif p.kind == _POSTURE:
                P[o : o + src.q_des.size] = src.q_des
            elif p.kind == _HOLD:
                P[o : o + 3] = src._p_ref
                P[o + 3 : o + 12] = src._R_ref.ravel()
            else:
                P[o : o + 6] = wrenches[src]

    def tick(self, wrenches: Any, dt: float, tol: float, x: np.ndarray) -> tuple[Any, ...]:
        """One tick at the kinematic state's ``(q, v)``: :func:`_plan_fill`, :func:`_plan_solve`."""
        self._refresh(wrenches)
        kin = self._kin
        model, data = kin.model, kin.data
        place = pin.updateFramePlacement
        poses = self._poses
        for i, fid in enumerate(self._ids):
            poses[i] = place(model, data, fid).homogeneous
        com = self._com
        com[0:3] = data.com[0]
        com[3:6] = data.vcom[0]
        com[6:9] = data.acom[0]
        st = self.structure
        local_wrenches, local_forces, widths, starts = self._layout.contact_stack
        A_dyn, offset, G, Rf = _plan_fill(
            self.F,
            self.ops,
            self.C,
            self.P,
            data.M,
            data.nle,
            data.J,
            data.dJ,
            kin.q,
            kin.v,
            data.Jcom,
            com,
            poses,
            self._masks,
            self._contact_frames,
            local_wrenches,
            widths,
            starts,
            dt,
        )
        return _plan_solve(
            self.F,
            self.I,
            self.D,
            st.cstart,
            st.cdiag,
            self._reg,
            st.eqs,
            st.pos_b,
            st.pos_n,
            st.B,
            st.N,
            st.w_bound,
            st.w_row,
            tol,
            x,
            A_dyn,
            offset,
            kin.v,
            dt,
            G,
            local_forces,
            Rf,
            self._contact_frames,
            widths,
            starts,
        )
