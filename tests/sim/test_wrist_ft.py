"""Wrist F/T sensors: calibration, compensation, and the wrench at the CoM (eq. 3's h)."""

import numpy as np
import pinocchio as pin
import pytest

from cocarry.demos.hold import HoldSummary, run_hold
from cocarry.errors import InvalidValueError
from cocarry.estimation.wrist_ft import (
    HandLoad,
    LowPassFilter,
    calibrate_hand_load,
    external_wrench_on_hand,
    model_hand_load,
    shift_wrench,
)
from cocarry.interface import WristReading
from cocarry.robot import SIDES, load_robot
from cocarry.sim.world import World, WorldConfig


@pytest.fixture(scope="module")
def at_rest() -> HoldSummary:
    return run_hold("talos", "box", duration_s=3.0)


@pytest.fixture(scope="module")
def pulled() -> HoldSummary:
    return run_hold("talos", "box", duration_s=4.0, pull_n=20.0)


def test_calibrated_hand_weight_is_the_simulated_subtree(at_rest: HoldSummary) -> None:
    world = World(WorldConfig())
    for side in SIDES:
        body = world.model.body(world.elements.hand_bodies[side]).id
        truth_n = world.model.body_subtreemass[body] * 9.81
        assert at_rest.hand_weights_n[side] == pytest.approx(truth_n, rel=0.01)


def test_wrists_carry_the_robot_share_of_the_weight(at_rest: HoldSummary) -> None:
    # the human holds part of the 15 N box; the robot's hands carry the rest
    assert at_rest.object_weight_n == pytest.approx(15.0)
    assert 0.0 < at_rest.human_vertical_force_n < at_rest.object_weight_n
    assert abs(at_rest.share_error_n) < 0.5
    # the load pulls the robot down: f_z at the CoM is minus the robot's share
    assert at_rest.wrench_at_com[2] == pytest.approx(-at_rest.robot_share_n, abs=0.5)
    assert abs(at_rest.wrench_at_com[0]) < 1.0
    assert at_rest.max_tilt_deg < 2.0


def test_human_pull_appears_at_the_com_with_its_sign(pulled: HoldSummary) -> None:
    # the human, ahead of the robot (+x), pulls 20 N forward: h_x = +20 N
    assert pulled.human_pull_x_n == pytest.approx(20.0, abs=1.0)
    assert pulled.wrench_at_com[0] == pytest.approx(pulled.human_pull_x_n, abs=1.0)
    assert abs(pulled.share_error_n) < 0.5
    # a forward pull at hand height pitches the robot forward: positive moment about y
    assert pulled.wrench_at_com[4] > 0.0


def test_calibration_recovers_a_known_hand() -> None:
    rng = np.random.default_rng(1)
    mass, com = 1.3, np.array([0.01, -0.02, -0.08])
    readings, rotations = [], []
    for _ in range(5):
        R = np.linalg.qr(rng.normal(size=(3, 3)))[0]
        R *= np.sign(np.linalg.det(R))
        f_hand = -mass * (R.T @ np.array([0, 0, -9.81]))
        readings.append(
            WristReading(
                force_n=f_hand + np.array([0.5, -0.2, 0.1]), torque_nm=np.cross(com, f_hand) + 0.03
            )
        )
        rotations.append(R)
    load = calibrate_hand_load(readings, rotations, with_offsets=True)
    assert load.mass_kg == pytest.approx(mass, rel=1e-9)
    np.testing.assert_allclose(load.com_sensor_m, com, atol=1e-9)
    np.testing.assert_allclose(load.force_offset_n, [0.5, -0.2, 0.1], atol=1e-9)
    # an empty hand reads no external wrench after compensation
    wrench = external_wrench_on_hand(readings[0], rotations[0], load)
    np.testing.assert_allclose(wrench, 0.0, atol=1e-9)


def test_shift_wrench_moves_the_moment() -> None:
    w = shift_wrench(np.array([0, 0, -10.0, 0, 0, 0]), np.array([1.0, 0, 0]), np.zeros(3))
    np.testing.assert_allclose(w, [0, 0, -10, 0, 10, 0])


def test_low_pass_filter_passes_dc_and_cuts_noise() -> None:
    lp = LowPassFilter(cutoff_hz=5.0, sample_period_s=0.005, size=1)
    lp.reset(np.zeros(1))
    step = [lp(np.array([3.0]))[0] for _ in range(400)]
    assert step[-1] == pytest.approx(3.0, abs=1e-9)  # unit DC gain
    assert max(step) < 3.0 * 1.06  # second-order Butterworth: about 4 % overshoot
    rng = np.random.default_rng(2)
    noisy = [lp(np.array([3.0 + rng.normal()]))[0] for _ in range(10000)]
    assert np.mean(noisy) == pytest.approx(3.0, abs=0.05)
    assert np.std(noisy) < 0.3  # white noise of std 1 through a 5 Hz / 100 Hz-Nyquist filter
    with pytest.raises(InvalidValueError, match="cutoff_hz"):
        LowPassFilter(cutoff_hz=150.0, sample_period_s=0.005, size=1)


def test_hand_load_weight() -> None:
    assert HandLoad(0.7136, np.zeros(3), np.zeros(3), np.zeros(3)).weight_n == pytest.approx(
        7.0, abs=1e-3
    )


def test_model_hand_is_the_simulated_subtree() -> None:
    """The calibration's prior: the hand beyond the sensor from the robot model's
    inertias agrees with MuJoCo's body subtree, mass and CoM in the sensor frame."""
    robot = load_robot("talos")
    world = World(WorldConfig())
    m, d = world.model, world.data
    for side in SIDES:
        prior = model_hand_load(robot, side)
        root = m.body(world.elements.hand_bodies[side]).id
        bodies = [b for b in range(m.nbody) if _descends(m, b, root)]
        mass = sum(m.body_mass[b] for b in bodies)
        assert prior.mass_kg == pytest.approx(mass, rel=1e-3)
        com_world = sum(m.body_mass[b] * d.xipos[b] for b in bodies) / mass
        T = robot.frame_pose(world.read().q, f"{side}_wrist_ft")
        np.testing.assert_allclose(prior.com_sensor_m, T.actInv(com_world), atol=1e-4)


def _descends(model, body: int, root: int) -> bool:
    while body > 0:
        if body == root:
            return True
        body = model.body_parentid[body]
    return False


@pytest.mark.parametrize("seed", range(4))
def test_standing_calibration_keeps_the_prior_where_the_readings_say_nothing(seed: int) -> None:
    """Standing still, the readings excite the CoM's along-gravity direction only
    through a sway of a few millidegrees: it keeps the model's value instead of
    amplifying the sensor noise (a plain least squares put the CoM 0.1-0.8 m away,
    differently for every noise seed); the directions across gravity come from the
    readings, whatever the prior says there."""
    rng = np.random.default_rng(seed)
    mass, com = 1.28, np.array([0.006, -0.003, -0.078])
    prior = com + np.array([0.01, -0.01, 0.0])  # the model wrong across gravity only
    readings, rotations = [], []
    for _ in range(40):
        R = pin.exp3(rng.normal(0.0, 5e-5, 3))  # a settling sway of about 3 mdeg [rad]
        f_hand = -mass * (R.T @ np.array([0, 0, -9.81]))
        readings.append(
            WristReading(
                force_n=f_hand + rng.normal(0.0, 0.02, 3),
                torque_nm=np.cross(com, f_hand) + rng.normal(0.0, 0.002, 3),
            )
        )
        rotations.append(R)
    load = calibrate_hand_load(readings, rotations, prior_com_sensor_m=prior)
    assert load.mass_kg == pytest.approx(mass, rel=1e-3)
    np.testing.assert_allclose(load.com_sensor_m, com, atol=1e-3)


def test_the_sideways_low_pass_slows_only_the_sideways_force_and_the_yaw_torque() -> None:
    """A 10 N step on every axis: the forward force, f_z and the roll and pitch torques
    pass at once; the sideways force and the yaw torque rise with the 0.3 Hz filter; the
    heading turns the frame (at 90 deg, world x is sideways)."""
    import math

    from cocarry.estimation.wrist_ft import SidewaysLowPass

    step = np.full(6, 10.0)
    for heading, sideways_axis in ((0.0, 1), (math.pi / 2, 0)):
        filt = SidewaysLowPass(0.3, 0.005)
        filt(np.zeros(6), heading)  # at rest
        first = filt(step, heading)
        forward_axis = 1 - sideways_axis
        assert abs(first[forward_axis] - 10.0) < 1e-9
        assert np.allclose(first[[2, 3, 4]], 10.0)
        assert abs(first[sideways_axis]) < 0.1 and abs(first[5]) < 0.1
        for _ in range(round(0.5 / 0.005)):
            half_second = filt(step, heading)
        assert 0.5 < half_second[sideways_axis] < 6.0  # still rising after 0.5 s
        for _ in range(round(5.0 / 0.005)):
            settled = filt(step, heading)
        assert np.allclose(settled, step, atol=0.05)
