"""Kinematic feasibility of grasp postures on the real Pinocchio model (Talos)."""

import dataclasses

import numpy as np
import pinocchio as pin
import pytest

from cocarry.carry.feasibility import (
    POSTURES,
    FeasibilityReport,
    InfeasibleGraspError,
    check_feasibility,
    require_feasible,
)
from cocarry.carry.posture_ik import (
    IkParameters,
    orientation_error_deg,
    solve_posture_ik,
    support_box,
)
from cocarry.carry.scenario import load_scenario, scenario_names
from cocarry.robot import SIDES, load_robot

FEASIBLE = [n for n in scenario_names() if n != "side-carry"]


@pytest.fixture(scope="module")
def talos():
    return load_robot("talos")


@pytest.fixture(scope="module")
def reports() -> dict[str, FeasibilityReport]:
    return {name: check_feasibility(load_scenario(name)) for name in scenario_names()}


@pytest.mark.parametrize("name", FEASIBLE)
def test_shipped_postures_are_feasible_on_talos(name: str, reports, talos) -> None:
    report = reports[name]
    assert report.feasible, report.explanation
    assert [c.posture for c in report.postures] == list(POSTURES)
    box_lo, box_hi = support_box(talos, talos.q_reference)
    for check in report.postures:
        for r in check.residuals:
            assert r.position_error_m <= 0.01 and r.orientation_error_deg <= 5.0
        q = check.q
        # the configuration is a real standing one: feet where they were, limits held,
        # the CoM over the feet
        for side in SIDES:
            ref = talos.frame_pose(talos.q_reference, f"{side}_sole")
            sole = talos.frame_pose(q, f"{side}_sole")
            assert np.linalg.norm(sole.translation - ref.translation) < 1e-4
            assert np.linalg.norm(pin.log3(sole.rotation @ ref.rotation.T)) < 1e-4
        assert np.all(q[7:] >= talos.model.lowerPositionLimit[7:] - 1e-9)
        assert np.all(q[7:] <= talos.model.upperPositionLimit[7:] + 1e-9)
        com = talos.com(q)
        assert np.all(com[:2] >= box_lo) and np.all(com[:2] <= box_hi)
        assert check.com_margin_m >= 0.0
        assert check.self_collisions == ()


def test_side_carry_is_infeasible_with_an_explanation(reports) -> None:
    report = reports["side-carry"]
    assert not report.feasible
    squeeze = report.postures[1]
    assert not squeeze.feasible
    worst = squeeze.worst()
    assert worst.position_error_m > 0.03  # several centimetres, not a tolerance matter
    text = report.explanation
    assert "infeasible" in text and "talos" in text
    assert worst.frame in text and "joints at their limits" in text
    assert squeeze.joints_at_limits
    assert squeeze.self_collisions and "links collide" in text
    with pytest.raises(InfeasibleGraspError) as err:
        require_feasible(load_scenario("side-carry"))
    assert err.value.report.scenario == "side-carry"
    assert "misses its target" in str(err.value)


def test_require_feasible_returns_the_report_when_feasible() -> None:
    assert require_feasible(load_scenario("bucket")).feasible


def test_ik_converges_and_strictly_improves(talos) -> None:
    target = talos.frame_pose(talos.q_reference, "right_grasp")
    target.translation = target.translation + np.array([0.25, 0.05, 0.15])
    one = solve_posture_ik(talos, {"right_grasp": target}, params=IkParameters(max_iterations=1))
    full = solve_posture_ik(talos, {"right_grasp": target})
    assert full.residuals[0].position_error_m < 1e-3
    assert full.residuals[0].position_error_m < 0.5 * one.residuals[0].position_error_m
    assert full.qp_failures == 0


def test_out_of_reach_target_leaves_the_residual_of_the_arm_length(talos) -> None:
    target = pin.SE3(np.eye(3), np.array([2.0, -0.3, 1.0]))
    start = np.linalg.norm(
        talos.frame_pose(talos.q_reference, "right_grasp").translation - target.translation
    )
    result = solve_posture_ik(talos, {"right_grasp": target})
    residual = result.residuals[0].position_error_m
    # the hand gets closer (leaning and stretching) but stays far: feet fixed, CoM over them
    assert 0.5 < residual < start - 0.3
    assert result.com_margin_m >= 0.0  # balance was kept while stretching
    assert result.joints_at_limits  # something stopped it


def test_body_frames_ignore_rotation_about_their_normal() -> None:
    R = pin.rpy.rpyToMatrix(0.3, -0.2, 0.1)
    about_normal = R @ pin.rpy.rpyToMatrix(0.0, 0.0, np.pi / 2)
    assert orientation_error_deg("chest", R, about_normal) == pytest.approx(0.0, abs=1e-9)
    assert orientation_error_deg("left_grasp", R, about_normal) == pytest.approx(90.0)
    tilted = R @ pin.rpy.rpyToMatrix(np.radians(10.0), 0.0, 0.0)
    assert orientation_error_deg("chest", R, tilted) == pytest.approx(10.0)


@pytest.mark.parametrize("robot", ["g1", "romeo"])
@pytest.mark.parametrize("name", ["table", "stretcher"])
def test_check_on_another_robot(name: str, robot: str) -> None:
    # the handles, placed for Talos, are also within the smaller robots' reach, held as
    # Talos holds them: the grasp frames share one convention (-z along the hand); with
    # the G1's wrist axes instead, its hands missed the stretcher's handles by 1.5 cm
    report = check_feasibility(load_scenario(name), robot_name=robot)
    assert report.robot == robot and len(report.postures) == 3
    assert all(len(c.residuals) == 2 for c in report.postures)
    # neither has SRDF collision pairs: adjacent links are excluded by the tree
    assert report.feasible, report.explanation


def test_reference_posture_is_collision_free_and_a_folded_arm_is_not(talos) -> None:
    from cocarry.carry.self_collision import self_collision_checker

    checker = self_collision_checker("talos")
    assert checker.pair_count > 100
    assert checker.colliding_pairs(talos.q_reference) == ()
    q = talos.q_reference.copy()
    # swing the right arm across the torso: shoulder pitched forward, rolled inwards,
    # elbow folded
    q[talos.idx_q("arm_right_1_joint")] = 1.5
    q[talos.idx_q("arm_right_2_joint")] = 0.0
    q[talos.idx_q("arm_right_3_joint")] = 1.5
    q[talos.idx_q("arm_right_4_joint")] = -2.3
    pairs = checker.colliding_pairs(q)
    assert pairs and all("right" in p.first or "right" in p.second for p in pairs)


@pytest.mark.parametrize("name", FEASIBLE)
def test_shipped_postures_can_be_held_against_gravity(name: str, reports) -> None:
    for check in reports[name].postures:
        assert check.overloaded_joints == ()


def test_arms_held_out_sideways_overload_the_shoulders(talos) -> None:
    # both hands 60 cm out to the sides at shoulder height: reachable, but the shoulder
    # roll joints (22 N m on Talos) cannot hold the arms there
    targets = {}
    for side, sign in (("left", 1.0), ("right", -1.0)):
        T = talos.frame_pose(talos.q_reference, f"{side}_grasp")
        T.translation = np.array([0.0, sign * 0.85, 1.40])
        targets[f"{side}_grasp"] = T
    free = solve_posture_ik(talos, targets, params=IkParameters(torque_ratio=None))
    assert max(free.static_torque_ratio.values()) > 1.0
    held = solve_posture_ik(talos, targets)
    worst = max(held.static_torque_ratio, key=held.static_torque_ratio.__getitem__)
    assert "arm" in worst
    # with the torque rows, the IK keeps every upper-body joint within its limit (with
    # margin) and gives up reach instead
    assert max(held.static_torque_ratio.values()) <= 1.0
    assert max(r.position_error_m for r in held.residuals) > max(
        r.position_error_m for r in free.residuals
    )


def test_a_heavy_object_overloads_the_arms_once_lifted() -> None:
    scenario = load_scenario("table")
    heavy = dataclasses.replace(scenario, object=dataclasses.replace(scenario.object, mass_kg=45.0))
    report = check_feasibility(heavy)
    assert not report.feasible
    lifted = report.postures[-1]
    assert lifted.posture == "lifted" and not lifted.feasible and lifted.overloaded_joints
    assert "221 N of the object's weight" in report.explanation
    # the lighter postures before the lift do not carry it
    assert report.postures[0].feasible
