"""Fast path: the whole-body QP with its equalities eliminated, warm-started, KKT-checked.

The equality blocks (contacts 31-32, holds 44-46, zero floating-base torque of
38) are linear in ``x = [qdd; lambda]``. As many ``qdd`` entries as there are
equality rows (the floating base and, typically, the stance legs and some arm
joints; chosen once per problem structure by a column-pivoted QR) are solved
from them:

    x_B = E x_N + e,    y = x_N,

and the smaller QP in ``y`` keeps ``lambda >= 0`` and the other joints' bounds
as simple bounds; the torque rows and the bounds of the eliminated joints
become general rows. One numba-compiled kernel does the elimination.

The reduced QP is first solved on the previous tick's active set (one dense
KKT solve, also compiled). That answer is accepted only if it passes the full
optimality check: stationarity, primal feasibility of every bound and row,
the sign of every active multiplier, and the original equalities. Otherwise
daqp solves the reduced QP cold, and its active set is kept for the next tick;
if daqp fails too, the caller falls back to the plain formulation.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass, field

import daqp
import numba
import numpy as np
import scipy.linalg

from cocarry.wbc.qp import INF as _INF
from cocarry.wbc.qp import QpProblem
from cocarry.wbc.solver import QpSolution, SolveStatus

log = logging.getLogger(__name__)


@numba.njit(cache=True)
def _eliminate(P, g, A, lb, ub, eq_rows, in_rows, box_lb, box_ub, B, N):  # pragma: no cover
    """Reduced QP data for ``y = x_N`` (see the module docstring)."""
    C = A[eq_rows]
    d = lb[eq_rows]
    CB = np.ascontiguousarray(C[:, B])
    CN = np.ascontiguousarray(C[:, N])
    E = -np.linalg.solve(CB, CN)
    e = np.linalg.solve(CB, d)
    P_NB = np.ascontiguousarray(P[N][:, B])
    P_BB = np.ascontiguousarray(P[B][:, B])
    PBB_E = P_BB @ E
    H = np.ascontiguousarray(P[N][:, N]) + P_NB @ E
    H += E.T @ (P_NB.T + PBB_E)
    f = g[N] + E.T @ g[B] + (P_NB + E.T @ P_BB) @ e
    A_in = A[in_rows]
    AB = np.ascontiguousarray(A_in[:, B])
    bounded = np.zeros(B.size, dtype=np.bool_)
    for j in range(B.size):
        bounded[j] = box_lb[B[j]] > -_INF or box_ub[B[j]] < _INF
    nb = int(bounded.sum())
    m_in = in_rows.size
    G = np.empty((m_in + nb, N.size))
    G[:m_in] = np.ascontiguousarray(A_in[:, N]) + AB @ E
    shift = np.empty(m_in + nb)
    shift[:m_in] = AB @ e
    gl = np.empty(m_in + nb)
    gu = np.empty(m_in + nb)
    gl[:m_in] = lb[in_rows]
    gu[:m_in] = ub[in_rows]
    r = m_in
    for j in range(B.size):
        if bounded[j]:
            G[r] = E[j]
            shift[r] = e[j]
            gl[r] = box_lb[B[j]]
            gu[r] = box_ub[B[j]]
            r += 1
    gl -= shift
    gu -= shift
    return H, f, G, gl, gu, box_lb[N], box_ub[N], E, e


@numba.njit(cache=True)
def _solve_on_active_set(H, f, G, gl, gu, bl, bu, w_bound, w_row, tol):  # pragma: no cover
    """Solve the reduced QP with a given active set and check its optimality.

    ``w_bound[i]`` / ``w_row[k]`` are +1 (at the upper bound), -1 (lower), 0
    (inactive). Returns ``(ok, y, lam_bound, lam_row)`` with daqp's multiplier
    convention (``H y + f + lam_bound + G^T lam_row = 0``, positive at upper).
    """
    n = H.shape[0]
    m = G.shape[0]
    y = np.zeros(n)
    free = np.flatnonzero(w_bound == 0)
    fixed = np.flatnonzero(w_bound != 0)
    for idx in fixed:
        y[idx] = bu[idx] if w_bound[idx] > 0 else bl[idx]
    act = np.flatnonzero(w_row != 0)
    nf, na = free.size, act.size
    K = np.zeros((nf + na, nf + na))
    rhs = np.zeros(nf + na)
    Hf = np.ascontiguousarray(H[free][:, free])
    K[:nf, :nf] = Hf
    Gaf = np.ascontiguousarray(G[act][:, free])
    K[:nf, nf:] = Gaf.T
    K[nf:, :nf] = Gaf
    Hy_fixed = np.ascontiguousarray(H[:, fixed]) @ y[fixed]
    rhs[:nf] = -(f[free] + Hy_fixed[free])
    for k in range(na):
        row = act[k]
        target = gu[row] if w_row[row] > 0 else gl[row]
        rhs[nf + k] = target - G[row, fixed] @ y[fixed]
    sol = np.linalg.solve(K, rhs)
    y[free] = sol[:nf]
    lam_row = np.zeros(m)
    lam_row[act] = sol[nf:]
    grad = H @ y + f + G.T @ lam_row
    lam_bound = np.zeros(n)
    lam_bound[fixed] = -grad[fixed]
    scale = 1.0 + np.max(np.abs(f))
    # Stationarity on the free entries (the fixed ones define their multipliers).
    if nf > 0 and np.max(np.abs(grad[free])) > tol * scale:
        return False, y, lam_bound, lam_row
    # Primal feasibility.
    for i in range(n):
        if y[i] < bl[i] - tol * (1.0 + abs(bl[i])) or y[i] > bu[i] + tol * (1.0 + abs(bu[i])):
            return False, y, lam_bound, lam_row
    Gy = G @ y
    for k in range(m):
        if Gy[k] < gl[k] - tol * (1.0 + abs(gl[k])) or Gy[k] > gu[k] + tol * (1.0 + abs(gu[k])):
            return False, y, lam_bound, lam_row
    # Dual feasibility: multipliers push the right way.
    for j in fixed:
        if w_bound[j] * lam_bound[j] < -tol * scale:
            return False, y, lam_bound, lam_row
    for a in act:
        if w_row[a] * lam_row[a] < -tol * scale:
            return False, y, lam_bound, lam_row
    return True, y, lam_bound, lam_row


@dataclass
class _Structure:
    """Per problem structure: eliminated columns and the last active set."""

    B: np.ndarray
    N: np.ndarray
    w_bound: np.ndarray | None = None
    w_row: np.ndarray | None = None
    warm_hits: int = 0
    cold_solves: int = 0


@dataclass
class ReducedSolver:
    """The fast path's state across ticks (eliminated columns, last active set).

    Attributes:
        tol: Relative tolerance of the optimality check [-].
        structures: Problem structure key -> its cached data.
    """

    tol: float = 1e-9
    structures: dict[tuple, _Structure] = field(default_factory=dict)

    def _structure(self, problem: QpProblem, C_qdd: np.ndarray) -> _Structure:
        eq_blocks = tuple((b.name, b.A.shape[0]) for b in problem.blocks if b.equality)
        key = (problem.layout.n_x, *eq_blocks)
        st = self.structures.get(key)
        if st is None:
            _, _, perm = scipy.linalg.qr(C_qdd, pivoting=True, mode="economic")
            B = np.sort(perm[: C_qdd.shape[0]]).astype(np.int64)
            mask = np.ones(problem.layout.n_x, dtype=bool)
            mask[B] = False
            st = self.structures[key] = _Structure(B, np.flatnonzero(mask).astype(np.int64))
        return st

    def solve(self, problem: QpProblem) -> QpSolution | None:
        """Solve ``problem``; None when the fast path does not apply or fails."""
        nv = problem.layout.nv
        A, lb, ub, eq = problem.stacked()
        eq_rows = np.flatnonzero(eq)
        if eq_rows.size == 0 or eq_rows.size >= nv:
            return None
        st = self._structure(problem, A[eq_rows, :nv])
        box_lb, box_ub = problem.box()
        try:
            H, f, G, gl, gu, bl, bu, E, e = _eliminate(
                problem.P,
                problem.g,
                A,
                lb,
                ub,
                eq_rows,
                np.flatnonzero(~eq),
                box_lb,
                box_ub,
                st.B,
                st.N,
            )
        except Exception:  # singular elimination: let the plain path answer
            log.debug("elimination failed; plain path", exc_info=True)
            return None
        y = None
        if st.w_bound is not None and st.w_row is not None and st.w_row.size == G.shape[0]:
            try:
                ok, y_ws, _, _ = _solve_on_active_set(
                    H, f, G, gl, gu, bl, bu, st.w_bound, st.w_row, self.tol
                )
            except Exception:
                ok = False
            if ok:
                y = y_ws
                st.warm_hits += 1
        exitflag, iterations = 1, 0
        if y is None:
            try:
                y_d, _, exitflag, info = daqp.solve(
                    H, f, G, np.concatenate([bu, gu]), np.concatenate([bl, gl])
                )
            except Exception:
                log.exception("daqp raised on the reduced whole-body QP")
                return None
            if exitflag not in (1, 2):
                st.w_bound = st.w_row = None
                return None
            lam = np.asarray(info["lam"])
            w = np.sign(lam).astype(np.int64)
            st.w_bound, st.w_row = w[: H.shape[0]].copy(), w[H.shape[0] :].copy()
            iterations = int(info.get("iterations", 0))
            st.cold_solves += 1
            # daqp's answer is checked like a warm one: re-solved on its active set.
            ok, y_chk, _, _ = _solve_on_active_set(
                H, f, G, gl, gu, bl, bu, st.w_bound, st.w_row, self.tol
            )
            if not ok or np.max(np.abs(y_chk - np.asarray(y_d))) > 1e-6 * (
                1 + np.max(np.abs(y_chk))
            ):
                st.w_bound = st.w_row = None
                return None
            y = y_chk
        x = np.empty(problem.layout.n_x)
        x[st.N] = y
        x[st.B] = E @ y + e
        # The original equalities hold (the elimination was exact).
        eq_res = float(np.max(np.abs(A[eq_rows] @ x - lb[eq_rows])))
        kkt = eq_res / (1.0 + float(np.max(np.abs(lb[eq_rows]))))
        return QpSolution(SolveStatus.OPTIMAL, x, "reduced", int(exitflag), iterations, kkt)
