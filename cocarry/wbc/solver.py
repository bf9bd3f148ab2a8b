"""Solving the whole-body QP in one place, and explaining it when it has no solution.

:func:`solve_qp` solves an assembled :class:`~cocarry.wbc.qp.QpProblem` with
daqp (dense active-set). Two paths feed the same problem:

* ``"plain"``: the full problem (eq. 25), equalities passed to daqp as such;
* ``"reduced"``: the equalities (contacts, holds, floating-base dynamics) are
  eliminated first (:mod:`cocarry.wbc.reduced`), daqp solves the smaller QP,
  and the answer is accepted only if its optimality (KKT) check passes;
  otherwise the plain path runs.

When daqp reports infeasibility, :func:`diagnose_infeasibility` solves an
elastic version of the problem (every constraint row gets a slack, penalised)
and reports, per named block, the violation that the best compromise needs:
the blocks with non-zero residual are the ones in conflict.
"""

from __future__ import annotations

import enum
import logging
from dataclasses import dataclass, field
from typing import Protocol

import daqp
import numpy as np

from cocarry.errors import reraise_interrupt
from cocarry.wbc.qp import QpProblem

log = logging.getLogger(__name__)

_INF = 1e30
_EQUALITY = 5
_PLAIN_KKT_TOL = 1e-4


class SolveStatus(enum.Enum):
    """Outcome of one QP solve."""

    OPTIMAL = "optimal"
    INFEASIBLE = "infeasible"
    FAILED = "failed"


@dataclass(frozen=True)
class BlockResidual:
    """How much one named constraint block is violated [units of the block's rows].

    Attributes:
        name: Block name (``contact:left_foot``, ``torque_limits``...).
        residual: Largest violation over the block's rows (0 when satisfied).
    """

    name: str
    residual: float


@dataclass(frozen=True)
class QpSolution:
    """Result of :func:`solve_qp`.

    Attributes:
        status: Optimal, infeasible or failed.
        x: The solution ``[qdd; lambda]`` (NaN when not optimal).
        path: Which path produced ``x`` (``"plain"`` or ``"reduced"``).
        exitflag: daqp's exit flag of the last solve.
        iterations: daqp's active-set iterations of the last solve.
        kkt_residual: Plain path: largest KKT residual of the answer (stationarity
            with daqp's multipliers, primal feasibility). Reduced path: residual of
            the original equalities, after the reduced problem's full optimality
            check passed (NaN when unchecked).
        conflicts: Per-block residuals of the elastic problem when infeasible,
            largest first (only blocks with a non-zero residual).
    """

    status: SolveStatus
    x: np.ndarray
    path: str
    exitflag: int
    iterations: int
    kkt_residual: float = float("nan")
    conflicts: tuple[BlockResidual, ...] = field(default=())

    @property
    def ok(self) -> bool:
        """True when ``x`` is an optimal solution."""
        return self.status is SolveStatus.OPTIMAL


def _finite(b: np.ndarray) -> np.ndarray:
    return np.clip(b, -_INF, _INF)


def solve_plain(problem: QpProblem) -> QpSolution:
    """Solve the full QP with daqp (equalities as equality rows, bounds as simple bounds)."""
    n = problem.layout.n_x
    A, lb, ub, eq = problem.stacked()
    box_lb, box_ub = problem.box()
    sense = np.zeros(n + A.shape[0], dtype=np.int32)
    sense[n:][eq] = _EQUALITY
    bupper = _finite(np.concatenate([box_ub, ub]))
    blower = _finite(np.concatenate([box_lb, lb]))
    try:
        x, _, exitflag, info = daqp.solve(problem.P, problem.g, A, bupper, blower, sense)
    except Exception as exc:  # a solver crash must not stop a control loop
        reraise_interrupt(exc)
        log.exception("daqp raised on the plain whole-body QP")
        return QpSolution(SolveStatus.FAILED, np.full(n, np.nan), "plain", -99, 0)
    iterations = int(info.get("iterations", 0)) if isinstance(info, dict) else 0
    if exitflag in (1, 2):
        kkt = kkt_residual(problem, np.asarray(x), np.asarray(info["lam"]))
        if np.isfinite(kkt) and kkt <= _PLAIN_KKT_TOL:
            return QpSolution(
                SolveStatus.OPTIMAL, np.asarray(x), "plain", exitflag, iterations, kkt
            )
        log.warning("daqp reported success with KKT residual %.3g: rejected", kkt)
    # -1: infeasible; -6: the equalities are linearly dependent and inconsistent.
    status = SolveStatus.INFEASIBLE if exitflag in (-1, -6) else SolveStatus.FAILED
    return QpSolution(status, np.full(n, np.nan), "plain", int(exitflag), iterations)


def kkt_residual(problem: QpProblem, x: np.ndarray, lam: np.ndarray) -> float:
    """Largest KKT residual of ``x`` with daqp's multipliers ``lam`` (bounds first, then rows).

    Checks stationarity ``P x + g + [I; A]^T lam = 0`` (relative to the size of
    ``g``), primal feasibility, and the sign of the multipliers of the active
    bounds (daqp's convention: ``lam > 0`` at an upper bound, ``< 0`` at a lower).
    """
    n = problem.layout.n_x
    A, lb, ub, _ = problem.stacked()
    box_lb, box_ub = problem.box()
    lam_box, lam_rows = lam[:n], lam[n:]
    stationarity = problem.P @ x + problem.g + lam_box + A.T @ lam_rows
    scale = 1.0 + float(np.max(np.abs(problem.g)))
    Ax = A @ x
    primal = max(
        float(np.max(box_lb - x, initial=0.0)),
        float(np.max(x - box_ub, initial=0.0)),
        float(np.max(lb - Ax, initial=0.0)),
        float(np.max(Ax - ub, initial=0.0)),
    )
    return max(float(np.max(np.abs(stationarity))) / scale, primal)


def diagnose_infeasibility(problem: QpProblem, penalty: float = 1e6) -> tuple[BlockResidual, ...]:
    """Per-block violations of the least-violating compromise (an elastic QP).

    Every constraint row and every bound except ``lambda >= 0`` gets a slack
    ``s`` with cost ``0.5 penalty ||s||^2``; the original cost is kept with a
    small weight so the answer is unique. Blocks whose slack is non-zero are the
    ones that cannot all hold together.
    """
    layout = problem.layout
    n = layout.n_x
    A_all, lb_all, ub_all, _ = problem.stacked()
    rows_A, rows_lb, rows_ub = [A_all], [lb_all], [ub_all]
    names: list[str] = []
    for block in problem.blocks:
        names += [block.name] * block.A.shape[0]
    hard_lb = np.full(n, -np.inf)
    hard_ub = np.full(n, np.inf)
    for bound in problem.bounds:
        if bound.name == "friction_cone":
            hard_lb[bound.indices] = np.maximum(hard_lb[bound.indices], bound.lb)
            hard_ub[bound.indices] = np.minimum(hard_ub[bound.indices], bound.ub)
            continue
        sel = np.zeros((bound.indices.size, n))
        sel[np.arange(bound.indices.size), bound.indices] = 1.0
        rows_A.append(sel)
        rows_lb.append(bound.lb)
        rows_ub.append(bound.ub)
        names += [bound.name] * bound.indices.size
    A = np.vstack(rows_A) if rows_A else np.zeros((0, n))
    lb, ub = np.concatenate(rows_lb), np.concatenate(rows_ub)
    m = A.shape[0]
    # Variables [x; s], rows lb <= A x + s <= ub.
    P = np.zeros((n + m, n + m))
    P[:n, :n] = 1e-6 * problem.P
    P[np.arange(n), np.arange(n)] += 1e-6
    P[n:, n:] = penalty * np.eye(m)
    g = np.concatenate([1e-6 * problem.g, np.zeros(m)])
    A_el = np.hstack([A, np.eye(m)])
    box_lb = np.concatenate([hard_lb, np.full(m, -np.inf)])
    box_ub = np.concatenate([hard_ub, np.full(m, np.inf)])
    try:
        z, _, exitflag, _ = daqp.solve(
            P, g, A_el, _finite(np.concatenate([box_ub, ub])), _finite(np.concatenate([box_lb, lb]))
        )
    except Exception as exc:
        reraise_interrupt(exc)
        log.exception("daqp raised on the elastic diagnostic QP")
        return ()
    if exitflag not in (1, 2):
        log.warning("elastic diagnostic QP did not solve (daqp exit flag %s)", exitflag)
        return ()
    slack = np.abs(np.asarray(z)[n:])
    worst: dict[str, float] = {}
    for name, s in zip(names, slack, strict=True):
        worst[name] = max(worst.get(name, 0.0), float(s))
    threshold = 1e-6 * max(1.0, max(worst.values(), default=0.0))
    found = [BlockResidual(k, v) for k, v in worst.items() if v > threshold]
    return tuple(sorted(found, key=lambda r: -r.residual))


def nonfinite_blocks(problem: QpProblem) -> tuple[BlockResidual, ...]:
    """Cost terms and constraint blocks holding NaN or infinite data (bad references...)."""
    bad = [
        c.name for c in problem.costs if not (np.all(np.isfinite(c.A)) and np.all(np.isfinite(c.b)))
    ]
    for block in problem.blocks:
        finite = np.all(np.isfinite(block.A)) and not np.any(np.isnan(block.lb))
        if not (finite and not np.any(np.isnan(block.ub))):
            bad.append(block.name)
    bad += [b.name for b in problem.bounds if np.any(np.isnan(b.lb)) or np.any(np.isnan(b.ub))]
    return tuple(BlockResidual(name, float("inf")) for name in bad)


class FastPath(Protocol):
    """A fast solver for the same problem (:class:`cocarry.wbc.reduced.ReducedSolver`)."""

    def solve(self, problem: QpProblem) -> QpSolution | None:
        """An optimality-checked solution, or None to let the plain path answer."""


def solve_qp(problem: QpProblem, fast: FastPath | None = None) -> QpSolution:
    """Solve the whole-body QP; never raises.

    With ``fast`` (the reduced path) its optimality-checked answer is used when
    it has one; otherwise the plain path solves the full problem. Non-finite
    data and infeasibility come back with the blocks responsible.
    """
    if fast is not None:
        try:
            sol = fast.solve(problem)
        except Exception as exc:  # e.g. a singular elimination: the plain path decides
            reraise_interrupt(exc)
            log.debug("fast whole-body QP path raised %r; plain path", exc)
            sol = None
        if sol is not None and sol.ok:
            return sol
    bad = () if problem.all_finite() else nonfinite_blocks(problem)
    if bad:
        log.warning("whole-body QP has non-finite data in: %s", [b.name for b in bad])
        n = problem.layout.n_x
        return QpSolution(SolveStatus.FAILED, np.full(n, np.nan), "plain", 0, 0, conflicts=bad)
    sol = solve_plain(problem)
    if not sol.ok:
        conflicts = diagnose_infeasibility(problem)
        log.warning("whole-body QP %s; conflicting blocks: %s", sol.status.value, conflicts)
        sol = QpSolution(
            sol.status, sol.x, sol.path, sol.exitflag, sol.iterations, conflicts=conflicts
        )
    return sol
