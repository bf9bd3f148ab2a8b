"""The carry's target shaping per FSM state (cocarry.carry.targets), without a simulation."""

import itertools

import numpy as np
import pinocchio as pin
import pytest

from cocarry.carry import targets as shaping
from cocarry.carry.feasibility import check_feasibility
from cocarry.carry.fsm import CarryState, FsmOutput, WpgMode, WpgRequest
from cocarry.carry.grasp_plan import plan_grasp
from cocarry.carry.scenario import Role, load_scenario
from cocarry.carry.targets import CarryTargets
from cocarry.robot import load_robot
from cocarry.sim.objects import get_object


@pytest.fixture(scope="module")
def talos():
    return load_robot("talos")


def _targets(talos, name: str) -> CarryTargets:
    sc = load_scenario(name)
    plan = plan_grasp(sc, talos, check_feasibility(sc))
    return CarryTargets(sc, talos, plan, get_object(sc.object.kind, sc.object.mass_kg))


def _out(
    state: CarryState, holding: bool, grasp_targets: str | None = None, lift_m: float = 0.0
) -> FsmOutput:
    request = WpgRequest(WpgMode.STANDING, Role.FOLLOWER, 0.0, None, None)
    return FsmOutput(state, "walk", request, holding, grasp_targets, None, lift_m, ())


@pytest.fixture(scope="module")
def table(talos) -> CarryTargets:
    return _targets(talos, "table")


def test_the_lift_raises_the_robots_end_and_pivots_about_the_partners_grip(table) -> None:
    T = table.T_world_object_plan
    lifted = table.lifted(T, 0.05)
    human = table._p_object_human
    robot_end = table.p_object_robot_end
    # the partner's grip does not move; the robot's end rises by the lift
    assert np.allclose(lifted.act(human), T.act(human), atol=1e-12)
    assert lifted.act(robot_end)[2] - T.act(robot_end)[2] == pytest.approx(0.05, abs=1e-3)
    # a rigid motion: the distance between the two ends is kept
    d0 = np.linalg.norm(T.act(robot_end) - T.act(human))
    assert np.linalg.norm(lifted.act(robot_end) - lifted.act(human)) == pytest.approx(d0)
    assert table.lifted(T, 0.0) is T


def test_placing_lowers_after_a_pause_at_its_speed_down_to_its_bound(table) -> None:
    placing = _out(CarryState.HOLD_PLACE, holding=True)
    t0 = 10.0
    assert table.place_descent_m(placing, t0) == 0.0
    assert table.place_descent_m(placing, t0 + shaping.PLACE_LOWER_S) == 0.0
    assert table.place_descent_m(placing, t0 + shaping.PLACE_LOWER_S + 1.0) == pytest.approx(
        shaping.PLACE_SPEED_MPS
    )
    assert table.place_descent_m(placing, t0 + 60.0) == shaping.PLACE_DESCENT_MAX_M
    # another state ends it; placing again starts from zero
    assert table.place_descent_m(_out(CarryState.HOLD_WALK_DOUBLE, holding=True), t0 + 61.0) == 0.0
    assert table.place_descent_m(placing, t0 + 62.0) == 0.0


def test_hands_reach_their_targets_along_a_smooth_path_rising_first(talos) -> None:
    targets = _targets(talos, "table")
    q = talos.q_reference.copy()
    out = _out(CarryState.PREGRASP, holding=False, grasp_targets="pregrasp")
    goal = targets.grasp_targets("pregrasp")
    start = {f: talos.frame_pose(q, f) for f in targets.frames}
    first = targets.shape(out, np.zeros(3), 0.0, 0.0, q)
    assert set(first.frames) == set(targets.frames)
    for f, ref in first.frames.items():
        assert np.allclose(ref.T_world_target.translation, start[f].translation, atol=1e-9)
        assert np.allclose(ref.velocity, 0.0)
    # the table's handles are above the hanging hands: each hand rises first, then crosses
    for f in targets.frames:
        assert goal[f].translation[2] > start[f].translation[2] + 0.02
    heights, across = [], []
    for t in np.arange(0.0, 20.0, 0.05):
        ref = targets.shape(out, np.zeros(3), 0.0, float(t), q).frames[targets.frames[0]]
        p = ref.T_world_target.translation
        heights.append(p[2])
        across.append(np.linalg.norm(p[:2] - start[targets.frames[0]].translation[:2]))
    f0 = targets.frames[0]
    risen = next(i for i, z in enumerate(heights) if z >= goal[f0].translation[2] - 1e-6)
    assert max(across[: risen + 1]) < 1e-6  # it did not move across while rising
    end = targets.shape(out, np.zeros(3), 0.0, 20.0, q)
    for f, ref in end.frames.items():
        assert ref.T_world_target.isApprox(goal[f], 1e-9)
        assert np.allclose(ref.velocity, 0.0)


def test_the_held_object_moves_rigidly_with_the_walk(talos) -> None:
    targets = _targets(talos, "table")
    q = talos.q_reference.copy()
    com0 = np.array([0.0, 0.0, 0.87])
    targets.start_carry(com0, 0.0)
    holding = _out(CarryState.HOLD_WALK_DOUBLE, holding=True)
    held = talos.frame_pose(q, targets.frames[0]) * targets.T_frame_object
    # the walk took the CoM 0.3 m ahead, 0.1 m left and turned it 10 deg
    yaw = np.radians(10.0)
    com1 = np.array([0.3, 0.1, 0.87])
    walk = pin.SE3(pin.rpy.rpyToMatrix(0.0, 0.0, yaw), np.zeros(3))
    walk.translation = np.r_[com1[:2], 0.0] - walk.rotation @ np.r_[com0[:2], 0.0]
    # the object's target starts where the commanded hands hold it (no jump) ...
    shaped = targets.shape(holding, com1, yaw, 0.0, q)
    assert shaped.object is not None and shaped.object_in_grasp is not None
    assert shaped.object.T_world_target.isApprox(held, 1e-9)
    # ... and goes to the pose it was held at, moved rigidly by the walk
    shaped = targets.shape(holding, com1, yaw, 10.0, q)
    assert shaped.object is not None
    assert shaped.object.T_world_target.isApprox(walk * held, 1e-9)
    assert np.allclose(shaped.object.velocity, 0.0)
    assert np.allclose(targets.object_target_xy, walk.act(held.translation)[:2])
    # a release then opens the hands around where the object was put down
    targets.released(q)
    placed = targets.grasp_targets("pregrasp")
    assert placed[targets.frames[0]].isApprox(
        targets.grasp_plan.frame_targets("pregrasp", held)[targets.frames[0]], 1e-9
    )


def test_a_body_grasp_approaches_along_its_stance_path_and_balances_over_its_com(talos) -> None:
    targets = _targets(talos, "front-wrap-box")
    plan = targets.grasp_plan
    q = talos.q_reference.copy()
    out = _out(CarryState.PREGRASP, holding=False, grasp_targets="pregrasp")
    samples = [targets.shape(out, np.zeros(3), 0.0, float(t), q) for t in np.arange(0, 12, 0.5)]
    for shaped in samples:
        assert shaped.standing_com is not None and shaped.com_height_m is not None
        q_path = shaped.posture
        # the frames' set-points are their poses along the configuration path
        for f, ref in shaped.frames.items():
            assert ref.T_world_target.isApprox(talos.frame_pose(q_path, f), 1e-9)
        # the standing CoM is the path's own CoM
        assert np.allclose(shaped.standing_com[0], talos.com(q_path)[:2], atol=1e-9)
        assert shaped.com_height_m == pytest.approx(talos.com(q_path)[2])
    # it starts at the commanded configuration and ends at the planned stance
    assert np.allclose(samples[0].posture, q, atol=1e-9)
    assert np.allclose(samples[-1].posture, plan.stances["pregrasp"], atol=1e-9)


def test_a_shoulder_grasp_stands_up_to_lift_along_a_minimum_jerk_height(talos) -> None:
    targets = _targets(talos, "shoulder-box")
    plan = targets.grasp_plan
    q = talos.q_reference.copy()
    low = float(plan.stance_com_m["squeeze"][2])
    high = float(plan.stance_com_m["lifted"][2])
    assert high > low
    down = _out(CarryState.HOLD_LIFT, holding=True, lift_m=0.0)
    assert targets.shape(down, np.zeros(3), 0.0, 0.0, q).com_height_m == pytest.approx(low)
    up = _out(CarryState.HOLD_LIFT, holding=True, lift_m=0.05)
    heights = [
        targets.shape(up, np.zeros(3), 0.0, 1.0 + t, q).com_height_m
        for t in np.linspace(0.0, shaping.STANCE_HEIGHT_TIME_S, 11)
    ]
    assert heights[0] == pytest.approx(low)
    assert heights[-1] == pytest.approx(high)
    assert heights[5] == pytest.approx(0.5 * (low + high))  # min-jerk: half way at half time
    assert all(b >= a - 1e-12 for a, b in itertools.pairwise(heights))
