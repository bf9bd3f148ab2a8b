"""The first step of a walk waits until it can capture the DCM (wpg.timing.step_captures)."""

import math

import numpy as np
import pytest

from cocarry.errors import InvalidValueError
from cocarry.wpg import WalkingParams
from cocarry.wpg.params import GRAVITY_MPS2, TimingParams
from cocarry.wpg.profiles import ForceProfile
from cocarry.wpg.standalone import make_generator, simulate, summarise
from cocarry.wpg.timing import FootPose, WalkingStateMachine, step_captures

ROBOT = WalkingParams().robot
OMEGA = math.sqrt(GRAVITY_MPS2 / ROBOT.com_height_m)
PERIOD = TimingParams().single_support_s
LEFT = FootPose(0.0, 0.5 * ROBOT.feet_distance_m)


def _captures(dcm_y: float, dcm_x: float = 0.0, stance: FootPose = LEFT) -> bool:
    return step_captures(np.array([dcm_x, dcm_y]), stance, "right", ROBOT, PERIOD, OMEGA)


def test_a_dcm_near_the_stance_foot_is_captured_and_one_between_the_feet_is_not() -> None:
    assert _captures(LEFT.y_m)  # over the stance foot: it can stand on it
    assert _captures(LEFT.y_m + 0.03)  # a little outward: the ZMP holds it there
    assert _captures(LEFT.y_m - 0.04)  # a little toward the swing side: the step catches it
    # midway: even with the ZMP at the stance box's inner edge the DCM runs away to the
    # swing side faster than the longest step
    assert not _captures(0.0)


def test_a_dcm_far_toward_the_swing_side_or_beyond_the_stance_foot_is_not() -> None:
    # a step of the nominal width catches a DCM that lands in its box: under a ZMP held
    # in the stance box the DCM grows by exp(omega T) on the way there
    grow = math.exp(OMEGA * PERIOD)
    hy = ROBOT.zmp_half_width_m
    edge = LEFT.y_m - (ROBOT.feet_distance_m + hy + (grow - 1.0) * hy) / grow
    assert _captures(edge + 1e-4)
    assert not _captures(edge - 1e-4)
    assert not _captures(LEFT.y_m + 0.15)  # outward of the stance: no step reaches it
    assert not _captures(0.0, dcm_x=0.3)  # far ahead of the longest step


def test_the_check_turns_with_the_stance_foot() -> None:
    turned = FootPose(0.0, 0.0, math.pi / 2)  # the stance's left is world -x
    # toward the swing side is world +x: 4 cm that way is caught, 8 cm is not
    assert step_captures(np.array([0.04, 0.0]), turned, "right", ROBOT, PERIOD, OMEGA)
    assert not step_captures(np.array([0.08, 0.0]), turned, "right", ROBOT, PERIOD, OMEGA)
    assert not step_captures(np.array([0.0, 0.3]), turned, "right", ROBOT, PERIOD, OMEGA)


def _sideways_push(force_n: float, delay_s: float) -> tuple[dict, float]:
    """A standing follower pushed sideways (toward -y) by a force ramped in over 0.5 s."""
    params = WalkingParams(timing=TimingParams(first_step_delay_max_s=delay_s))
    h = np.zeros((4, 6))
    h[2:, 1] = -force_n
    profile = ForceProfile("sideways", np.array([0.0, 0.5, 1.0, 8.0]), h)
    log = simulate(make_generator("follower", params), profile, 8.0)
    first_touchdown = log.touchdowns[0][0] if log.touchdowns else math.inf
    return summarise(log, params.robot.max_lean_m), first_touchdown


def test_a_sideways_push_toward_the_swing_side_waits_for_the_lean() -> None:
    held, first = _sideways_push(30.0, 1.0)
    assert not held["balance_lost"]
    assert held["qp_failures"] == 0
    assert held["steps"] >= 4
    # the fixed timing lifts the right foot 0.3 s after the walk starts: too early to lean
    lost, first_fixed = _sideways_push(30.0, 0.0)
    assert lost["balance_lost"]
    assert first >= first_fixed + 0.1 - 1e-9  # one sample later, at least


@pytest.mark.parametrize("delay_s", [-0.1, 0.05])
def test_a_delay_that_is_not_whole_samples_is_refused(delay_s: float) -> None:
    with pytest.raises(InvalidValueError, match="first_step_delay_max_s"):
        TimingParams(first_step_delay_max_s=delay_s)


def _machine(timing: TimingParams) -> WalkingStateMachine:
    feet = {"left": LEFT, "right": FootPose(0.0, -LEFT.y_m)}
    return WalkingStateMachine(ROBOT, timing, feet)


def test_a_second_walk_stopped_before_its_first_lift_off_stands_again() -> None:
    machine = _machine(TimingParams())
    machine.start("right")
    while machine.steps_landed < 1:
        machine.advance(None)
    machine.stop()
    while machine.mode != "standing":
        machine.advance(None)
    landed = machine.steps_landed
    machine.start("right")  # the second walk
    assert machine.before_first_lift_off
    assert machine.postpone_first_lift_off() == TimingParams().ticks_per_sample
    machine.stop()  # before its first foot lifts: no stop step to take
    assert machine.mode == "standing"
    assert machine.steps_landed == landed
    assert machine.postpone_first_lift_off() == 0  # only while walking


def test_a_long_transition_is_opened_up_to_the_next_sample_end() -> None:
    timing = TimingParams(transition_s=0.2, initial_double_support_s=0.4)
    machine = _machine(timing)
    machine.start("right")
    while machine.tick < machine.lift_off_tick - 1:
        machine.advance(None)
    delay = machine.postpone_first_lift_off()
    # the tick is back before the ZMP binds to the stance foot, on a sample boundary
    assert machine.tick < machine.support_start
    assert machine.support_start % timing.ticks_per_sample == 0
    assert delay == 2 * timing.ticks_per_sample
