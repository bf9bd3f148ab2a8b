"""The simulated human partner: intention, admittance, and the force it logs."""

import math

import numpy as np
import pinocchio as pin
import pytest

from cocarry.control.posture import PostureHoldController
from cocarry.errors import InvalidValueError
from cocarry.robot import load_robot
from cocarry.sim.human import HumanParams, HumanPartner, PathSegment, path_velocity
from cocarry.sim.objects import get_object
from cocarry.sim.world import HumanSetup, World, WorldConfig
from cocarry.spatial import turned_rad

WALK = (PathSegment(0.1, 0.0, 10.0), PathSegment(0.0, 0.0, 5.0))  # 1 m at 0.1 m/s, then stop


def test_path_velocity_segments() -> None:
    np.testing.assert_allclose(path_velocity(WALK, 5.0), [0.1, 0.0])
    np.testing.assert_allclose(path_velocity(WALK, 12.0), [0.0, 0.0])
    np.testing.assert_allclose(path_velocity(WALK, 99.0), [0.0, 0.0])
    np.testing.assert_allclose(
        path_velocity((PathSegment(0.2, np.pi / 2, 1.0),), 0.5), [0.0, 0.2], atol=1e-12
    )


def test_a_turning_segment_turns_the_walk_and_the_facing() -> None:
    # a quarter circle to the left in 10 s at 0.1 m/s, then a stop
    corner = (PathSegment(0.1, 0.0, 10.0, turn_rad=np.pi / 2), PathSegment(0.0, 0.0, 5.0))
    np.testing.assert_allclose(path_velocity(corner, 0.0), [0.1, 0.0], atol=1e-12)
    np.testing.assert_allclose(path_velocity(corner, 9.999999), [0.0, 0.1], atol=1e-6)
    assert turned_rad(corner, 5.0) == pytest.approx(np.pi / 4)
    assert turned_rad(corner, 99.0) == pytest.approx(np.pi / 2)
    human = HumanPartner(
        HumanParams(), corner, np.array([1.0, 0.0, 0.9]), heading_rad=0.0, object_mass_kg=1.0
    )
    hand_from_body = human.p_world_hand_m[:2] - human.p_world_body_m
    body0 = human.p_world_body_m.copy()
    dt = 0.001
    for i in range(15000):
        # a grip that goes wherever the hand goes, at the hand's velocity (the body's,
        # plus the turn carrying the hand round the body's centre)
        rate = np.pi / 2 / 10.0 if i * dt < 10.0 else 0.0
        offset = human.p_world_hand_m[:2] - human.p_world_body_m
        v = np.append(human.v_world_body_mps + rate * np.array([-offset[1], offset[0]]), 0.0)
        human.step(i * dt, dt, human.p_world_hand_m, v)
    assert human.heading_rad == pytest.approx(np.pi / 2)
    # the hand turned with the body: now on its left
    turned = human.p_world_hand_m[:2] - human.p_world_body_m
    np.testing.assert_allclose(turned, [-hand_from_body[1], hand_from_body[0]], atol=1e-9)
    # round the arc of radius 1 / (pi / 2), within the admittance's lag
    radius = 1.0 / (np.pi / 2)
    np.testing.assert_allclose(human.p_world_body_m - body0, [radius, radius], atol=0.03)


def test_a_grip_that_follows_a_turning_hand_feels_only_the_weight() -> None:
    # a quarter turn on the spot in 10 s: the hand goes round the body's centre; a grip
    # moving with it (position and velocity) leaves the hand's spring and damper idle
    spin = (PathSegment(0.0, 0.0, 10.0, turn_rad=np.pi / 2),)
    params = HumanParams()
    human = HumanPartner(
        params, spin, np.array([1.0, 0.0, 0.9]), heading_rad=0.0, object_mass_kg=1.0
    )
    dt = 0.001
    rate = np.pi / 2 / 10.0
    for i in range(1, 9000):
        offset = human.p_world_hand_m[:2] - human.p_world_body_m
        # where the hand will be once the body has turned this step, and its velocity
        turn = turned_rad(spin, i * dt) - turned_rad(spin, (i - 1) * dt)
        c, s = np.cos(turn), np.sin(turn)
        grip = human.p_world_hand_m.copy()
        grip[:2] = human.p_world_body_m + np.array(
            [c * offset[0] - s * offset[1], s * offset[0] + c * offset[1]]
        )
        v_grip = np.zeros(3)
        v_grip[:2] = rate * np.array(
            [-grip[1] + human.p_world_body_m[1], grip[0] - human.p_world_body_m[0]]
        )
        force = human.step(i * dt, dt, grip, v_grip)
        np.testing.assert_allclose(force[:2], 0.0, atol=1e-6)
    assert human.heading_rad == pytest.approx(rate * 8.999, abs=1e-3)


def test_unresisted_human_walks_its_path() -> None:
    params = HumanParams()
    human = HumanPartner(
        params, WALK, np.array([1.0, 0.0, 0.9]), heading_rad=np.pi, object_mass_kg=1.0
    )
    start = human.p_world_hand_m.copy()
    dt = 0.001
    for i in range(15000):
        # a grip that goes wherever the hand goes: only the weight share is felt
        force = human.step(i * dt, dt, human.p_world_hand_m, np.append(human.v_world_body_mps, 0.0))
        np.testing.assert_allclose(force, [0.0, 0.0, params.weight_share * 9.81], atol=1e-9)
    assert human.p_world_hand_m[0] - start[0] == pytest.approx(1.0, abs=0.01)
    assert np.linalg.norm(human.v_world_body_mps) < 1e-3


def test_human_drags_an_anchored_object_with_its_admittance() -> None:
    """The object slides on a viscous anchor (damping b_a); the human walks 1 m at 0.1 m/s
    and stops. Admittance theory: the object moves at v = B_h v_i / (B_h + b_a) and the
    human's force is f = b_a v = B_h (v_i - v_body)."""
    b_anchor = 100.0
    params = HumanParams(admittance_damping_n_s_per_m=100.0)
    robot = load_robot("talos")
    world = World(
        WorldConfig(object_anchor_damping_n_s_per_m=b_anchor),
        get_object("box"),
        pin.SE3(np.eye(3), np.array([1.6, 0.0, 0.9])),
        HumanSetup(params, WALK),
    )
    controller = PostureHoldController(robot, robot.q_reference)
    human = world.human
    assert human is not None
    x0 = world.object_pose().translation[0]
    for _ in range(round(15.0 / world.config.control_period_s)):
        world.send(controller.command())
        world.step()
    logged = human.log.arrays()
    t, f = logged["time_s"], logged["force_on_object_n"]
    v_body, v_int = logged["v_world_body_mps"], logged["v_intent_mps"]
    walking = (t > 2.0) & (t < 10.0)
    v_expected = (
        params.admittance_damping_n_s_per_m * 0.1 / (params.admittance_damping_n_s_per_m + b_anchor)
    )
    f_expected = b_anchor * v_expected
    assert np.mean(f[walking, 0]) == pytest.approx(f_expected, rel=0.05)
    # the logged force is the admittance's: f = B_h (v_i - v_body) at steady state
    admittance_force = params.admittance_damping_n_s_per_m * (
        v_int[walking, 0] - v_body[walking, 0]
    )
    np.testing.assert_allclose(f[walking, 0], admittance_force, atol=0.3)
    # the object's end moved with it, then everything stopped and the pull vanished
    moved = world.object_pose().translation[0] - x0
    assert moved == pytest.approx(v_expected * 10.0, rel=0.1)
    stopped = t > 12.0
    assert np.all(np.abs(f[stopped, 0]) < 0.5)
    assert np.all(np.abs(v_body[stopped, 0]) < 0.01)
    # the human supports its share of the weight throughout
    assert np.mean(f[walking, 2]) == pytest.approx(params.weight_share * 15.0, abs=0.5)


def test_bad_human_parameters() -> None:
    with pytest.raises(InvalidValueError, match="weight_share"):
        HumanParams(weight_share=1.5)
    with pytest.raises(InvalidValueError, match="duration_s"):
        PathSegment(0.1, 0.0, 0.0)


def _follow(human: HumanPartner, seconds: float, yaw_rad: float, t0: float = 0.0) -> float:
    """Advance a human whose grip sits on its hand at rest, the object at ``yaw_rad``."""
    dt = 0.002
    steps = round(seconds / dt)
    for i in range(steps):
        hand = human.p_world_hand_m.tolist()
        human.advance(t0 + i * dt, dt, hand, [0.0, 0.0, 0.0], object_yaw_rad=yaw_rad)
    return t0 + steps * dt


def test_a_following_human_turns_with_the_object_about_its_hand() -> None:
    # no intention of its own: it follows, and turns with the table it holds
    still = (PathSegment(0.0, 0.0, 30.0),)
    human = HumanPartner(
        HumanParams(), still, np.array([1.0, 0.0, 0.9]), heading_rad=np.pi, object_mass_kg=8.0
    )
    t = _follow(human, 1.0, 0.0)
    # within the 5 deg dead band it does not turn
    t = _follow(human, 2.0, np.radians(4.0), t)
    assert human.heading_rad == pytest.approx(np.pi)
    hand = human.p_world_hand_m.copy()
    body = human.p_world_body_m.copy()
    # the object turned 30 deg: the human turns back to its facing on it, at 30 deg/s
    t = _follow(human, 0.5, np.radians(30.0), t)
    assert human.heading_rad == pytest.approx(np.pi + np.radians(15.0), abs=np.radians(0.1))
    t = _follow(human, 1.5, np.radians(30.0), t)
    assert human.heading_rad == pytest.approx(np.pi + np.radians(30.0), abs=np.radians(0.5))
    # about its hand: the hand stayed, the body swung round it
    np.testing.assert_allclose(human.p_world_hand_m, hand, atol=1e-6)
    swung = human.p_world_body_m - hand[:2]
    assert np.linalg.norm(swung) == pytest.approx(np.linalg.norm(body - hand[:2]))
    assert np.degrees(np.arctan2(swung[1], swung[0])) == pytest.approx(30.0, abs=0.5)


def test_a_leading_human_turns_only_with_its_path() -> None:
    walk = (PathSegment(0.1, 0.0, 30.0),)
    human = HumanPartner(
        HumanParams(), walk, np.array([1.0, 0.0, 0.9]), heading_rad=np.pi, object_mass_kg=8.0
    )
    _follow(human, 3.0, np.radians(30.0))
    assert human.heading_rad == pytest.approx(np.pi)
    # nor does a follower told not to
    off = HumanParams(follow_turn_deadband_rad=None)
    human = HumanPartner(off, (PathSegment(0.0, 0.0, 30.0),), np.array([1.0, 0.0, 0.9]), np.pi, 8.0)
    _follow(human, 3.0, np.radians(30.0))
    assert human.heading_rad == pytest.approx(np.pi)


def test_the_follow_turn_dead_band_is_checked() -> None:
    for bad in (0.0, math.pi):
        with pytest.raises(InvalidValueError, match=r"follow_turn_deadband_rad.*\(0, pi\)"):
            HumanParams(follow_turn_deadband_rad=bad)
    with pytest.raises(InvalidValueError, match="follow_turn_rate_radps"):
        HumanParams(follow_turn_rate_radps=-1.0)
