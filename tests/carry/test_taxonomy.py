"""Taxonomy of collaborative carrying (paper Sec. II-A): classification from geometry."""

import pytest

from cocarry.carry.taxonomy import (
    AgentPose,
    GraspType,
    Proximity,
    TaxonomyClass,
    TaxonomyParameters,
    View,
    bearing_deg,
    check_declared_class,
    classify,
    classify_view,
)
from cocarry.errors import InvalidValueError

ROBOT = AgentPose((0.0, 0.0), 0.0)


@pytest.mark.parametrize(
    ("p_human", "expected"),
    [
        ((2.0, 0.0), View.FRONT),  # straight ahead
        ((1.0, 1.0), View.FRONT),  # 45 deg < 60 deg nominal
        ((0.0, -1.0), View.SIDE),  # 90 deg: needs a head turn
        ((-1.0, 1.2), View.SIDE),  # 129.8 deg < 130 deg extended
        ((-1.0, 1.1), View.BACK),  # 132.3 deg
        ((-1.0, 0.0), View.BACK),  # behind
    ],
)
def test_robot_view_follows_the_fields_of_view(p_human, expected) -> None:
    params = TaxonomyParameters(nominal_fov_half_angle_deg=60.0, extended_fov_half_angle_deg=130.0)
    assert classify_view(ROBOT, AgentPose(p_human, 0.0), params) == expected


def test_bearing_accounts_for_the_observer_heading() -> None:
    human = AgentPose((1.0, 0.0), 180.0)
    assert bearing_deg(human, ROBOT) == pytest.approx(0.0)
    assert abs(bearing_deg(ROBOT, AgentPose((-1.0, 1e-9), 0.0))) == pytest.approx(180.0)
    turned = AgentPose((0.0, 0.0), 90.0)
    assert bearing_deg(turned, AgentPose((1.0, 0.0), 0.0)) == pytest.approx(-90.0)


def test_touch_distance_separates_near_and_far() -> None:
    params = TaxonomyParameters(touch_distance_m=1.0)
    near = classify(GraspType.HAND, ROBOT, AgentPose((0.99, 0.0), 180.0), params)
    far = classify(GraspType.HAND, ROBOT, AgentPose((1.01, 0.0), 180.0), params)
    assert near.proximity == Proximity.NEAR and far.proximity == Proximity.FAR
    assert near.robot_view == View.FRONT and near.human_view == View.FRONT


def test_leader_ahead_sees_its_follower_in_the_back() -> None:
    # shoulder carry in line: the robot ahead, the human behind facing the same way
    cls = classify(GraspType.BODY, ROBOT, AgentPose((-0.75, 0.0), 0.0))
    assert cls == TaxonomyClass(GraspType.BODY, Proximity.NEAR, View.BACK, View.FRONT)
    assert cls.label() == "body/near/back-front"


def test_declared_class_mismatch_is_reported_per_field() -> None:
    declared = TaxonomyClass(GraspType.HAND, Proximity.NEAR, View.FRONT, View.FRONT)
    check = check_declared_class(declared, ROBOT, AgentPose((2.0, 0.0), 0.0))
    assert not check.ok
    assert check.computed.proximity == Proximity.FAR and check.computed.human_view == View.BACK
    assert any(m.startswith("proximity: declared near, computed far") for m in check.mismatches)
    assert any(m.startswith("human_view") for m in check.mismatches)
    assert check_declared_class(check.computed, ROBOT, AgentPose((2.0, 0.0), 0.0)).ok


@pytest.mark.parametrize(
    "kwargs",
    [
        {"touch_distance_m": 0.0},
        {"nominal_fov_half_angle_deg": 90.0, "extended_fov_half_angle_deg": 60.0},
        {"extended_fov_half_angle_deg": 200.0},
    ],
)
def test_bad_parameters_are_refused(kwargs) -> None:
    with pytest.raises(InvalidValueError):
        TaxonomyParameters(**kwargs)
