"""Fast path: the whole-body QP with its equalities eliminated, warm-started, KKT-checked.

This is the one place where the fast path meets the problem: it reads the
tasks' :class:`~cocarry.wbc.qp.CostTerm` s and the constraints' blocks of a
:class:`~cocarry.wbc.qp.QpProblem` as they are (no dense ``P`` over all of
``x``), and answers the same QP (eq. 25) as the plain formulation of
:mod:`cocarry.wbc.solver`.

The equality blocks (contacts 31-32, holds 44-46, zero floating-base torque of
38) are linear in ``x = [qdd; lambda]``. As many ``qdd`` entries as there are
equality rows (the floating base and, typically, the stance legs and some arm
joints; chosen once per problem structure by a column-pivoted QR) are solved
from them:

    x_B = E x_N + e,    y = x_N,

and the smaller QP in ``y`` keeps ``lambda >= 0`` and the other joints' bounds
as simple bounds; the torque rows and the bounds of the eliminated joints
become general rows. The reduced cost is summed straight from the cost terms:
a task row ``a`` (weight ``w``, target ``b``) becomes the row
``a_N + a_B E`` with target ``b - a_B e``, a diagonal term (posture,
``||lambda||^2``, regularisation) on an eliminated entry the row ``E_j``.
The generator weights enter the equalities only through the floating-base
rows of eq. 38, so their columns of ``E`` have rank 6 at most; the reduced
cost's lambda blocks are summed in that factored form (:func:`_prepare`).

One compiled call (:func:`_fast_tick`) eliminates, sums the reduced cost,
solves the reduced QP on the previous tick's active set (a Cholesky factor of
the free block, a Schur complement for the active rows) and checks that answer
in full: stationarity, primal feasibility of every bound and row (the rows
evaluated on ``x``), the sign of every active multiplier, and the original
equalities. Otherwise daqp solves the reduced QP cold (:func:`_reduced_qp`
builds it with every row), its active set is re-checked the same way and kept
for the next tick; if that fails too, the caller falls back to the plain
formulation. The warm check is NaN-safe: data that are not finite fail it and
go to the cold path, which checks them before daqp sees them.

The kernels take the terms and blocks as tuples padded to fixed lengths, so
numba compiles each kernel once for all the usual problem structures (the
fast tick's plan, :mod:`cocarry.wbc.plan`, calls :func:`_fast_tick` with views
of its buffer, of the same types). A problem built by the controller names its
structure (``QpProblem.structure``); others are keyed by their blocks' and
terms' names and shapes.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass, field
from typing import Any

import daqp
import numba
import numpy as np
import scipy.linalg

from cocarry.errors import reraise_interrupt
from cocarry.wbc.qp import INF as _INF
from cocarry.wbc.qp import QpProblem
from cocarry.wbc.solver import QpSolution, SolveStatus

log = logging.getLogger(__name__)

# ----------------------------------------------------------------- dense kernels


@numba.njit(cache=True, fastmath={"reassoc", "contract"})
def _lu_factor(A, piv):  # pragma: no cover
    """In-place LU with partial pivoting (rows swapped whole, LAPACK style).

    Written out because LAPACK's call overhead dominates at these sizes (24 x 24).
    Returns False when ``A`` is singular (a pivot below 1e-12 of its largest entry).
    """
    n = A.shape[0]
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
            return False
        piv[k] = p
        if p != k:
            for j in range(n):
                A[k, j], A[p, j] = A[p, j], A[k, j]
        inv = 1.0 / A[k, k]
        for i in range(k + 1, n):
            factor = A[i, k] * inv
            A[i, k] = factor
            if factor != 0.0:
                for j in range(k + 1, n):
                    A[i, j] -= factor * A[k, j]
    return True


@numba.njit(cache=True, fastmath={"reassoc", "contract"})
def _lu_solve(LU, piv, X):  # pragma: no cover
    """``X <- A^{-1} X`` in place from :func:`_lu_factor`'s output (``X``: n x r)."""
    n, r = X.shape
    for k in range(n):
        p = piv[k]
        if p != k:
            for j in range(r):
                X[k, j], X[p, j] = X[p, j], X[k, j]
    for k in range(n):
        for i in range(k + 1, n):
            factor = LU[i, k]
            if factor != 0.0:
                for j in range(r):
                    X[i, j] -= factor * X[k, j]
    for k in range(n - 1, -1, -1):
        inv = 1.0 / LU[k, k]
        for j in range(r):
            X[k, j] *= inv
        for i in range(k):
            factor = LU[i, k]
            if factor != 0.0:
                for j in range(r):
                    X[i, j] -= factor * X[k, j]


@numba.njit(cache=True, fastmath={"reassoc", "contract"})
def _cholesky(A):  # pragma: no cover
    """In-place lower Cholesky factor of a symmetric matrix; False when not positive definite."""
    n = A.shape[0]
    for j in range(n):
        acc = A[j, j]
        for p in range(j):
            acc -= A[j, p] * A[j, p]
        if not acc > 0.0:
            return False
        d = np.sqrt(acc)
        A[j, j] = d
        inv = 1.0 / d
        for i in range(j + 1, n):
            acc = A[i, j]
            for p in range(j):
                acc -= A[i, p] * A[j, p]
            A[i, j] = acc * inv
    return True


@numba.njit(cache=True, fastmath={"reassoc", "contract"})
def _forward(L, b):  # pragma: no cover
    """``b <- L^{-1} b`` in place (lower triangular ``L``)."""
    for i in range(b.size):
        acc = b[i]
        for p in range(i):
            acc -= L[i, p] * b[p]
        b[i] = acc / L[i, i]


@numba.njit(cache=True, fastmath={"reassoc", "contract"})
def _backward(L, b):  # pragma: no cover
    """``b <- L^{-T} b`` in place (lower triangular ``L``)."""
    for i in range(b.size - 1, -1, -1):
        acc = b[i]
        for p in range(i + 1, b.size):
            acc -= L[p, i] * b[p]
        b[i] = acc / L[i, i]


@numba.njit(cache=True, fastmath={"reassoc", "contract"})
def _add_square(H, f, row, w, c0):  # pragma: no cover
    """One row of ``0.5 w (row y + c0)^2``: ``H += w row row^T`` (lower), ``f += w c0 row``."""
    for i in range(row.size):
        s = w * row[i]
        f[i] += s * c0
        for j in range(i + 1):
            H[i, j] += s * row[j]


# ----------------------------------------------------------------- the reduced QP


@numba.njit(cache=True, fastmath={"reassoc", "contract"})
def _sum(a):  # pragma: no cover
    """Sum of all entries of a vector: finite exactly when every entry is (short of overflow)."""
    acc = 0.0
    for i in range(a.size):
        acc += a[i]
    return acc


@numba.njit(cache=True, fastmath={"reassoc", "contract"})
def _sum2(a):  # pragma: no cover
    """:func:`_sum` of a matrix."""
    acc = 0.0
    for i in range(a.shape[0]):
        for j in range(a.shape[1]):
            acc += a[i, j]
    return acc


@numba.njit(cache=True, fastmath={"reassoc", "contract"})
def _has_nan(a):  # pragma: no cover
    found = False
    for i in range(a.size):
        found |= a[i] != a[i]
    return found


@numba.njit(cache=True, fastmath={"reassoc", "contract"})
def _finite_data(cA, cb, cw, cdiag, As, lbs, ubs, eqs, b_lb, b_ub, full):  # pragma: no cover
    """True when no cost or row entry is NaN or infinite (bounds may be infinite, not NaN).

    Without ``full`` only the bounds are checked for NaN: a non-finite cost or
    row entry then shows in the answer, which the (NaN-safe) optimality check
    of :func:`_fast_tick` rejects.
    """
    bad = False
    for t in range(len(As)):
        if not eqs[t]:
            bad |= _has_nan(lbs[t]) or _has_nan(ubs[t])
    for t in range(len(b_lb)):
        bad |= _has_nan(b_lb[t]) or _has_nan(b_ub[t])
    if bad or not full:
        return not bad
    acc = 0.0
    for t in range(len(cA)):
        acc += _sum(cb[t]) + _sum(cw[t])
        if not cdiag[t]:  # a diagonal term's matrix is the identity and is not read
            acc += _sum2(cA[t])
    for t in range(len(As)):
        acc += _sum2(As[t])
        if eqs[t]:
            acc += _sum(lbs[t])
    return np.isfinite(acc)


@numba.njit(cache=True, fastmath={"reassoc", "contract"})
def _prepare(
    cA, cb, cw, cstart, cdiag, reg, nv, As, lbs, ubs, eqs, b_idx, b_lb, b_ub, pos_b, pos_n, B, full
):  # pragma: no cover
    """Eliminate the equalities and sum the reduced cost.

    Returns ``(ok, H, f, E, e, box_lb, box_ub)``: the reduced Hessian and
    gradient over ``y = x_N`` (cost ``0.5 y^T H y + f^T y`` up to a constant),
    ``x_B = E y + e``, and the intersection of the bound blocks on ``x``
    (clipped to ``+-INF``). ``ok`` is False when the data are not finite (see
    :func:`_finite_data` for ``full``) or the eliminated block is singular.

    ``y = [y_q; lambda]``: the eliminated entries are accelerations, so every
    generator weight stays in ``y``. Generator weights enter the equalities only
    through a few rows ``S`` (the floating-base rows of eq. 38), so their columns
    of ``E`` are ``W V`` with ``W = C_B^{-1}`` restricted to ``S`` (k x |S|) and
    ``V`` those rows of ``-C_lambda`` (|S| x n_lambda): the reduced cost's
    lambda blocks are summed through ``W`` and multiplied by ``V`` once.
    """
    n, k = pos_b.size, B.size
    m = n - k
    mq = nv - k
    nl = n - nv
    H = np.zeros((m, m))
    f = np.zeros(m)
    E = np.zeros((k, m))
    e = np.zeros(k)
    box_lb = np.full(n, -_INF)
    box_ub = np.full(n, _INF)
    if mq < 0 or not _finite_data(cA, cb, cw, cdiag, As, lbs, ubs, eqs, b_lb, b_ub, full):
        return False, H, f, E, e, box_lb, box_ub
    for t in range(len(b_idx)):
        idx, lo, hi = b_idx[t], b_lb[t], b_ub[t]
        for a in range(idx.size):
            box_lb[idx[a]] = max(box_lb[idx[a]], lo[a])
            box_ub[idx[a]] = min(box_ub[idx[a]], hi[a])
    # Equality rows C_B x_B + C_q y_q + C_l lambda = d.
    CB = np.zeros((k, k))
    Rq = np.zeros((k, mq + 1))
    L = np.zeros((k, nl))
    in_s = np.zeros(k, dtype=np.bool_)
    r = 0
    for t in range(len(As)):
        if not eqs[t]:
            continue
        A, lo = As[t], lbs[t]
        for a in range(A.shape[0]):
            if r == k:
                return False, H, f, E, e, box_lb, box_ub
            for c in range(A.shape[1]):
                val = A[a, c]
                if pos_b[c] >= 0:
                    CB[r, pos_b[c]] = val
                elif c < nv:
                    Rq[r, pos_n[c]] = -val
                elif val != 0.0:
                    L[r, c - nv] = -val
                    in_s[r] = True
            Rq[r, mq] = lo[a]
            r += 1
    piv = np.zeros(k, dtype=np.int64)
    if r != k or not _lu_factor(CB, piv):
        return False, H, f, E, e, box_lb, box_ub
    ns = 0
    for i in range(k):
        ns += in_s[i]
    # X = C_B^{-1} [-C_q | d | I_S] = [E_q | e | W].
    X = np.zeros((k, mq + 1 + ns))
    V = np.empty((ns, nl))
    q = 0
    for i in range(k):
        for c in range(mq + 1):
            X[i, c] = Rq[i, c]
        if in_s[i]:
            X[i, mq + 1 + q] = 1.0
            V[q] = L[i]
            q += 1
    _lu_solve(CB, piv, X)
    W = X[:, mq + 1 :]
    for j in range(k):
        for i in range(mq):
            E[j, i] = X[j, i]
        e[j] = X[j, mq]
        for s in range(ns):
            w_js = W[j, s]
            for i in range(nl):
                E[j, mq + i] += w_js * V[s, i]
    # Reduced cost. qq block (lower) in H; the lambda blocks through W:
    # P1t (|S| x mq) for H_lq = V^T P1t, M (|S| x |S|) for H_ll = V^T M V, fs for f_l = V^T fs.
    P1t = np.zeros((ns, mq))
    M = np.zeros((ns, ns))
    fs = np.zeros(ns)
    d = np.full(n, reg)
    gd = np.zeros(n)
    rq = np.empty(mq)
    u = np.empty(ns)
    full = np.empty(m)
    for t in range(len(cA)):
        s0, b, w = cstart[t], cb[t], cw[t]
        if cdiag[t]:
            for i in range(b.size):
                d[s0 + i] += w[i]
                gd[s0 + i] -= w[i] * b[i]
            continue
        A = cA[t]
        for a in range(A.shape[0]):
            wa = w[a]
            if wa == 0.0:
                continue
            rq[:] = 0.0
            u[:] = 0.0
            full[mq:] = 0.0
            on_lambda = False
            c0 = -b[a]
            for c in range(A.shape[1]):
                val = A[a, c]
                if val == 0.0:
                    continue
                col = s0 + c
                p = pos_n[col]
                if p >= mq:
                    full[p] += val
                    on_lambda = True
                elif p >= 0:
                    rq[p] += val
                else:
                    j = pos_b[col]
                    c0 += val * e[j]
                    for i in range(mq):
                        rq[i] += val * E[j, i]
                    for i in range(ns):
                        u[i] += val * W[j, i]
            if on_lambda:  # a task row on the generator weights: summed in full
                full[:mq] = rq
                for i in range(nl):
                    for s in range(ns):
                        full[mq + i] += u[s] * V[s, i]
                _add_square(H, f, full, wa, c0)
            else:
                _add_factored(H, f, P1t, M, fs, rq, u, wa, c0)
    for col in range(n):
        p = pos_n[col]
        if p >= 0:
            H[p, p] += d[col]
            f[p] += gd[col]
        else:
            # 0.5 d x_j^2 + gd x_j with x_j = E_qj y_q + W_j V lambda + e_j.
            j = pos_b[col]
            if d[col] != 0.0:  # (d == 0 means no term on x_j: gd is 0 too)
                _add_factored(H, f, P1t, M, fs, E[j, :mq], W[j], d[col], e[j] + gd[col] / d[col])
    # H_lq = V^T P1t, H_ll += V^T M V (lower), f_l += V^T fs (rows of V in turn).
    MV = np.zeros((ns, nl))
    for s in range(ns):
        for t in range(ns):
            m_st = M[s, t]
            for c in range(nl):
                MV[s, c] += m_st * V[t, c]
    for s in range(ns):
        for i in range(nl):
            v = V[s, i]
            f[mq + i] += v * fs[s]
            for p in range(mq):
                H[mq + i, p] += v * P1t[s, p]
            for c in range(i + 1):
                H[mq + i, mq + c] += v * MV[s, c]
    for i in range(m):
        for c in range(i):
            H[c, i] = H[i, c]
    return True, H, f, E, e, box_lb, box_ub


@numba.njit(cache=True, fastmath={"reassoc", "contract"})
def _add_factored(H, f, P1t, M, fs, rq, u, w, c0):  # pragma: no cover
    """``0.5 w (rq y_q + u V lambda + c0)^2``: qq block into H (lower), the rest into P1t, M, fs."""
    mq, ns = rq.size, u.size
    for i in range(mq):
        s = w * rq[i]
        f[i] += s * c0
        for c in range(i + 1):
            H[i, c] += s * rq[c]
    for i in range(ns):
        s = w * u[i]
        fs[i] += s * c0
        for c in range(ns):
            M[i, c] += s * u[c]
        for c in range(mq):
            P1t[i, c] += s * rq[c]


@numba.njit(cache=True, fastmath={"reassoc", "contract"})
def _reduce_row(A, a, pos_b, pos_n, E, e, out):  # pragma: no cover
    """``out = A[a]_N + A[a]_B E``; returns ``A[a]_B e`` (the row's constant in ``y``)."""
    out[:] = 0.0
    shift = 0.0
    for c in range(A.shape[1]):
        val = A[a, c]
        if val == 0.0:
            continue
        if pos_n[c] >= 0:
            out[pos_n[c]] += val
        else:
            j = pos_b[c]
            shift += val * e[j]
            for i in range(out.size):
                out[i] += val * E[j, i]
    return shift


@numba.njit(cache=True, fastmath={"reassoc", "contract"})
def _clip(v):  # pragma: no cover
    return min(max(v, -_INF), _INF)


@numba.njit(cache=True, fastmath={"reassoc", "contract"})
def _n_rows(As, eqs, B, box_lb, box_ub):  # pragma: no cover
    """Number of general rows of the reduced QP (inequality rows, bounded eliminated entries)."""
    n = 0
    for t in range(len(As)):
        if not eqs[t]:
            n += As[t].shape[0]
    for j in range(B.size):
        if box_lb[B[j]] > -_INF or box_ub[B[j]] < _INF:
            n += 1
    return n


@numba.njit(cache=True, fastmath={"reassoc", "contract"})
def _active_rows(
    As, lbs, ubs, eqs, B, pos_b, pos_n, E, e, box_lb, box_ub, w_row
):  # pragma: no cover
    """The active general rows in ``y``: ``(G_a, targets, signs)``, in row order."""
    m = pos_n.size - B.size
    na = 0
    for r in range(w_row.size):
        if w_row[r] != 0:
            na += 1
    Ga = np.zeros((na, m))
    ta = np.empty(na)
    sa = np.empty(na, dtype=np.int64)
    r = 0
    q = 0
    for t in range(len(As)):
        if eqs[t]:
            continue
        A = As[t]
        for a in range(A.shape[0]):
            if w_row[r] != 0:
                bound = ubs[t][a] if w_row[r] > 0 else lbs[t][a]
                shift = _reduce_row(A, a, pos_b, pos_n, E, e, Ga[q])
                ta[q] = _clip(bound) - shift
                sa[q] = w_row[r]
                q += 1
            r += 1
    for j in range(B.size):
        if box_lb[B[j]] > -_INF or box_ub[B[j]] < _INF:
            if w_row[r] != 0:
                Ga[q, :] = E[j]
                ta[q] = (box_ub[B[j]] if w_row[r] > 0 else box_lb[B[j]]) - e[j]
                sa[q] = w_row[r]
                q += 1
            r += 1
    return Ga, ta, sa


@numba.njit(cache=True, fastmath={"reassoc", "contract"})
def _solve_on_active_set(H, f, bl, bu, w_bound, Ga, ta, y, mu):  # pragma: no cover
    """The equality-constrained QP of an active set: bounds fixed, active rows as equalities.

    ``H_ff y_f + G_f^T mu = -(f_f + H_fF y_F)``, ``G_f y_f = t - G_F y_F``, by a
    Cholesky factor of ``H_ff`` and of the Schur complement ``G_f H_ff^{-1} G_f^T``.
    Fills ``y`` and ``mu``; returns False when either factor does not exist.
    """
    m = H.shape[0]
    nf = 0
    for i in range(m):
        if w_bound[i] == 0:
            nf += 1
        else:
            y[i] = bu[i] if w_bound[i] > 0 else bl[i]
    free = np.empty(nf, dtype=np.int64)
    fixed = np.empty(m - nf, dtype=np.int64)
    q = 0
    for i in range(m):
        if w_bound[i] == 0:
            free[q] = i
            q += 1
        else:
            fixed[i - q] = i
    L = np.empty((nf, nf))
    rhs = np.empty(nf)
    for a in range(nf):
        i = free[a]
        for c in range(a + 1):
            L[a, c] = H[i, free[c]]
        acc = f[i]
        for c in fixed:
            acc += H[i, c] * y[c]
        rhs[a] = -acc
    if not _cholesky(L):
        return False
    _forward(L, rhs)
    na = Ga.shape[0]
    if na > 0:
        # Z = L^{-1} G_f^T (row q of Zt is column q of Z); S = Z^T Z.
        Zt = np.empty((na, nf))
        S = np.empty((na, na))
        g_mu = np.empty(na)
        for q in range(na):
            acc = -ta[q]
            for c in fixed:
                acc += Ga[q, c] * y[c]
            for a in range(nf):
                Zt[q, a] = Ga[q, free[a]]
            _forward(L, Zt[q])
            # G_f y0 - t' with y0 = L^{-T} rhs, i.e. Z^T rhs.
            for a in range(nf):
                acc += Zt[q, a] * rhs[a]
            g_mu[q] = acc
        for q in range(na):
            for p in range(q + 1):
                acc = 0.0
                for a in range(nf):
                    acc += Zt[q, a] * Zt[p, a]
                S[q, p] = acc
        if not _cholesky(S):
            return False
        _forward(S, g_mu)
        _backward(S, g_mu)
        for q in range(na):
            mu[q] = g_mu[q]
            for a in range(nf):
                rhs[a] -= Zt[q, a] * g_mu[q]
    _backward(L, rhs)
    for a in range(nf):
        y[free[a]] = rhs[a]
    return True


@numba.njit(cache=True, fastmath={"reassoc", "contract"})
def _fast_tick(
    cA,
    cb,
    cw,
    cstart,
    cdiag,
    reg,
    nv,
    As,
    lbs,
    ubs,
    eqs,
    b_idx,
    b_lb,
    b_ub,
    pos_b,
    pos_n,
    B,
    N,
    w_bound,
    w_row,
    tol,
    x,
):  # pragma: no cover
    """Eliminate, solve on the given active set, check, map back: one compiled call.

    Writes ``x`` and returns ``(status, residual)``: status 0 (answer accepted;
    residual of the original equalities), 1 (not accepted: the active set does
    not give the optimum, or the data are not finite (every check is NaN-safe),
    or the elimination is singular; the cold path decides).
    """
    ok, H, f, E, e, box_lb, box_ub = _prepare(
        cA,
        cb,
        cw,
        cstart,
        cdiag,
        reg,
        nv,
        As,
        lbs,
        ubs,
        eqs,
        b_idx,
        b_lb,
        b_ub,
        pos_b,
        pos_n,
        B,
        False,
    )
    if not ok:
        return 1, 0.0
    m = N.size
    if w_bound.size != m or w_row.size != _n_rows(As, eqs, B, box_lb, box_ub):
        return 1, 0.0
    bl = np.empty(m)
    bu = np.empty(m)
    for a in range(m):
        bl[a] = box_lb[N[a]]
        bu[a] = box_ub[N[a]]
    Ga, ta, sa = _active_rows(As, lbs, ubs, eqs, B, pos_b, pos_n, E, e, box_lb, box_ub, w_row)
    y = np.empty(m)
    mu = np.zeros(ta.size)
    if not _solve_on_active_set(H, f, bl, bu, w_bound, Ga, ta, y, mu):
        return 1, 0.0
    # Stationarity H y + f + G_a^T mu + lam_bound = 0 (daqp's sign convention:
    # positive multipliers at upper bounds); lam_bound is zero on the free entries.
    scale = 1.0
    for i in range(m):
        scale = max(scale, 1.0 + abs(f[i]))
    grad = f.copy()
    for i in range(m):
        acc = 0.0
        for c in range(m):
            acc += H[i, c] * y[c]
        grad[i] += acc
    for q in range(mu.size):
        for i in range(m):
            grad[i] += Ga[q, i] * mu[q]
    for i in range(m):
        if w_bound[i] == 0:
            if not abs(grad[i]) <= tol * scale:
                return 1, 0.0
        elif not -w_bound[i] * grad[i] >= -tol * scale:
            return 1, 0.0
        if not bl[i] - tol * (1.0 + abs(bl[i])) <= y[i] <= bu[i] + tol * (1.0 + abs(bu[i])):
            return 1, 0.0
    for q in range(mu.size):
        if not sa[q] * mu[q] >= -tol * scale:
            return 1, 0.0
    # x, then every row of the original problem evaluated on it.
    for j in range(m):
        x[N[j]] = y[j]
    for j in range(B.size):
        acc = e[j]
        for i in range(m):
            acc += E[j, i] * y[i]
        x[B[j]] = acc
        lo, hi = box_lb[B[j]], box_ub[B[j]]
        if not lo - tol * (1.0 + abs(lo)) <= acc <= hi + tol * (1.0 + abs(hi)):
            return 1, 0.0
    res = 0.0
    for t in range(len(As)):
        A, lo, hi = As[t], lbs[t], ubs[t]
        for a in range(A.shape[0]):
            acc = 0.0
            for c in range(A.shape[1]):
                acc += A[a, c] * x[c]
            if eqs[t]:
                gap = abs(acc - lo[a])
                if not gap <= res:  # NaN-safe maximum
                    res = gap
            else:
                low, high = _clip(lo[a]), _clip(hi[a])
                if not low - tol * (1.0 + abs(low)) <= acc <= high + tol * (1.0 + abs(high)):
                    return 1, 0.0
    return 0, res


@numba.njit(cache=True, fastmath={"reassoc", "contract"})
def _reduced_qp(
    cA, cb, cw, cstart, cdiag, reg, nv, As, lbs, ubs, eqs, b_idx, b_lb, b_ub, pos_b, pos_n, B, N
):  # pragma: no cover
    """The reduced QP with every row, for a cold solve: ``(ok, H, f, G, gl, gu, bl, bu)``.

    Rows: the inequality blocks' rows in order, then the eliminated entries
    with a finite bound (the order of the active set's ``w_row``).
    """
    ok, H, f, E, e, box_lb, box_ub = _prepare(
        cA,
        cb,
        cw,
        cstart,
        cdiag,
        reg,
        nv,
        As,
        lbs,
        ubs,
        eqs,
        b_idx,
        b_lb,
        b_ub,
        pos_b,
        pos_n,
        B,
        True,
    )
    m = N.size
    n_rows = _n_rows(As, eqs, B, box_lb, box_ub)
    G = np.zeros((n_rows, m))
    gl = np.empty(n_rows)
    gu = np.empty(n_rows)
    bl = np.empty(m)
    bu = np.empty(m)
    if not ok:
        return False, H, f, G, gl, gu, bl, bu
    for a in range(m):
        bl[a] = box_lb[N[a]]
        bu[a] = box_ub[N[a]]
    r = 0
    for t in range(len(As)):
        if eqs[t]:
            continue
        A = As[t]
        for a in range(A.shape[0]):
            shift = _reduce_row(A, a, pos_b, pos_n, E, e, G[r])
            gl[r] = _clip(lbs[t][a]) - shift
            gu[r] = _clip(ubs[t][a]) - shift
            r += 1
    for j in range(B.size):
        if box_lb[B[j]] > -_INF or box_ub[B[j]] < _INF:
            G[r, :] = E[j]
            gl[r] = box_lb[B[j]] - e[j]
            gu[r] = box_ub[B[j]] - e[j]
            r += 1
    return True, H, f, G, gl, gu, bl, bu


# ----------------------------------------------------------------- the solver


@dataclass
class _Structure:
    """Per problem structure: eliminated columns, constant flags, the last active set."""

    B: np.ndarray
    N: np.ndarray
    pos_b: np.ndarray
    pos_n: np.ndarray
    eqs: np.ndarray
    cstart: np.ndarray
    cdiag: np.ndarray
    slots: tuple[int, int, int]
    w_bound: np.ndarray | None = None
    w_row: np.ndarray | None = None
    convert: bool = False
    warm_hits: int = 0
    cold_solves: int = 0


def _padded_flags(flags: list[bool], size: int) -> np.ndarray:
    return np.array(flags + [False] * (size - len(flags)), dtype=np.bool_)


def _structure_key(problem: QpProblem) -> tuple:
    return (
        problem.layout.n_x,
        tuple([(b.name, b.equality, b.A.shape[0]) for b in problem.blocks]),
        tuple([(c.name, c.columns_start, c.diagonal) for c in problem.costs]),
        len(problem.bounds),
    )


def _f64(a: np.ndarray) -> np.ndarray:
    return np.ascontiguousarray(a, dtype=np.float64)


_NO_MATRIX = np.zeros((0, 0))
_NO_VECTOR = np.zeros(0)
_NO_INDEX = np.zeros(0, dtype=np.int64)


def _slots(n: int, least: int) -> int:
    """Tuple length for ``n`` entries: a power of two, at least ``least``.

    numba compiles the kernels once per tuple length; padding the tuples (with
    empty entries, which contribute nothing) keeps that to one compilation for
    every usual problem.
    """
    size = least
    while size < n:
        size *= 2
    return size


def _pad(items: list, size: int, filler: Any) -> tuple:
    return tuple(items + [filler] * (size - len(items)))


def _pack(problem: QpProblem, st: _Structure, convert: bool) -> tuple[Any, ...]:
    """The kernels' arguments: the cost terms, the blocks and the bounds, as padded tuples."""
    costs, blocks, bounds = problem.costs, problem.blocks, problem.bounds
    nc, nb, nd = st.slots
    if convert:
        f = _f64
        return (
            _pad([f(c.A) for c in costs], nc, _NO_MATRIX),
            _pad([f(c.b) for c in costs], nc, _NO_VECTOR),
            _pad([f(c.weight) for c in costs], nc, _NO_VECTOR),
            st.cstart,
            st.cdiag,
            float(problem.regularisation),
            problem.layout.nv,
            _pad([f(b.A) for b in blocks], nb, _NO_MATRIX),
            _pad([f(b.lb) for b in blocks], nb, _NO_VECTOR),
            _pad([f(b.ub) for b in blocks], nb, _NO_VECTOR),
            st.eqs,
            _pad([np.ascontiguousarray(b.indices, np.int64) for b in bounds], nd, _NO_INDEX),
            _pad([f(b.lb) for b in bounds], nd, _NO_VECTOR),
            _pad([f(b.ub) for b in bounds], nd, _NO_VECTOR),
            st.pos_b,
            st.pos_n,
            st.B,
            st.N,
        )
    return (
        _pad([c.A for c in costs], nc, _NO_MATRIX),
        _pad([c.b for c in costs], nc, _NO_VECTOR),
        _pad([c.weight for c in costs], nc, _NO_VECTOR),
        st.cstart,
        st.cdiag,
        float(problem.regularisation),
        problem.layout.nv,
        _pad([b.A for b in blocks], nb, _NO_MATRIX),
        _pad([b.lb for b in blocks], nb, _NO_VECTOR),
        _pad([b.ub for b in blocks], nb, _NO_VECTOR),
        st.eqs,
        _pad([b.indices for b in bounds], nd, _NO_INDEX),
        _pad([b.lb for b in bounds], nd, _NO_VECTOR),
        _pad([b.ub for b in bounds], nd, _NO_VECTOR),
        st.pos_b,
        st.pos_n,
        st.B,
        st.N,
    )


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
        key = problem.structure
        if key is None:
            key = _structure_key(problem)
        st = self.structures.get(key)
        if st is None:
            nv, n = problem.layout.nv, problem.layout.n_x
            A, _, _, eq = problem.stacked()
            C_qdd = A[eq, :nv]
            if C_qdd.shape[0] == 0 or C_qdd.shape[0] >= nv:
                return None
            _, _, perm = scipy.linalg.qr(C_qdd, pivoting=True, mode="economic")
            B = np.sort(perm[: C_qdd.shape[0]]).astype(np.int64)
            mask = np.ones(n, dtype=bool)
            mask[B] = False
            N = np.flatnonzero(mask).astype(np.int64)
            pos_b = np.full(n, -1, dtype=np.int64)
            pos_n = np.full(n, -1, dtype=np.int64)
            pos_b[B] = np.arange(B.size)
            pos_n[N] = np.arange(N.size)
            slots = (
                _slots(len(problem.costs), 8),
                _slots(len(problem.blocks), 8),
                _slots(len(problem.bounds), 4),
            )
            st = self.structures[key] = _Structure(
                B,
                N,
                pos_b,
                pos_n,
                _padded_flags([b.equality for b in problem.blocks], slots[1]),
                np.array(
                    [c.columns_start for c in problem.costs]
                    + [0] * (slots[0] - len(problem.costs)),
                    dtype=np.int64,
                ),
                _padded_flags([c.diagonal for c in problem.costs], slots[0]),
                slots,
            )
        return st

    def solve(self, problem: QpProblem) -> QpSolution | None:
        """Solve ``problem``; None when the fast path does not apply or fails."""
        st = self._structure(problem)
        if st is None:
            return None
        x = np.empty(problem.layout.n_x)
        try:
            try:
                return self._solve(st, _pack(problem, st, st.convert), x)
            except numba.core.errors.TypingError:
                # The tasks and constraints make contiguous float64 arrays; when one is
                # not, numba cannot type the tuples: convert them from then on.
                if st.convert:
                    raise
                log.warning("fast path: cost or block data not contiguous float64; converted")
                st.convert = True
                return self._solve(st, _pack(problem, st, True), x)
        except Exception as exc:  # e.g. a numerical failure in a kernel: the plain path answers
            reraise_interrupt(exc)
            log.debug("fast path failed; plain path", exc_info=True)
            return None

    def _solve(self, st: _Structure, data: tuple[Any, ...], x: np.ndarray) -> QpSolution | None:
        if st.w_bound is not None and st.w_row is not None:
            args = (*data, st.w_bound, st.w_row, self.tol, x)
            status, res = _fast_tick(*args)
            if status == 0:
                st.warm_hits += 1
                return self._accept(x, res)
        st.w_bound = st.w_row = None
        return self._solve_cold(st, data, x)

    @staticmethod
    def _accept(x: np.ndarray, res: float) -> QpSolution | None:
        # The original equalities hold (the elimination is exact up to round-off).
        if not res <= 1e-6:
            return None
        return QpSolution(SolveStatus.OPTIMAL, x, "reduced", 1, 0, float(res))

    def _solve_cold(
        self, st: _Structure, data: tuple[Any, ...], x: np.ndarray
    ) -> QpSolution | None:
        """daqp on the reduced QP, its answer re-checked on its own active set."""
        ok, H, f, G, gl, gu, bl, bu = _reduced_qp(*data)
        if not ok:
            return None
        try:
            y_d, _, exitflag, info = daqp.solve(
                H, f, G, np.concatenate([bu, gu]), np.concatenate([bl, gl])
            )
        except Exception as exc:
            reraise_interrupt(exc)
            log.exception("daqp raised on the reduced whole-body QP")
            return None
        if exitflag not in (1, 2):
            return None
        y_d = np.asarray(y_d)
        w = np.sign(np.asarray(info["lam"])).astype(np.int64)
        w_bound, w_row = w[: H.shape[0]].copy(), w[H.shape[0] :].copy()
        st.cold_solves += 1
        args = (*data, w_bound, w_row, self.tol, x)
        status, res = _fast_tick(*args)
        if status != 0:
            # A constraint daqp holds with a zero multiplier (a joint reaching its
            # limit): add the bounds and rows its answer touches, and check again.
            at_upper = np.concatenate(
                [y_d >= bu - 1e-9 * (1 + np.abs(bu)), G @ y_d >= gu - 1e-9 * (1 + np.abs(gu))]
            )
            at_lower = np.concatenate(
                [y_d <= bl + 1e-9 * (1 + np.abs(bl)), G @ y_d <= gl + 1e-9 * (1 + np.abs(gl))]
            )
            w = np.where(w != 0, w, np.where(at_upper, 1, np.where(at_lower, -1, 0)))
            w_bound, w_row = w[: H.shape[0]].copy(), w[H.shape[0] :].copy()
            args = (*data, w_bound, w_row, self.tol, x)
            status, res = _fast_tick(*args)
            if status != 0:
                return None
        y = x[st.N]
        gap = float(np.max(np.abs(y - y_d)))
        if gap > 1e-6 * (1.0 + float(np.max(np.abs(y)))):
            return None
        st.w_bound, st.w_row = w_bound, w_row
        return self._accept(x, res)
