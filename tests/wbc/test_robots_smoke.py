"""Every registered robot stands and holds its hands together for a few ticks, no NaN."""

from __future__ import annotations

import numpy as np
import pytest

from cocarry.robot import load_robot, robot_names
from cocarry.wbc import PointReference, WbcTargets, WholeBodyController
from cocarry.wbc.states import double_support, hold_walk


@pytest.mark.parametrize("name", robot_names())
def test_every_robot_stands_and_holds(name: str) -> None:
    robot = load_robot(name)
    ctrl = WholeBodyController(robot)
    target = PointReference(robot.com(robot.q_reference) + np.array([0.0, 0.01, 0.0]))
    for problem in (double_support(), hold_walk(("left_grasp", "right_grasp"), "double")):
        for _ in range(20):
            res = ctrl.step(problem, WbcTargets(com=target))
            assert not res.fallback, res.message
            assert np.all(np.isfinite(res.joint_setpoints))
        f_z = sum(w[2] for w in res.contact_wrenches.values())
        assert f_z == pytest.approx(robot.mass_kg * 9.81, rel=0.05)
