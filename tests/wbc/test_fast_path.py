"""The reduced (equality-eliminated) path gives the plain formulation's answer, KKT-checked."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from cocarry.robot import RobotModel
from cocarry.wbc import PointReference, PoseReference, WbcTargets, WholeBodyController
from cocarry.wbc.reduced import ReducedSolver
from cocarry.wbc.solver import kkt_residual, solve_plain
from cocarry.wbc.states import (
    StateProblem,
    double_support,
    grasp,
    hold_lift_place,
    hold_walk,
    single_support,
)

GRASPS = ("left_grasp", "right_grasp")


def _cases() -> list[StateProblem]:
    return [
        double_support(),
        single_support("left"),
        single_support("right"),
        grasp(GRASPS, "squeeze"),
        hold_lift_place(GRASPS),
        hold_walk(GRASPS, "double"),
        hold_walk(GRASPS, "right"),
    ]


@pytest.mark.parametrize("problem", _cases(), ids=lambda p: p.name)
def test_reduced_equals_plain(talos: RobotModel, problem: StateProblem) -> None:
    ctrl = WholeBodyController(talos)
    rng = np.random.default_rng(3)
    q = pin.integrate(talos.model, talos.q_reference, 0.02 * rng.standard_normal(talos.model.nv))
    lo, hi = talos.model.lowerPositionLimit[7:], talos.model.upperPositionLimit[7:]
    q[7:] = np.clip(q[7:], lo + 0.05 * (hi - lo), hi - 0.05 * (hi - lo))
    ctrl.reset(q, 0.05 * rng.standard_normal(talos.model.nv))
    ctrl.kin.update(ctrl.q_cmd, ctrl.v_cmd)
    p_com = ctrl.kin.com().p_world_com + np.array([0.01, -0.02, -0.01])
    T_grasp = ctrl.kin.frame("left_grasp").T_world_frame
    targets = WbcTargets(
        com=PointReference(p_com, np.array([0.05, 0.0, 0.0])),
        swing_foot=PoseReference(pin.SE3(np.eye(3), np.array([0.05, -0.08, 0.03]))),
        frames={"left_grasp": PoseReference(pin.SE3(T_grasp.rotation, T_grasp.translation + 0.02))},
        wrenches={"left_grasp": np.array([0.0, 0.0, -30.0, 0.0, 0.0, 0.0])},
    )
    qp = ctrl.build(problem, targets)
    plain = solve_plain(qp)
    solver = ReducedSolver()
    fast = solver.solve(qp)
    warm = solver.solve(qp)  # second solve: on the first one's active set
    assert plain.ok and fast is not None and fast.ok
    assert fast.kkt_residual < 1e-8
    assert warm is not None and warm.ok and np.allclose(warm.x, fast.x, atol=1e-9)
    assert sum(st.warm_hits for st in solver.structures.values()) == 1
    nv = talos.model.nv
    assert np.allclose(fast.x[:nv], plain.x[:nv], atol=1e-7)
    assert np.allclose(fast.x[nv:], plain.x[nv:], atol=1e-5)


def test_wrong_warm_active_set_is_rejected_by_the_optimality_check(talos: RobotModel) -> None:
    ctrl = WholeBodyController(talos)
    ctrl.kin.update(ctrl.q_cmd, ctrl.v_cmd)
    qp = ctrl.build(hold_lift_place(GRASPS), WbcTargets())
    solver = ReducedSolver()
    first = solver.solve(qp)
    assert first is not None and first.ok
    (st,) = solver.structures.values()
    assert st.w_bound is not None
    st.w_bound = np.where(np.arange(st.w_bound.size) >= 14, -1, 0)  # every lambda at zero
    again = solver.solve(qp)
    assert again is not None and np.allclose(again.x, first.x, atol=1e-9)
    assert st.warm_hits == 0 and st.cold_solves == 2  # the wrong guess was not accepted


def test_kkt_check_rejects_a_wrong_answer(talos: RobotModel) -> None:
    ctrl = WholeBodyController(talos)
    ctrl.kin.update(ctrl.q_cmd, ctrl.v_cmd)
    qp = ctrl.build(double_support(), WbcTargets())
    sol = solve_plain(qp)
    n_rows = qp.stacked()[0].shape[0]
    lam = np.zeros(qp.layout.n_x + n_rows)
    assert kkt_residual(qp, sol.x + 1e-3, lam) > 1e-3
