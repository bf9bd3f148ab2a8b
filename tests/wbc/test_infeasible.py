"""A QP that cannot be solved returns a flagged fallback naming the conflicting blocks."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from wbc_helpers import GRASPS

from cocarry.robot import RobotModel
from cocarry.wbc import PointReference, SurfaceContact, WbcTargets, WholeBodyController
from cocarry.wbc.states import StateProblem, double_support


def _conflicting_controller(
    talos: RobotModel,
) -> tuple[WholeBodyController, StateProblem, WbcTargets]:
    ctrl = WholeBodyController(talos)
    for frame in GRASPS:
        ctrl.add_contact(SurfaceContact(f"{frame}_wall", frame, 0.05, 0.05))
    problem = StateProblem(
        "hands_on_wall_pulled_apart",
        "set_point",
        ("left_foot", "right_foot", "left_grasp_wall", "right_grasp_wall"),
        holds=GRASPS,
    )
    T_a_b = talos.frame_pose(talos.q_reference, GRASPS[0]).actInv(
        talos.frame_pose(talos.q_reference, GRASPS[1])
    )
    # The hold asks for the hands 10 cm further apart than they are; the wall contacts forbid it.
    pulled = pin.SE3(T_a_b.rotation, T_a_b.translation + T_a_b.rotation.T @ np.array([0, -0.1, 0]))
    return ctrl, problem, WbcTargets(hold_references={GRASPS: pulled})


def test_infeasible_problem_returns_fallback_with_conflicting_blocks(talos: RobotModel) -> None:
    ctrl, problem, targets = _conflicting_controller(talos)
    good = ctrl.step(double_support())
    assert not good.fallback
    res = ctrl.step(problem, targets)
    assert res.fallback
    names = {c.name for c in res.conflicts}
    assert {
        "contact:left_grasp_wall",
        "contact:right_grasp_wall",
        "hold:left_grasp-right_grasp",
    } <= names
    assert "friction_cone" not in names
    assert "hold:left_grasp-right_grasp" in res.message
    # The fallback holds the last feasible posture: it moves at most by what the last
    # (damped) velocity covers in one tick.
    drift = np.max(np.abs(good.v_command[6:])) * ctrl.params.dt_s
    assert np.allclose(res.q_command[7:], good.q_command[7:], atol=drift + 1e-9)
    assert np.all(np.isfinite(res.joint_setpoints))


def test_feasible_problem_has_no_conflicts(talos: RobotModel) -> None:
    ctrl = WholeBodyController(talos)
    res = ctrl.step(double_support())
    assert not res.fallback and res.conflicts == ()


def test_nan_reference_never_raises(talos: RobotModel) -> None:
    ctrl = WholeBodyController(talos)
    res = ctrl.step(double_support(), WbcTargets(com=PointReference(np.full(3, np.nan))))
    assert res.fallback
    assert np.all(np.isfinite(res.joint_setpoints))
    assert {c.name for c in res.conflicts} == {"com"}
    # And the controller recovers on the next tick with a sane reference.
    sane = WbcTargets(com=PointReference(talos.com(talos.q_reference)))
    assert not ctrl.step(double_support(), sane).fallback


def test_an_interrupt_inside_the_solver_is_not_a_fallback(talos: RobotModel, monkeypatch) -> None:
    """A Ctrl-C that arrives inside a compiled call comes out as a SystemError whose context
    is the KeyboardInterrupt: the controller's catch-all must let it through."""
    from cocarry.wbc import controller as module

    def interrupted(*args, **kwargs):
        try:
            raise KeyboardInterrupt
        except KeyboardInterrupt as err:
            raise SystemError(
                "<built-in function solve> returned a result with an error set"
            ) from err

    ctrl = WholeBodyController(talos)
    monkeypatch.setattr(module, "solve_qp", interrupted)
    with pytest.raises(KeyboardInterrupt):
        ctrl.step(double_support())
    monkeypatch.setattr(module, "solve_qp", lambda *a, **k: (_ for _ in ()).throw(ValueError("x")))
    assert ctrl.step(double_support()).fallback  # an ordinary failure still falls back
