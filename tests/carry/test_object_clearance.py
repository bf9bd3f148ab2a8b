"""Clearance between the robot's links and the grasped object (coal signed distances)."""

import numpy as np
import pinocchio as pin
import pytest

from cocarry.carry.feasibility import FeasibilityTolerances, check_feasibility
from cocarry.carry.object_clearance import ObjectClearance, exempt_joints
from cocarry.carry.posture_ik import HAND_FRAMES, solve_posture_ik
from cocarry.carry.scenario import load_scenario
from cocarry.robot import load_robot
from cocarry.sim.objects import get_object

# A box hugged with the forearms reaching its side faces at the level of the elbows and
# the chest on its near face: on Talos the upper arms then pass through its top corners.
BOX = "tall_carton"  # 0.40 x 0.54 x 0.30 m
T_WORLD_BOX = pin.SE3(np.eye(3), np.array([0.33, 0.0, 1.30]))
FRAMES_IN_BOX = {
    "chest": pin.SE3(pin.rpy.rpyToMatrix(0.0, np.pi / 2, 0.0), np.array([-0.185, 0.0, 0.07])),
    "left_forearm": pin.SE3(
        pin.rpy.rpyToMatrix(np.pi / 2, 0.0, np.radians(10.0)), np.array([-0.09, 0.25, -0.14])
    ),
    "right_forearm": pin.SE3(
        pin.rpy.rpyToMatrix(-np.pi / 2, 0.0, np.radians(-10.0)), np.array([-0.09, -0.25, -0.14])
    ),
}


@pytest.fixture(scope="module")
def talos():
    return load_robot("talos")


def _clearance(talos, T_world_box: pin.SE3, margin_m: float = 0.0) -> ObjectClearance:
    exempt = exempt_joints(talos, tuple(FRAMES_IN_BOX), HAND_FRAMES)
    return ObjectClearance(talos, get_object(BOX), T_world_box, exempt, margin_m)


def test_signed_distance_follows_the_box(talos) -> None:
    """Moving the box 3 cm away from the robot adds 3 cm to its nearest link's distance."""
    near = _clearance(talos, T_WORLD_BOX).clearances(talos.model, talos.q_reference)
    moved = pin.SE3(np.eye(3), T_WORLD_BOX.translation + np.array([0.03, 0.0, 0.0]))
    far = _clearance(talos, moved).clearances(talos.model, talos.q_reference)
    d_near = {c.link: c.distance_m for c in near}
    d_far = {c.link: c.distance_m for c in far}
    link = near[0].link
    assert d_far[link] - d_near[link] == pytest.approx(0.03, abs=2e-3)
    # the grasping links are exempt: the torso carries the chest frame
    assert "torso_2_link" not in d_near


def test_ik_keeps_the_other_links_out_of_the_object(talos) -> None:
    targets = {f: T_WORLD_BOX * T for f, T in FRAMES_IN_BOX.items()}
    free = solve_posture_ik(talos, targets)
    clearance = _clearance(talos, T_WORLD_BOX)
    inside = clearance.clearances(talos.model, free.q)[0]
    assert inside.distance_m < -0.03  # without the rows an upper arm is deep in the box
    kept = solve_posture_ik(talos, targets, clearance=clearance)
    assert clearance.clearances(talos.model, kept.q)[0].distance_m > -0.005
    # the feet stay where they are either way
    for side in ("left", "right"):
        T = talos.frame_pose(kept.q, f"{side}_sole")
        T_ref = talos.frame_pose(talos.q_reference, f"{side}_sole")
        assert np.linalg.norm(T.translation - T_ref.translation) < 1e-3


def test_feasibility_names_the_links_that_run_into_the_object() -> None:
    """The shoulder pad touches the box; its neighbouring link cannot stay 5 cm away."""
    tol = FeasibilityTolerances(squeeze_clearance_m=0.05)
    report = check_feasibility(load_scenario("shoulder-box"), tolerances=tol)
    assert not report.feasible
    squeeze = next(c for c in report.postures if c.posture == "squeeze")
    assert squeeze.object_intrusions
    assert all(i.distance_m < 0.05 - tol.clearance_tolerance_m for i in squeeze.object_intrusions)
    assert f"run into the object: {squeeze.object_intrusions[0].link}" in report.explanation
    # at the default clearances the same scenario is feasible
    assert check_feasibility(load_scenario("shoulder-box")).feasible
