"""Whole-body QP controller (paper Sec. V): tasks, contacts, holds, per-state problems.

Knows Pinocchio and the QP solver, not the simulator. Entry point:
:class:`WholeBodyController` with the per-state problem factories of
:mod:`cocarry.wbc.states` and :meth:`WholeBodyController.step`.
"""

from cocarry.wbc.contacts import FrictionParams, SurfaceContact
from cocarry.wbc.controller import (
    MeasuredState,
    WbcParams,
    WbcResult,
    WbcTargets,
    WholeBodyController,
)
from cocarry.wbc.solver import BlockResidual, QpSolution, SolveStatus, solve_qp
from cocarry.wbc.states import (
    StateProblem,
    double_support,
    grasp,
    hold_lift_place,
    hold_walk,
    single_support,
)
from cocarry.wbc.tasks import PointReference, PoseReference, TaskGains

__all__ = [
    "BlockResidual",
    "FrictionParams",
    "MeasuredState",
    "PointReference",
    "PoseReference",
    "QpSolution",
    "SolveStatus",
    "StateProblem",
    "SurfaceContact",
    "TaskGains",
    "WbcParams",
    "WbcResult",
    "WbcTargets",
    "WholeBodyController",
    "double_support",
    "grasp",
    "hold_lift_place",
    "hold_walk",
    "single_support",
    "solve_qp",
]
