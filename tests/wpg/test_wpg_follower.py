"""Follower (eq. 16-18): impedance walking under a pull, stop and restart."""

import dataclasses

import numpy as np
import pytest
from wpg_helpers import assert_steps_in_bounds, max_jump

from cocarry.wpg import Impedance, WalkingParams, WalkingPatternGenerator, feet_side_by_side
from cocarry.wpg.profiles import constant_profile, load_profile
from cocarry.wpg.standalone import make_generator, simulate, summarise

PARAMS = WalkingParams()


@pytest.fixture(scope="module")
def pull() -> dict:
    log = simulate(make_generator("follower", PARAMS), load_profile("constant_pull"), 12.0)
    return {"log": log, "summary": summarise(log, PARAMS.robot.max_lean_m)}


@pytest.fixture(scope="module")
def pull_stop_pull():
    return simulate(make_generator("follower", PARAMS), load_profile("pull_stop_pull"), 19.0)


def test_constant_pull_settles_to_the_impedance_velocity(pull: dict) -> None:
    log = pull["log"]
    expected = PARAMS.impedance.steady_velocity_mps(10.0)  # K = 0: v = f / B
    window = (log.t_s >= 6.0) & (log.t_s < 12.0)  # whole number of 0.8 s steps after settling
    v = log.v_world_com[window].mean(axis=0)
    assert v[0] == pytest.approx(expected, rel=0.10)
    assert abs(v[1]) < 0.1 * expected
    assert pull["summary"]["steps"] >= 12


def test_constant_pull_keeps_the_zmp_and_the_footsteps_in_bounds(pull: dict) -> None:
    log = pull["log"]
    assert pull["summary"]["qp_failures"] == 0
    assert log.zmp_violation_m.max() < 1e-9
    assert log.zmp_violation_measured_m.max() < 1e-9  # the measured wrench is the predicted one
    # the double-support box is a bounding box: check the exact hull of the soles too
    assert log.zmp_outside_hull_m.max() < 1e-9
    assert_steps_in_bounds(log, PARAMS.robot)


def test_com_and_swing_references_are_smooth(pull: dict) -> None:
    log = pull["log"]
    dt = PARAMS.timing.control_period_s
    # position and velocity change by no more than velocity / acceleration bounds times dt
    assert max_jump(log.p_world_com) < 0.5 * dt
    assert max_jump(log.v_world_com) < 2.0 * dt
    z = log.swing_z_m
    assert z.max() == pytest.approx(PARAMS.robot.step_height_m, abs=2e-3)
    assert max_jump(z[:, None]) < 0.6 * dt  # swing height speed < 0.6 m/s, no jump


def test_pull_stop_pull_walks_stops_feet_together_and_walks_again(pull_stop_pull) -> None:
    log = pull_stop_pull
    landed = np.array([t for t, _, _ in log.touchdowns])
    assert np.sum(landed < 8.0) >= 6  # walks during the first pull
    assert not np.any((landed > 10.5) & (landed < 13.5))  # stands while the force is off
    assert np.sum(landed > 14.0) >= 4  # walks again
    # standing between the pulls: feet side by side at the nominal distance
    standing = (log.t_s > 11.0) & (log.t_s < 13.0)
    assert all(s == "double" for s, keep in zip(log.support, standing, strict=True) if keep)
    before = [pose for t, _, pose in log.touchdowns if t < 11.0][-2:]
    assert abs(before[0].x_m - before[1].x_m) < 1e-9
    assert abs(before[0].y_m - before[1].y_m) == pytest.approx(
        PARAMS.robot.feet_distance_m, abs=1e-9
    )
    assert np.abs(log.v_world_com[standing]).max() < 0.01
    assert log.qp_failures == 0
    assert log.zmp_violation_m.max() < 1e-6
    assert_steps_in_bounds(log, PARAMS.robot)


def test_stiffness_pulls_to_the_equilibrium_point_not_to_the_world_origin() -> None:
    params = WalkingParams(impedance=Impedance(0.0, 100.0, 50.0))
    feet = feet_side_by_side(np.array([5.0, 0.0]), params.robot.feet_distance_m)
    gen = WalkingPatternGenerator(params, feet=feet)
    log = simulate(gen, constant_profile(np.array([10.0, 0, 0, 0, 0, 0])), 14.0)
    # eq. 16 at rest: f = K (c - c_eq), c_eq = the start, 5 m from the origin
    assert log.p_world_com[-1, 0] == pytest.approx(5.0 + 10.0 / 50.0, abs=0.01)
    assert abs(log.v_world_com[-1, 0]) < 0.01
    assert log.qp_failures == 0


def test_rotated_feet_walk_along_their_heading_inside_rotated_bounds() -> None:
    yaw = 0.5
    feet = feet_side_by_side(np.array([1.0, 2.0]), PARAMS.robot.feet_distance_m, yaw)
    gen = WalkingPatternGenerator(PARAMS, feet=feet)
    pull = 10.0 * np.array([np.cos(yaw), np.sin(yaw), 0, 0, 0, 0])
    log = simulate(gen, constant_profile(pull), 8.2)
    assert log.qp_failures == 0
    assert log.zmp_violation_m.max() < 1e-9  # against the rotated boxes
    assert_steps_in_bounds(log, PARAMS.robot)  # in each preceding foot's rotated frame
    assert all(pose.yaw_rad == yaw for _, _, pose in log.touchdowns)
    window = (log.t_s >= 1.8) & (log.t_s < 8.2)  # four whole step pairs
    v = log.v_world_com[window].mean(axis=0)
    along = v @ np.array([np.cos(yaw), np.sin(yaw)])
    across = v @ np.array([-np.sin(yaw), np.cos(yaw)])
    assert along == pytest.approx(0.1, rel=0.10)
    assert abs(across) < 0.2 * along


def test_solving_at_40_hz_samples_the_plan_and_keeps_the_walk() -> None:
    """Between solves the CoM follows the last plan's jerk; the walk (steps, speed, ZMP
    bounds) stays that of a solve at every tick."""
    import dataclasses

    every = simulate(make_generator("follower", PARAMS), load_profile("pull_stop_pull"), 19.0)
    timing = dataclasses.replace(PARAMS.timing, solve_period_s=0.025)
    params = dataclasses.replace(PARAMS, timing=timing)
    generator = make_generator("follower", params)
    solved = []
    original = generator.mpc.solve

    def counting(*args, **kwargs):
        solved.append(generator.machine.tick)
        return original(*args, **kwargs)

    generator.mpc.solve = counting  # type: ignore[method-assign]
    sparse = simulate(generator, load_profile("pull_stop_pull"), 19.0)
    ticks = len(sparse.t_s)
    # at most one solve in five ticks, plus the events (start, stop, touchdowns)
    assert len(solved) < 0.2 * ticks + 2 * len(sparse.touchdowns) + 10
    assert len(solved) > 0.19 * ticks
    assert len(sparse.touchdowns) == len(every.touchdowns)
    assert sparse.zmp_violation_m.max() < 1e-9
    gap = np.linalg.norm(sparse.p_world_com - every.p_world_com, axis=1)
    assert gap.max() < 0.01  # [m]
    with pytest.raises(ValueError, match="solve_period_s"):
        dataclasses.replace(PARAMS.timing, solve_period_s=0.2)  # beyond the sample period


def _landings(params: WalkingParams, dcm_error_m, ticks: int = 900) -> list:
    """(side, pose) of each touchdown of a follower pulled forward by 10 N."""
    generator = make_generator("follower", params)
    h = np.array([10.0, 0.0, 0.0, 0.0, 0.0, 0.0])
    landings = []
    for _ in range(ticks):
        ref = generator.update(h, dcm_error_m=dcm_error_m)
        if ref.touchdown is not None:
            landings.append((ref.touchdown, ref.feet[ref.touchdown]))
    return landings


def test_a_measured_dcm_error_moves_the_landing_to_capture_it() -> None:
    """Capture-point step adjustment: a DCM error of 3 cm to the left lands the left foot
    further left, within the step bounds (the right foot cannot cross over to the left:
    it stays at the least feet distance); under the dead band nothing moves; off by
    default."""
    import dataclasses

    on = dataclasses.replace(PARAMS, step_adjustment_gain=1.0)
    nominal = _landings(on, None)
    assert _landings(PARAMS, np.array([0.0, 0.03])) == nominal  # gain 0: off
    assert _landings(on, np.array([0.0, 0.005])) == nominal  # inside the dead band
    shifted = _landings(on, np.array([0.0, 0.03]))
    assert len(shifted) >= 4 and len(nominal) >= 4
    # the first step, the left foot's, lands to the left of where it would have
    first_nominal, first_shifted = nominal[0][1], shifted[0][1]
    assert nominal[0][0] == shifted[0][0] == "left"
    assert first_shifted.y_m > first_nominal.y_m + 0.01
    robot = PARAMS.robot
    feet = dict(make_generator("follower", PARAMS).machine.feet)
    for side, pose in shifted:  # every landing inside the step box of the stance foot
        stance = feet["right" if side == "left" else "left"]
        lateral = (pose.y_m - stance.y_m) * (1.0 if side == "left" else -1.0)
        assert robot.feet_distance_min_m - 1e-9 <= lateral <= robot.feet_distance_max_m + 1e-9
        feet[side] = pose


TURNING = dataclasses.replace(
    PARAMS, yaw_impedance=dataclasses.replace(PARAMS.yaw_impedance, damping_nms_per_rad=60.0)
)
"""The follower with its yaw impedance on (it is off by default)."""


def _turned_deg(log) -> float:
    """The last landing's yaw [deg]."""
    return float(np.degrees(log.touchdowns[-1][2].yaw_rad))


@pytest.mark.parametrize("torque_nm", [12.0, -12.0])
def test_a_vertical_torque_turns_the_follower_towards_it(torque_nm: float) -> None:
    # a pull walks it, the torque about the vertical turns its footsteps (the yaw
    # impedance: I psi_dd + B psi_d = n_z, beyond the dead zone), at most a step's turn
    gen = make_generator("follower", TURNING)
    log = simulate(gen, constant_profile(np.array([8.0, 0.0, 0.0, 0.0, 0.0, torque_nm])), 8.0)
    imp, robot = TURNING.yaw_impedance, TURNING.robot
    rate = (abs(torque_nm) - imp.deadzone_nm) / imp.damping_nms_per_rad  # steady [rad/s]
    turned = _turned_deg(log)
    assert np.sign(turned) == np.sign(torque_nm)
    # within the yaw impedance's steady rate over the walk (the feet lag it by a step)
    walked_s = log.touchdowns[-1][0] - log.touchdowns[0][0] + PARAMS.timing.step_period_s
    assert abs(turned) <= np.degrees(rate * walked_s) + np.degrees(robot.max_turn_per_step_rad)
    assert abs(turned) >= 0.5 * np.degrees(rate * (walked_s - 2 * PARAMS.timing.step_period_s))
    yaws = [pose.yaw_rad for _, _, pose in log.touchdowns]
    assert np.max(np.abs(np.diff(yaws))) <= robot.max_turn_per_step_rad + 1e-9
    assert log.zmp_violation_m.max() < 1e-9  # in the turned soles' boxes


def test_a_torque_inside_the_dead_zone_or_without_damping_does_not_turn() -> None:
    small = TURNING.yaw_impedance.deadzone_nm * 0.9
    log = simulate(
        make_generator("follower", TURNING),
        constant_profile(np.array([8.0, 0.0, 0.0, 0.0, 0.0, small])),
        6.0,
    )
    assert _turned_deg(log) == 0.0
    assert not PARAMS.yaw_impedance.enabled  # off by default
    log = simulate(
        make_generator("follower", PARAMS),
        constant_profile(np.array([8.0, 0.0, 0.0, 0.0, 0.0, 12.0])),
        6.0,
    )
    assert _turned_deg(log) == 0.0


def test_the_body_heading_is_continuous_while_the_feet_turn() -> None:
    gen = make_generator("follower", TURNING)
    log = simulate(
        gen, constant_profile(np.array([8.0, 0.0, 0.0, 0.0, 0.0, 12.0])), 8.0, keep_references=True
    )
    heading = np.unwrap([ref.heading_rad for ref in log.references])
    dt = PARAMS.timing.control_period_s
    assert np.max(np.abs(np.diff(heading))) < TURNING.yaw_impedance.max_rate_radps * 2 * dt + 1e-6
    assert heading[-1] > 0.1  # it turned
