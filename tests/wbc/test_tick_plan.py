"""The fast tick's plan fills the same numbers as build() and gives the plain answers."""

from __future__ import annotations

import dataclasses

import numpy as np
import pinocchio as pin
import pytest
from wbc_helpers import GRASPS, random_state, state_problems

from cocarry.robot import RobotModel
from cocarry.wbc import PointReference, PoseReference, WbcTargets, WholeBodyController
from cocarry.wbc.plan import TickPlan
from cocarry.wbc.solver import solve_plain
from cocarry.wbc.states import StateProblem, double_support, grasp, hold_lift_place

BODY = ("left_forearm", "chest", "right_forearm")


def _cases() -> list[StateProblem]:
    return [
        *state_problems(),
        grasp(GRASPS, "pregrasp", axes="position"),
        dataclasses.replace(hold_lift_place(BODY), hold_axes="position"),
    ]


def _random_state(ctrl: WholeBodyController, talos: RobotModel, rng: np.random.Generator) -> None:
    ctrl.reset(*random_state(talos, rng, 0.03, 0.1))


def _targets(ctrl: WholeBodyController, rng: np.random.Generator, load: bool) -> WbcTargets:
    ctrl.kin.update(ctrl.q_cmd, ctrl.v_cmd)
    p_com = ctrl.kin.com().p_world_com + 0.02 * rng.standard_normal(3)
    T_grasp = ctrl.kin.frame("left_grasp").T_world_frame
    T_swing = pin.SE3(np.eye(3), np.array([0.05, -0.08, 0.03]) + 0.01 * rng.standard_normal(3))
    T_object = pin.SE3(T_grasp.rotation, T_grasp.translation + 0.01 * rng.standard_normal(3))
    wrenches = {"right_grasp": 5.0 * rng.standard_normal(6)} if load else {}
    return WbcTargets(
        com=PointReference(p_com, 0.05 * rng.standard_normal(3), 0.2 * rng.standard_normal(3)),
        swing_foot=PoseReference(T_swing, 0.05 * rng.standard_normal(6)),
        frames={
            "left_grasp": PoseReference(pin.SE3(T_grasp.rotation, T_grasp.translation + 0.02)),
            "right_grasp": PoseReference(ctrl.kin.frame("right_grasp").T_world_frame),
        },
        object=PoseReference(T_object),
        posture=pin.integrate(ctrl.robot.model, ctrl.robot.q_reference, 0.01 * np.ones(38)),
        wrenches=wrenches,
    )


def _plan(ctrl: WholeBodyController, problem: StateProblem, targets: WbcTargets) -> TickPlan:
    for _ in range(3):  # a plan once the structure has an active set
        ctrl.step(problem, targets)
    plan = ctrl._plans.get((problem, tuple(targets.wrenches)))
    assert plan is not None
    return plan


@pytest.mark.parametrize("load", [False, True], ids=["no_load", "load"])
@pytest.mark.parametrize("problem", _cases(), ids=lambda p: p.name)
def test_plan_fills_what_build_does_and_answers_as_the_plain_path(
    talos: RobotModel, problem: StateProblem, load: bool
) -> None:
    ctrl = WholeBodyController(talos)
    rng = np.random.default_rng(7)
    _random_state(ctrl, talos, rng)
    targets = _targets(ctrl, rng, load)
    plan = _plan(ctrl, problem, targets)
    for _ in range(3):  # random states, the plan made at another one
        _random_state(ctrl, talos, rng)
        targets = _targets(ctrl, rng, load)
        ctrl.kin.update_dynamics(ctrl.q_cmd, ctrl.v_cmd)
        tasks = tuple(ctrl._tasks(problem, targets))
        assert plan.matches(tasks, ctrl._constraints[problem])
        x = np.empty(ctrl._layouts[problem.contacts].n_x)
        status, _, tau, v_next, _, wrenches, _ = plan.tick(targets.wrenches, 0.005, 1e-9, x)
        qp = ctrl.build(problem, targets)
        cost_A, cost_b, cost_w, A, lb, ub, idx, b_lb, b_ub = plan.views()
        for got, terms in (
            (cost_A, [c.A for c in qp.costs]),
            (cost_b, [c.b for c in qp.costs]),
            (cost_w, [c.weight for c in qp.costs]),
            (A, [b.A for b in qp.blocks]),
            (lb, [b.lb for b in qp.blocks]),
            (ub, [b.ub for b in qp.blocks]),
            (idx, [b.indices for b in qp.bounds]),
            (b_lb, [b.lb for b in qp.bounds]),
            (b_ub, [b.ub for b in qp.bounds]),
        ):
            assert len(got) >= len(terms) and all(g.size == 0 for g in got[len(terms) :])
            for g, t in zip(got, terms, strict=False):
                assert g.shape == t.shape
                np.testing.assert_allclose(g, t, rtol=1e-12, atol=1e-10)
        plain = solve_plain(qp)
        assert plain.ok
        if status == 0:  # accepted on the last active set: the plain answer
            nv = talos.model.nv
            np.testing.assert_allclose(x[:nv], plain.x[:nv], atol=1e-8)
            tick = ctrl._tick
            np.testing.assert_allclose(
                tau, tick.dynamics_matrix @ x + tick.dynamics_offset, rtol=1e-12, atol=1e-9
            )
            np.testing.assert_allclose(v_next, ctrl.kin.v + 0.005 * x[:nv], atol=1e-12)
            for i, contact in enumerate(qp.layout.contacts):
                lam = x[qp.layout.lambda_slices[contact.name]]
                np.testing.assert_allclose(wrenches[i], tick.G[contact.name] @ lam, atol=1e-9)


@pytest.mark.parametrize("problem", _cases(), ids=lambda p: p.name)
def test_controller_with_plans_steps_as_without(
    talos: RobotModel, problem: StateProblem, monkeypatch: pytest.MonkeyPatch
) -> None:
    """The same closed-loop run, every tick (fast ticks through the plan, others built)."""
    planned, built = WholeBodyController(talos), WholeBodyController(talos)
    monkeypatch.setattr(built, "_make_plan", lambda *args: None)
    rng = np.random.default_rng(11)
    targets = _targets(planned, rng, load=True)
    for _ in range(40):
        a, b = planned.step(problem, targets), built.step(problem, targets)
        assert not a.fallback and not b.fallback
        np.testing.assert_allclose(a.qdd, b.qdd, atol=1e-8)
        np.testing.assert_allclose(a.q_command, b.q_command, atol=1e-10)
        np.testing.assert_allclose(a.tau, b.tau, atol=1e-6)
        for name, f in a.contact_forces.items():
            np.testing.assert_allclose(f, b.contact_forces[name], atol=1e-5)
    assert planned._plans and not built._plans
    assert sum(p.hits for p in planned._plans.values() if p is not None) >= 5


def test_a_new_hold_or_object_task_makes_a_new_plan(talos: RobotModel) -> None:
    ctrl = WholeBodyController(talos)
    problem = hold_lift_place(GRASPS)
    for _ in range(3):
        ctrl.step(problem, WbcTargets())
    first = ctrl._plans[(problem, ())]
    ctrl.step(double_support(), WbcTargets())
    for _ in range(3):
        res = ctrl.step(problem, WbcTargets())
        assert not res.fallback
    second = ctrl._plans[(problem, ())]
    assert second is not None and second is not first  # the hold's object task is new
