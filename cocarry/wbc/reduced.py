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
def _lu_solve(A_in, B_in):  # pragma: no cover
    """``A^{-1} B`` by LU with partial pivoting; raises on a singular ``A``.

    Written out because LAPACK's call overhead dominates at these sizes (24 x 24).
    """
    A = A_in.copy()
    X = B_in.copy()
    n, m = A.shape[0], X.shape[1]
    scale = 0.0
    for i in range(n):
        for j in range(n):
            scale = max(scale, abs(A[i, j]))
    for k in range(n):
        p, best = k, abs(A[k, k])
        for i in range(k + 1, n):
            if abs(A[i, k]) > best:
                best, p = abs(A[i, k]), i
        if best <= 1e-12 * scale:
            raise ValueError("singular elimination matrix")
        if p != k:
            for j in range(n):
                A[k, j], A[p, j] = A[p, j], A[k, j]
            for j in range(m):
                X[k, j], X[p, j] = X[p, j], X[k, j]
        for i in range(k + 1, n):
            factor = A[i, k] / A[k, k]
            if factor != 0.0:
                for j in range(k + 1, n):
                    A[i, j] -= factor * A[k, j]
                for j in range(m):
                    X[i, j] -= factor * X[k, j]
    for k in range(n - 1, -1, -1):
        for j in range(m):
            acc = X[k, j]
            for i in range(k + 1, n):
                acc -= A[k, i] * X[i, j]
            X[k, j] = acc / A[k, k]
    return X


@numba.njit(cache=True)
def _all_finite(M):  # pragma: no cover
    for i in range(M.shape[0]):
        for j in range(M.shape[1]):
            if not np.isfinite(M[i, j]):
                return False
    return True


@numba.njit(cache=True)
def _any_nan(v):  # pragma: no cover
    for i in range(v.size):  # noqa: SIM110 (explicit loop: no allocation in the kernel)
        if np.isnan(v[i]):
            return True
    return False


@numba.njit(cache=True)
def _eliminate(P, g, As, lbs, ubs, eqs, b_idx, b_lb, b_ub, B, N):  # pragma: no cover
    """Reduced QP data for ``y = x_N``, read straight from the constraint blocks.

    ``As`` / ``lbs`` / ``ubs`` are the blocks' matrices (over the first
    ``A.shape[1]`` entries of ``x``) and bounds, ``eqs`` their equality flags;
    ``b_idx`` / ``b_lb`` / ``b_ub`` the bound blocks. Returns ``ok`` False when
    the data are not finite; raises when the eliminated block is singular.
    """
    n, k, m = P.shape[0], B.size, N.size
    pos_B = np.full(n, -1)
    pos_N = np.full(n, -1)
    for j in range(k):
        pos_B[B[j]] = j
    for j in range(m):
        pos_N[N[j]] = j
    box_lb = np.full(n, -_INF)
    box_ub = np.full(n, _INF)
    for t in range(len(b_idx)):
        idx, lo, hi = b_idx[t], b_lb[t], b_ub[t]
        for a in range(idx.size):
            box_lb[idx[a]] = max(box_lb[idx[a]], lo[a])
            box_ub[idx[a]] = min(box_ub[idx[a]], hi[a])
    ok = _all_finite(P) and _all_finite(g.reshape(1, -1))
    n_in = 0
    n_eq = 0
    for t in range(len(As)):
        ok = ok and _all_finite(As[t]) and not _any_nan(lbs[t]) and not _any_nan(ubs[t])
        if eqs[t]:
            n_eq += As[t].shape[0]
        else:
            n_in += As[t].shape[0]
    if not ok or n_eq != k:
        z = np.zeros((0, 0))
        v = np.zeros(0)
        return False, z, v, z, v, v, v, v, z, v, box_lb, box_ub
    # Equality rows -> [C_B | -C_N | d]; inequality rows -> their B and N parts.
    CB = np.zeros((k, k))
    rhs = np.zeros((k, m + 1))
    A_inB = np.zeros((n_in, k))
    G = np.zeros((n_in + k, m))
    gl = np.empty(n_in + k)
    gu = np.empty(n_in + k)
    re = 0
    ri = 0
    for t in range(len(As)):
        A, lo, hi = As[t], lbs[t], ubs[t]
        for a in range(A.shape[0]):
            if eqs[t]:
                for c in range(A.shape[1]):
                    if pos_B[c] >= 0:
                        CB[re, pos_B[c]] = A[a, c]
                    else:
                        rhs[re, pos_N[c]] = -A[a, c]
                rhs[re, m] = min(max(lo[a], -_INF), _INF)
                re += 1
            else:
                for c in range(A.shape[1]):
                    if pos_B[c] >= 0:
                        A_inB[ri, pos_B[c]] = A[a, c]
                    else:
                        G[ri, pos_N[c]] = A[a, c]
                gl[ri] = min(max(lo[a], -_INF), _INF)
                gu[ri] = min(max(hi[a], -_INF), _INF)
                ri += 1
    Ee = _lu_solve(CB, rhs)
    E = np.ascontiguousarray(Ee[:, :m])
    e = np.ascontiguousarray(Ee[:, m])
    P_NB = np.empty((m, k))
    P_BB = np.empty((k, k))
    H = np.empty((m, m))
    for a in range(m):
        for c in range(k):
            P_NB[a, c] = P[N[a], B[c]]
        for c in range(m):
            H[a, c] = P[N[a], N[c]]
    for a in range(k):
        for c in range(k):
            P_BB[a, c] = P[B[a], B[c]]
    gB = np.empty(k)
    gN = np.empty(m)
    for a in range(k):
        gB[a] = g[B[a]]
    for a in range(m):
        gN[a] = g[N[a]]
    PBB_E = P_BB @ E
    H += P_NB @ E
    H += E.T @ (P_NB.T + PBB_E)
    f = gN + E.T @ gB + (P_NB + E.T @ P_BB) @ e
    # Inequality rows, then the bounds of the eliminated (bounded) entries.
    G[:n_in] += A_inB @ E
    shift = np.zeros(n_in + k)
    shift[:n_in] = A_inB @ e
    r = n_in
    for j in range(k):
        if box_lb[B[j]] > -_INF or box_ub[B[j]] < _INF:
            G[r] = E[j]
            shift[r] = e[j]
            gl[r] = box_lb[B[j]]
            gu[r] = box_ub[B[j]]
            r += 1
    G = np.ascontiguousarray(G[:r])
    gl = gl[:r] - shift[:r]
    gu = gu[:r] - shift[:r]
    bl = np.empty(m)
    bu = np.empty(m)
    for a in range(m):
        bl[a] = box_lb[N[a]]
        bu[a] = box_ub[N[a]]
    return True, H, f, G, gl, gu, bl, bu, E, e, box_lb, box_ub


@numba.njit(cache=True)
def _cholesky_solve(A, b):  # pragma: no cover
    """``A^{-1} b`` for a symmetric positive definite ``A``; raises when it is not."""
    n = A.shape[0]
    L = np.zeros((n, n))
    for j in range(n):
        acc = A[j, j]
        for p in range(j):
            acc -= L[j, p] * L[j, p]
        if acc <= 0.0:
            raise ValueError("matrix not positive definite")
        L[j, j] = np.sqrt(acc)
        for i in range(j + 1, n):
            acc = A[i, j]
            for p in range(j):
                acc -= L[i, p] * L[j, p]
            L[i, j] = acc / L[j, j]
    z = b.copy()
    for i in range(n):
        for p in range(i):
            z[i] -= L[i, p] * z[p]
        z[i] /= L[i, i]
    for i in range(n - 1, -1, -1):
        for p in range(i + 1, n):
            z[i] -= L[p, i] * z[p]
        z[i] /= L[i, i]
    return z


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
    # Usually only bounds are active: H_ff is positive definite, Cholesky suffices.
    sol = _cholesky_solve(K, rhs) if na == 0 else _lu_solve(K, rhs.reshape(-1, 1))[:, 0]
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


@numba.njit(cache=True)
def _map_back(y, E, e, B, N, As, lbs, eqs):  # pragma: no cover
    """``x`` from ``y`` and the largest residual of the original equality rows."""
    x = np.empty(B.size + N.size)
    for j in range(N.size):
        x[N[j]] = y[j]
    xB = E @ y + e
    for j in range(B.size):
        x[B[j]] = xB[j]
    res = 0.0
    for t in range(len(As)):
        if eqs[t]:
            A, lo = As[t], lbs[t]
            for a in range(A.shape[0]):
                acc = -lo[a]
                for c in range(A.shape[1]):
                    acc += A[a, c] * x[c]
                res = max(res, abs(acc))
    return x, res


@numba.njit(cache=True)
def _fast_tick(
    P, g, As, lbs, ubs, eqs, b_idx, b_lb, b_ub, B, N, w_bound, w_row, tol
):  # pragma: no cover
    """Eliminate, solve on the given active set, check, map back: one compiled call.

    Returns ``(status, x, residual, reduced data...)`` with status -1 (data not
    finite), 0 (warm answer accepted), 1 (needs a cold solve of the reduced QP).
    """
    ok, H, f, G, gl, gu, bl, bu, E, e, _, _ = _eliminate(
        P, g, As, lbs, ubs, eqs, b_idx, b_lb, b_ub, B, N
    )
    x = np.zeros(0)
    if not ok:
        return -1, x, 0.0, H, f, G, gl, gu, bl, bu, E, e
    if w_bound.size != H.shape[0] or w_row.size != G.shape[0]:
        return 1, x, 0.0, H, f, G, gl, gu, bl, bu, E, e
    warm_ok, y, _, _ = _solve_on_active_set(H, f, G, gl, gu, bl, bu, w_bound, w_row, tol)
    if not warm_ok:
        return 1, x, 0.0, H, f, G, gl, gu, bl, bu, E, e
    x, res = _map_back(y, E, e, B, N, As, lbs, eqs)
    return 0, x, res, H, f, G, gl, gu, bl, bu, E, e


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

    def _structure(self, problem: QpProblem) -> _Structure | None:
        eq_blocks = tuple((b.name, b.A.shape[0]) for b in problem.blocks if b.equality)
        key = (problem.layout.n_x, *eq_blocks)
        st = self.structures.get(key)
        if st is None:
            nv = problem.layout.nv
            A, _, _, eq = problem.stacked()
            C_qdd = A[eq, :nv]
            if C_qdd.shape[0] == 0 or C_qdd.shape[0] >= nv:
                return None
            _, _, perm = scipy.linalg.qr(C_qdd, pivoting=True, mode="economic")
            B = np.sort(perm[: C_qdd.shape[0]]).astype(np.int64)
            mask = np.ones(problem.layout.n_x, dtype=bool)
            mask[B] = False
            st = self.structures[key] = _Structure(B, np.flatnonzero(mask).astype(np.int64))
        return st

    def solve(self, problem: QpProblem) -> QpSolution | None:
        """Solve ``problem``; None when the fast path does not apply or fails."""
        st = self._structure(problem)
        if st is None:
            return None
        blocks, bounds = problem.blocks, problem.bounds
        As = tuple(np.ascontiguousarray(b.A) for b in blocks)
        lbs = tuple(np.ascontiguousarray(b.lb) for b in blocks)
        eqs = np.array([b.equality for b in blocks])
        no_guess = np.zeros(0, dtype=np.int64)
        try:
            status, x, res, H, f, G, gl, gu, bl, bu, E, e = _fast_tick(
                problem.P,
                problem.g,
                As,
                lbs,
                tuple(np.ascontiguousarray(b.ub) for b in blocks),
                eqs,
                tuple(b.indices.astype(np.int64) for b in bounds),
                tuple(np.ascontiguousarray(b.lb, dtype=float) for b in bounds),
                tuple(np.ascontiguousarray(b.ub, dtype=float) for b in bounds),
                st.B,
                st.N,
                no_guess if st.w_bound is None else st.w_bound,
                no_guess if st.w_row is None else st.w_row,
                self.tol,
            )
        except Exception:  # singular elimination: let the plain path answer
            log.debug("fast path failed; plain path", exc_info=True)
            return None
        if status < 0:
            return None
        if status == 0:
            st.warm_hits += 1
        else:
            y = self._solve_cold(st, H, f, G, gl, gu, bl, bu)
            if y is None:
                return None
            x, res = _map_back(y, E, e, st.B, st.N, As, lbs, eqs)
        # The original equalities hold (the elimination is exact up to round-off).
        if res > 1e-6:
            return None
        return QpSolution(SolveStatus.OPTIMAL, x, "reduced", 1, 0, float(res))

    def _solve_cold(self, st: _Structure, H, f, G, gl, gu, bl, bu) -> np.ndarray | None:
        """daqp on the reduced QP, its answer re-checked on its own active set."""
        try:
            y_d, _, exitflag, info = daqp.solve(
                H, f, G, np.concatenate([bu, gu]), np.concatenate([bl, gl])
            )
        except Exception:
            log.exception("daqp raised on the reduced whole-body QP")
            return None
        st.w_bound = st.w_row = None
        if exitflag not in (1, 2):
            return None
        w = np.sign(np.asarray(info["lam"])).astype(np.int64)
        w_bound, w_row = w[: H.shape[0]].copy(), w[H.shape[0] :].copy()
        st.cold_solves += 1
        ok, y_chk, _, _ = _solve_on_active_set(H, f, G, gl, gu, bl, bu, w_bound, w_row, self.tol)
        gap = float(np.max(np.abs(y_chk - np.asarray(y_d))))
        if not ok or gap > 1e-6 * (1.0 + float(np.max(np.abs(y_chk)))):
            return None
        st.w_bound, st.w_row = w_bound, w_row
        return y_chk
