"""The grasp plan: the IK's stances and the grasp-frame poses in them."""

import numpy as np
import pytest

from cocarry.carry.feasibility import check_feasibility, upper_body_q_indices
from cocarry.carry.grasp_plan import plan_grasp
from cocarry.carry.scenario import load_scenario
from cocarry.errors import UnknownNameError
from cocarry.robot import load_robot


@pytest.fixture(scope="module")
def talos():
    return load_robot("talos")


def test_plan_poses_are_the_stances_frames_next_to_the_scenario_targets(talos) -> None:
    sc = load_scenario("front-wrap-box")
    plan = plan_grasp(sc, talos, check_feasibility(sc))
    assert plan.from_ik
    T_world_object = sc.object.T_world_object()
    for which in ("pregrasp", "squeeze"):
        planned = plan.frame_targets(which, T_world_object)
        wanted = sc.grasp_targets(which)
        for frame, T in planned.items():
            # the frame where the stance puts it ...
            T_stance = talos.frame_pose(plan.stances[which], frame)
            assert np.allclose(T.translation, T_stance.translation, atol=1e-9)
            # ... which is the scenario's target within the feasibility tolerance
            assert np.linalg.norm(T.translation - wanted[frame].translation) <= 0.01
    # postures keep the legs and base of the reference; only the upper body moves
    upper = upper_body_q_indices(talos)
    q = plan.posture("squeeze")
    others = np.setdiff1d(np.arange(q.size), upper)
    assert np.allclose(q[others], talos.q_reference[others])
    assert np.allclose(q[upper], plan.stances["squeeze"][upper])


def test_plan_of_an_infeasible_scenario_falls_back_to_its_own_poses(talos) -> None:
    sc = load_scenario("side-carry")
    plan = plan_grasp(sc, talos, check_feasibility(sc))
    assert not plan.from_ik
    T = sc.object.T_world_object()
    for frame, pose in plan.frame_targets("squeeze", T).items():
        assert np.allclose(pose.translation, sc.grasp_targets("squeeze")[frame].translation)
    with pytest.raises(UnknownNameError, match="pregrasp"):
        plan.frame_targets("hug", T)
