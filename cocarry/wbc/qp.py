"""QP data types: layout of ``x = [qdd; lambda]`` (eq. 23), cost terms, constraint blocks.

Every task contributes a :class:`CostTerm` (a weighted least-squares term
``0.5 sum_i w_i (A x - b)_i^2``, the form (2a) of the paper's tasks) and every
constraint a :class:`ConstraintBlock` (``lb <= A x <= ub``, with ``lb == ub``
for equalities) or a :class:`BoundBlock` (bounds on some entries of ``x``).
Each block has a name: it is what the infeasibility diagnostic reports.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from cocarry.wbc.contacts import SurfaceContact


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


@dataclass(frozen=True)
class CostTerm:
    """One task's least-squares contribution ``0.5 sum_i w_i ((A x)_i - b_i)^2``.

    Attributes:
        name: Task name (``com``, ``posture``, ``frame:left_grasp``...).
        A: Rows over the first ``A.shape[1]`` entries of ``x`` (tasks on ``qdd``
            only give nv columns, which the assembly pads with zeros).
        b: Right-hand side, one per row.
        weight: Non-negative weight per row.
        columns_start: Index in ``x`` of ``A``'s first column.
    """

    name: str
    A: np.ndarray
    b: np.ndarray
    weight: np.ndarray
    columns_start: int = 0


@dataclass(frozen=True)
class ConstraintBlock:
    """A named block of linear constraints ``lb <= A x <= ub`` (``lb == ub``: equality).

    Attributes:
        name: Block name, reported by the infeasibility diagnostic.
        A: Constraint matrix (k x n_x).
        lb: Lower bounds (k,).
        ub: Upper bounds (k,).
        equality: True when ``lb == ub`` row by row.
    """

    name: str
    A: np.ndarray
    lb: np.ndarray
    ub: np.ndarray
    equality: bool = False


@dataclass(frozen=True)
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
    """A fully assembled QP: ``min 0.5 x^T P x + g^T x`` subject to named blocks.

    Attributes:
        layout: The layout of ``x``.
        P: Hessian (n_x x n_x), symmetric positive definite.
        g: Linear cost term (n_x,).
        costs: The cost terms ``P`` and ``g`` were summed from (for inspection).
        blocks: Constraint blocks (equalities and inequalities).
        bounds: Bound blocks.
    """

    layout: QpLayout
    P: np.ndarray
    g: np.ndarray
    costs: list[CostTerm]
    blocks: list[ConstraintBlock]
    bounds: list[BoundBlock]

    def box(self) -> tuple[np.ndarray, np.ndarray]:
        """Intersection of all bound blocks on ``x`` (``-inf``/``inf`` where unbounded)."""
        lb = np.full(self.layout.n_x, -np.inf)
        ub = np.full(self.layout.n_x, np.inf)
        for block in self.bounds:
            lb[block.indices] = np.maximum(lb[block.indices], block.lb)
            ub[block.indices] = np.minimum(ub[block.indices], block.ub)
        return lb, ub

    def stacked(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """All constraint blocks stacked: ``(A, lb, ub, is_equality)``."""
        n = self.layout.n_x
        if not self.blocks:
            return np.zeros((0, n)), np.zeros(0), np.zeros(0), np.zeros(0, dtype=bool)
        A = np.vstack([b.A for b in self.blocks])
        lb = np.concatenate([b.lb for b in self.blocks])
        ub = np.concatenate([b.ub for b in self.blocks])
        eq = np.concatenate([np.full(b.A.shape[0], b.equality) for b in self.blocks])
        return A, lb, ub, eq


def assemble_costs(
    layout: QpLayout, costs: list[CostTerm], regularisation: float
) -> tuple[np.ndarray, np.ndarray]:
    """Sum cost terms into ``(P, g)``; ``regularisation`` [-] is added on the diagonal."""
    n = layout.n_x
    P = np.zeros((n, n))
    g = np.zeros(n)
    for term in costs:
        cols = slice(term.columns_start, term.columns_start + term.A.shape[1])
        WA = term.A * term.weight[:, None]
        P[cols, cols] += term.A.T @ WA
        g[cols] -= WA.T @ term.b
    P[np.diag_indices(n)] += regularisation
    return P, g
