"""QP data types: layout of ``x = [qdd; lambda]`` (eq. 23), cost terms, constraint blocks.

Every task contributes a :class:`CostTerm` (a weighted least-squares term
``0.5 sum_i w_i (A x - b)_i^2``, the form (2a) of the paper's tasks) and every
constraint a :class:`ConstraintBlock` (``lb <= A x <= ub``, with ``lb == ub``
for equalities) or a :class:`BoundBlock` (bounds on some entries of ``x``).
Each block has a name: it is what the infeasibility diagnostic reports.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass, field

import numpy as np

from cocarry.wbc.contacts import SurfaceContact

INF = 1e30
"""Bounds beyond this are "no bound" (the solvers' convention for infinity)."""


@dataclass(frozen=True)
class QpLayout:
    """Where each part of ``x = [qdd; lambda]`` (eq. 23) sits.

    Attributes:
        nv: Number of generalised accelerations (floating base included).
        contacts: Active contacts, in the order of their generator weights.
        lambda_slices: Contact name -> slice of ``x`` holding its generator weights.
        n_x: Size of ``x``.
    """

    nv: int
    contacts: tuple[SurfaceContact, ...]
    lambda_slices: dict[str, slice] = field(init=False)
    n_x: int = field(init=False)

    def __post_init__(self) -> None:
        slices: dict[str, slice] = {}
        start = self.nv
        for contact in self.contacts:
            slices[contact.name] = slice(start, start + contact.n_lambda)
            start += contact.n_lambda
        object.__setattr__(self, "lambda_slices", slices)
        object.__setattr__(self, "n_x", start)

    @property
    def n_lambda(self) -> int:
        """Number of friction-cone generator weights."""
        return self.n_x - self.nv

    @functools.cached_property
    def contact_stack(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """The contacts' constant matrices stacked for the compiled kernels (once per layout).

        ``(local G (k x 6 x w), local K_fc (k x 12 x w), widths (k,), first lambda (k,))``:
        per contact the wrench at its frame origin and the corner forces per unit
        generator weight in the contact frame (eq. 24), zero-padded to the widest
        contact ``w``; ``k`` is the number of contacts padded to 4 (or a power of
        two), the padding contacts of width 0 (one compilation of the kernels).
        """
        k = 4
        while k < len(self.contacts):
            k *= 2
        w = max([c.n_lambda for c in self.contacts], default=0)
        G = np.zeros((k, 6, w))
        K = np.zeros((k, 12, w))
        widths = np.zeros(k, dtype=np.int64)
        starts = np.full(k, self.n_x, dtype=np.int64)
        for i, contact in enumerate(self.contacts):
            n = contact.n_lambda
            G[i, :, :n] = contact.local_wrenches
            K[i, :, :n] = contact.local_point_forces
            widths[i], starts[i] = n, self.lambda_slices[contact.name].start
        return G, K, widths, starts


@dataclass(slots=True)
class CostTerm:
    """One task's least-squares contribution ``0.5 sum_i w_i ((A x)_i - b_i)^2``.

    Built every tick and read-only by convention (slotted, not frozen: a frozen
    dataclass costs about a microsecond per construction; likewise for the blocks).

    Attributes:
        name: Task name (``com``, ``posture``, ``frame:left_grasp``...).
        A: Rows over the first ``A.shape[1]`` entries of ``x`` (tasks on ``qdd``
            only give nv columns, which the assembly pads with zeros).
        b: Right-hand side, one per row.
        weight: Non-negative weight per row.
        columns_start: Index in ``x`` of ``A``'s first column.
        diagonal: True when ``A`` is the identity (posture, ``||lambda||^2``): the
            assembly then adds ``weight`` to the Hessian's diagonal directly.
    """

    name: str
    A: np.ndarray
    b: np.ndarray
    weight: np.ndarray
    columns_start: int = 0
    diagonal: bool = False


@dataclass(slots=True)
class ConstraintBlock:
    """A named block of linear constraints ``lb <= A x <= ub`` (``lb == ub``: equality).

    Attributes:
        name: Block name, reported by the infeasibility diagnostic.
        A: Constraint matrix over the first ``A.shape[1]`` entries of ``x`` (rows
            on ``qdd`` only give nv columns; the stacking pads with zeros).
        lb: Lower bounds (k,).
        ub: Upper bounds (k,).
        equality: True when ``lb == ub`` row by row.
    """

    name: str
    A: np.ndarray
    lb: np.ndarray
    ub: np.ndarray
    equality: bool = False


@dataclass(slots=True)
class BoundBlock:
    """A named block of bounds ``lb <= x[indices] <= ub``.

    Attributes:
        name: Block name, reported by the infeasibility diagnostic.
        indices: Entries of ``x`` that are bounded.
        lb: Lower bounds (len(indices),).
        ub: Upper bounds (len(indices),).
    """

    name: str
    indices: np.ndarray
    lb: np.ndarray
    ub: np.ndarray


@dataclass
class QpProblem:
    """The whole-body QP (eq. 25): ``min 0.5 x^T P x + g^T x`` subject to named blocks.

    The cost is kept as its terms; ``P`` and ``g`` are summed from them on first
    use (the plain path and the diagnostics need them, the reduced path reads
    the terms directly).

    Attributes:
        layout: The layout of ``x``.
        costs: The tasks' cost terms.
        blocks: Constraint blocks (equalities and inequalities).
        bounds: Bound blocks.
        regularisation: Added to the Hessian's diagonal [-].
        structure: Optional key naming the problem's structure (the same key means
            the same cost terms, blocks and bounds in the same order, with the same
            shapes); the reduced path then need not derive it from the data.
    """

    layout: QpLayout
    costs: list[CostTerm]
    blocks: list[ConstraintBlock]
    bounds: list[BoundBlock]
    regularisation: float = 0.0
    structure: tuple | None = None

    @functools.cached_property
    def _cost(self) -> tuple[np.ndarray, np.ndarray]:
        return assemble_costs(self.layout, self.costs, self.regularisation)

    @property
    def P(self) -> np.ndarray:
        """Hessian (n_x x n_x), symmetric positive definite."""
        return self._cost[0]

    @property
    def g(self) -> np.ndarray:
        """Linear cost term (n_x,)."""
        return self._cost[1]

    @functools.cached_property
    def _box(self) -> tuple[np.ndarray, np.ndarray]:
        lb = np.full(self.layout.n_x, -INF)
        ub = np.full(self.layout.n_x, INF)
        for block in self.bounds:
            lb[block.indices] = np.maximum(lb[block.indices], block.lb)
            ub[block.indices] = np.minimum(ub[block.indices], block.ub)
        np.clip(lb, -INF, INF, out=lb)
        np.clip(ub, -INF, INF, out=ub)
        return lb, ub

    def box(self) -> tuple[np.ndarray, np.ndarray]:
        """Intersection of all bound blocks on ``x`` (``-INF``/``INF`` where unbounded)."""
        return self._box

    def stacked(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """All blocks stacked: ``(A, lb, ub, is_equality)``, bounds clipped to ``INF``."""
        return self._stacked

    def all_finite(self) -> bool:
        """True when the cost and constraint data hold no NaN (and no infinite matrix entry)."""
        A, lb, ub, _ = self._stacked
        box_lb, box_ub = self._box
        # One reduction per array: a NaN or an infinite entry makes the sum non-finite.
        total = self.P.sum() + self.g.sum() + A.sum() + lb.sum() + ub.sum()
        return bool(np.isfinite(total + box_lb.sum() + box_ub.sum()))

    @functools.cached_property
    def _stacked(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        n = self.layout.n_x
        m = sum(b.A.shape[0] for b in self.blocks)
        A = np.zeros((m, n))
        lb, ub = np.empty(m), np.empty(m)
        eq = np.zeros(m, dtype=bool)
        r = 0
        for b in self.blocks:
            k, w = b.A.shape
            A[r : r + k, :w] = b.A
            lb[r : r + k] = b.lb
            ub[r : r + k] = b.ub
            eq[r : r + k] = b.equality
            r += k
        np.clip(lb, -INF, INF, out=lb)
        np.clip(ub, -INF, INF, out=ub)
        return A, lb, ub, eq


def assemble_costs(
    layout: QpLayout, costs: list[CostTerm], regularisation: float
) -> tuple[np.ndarray, np.ndarray]:
    """Sum cost terms into ``(P, g)``; ``regularisation`` [-] is added on the diagonal."""
    n = layout.n_x
    P = np.zeros((n, n))
    g = np.zeros(n)
    diag = np.full(n, regularisation)
    for term in costs:
        if term.diagonal:
            idx = slice(term.columns_start, term.columns_start + term.b.size)
            diag[idx] += term.weight
            g[idx] -= term.weight * term.b
            continue
        cols = slice(term.columns_start, term.columns_start + term.A.shape[1])
        WA = term.A * term.weight[:, None]
        P[cols, cols] += term.A.T @ WA
        g[cols] -= WA.T @ term.b
    P.flat[:: n + 1] += diag
    return P, g
