"""Fast path: the whole-body QP with its equalities eliminated, checked by KKT.

The equality blocks (contacts 31-32, holds 44-46, zero floating-base torque of
38) involve ``qdd`` and, for the dynamics, ``lambda``. We pick as many ``qdd``
entries as there are equality rows (the floating base and, typically, the
stance legs and arm joints, chosen by a column-pivoted QR once per problem
structure), solve them from the equalities with one LU,

    x_B = E x_N + e,    x = T y + t,    y = x_N,

and hand daqp the smaller problem in ``y``: ``lambda >= 0`` and the bounds of
the remaining joints stay simple bounds, the torque rows and the bounds of the
eliminated joints become general rows. The answer is mapped back to ``x`` and
accepted only after a full KKT check on the original problem (the equality
multipliers are recovered from the eliminated columns); otherwise the caller
solves the plain problem.
"""

from __future__ import annotations

import logging

import daqp
import numpy as np
import scipy.linalg

from cocarry.wbc.qp import QpProblem
from cocarry.wbc.solver import QpSolution, SolveStatus

log = logging.getLogger(__name__)

_INF = 1e30
_pivot_cache: dict[tuple, np.ndarray] = {}


def _structure_key(problem: QpProblem) -> tuple:
    return (
        problem.layout.n_x,
        *tuple((b.name, b.A.shape[0]) for b in problem.blocks if b.equality),
    )


def _pivots(problem: QpProblem, C_qdd: np.ndarray) -> np.ndarray:
    """Columns of ``qdd`` to eliminate (cached per problem structure)."""
    key = _structure_key(problem)
    piv = _pivot_cache.get(key)
    if piv is None:
        _, _, perm = scipy.linalg.qr(C_qdd, pivoting=True, mode="economic")
        piv = np.sort(perm[: C_qdd.shape[0]])
        _pivot_cache[key] = piv
    return piv


def solve_reduced(problem: QpProblem) -> QpSolution | None:
    """Solve ``problem`` on the equality-eliminated variables; None when not applicable."""
    layout = problem.layout
    n, nv = layout.n_x, layout.nv
    A, lb, ub, eq = problem.stacked()
    C, d = A[eq], lb[eq]
    k = C.shape[0]
    if k == 0 or k >= nv:
        return None
    B = _pivots(problem, C[:, :nv])
    lu, piv = scipy.linalg.lu_factor(C[:, B], check_finite=False)
    diag = np.abs(np.diag(lu))
    if diag.min() < 1e-9 * diag.max():
        _pivot_cache.pop(_structure_key(problem), None)
        return None
    mask = np.ones(n, dtype=bool)
    mask[B] = False
    N = np.flatnonzero(mask)
    E = -scipy.linalg.lu_solve((lu, piv), C[:, N], check_finite=False)
    e = scipy.linalg.lu_solve((lu, piv), d, check_finite=False)
    m = N.size
    T = np.zeros((n, m))
    T[B] = E
    T[N, np.arange(m)] = 1.0
    t = np.zeros(n)
    t[B] = e
    P_r = T.T @ problem.P @ T
    g_r = T.T @ (problem.P @ t + problem.g)
    # General rows: the inequality blocks, then the bounds of the eliminated entries.
    box_lb, box_ub = problem.box()
    A_in, lb_in, ub_in = A[~eq], lb[~eq], ub[~eq]
    bounded_B = np.isfinite(box_lb[B]) | np.isfinite(box_ub[B])
    G = np.vstack([A_in @ T, E[bounded_B]])
    shift = np.concatenate([A_in @ t, e[bounded_B]])
    g_lb = np.concatenate([lb_in, box_lb[B][bounded_B]]) - shift
    g_ub = np.concatenate([ub_in, box_ub[B][bounded_B]]) - shift
    bupper = np.clip(np.concatenate([box_ub[N], g_ub]), -_INF, _INF)
    blower = np.clip(np.concatenate([box_lb[N], g_lb]), -_INF, _INF)
    try:
        y, _, exitflag, info = daqp.solve(P_r, g_r, G, bupper, blower)
    except Exception:
        log.exception("daqp raised on the reduced whole-body QP")
        return None
    if exitflag not in (1, 2):
        return None
    y = np.asarray(y)
    x = T @ y + t
    # Multipliers of the original problem: bounds and inequality rows map back directly.
    lam = np.asarray(info["lam"])
    lam_box = np.zeros(n)
    lam_box[N] = lam[:m]
    n_in = A_in.shape[0]
    mu_in = lam[m : m + n_in]
    lam_box[B[bounded_B]] = lam[m + n_in :]
    residual = problem.P @ x + problem.g + lam_box + A_in.T @ mu_in
    nu = scipy.linalg.lu_solve((lu, piv), -residual[B], trans=1, check_finite=False)
    lam_rows = np.zeros(A.shape[0])
    lam_rows[eq] = nu
    lam_rows[~eq] = mu_in
    from cocarry.wbc.solver import kkt_residual

    kkt = kkt_residual(problem, x, np.concatenate([lam_box, lam_rows]))
    iterations = int(info.get("iterations", 0)) if isinstance(info, dict) else 0
    return QpSolution(SolveStatus.OPTIMAL, x, "reduced", int(exitflag), iterations, kkt)
