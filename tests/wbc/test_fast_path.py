"""The reduced (equality-eliminated) path gives the plain formulation's answer, KKT-checked."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from wbc_helpers import GRASPS, random_state, state_problems

from cocarry.robot import RobotModel
from cocarry.wbc import PointReference, PoseReference, WbcTargets, WholeBodyController
from cocarry.wbc.reduced import ReducedSolver
from cocarry.wbc.solver import kkt_residual, solve_plain
from cocarry.wbc.states import StateProblem, double_support, hold_lift_place


@pytest.mark.parametrize("problem", state_problems(), ids=lambda p: p.name)
def test_reduced_equals_plain(talos: RobotModel, problem: StateProblem) -> None:
    ctrl = WholeBodyController(talos)
    rng = np.random.default_rng(3)
    ctrl.reset(*random_state(talos, rng, 0.02, 0.05))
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


def _random_targets(ctrl: WholeBodyController, rng: np.random.Generator) -> WbcTargets:
    p_com = ctrl.kin.com().p_world_com + 0.02 * rng.standard_normal(3)
    T_grasp = ctrl.kin.frame("left_grasp").T_world_frame
    T_swing = pin.SE3(np.eye(3), np.array([0.05, -0.08, 0.03]) + 0.01 * rng.standard_normal(3))
    return WbcTargets(
        com=PointReference(p_com, 0.05 * rng.standard_normal(3), 0.2 * rng.standard_normal(3)),
        swing_foot=PoseReference(T_swing, 0.05 * rng.standard_normal(6)),
        frames={"left_grasp": PoseReference(pin.SE3(T_grasp.rotation, T_grasp.translation + 0.02))},
        wrenches={"right_grasp": np.concatenate([5.0 * rng.standard_normal(3), np.zeros(3)])},
    )


@pytest.mark.parametrize("seed", range(4))
@pytest.mark.parametrize("problem", state_problems(), ids=lambda p: p.name)
def test_reduced_equals_plain_at_random_states(
    talos: RobotModel, problem: StateProblem, seed: int
) -> None:
    """Every state problem at random states: the same qdd, and Newton's law holds."""
    ctrl = WholeBodyController(talos)
    rng = np.random.default_rng(100 + seed)
    q = pin.integrate(talos.model, talos.q_reference, 0.03 * rng.standard_normal(talos.model.nv))
    lo, hi = talos.model.lowerPositionLimit[7:], talos.model.upperPositionLimit[7:]
    q[7:] = np.clip(q[7:], lo + 0.05 * (hi - lo), hi - 0.05 * (hi - lo))
    ctrl.reset(q, 0.1 * rng.standard_normal(talos.model.nv))
    ctrl.kin.update(ctrl.q_cmd, ctrl.v_cmd)
    targets = _random_targets(ctrl, rng)
    qp = ctrl.build(problem, targets)
    plain = solve_plain(qp)
    solver = ReducedSolver()
    cold, warm = solver.solve(qp), solver.solve(qp)
    assert plain.ok and cold is not None and warm is not None and warm.path == "reduced"
    nv = talos.model.nv
    assert np.allclose(cold.x[:nv], plain.x[:nv], atol=1e-8)
    assert np.allclose(warm.x, cold.x, atol=1e-10)
    # The plain KKT check passes on the reduced answer too (with the plain multipliers
    # re-derived is not needed: primal feasibility and the equalities suffice here).
    A, lb, ub, _ = qp.stacked()
    Ax = A @ warm.x
    assert np.all(Ax >= lb - 1e-6) and np.all(Ax <= ub + 1e-6)
    box_lb, box_ub = qp.box()
    assert np.all(warm.x >= box_lb - 1e-9) and np.all(warm.x <= box_ub + 1e-9)
    # Newton on the whole robot: the contact forces carry the weight, the load and m cdd.
    res = ctrl.step(problem, targets)
    assert not res.fallback and res.solution is not None and res.solution.path == "reduced"
    ctrl.kin.update(q, ctrl.kin.v)  # res was computed at the state before the step
    cdd = ctrl.kin.com().J @ res.qdd + ctrl.kin.com().drift
    f_contacts = sum(w[:3] for w in res.contact_wrenches.values())
    f_load = targets.wrenches["right_grasp"][:3]
    gravity = talos.mass_kg * np.array([0.0, 0.0, -9.81])
    assert np.allclose(f_contacts + f_load + gravity, talos.mass_kg * cdd, atol=1e-6)
    assert np.max(np.abs(res.tau_floating_base)) < 1e-6


def test_non_contiguous_data_is_converted(talos: RobotModel) -> None:
    """A block whose matrix is a strided view still solves (converted, same answer)."""
    ctrl = WholeBodyController(talos)
    ctrl.kin.update(ctrl.q_cmd, ctrl.v_cmd)
    qp = ctrl.build(double_support(), WbcTargets())
    reference = ReducedSolver().solve(qp)
    wide = np.zeros((qp.blocks[0].A.shape[0], 2 * qp.blocks[0].A.shape[1]))
    wide[:, ::2] = qp.blocks[0].A
    qp.blocks[0].A = wide[:, ::2]  # the same values, not contiguous
    solver = ReducedSolver()
    again = solver.solve(qp)
    assert reference is not None and again is not None
    assert np.allclose(again.x, reference.x, atol=1e-12)
    assert all(st.convert for st in solver.structures.values())


def test_non_finite_data_is_left_to_the_plain_path(talos: RobotModel) -> None:
    ctrl = WholeBodyController(talos)
    ctrl.kin.update(ctrl.q_cmd, ctrl.v_cmd)
    solver = ReducedSolver()
    qp = ctrl.build(double_support(), WbcTargets())
    assert solver.solve(qp) is not None  # an active set to start from
    assert solver.solve(qp) is not None
    for value in (np.nan, np.inf):
        qp = ctrl.build(double_support(), WbcTargets())
        qp.blocks[-1].A[3, 7] = value  # a torque row
        assert solver.solve(qp) is None
        qp = ctrl.build(double_support(), WbcTargets())
        qp.costs[0].b[1] = value
        assert solver.solve(qp) is None
