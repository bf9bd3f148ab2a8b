"""Turning while walking: the body's heading, the follower's yaw impedance, and where a
stop step lands (issue 12)."""

import dataclasses
import math

import numpy as np
import pytest

from cocarry.wpg import LeaderPath, VelocitySegment, WalkingParams, WalkingPatternGenerator
from cocarry.wpg.generator import feet_side_by_side
from cocarry.wpg.params import TimingParams, YawImpedance
from cocarry.wpg.timing import FootPose, WalkingStateMachine

PARAMS = WalkingParams()
DT = PARAMS.timing.control_period_s


def _run(wpg: WalkingPatternGenerator, seconds: float, h: np.ndarray) -> list:
    return [wpg.update(h) for _ in range(round(seconds / DT))]


def test_a_leaders_body_heading_turns_smoothly_with_its_path() -> None:
    # 3 s straight, then a quarter circle to the left in 7 s; the feet turn a step at a
    # time, the body (which the pelvis and the held object follow) with the path
    path = LeaderPath(
        (VelocitySegment(0.1, 0.0, 3.0), VelocitySegment(0.1, 0.0, 7.0, turn_rad=math.pi / 2))
    )
    wpg = WalkingPatternGenerator(PARAMS, role="leader", path=path)
    refs = _run(wpg, 12.0, np.zeros(6))
    heading = np.array([r.heading_rad for r in refs])
    rate_limit = PARAMS.yaw_impedance.max_rate_radps * DT
    assert np.abs(np.diff(heading)).max() <= rate_limit + 1e-12
    # while the arc is walked it is the path's facing now (7 s for 90 deg: 12.9 deg/s)
    t = np.array([r.t_s for r in refs])
    on_arc = (t > 4.0) & (t < 9.5)
    facing = (t[on_arc] - 3.0 - DT) / 7.0 * (math.pi / 2)
    assert heading[on_arc] == pytest.approx(facing, abs=2 * rate_limit)
    # never more than a step's turn from where the feet face
    feet = np.array([0.5 * (r.feet["left"].yaw_rad + r.feet["right"].yaw_rad) for r in refs])
    assert np.abs(heading - feet).max() <= PARAMS.robot.max_turn_per_step_rad
    assert heading[-1] == pytest.approx(math.pi / 2, abs=1e-9)
    assert not refs[-1].walking


@pytest.mark.parametrize("turn_s", [2.0, 12.0])
def test_a_leaders_body_stays_within_a_steps_turn_of_its_feet(turn_s: float) -> None:
    # a quarter turn in 2 s (45 deg/s: faster than the feet and the rate limit) and in
    # 12 s; the body's heading never twists more than a step's turn off the feet, and
    # the rate it reports is the one it moves at
    path = LeaderPath(
        (VelocitySegment(0.1, 0.0, 1.0), VelocitySegment(0.1, 0.0, turn_s, math.pi / 2))
    )
    wpg = WalkingPatternGenerator(PARAMS, role="leader", path=path)
    refs = _run(wpg, turn_s + 4.0, np.zeros(6))
    heading = np.array([r.heading_rad for r in refs])
    feet = np.array([0.5 * (r.feet["left"].yaw_rad + r.feet["right"].yaw_rad) for r in refs])
    assert np.abs(heading - feet).max() <= PARAMS.robot.max_turn_per_step_rad + 1e-9
    rates = np.array([r.heading_rate_radps for r in refs[1:]])
    assert rates == pytest.approx(np.diff(heading) / DT, abs=1e-9)
    # standing at the end, it faces where the feet face (the fast turn's path ends
    # before its feet, at most a step's turn a step, have turned all the way)
    assert not refs[-1].walking and heading[-1] == pytest.approx(feet[-1], abs=1e-9)
    assert feet[-1] > math.radians(30.0)


def test_a_follower_turned_by_a_vertical_torque_turns_smoothly_within_its_bounds() -> None:
    # a partner pulls 5 N forward and twists 8 N m to the left: the yaw impedance
    # (I psi_dd + B psi_d = n_z beyond the dead zone) turns the walking follower
    imp = YawImpedance(
        inertia_kg_m2=100.0, damping_nms_per_rad=15.0, max_accel_radps2=0.05, deadzone_nm=3.0
    )
    params = dataclasses.replace(PARAMS, yaw_impedance=imp)
    wpg = WalkingPatternGenerator(params, role="follower")
    h = np.array([5.0, 0.0, 0.0, 0.0, 0.0, 8.0])
    refs = _run(wpg, 8.0, h)
    heading = np.array([r.heading_rad for r in refs])
    rates = np.diff(heading) / DT
    assert np.abs(rates).max() <= imp.max_rate_radps + 1e-9
    # the rate grows no faster than the acceleration bound allows
    assert np.abs(np.diff(rates)).max() <= imp.max_accel_radps2 * DT + 1e-6
    assert heading[-1] > math.radians(10.0)
    # the footsteps turn after the body, never more than a step's turn behind
    last = refs[-1]
    feet = 0.5 * (last.feet["left"].yaw_rad + last.feet["right"].yaw_rad)
    assert 0.0 < feet <= heading[-1] + 1e-9
    assert heading[-1] - feet <= params.robot.max_turn_per_step_rad + 1e-9
    # the opposite torque turns it the other way
    wpg = WalkingPatternGenerator(params, role="follower")
    assert _run(wpg, 8.0, h * np.array([1, 1, 1, 1, 1, -1]))[-1].heading_rad < -math.radians(10)


def _machine(band_m: float | None) -> WalkingStateMachine:
    feet = feet_side_by_side(np.zeros(2), PARAMS.robot.feet_distance_m)
    machine = WalkingStateMachine(PARAMS.robot, TimingParams(), feet)
    if band_m is not None:
        machine.stop_centre_deadband_m = band_m
    return machine


@pytest.mark.parametrize("yaw", [0.0, math.radians(19.0), math.radians(-120.0)])
def test_a_stop_step_centres_the_final_feet_under_the_dcm(yaw: float) -> None:
    robot = PARAMS.robot
    left = FootPose(1.0, 0.3, yaw)
    machine = _machine(band_m=0.03)
    beside = left.offset(0.0, -robot.feet_distance_m)
    # no DCM given: beside the preceding foot at the nominal distance, as always
    assert machine.stop_pose(left, "right") == beside
    # a DCM 9 cm ahead of the pair's midpoint (a CoM left ahead of feet that shuffled
    # back under it): the stop step lands ahead so the midpoint is within 3 cm of it
    mid = 0.5 * (left.p_world_foot + beside.p_world_foot)
    ahead = np.array([math.cos(yaw), math.sin(yaw)])
    machine.stop_centre_m = tuple(mid + 0.09 * ahead)
    pose = machine.stop_pose(left, "right")
    forward, lateral = left.local((pose.x_m, pose.y_m))
    assert forward == pytest.approx(2 * (0.09 - 0.03))
    assert lateral == pytest.approx(-robot.feet_distance_m)
    assert pose.yaw_rad == yaw
    # within the dead band it stays beside
    machine.stop_centre_m = tuple(mid - 0.02 * ahead)
    assert machine.stop_pose(left, "right") == beside
    # far ahead: no further than the longest step
    machine.stop_centre_m = tuple(mid + 1.0 * ahead)
    forward, _ = left.local(
        (machine.stop_pose(left, "right").x_m, machine.stop_pose(left, "right").y_m)
    )
    assert forward == pytest.approx(robot.step_length_max_m)
    # behind: back, no further than the step bounds let a foot go back
    machine.stop_centre_m = tuple(mid - 1.0 * ahead)
    forward, _ = left.local(
        (machine.stop_pose(left, "right").x_m, machine.stop_pose(left, "right").y_m)
    )
    assert forward == pytest.approx(robot.step_length_min_m)


@pytest.mark.parametrize("band_m", [0.03, None])
def test_the_generator_gives_its_stop_step_the_model_dcm(band_m: float | None) -> None:
    # every tick the step timing gets the model's DCM (c + c_dot / omega), where a stop
    # step centres the final feet; with the centring off it gets none
    params = dataclasses.replace(PARAMS, stop_centre_deadband_m=band_m)
    wpg = WalkingPatternGenerator(params, role="leader", path=LeaderPath.straight(0.15, 3.0))
    omega = math.sqrt(9.81 / params.robot.com_height_m)
    for _ in range(round(2.0 / DT)):
        ref = wpg.update(np.zeros(6))
        if band_m is None:
            assert wpg.machine.stop_centre_m is None
            continue
        dcm = ref.p_world_com[:2] + ref.v_world_com[:2] / omega
        # given at the start of the tick, before the model moves by one tick
        assert wpg.machine.stop_centre_m == pytest.approx(dcm, abs=2e-3)
        assert wpg.machine.stop_centre_deadband_m == band_m
