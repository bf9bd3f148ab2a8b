"""When a walk may stop (:meth:`cocarry.wpg.generator.WalkingPatternGenerator._capturable`):
its forward motion must be slow enough to be caught over feet side by side, and its DCM
must lie sideways between the feet. The sideways sway itself, which on a wide stance and
narrow soles is fast (a G1: up to 0.44 m/s in the closed loop), does not keep it
stepping: judged on the speed's norm, a walk on the G1 could stop only at the turns of
its sway."""

import math

import numpy as np
import pytest

from cocarry.robot.model import load_robot
from cocarry.run.runner import walking_params
from cocarry.wpg.standalone import make_generator


@pytest.fixture(scope="module")
def params():
    return walking_params(load_robot("g1"))  # 0.24 m stance, 7 cm soles, CoM at 0.67 m


def _swaying(params, v_world_mps: tuple[float, float], y_world_m: float = 0.0, landed: int = 2):
    """A G1 generator whose model CoM sits between its feet at ``y_world_m`` [m], moving
    at ``v_world_mps`` [m/s], ``landed`` steps into its walk."""
    generator = make_generator("follower", params)
    generator._state[0] = np.array([generator._state[0][0], y_world_m])
    generator._state[1] = np.asarray(v_world_mps, dtype=float)
    generator.machine.steps_landed += landed
    return generator


def test_a_fast_sideways_sway_with_the_dcm_between_the_feet_may_stop(params) -> None:
    omega = math.sqrt(9.81 / params.robot.com_height_m)
    bound_m = params.stop_capture_fraction * params.robot.zmp_half_length_m
    sway = 0.3
    assert sway / omega > 2.0 * bound_m  # beyond the bound the speed's norm was held to
    assert _swaying(params, (0.0, sway))._capturable()
    assert _swaying(params, (0.0, -sway))._capturable()
    # before a step of the walk has landed there is no sway: the motion counts in full
    assert not _swaying(params, (0.0, sway), landed=0)._capturable()


def test_a_dcm_beyond_the_feet_sideways_keeps_the_walk_stepping(params) -> None:
    # the CoM over the left foot (0.12 m out), still swinging out at 0.3 m/s: its DCM is
    # 8 cm beyond the sole's centre, outside the ZMP box around both feet
    assert not _swaying(params, (0.0, 0.3), y_world_m=0.12)._capturable()
    assert not _swaying(params, (0.0, -0.3), y_world_m=-0.12)._capturable()


def test_a_fast_forward_motion_keeps_the_walk_stepping(params) -> None:
    omega = math.sqrt(9.81 / params.robot.com_height_m)
    bound_m = params.stop_capture_fraction * params.robot.zmp_half_length_m
    slow, fast = 0.9 * bound_m * omega, 1.1 * bound_m * omega
    assert _swaying(params, (slow, 0.0))._capturable()
    assert not _swaying(params, (fast, 0.0))._capturable()
    assert not _swaying(params, (-fast, 0.1))._capturable()


def test_a_stop_step_lands_out_far_enough_to_hold_the_dcm_forecast(params) -> None:
    """The stop step lands beside the stance foot at the nominal distance, or further out
    when the DCM forecast after its landing lies beyond the landed sole's ZMP box; never
    beyond the largest feet distance."""
    from cocarry.wpg.timing import FootPose, WalkingStateMachine

    robot = params.robot
    stance = FootPose(0.8, -0.17, 0.0)
    machine = WalkingStateMachine(robot, params.timing, {"left": stance, "right": stance})
    nominal = machine.stop_pose(stance, "left")
    assert nominal.y_m - stance.y_m == pytest.approx(robot.feet_distance_m)
    # a forecast within reach of the nominal landing's ZMP box: no change
    machine.stop_capture_m = (0.8, stance.y_m + robot.feet_distance_m + robot.zmp_half_width_m)
    assert machine.stop_pose(stance, "left").y_m == pytest.approx(nominal.y_m)
    # 3 cm beyond it: the landing moves out 3 cm, its box's edge on the forecast
    far_y = stance.y_m + robot.feet_distance_m + robot.zmp_half_width_m + 0.03
    machine.stop_capture_m = (0.8, far_y)
    wide = machine.stop_pose(stance, "left")
    assert wide.y_m + robot.zmp_half_width_m == pytest.approx(far_y)
    assert wide.x_m == pytest.approx(stance.x_m)
    # far beyond: the largest feet distance
    machine.stop_capture_m = (0.8, stance.y_m + 1.0)
    widest = machine.stop_pose(stance, "left")
    assert widest.y_m - stance.y_m == pytest.approx(robot.feet_distance_max_m)
    # mirrored for a right stop step
    left_stance = FootPose(0.8, 0.07, 0.0)
    machine.stop_capture_m = (0.8, left_stance.y_m - 1.0)
    right = machine.stop_pose(left_stance, "right")
    assert left_stance.y_m - right.y_m == pytest.approx(robot.feet_distance_max_m)
