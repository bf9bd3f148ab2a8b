"""The follower's impedance (eq. 16-17) in a loop with a simulated partner, MPC alone.

The partner is the simulation's human model (body admittance M_h, B_h towards its
intended velocity, hand spring on the grip); the grip rides on the generator's CoM
reference. The loop feeds the generator as the closed-loop runner does: the force
itself to the impedance, its gait-cycle average to the ZMP model and the decisions.
"""

import dataclasses

import numpy as np
import pytest

from cocarry.errors import InvalidValueError
from cocarry.sim.human import HumanParams, HumanPartner, PathSegment
from cocarry.wpg import Impedance, WalkingParams, WalkingPatternGenerator
from cocarry.wpg.params import MpcWeights

FOLLOWER = dataclasses.replace(
    WalkingParams(),
    impedance=Impedance(mass_kg=30.0, damping_ns_per_m=4.0),
    follower_deadzone_n=0.25,
    weights=MpcWeights(follower=0.0, follower_track=50.0),
)
"""The closed-loop runner's follower: a light impedance whose trajectory the MPC tracks."""
DT = FOLLOWER.timing.control_period_s
GRIP_OFFSET_M = np.array([1.5, 0.0, 0.9])


def _walk_with_partner(
    params: WalkingParams, damping: float, mass: float, speed: float, walk_s: float
) -> dict[str, np.ndarray]:
    gen = WalkingPatternGenerator(params)
    human = HumanPartner(
        HumanParams(admittance_mass_kg=mass, admittance_damping_n_s_per_m=damping),
        (PathSegment(speed, 0.0, walk_s), PathSegment(0.0, 0.0, 4.0)),
        GRIP_OFFSET_M,
        np.pi,
        1.3,
    )
    window: list[np.ndarray] = []
    ticks = round(2 * params.timing.step_period_s / DT)
    p_grip, v_grip = GRIP_OFFSET_M.copy(), np.zeros(3)
    rows: dict[str, list] = {k: [] for k in ("t", "v_human", "v_intent", "force", "violation")}
    for k in range(round((walk_s + 4.0) / DT)):
        t = k * DT
        force = human.step(t, DT, p_grip, v_grip)[:2]
        window = [*window[-(ticks - 1) :], force]
        pull = np.mean(window, axis=0)
        ref = gen.update(np.r_[pull, 0.0, 0.0, 0.0, 0.0], f_world_pull=pull, f_world_follower=force)
        p_grip = GRIP_OFFSET_M + np.r_[ref.p_world_com[:2], 0.0]
        v_grip = np.r_[ref.v_world_com[:2], 0.0]
        rows["t"].append(t)
        # along its path (+x): the sideways jiggle the robot's sway gives a light partner
        # through its stiff hand is no progress
        rows["v_human"].append(human.v_world_body_mps[0])
        rows["v_intent"].append(np.linalg.norm(human.intent(t)))
        rows["force"].append(force[0])
        rows["violation"].append(ref.zmp_bounds.violation_m(ref.p_world_zmp))
    return {k: np.array(v) for k, v in rows.items()}


@pytest.mark.parametrize(
    ("damping", "mass", "speed"),
    [(30.0, 2.0, 0.1), (30.0, 20.0, 0.2), (60.0, 5.0, 0.1), (60.0, 20.0, 0.2), (120.0, 20.0, 0.03)],
)
def test_a_light_follower_lets_its_partner_walk_at_its_pace(
    damping: float, mass: float, speed: float
) -> None:
    log = _walk_with_partner(FOLLOWER, damping, mass, speed, 8.0)
    t, walking = log["t"], log["v_intent"] > 0
    ratio = log["v_human"][walking].mean() / log["v_intent"][walking].mean()
    steady = log["v_human"][(t > 4.0) & (t < 8.0)].mean() / speed
    # the paper's damper (B = 100 N s/m) lets a 60 N s/m partner reach 0.375 of its pace;
    # against B the steady pace is (B_h v - deadzone) / (B_h + B): 0.81-0.95 of it here
    imp = FOLLOWER.impedance
    expected = (damping * speed - FOLLOWER.follower_deadzone_n) / (
        (damping + imp.damping_ns_per_m) * speed
    )
    assert steady >= 0.95 * expected
    assert ratio >= (0.8 if damping >= 60.0 else 0.7)  # the start takes a second or two
    # pulling a newton or so along its path (the paper's damper: 5-6 N)
    assert abs(log["force"][walking & (t > 2.0)].mean()) <= 1.5
    # no oscillation that grows: the last walking second is as calm as the pace asks
    assert log["v_human"][walking & (t > 7.0)].max() < 1.1 * speed
    assert log["violation"].max() < 1e-9  # the planned ZMP stays in its support
    # the partner stops: so does the robot, within a few seconds
    assert np.abs(log["v_human"][t > 11.0]).max() < 0.03


def test_a_partner_too_soft_for_the_trigger_never_starts_the_walk() -> None:
    """30 N s/m at 0.03 m/s pulls at most 0.9 N: under the paper's 1 N trigger."""
    log = _walk_with_partner(FOLLOWER, 30.0, 2.0, 0.03, 8.0)
    assert np.abs(log["v_human"]).max() < 0.01


def test_the_paper_damper_drags_the_partner() -> None:
    log = _walk_with_partner(WalkingParams(), 60.0, 5.0, 0.1, 8.0)
    walking = log["v_intent"] > 0
    ratio = log["v_human"][walking].mean() / log["v_intent"][walking].mean()
    assert ratio < 0.5


def test_the_virtual_mass_bounds_the_follower_acceleration() -> None:
    gen = WalkingPatternGenerator(FOLLOWER)
    speeds = []
    for _ in range(400):
        gen.update(np.array([60.0, 0.0, 0.0, 0.0, 0.0, 0.0]))
        speeds.append(gen.v_world_follower[0])
    accel = np.diff(speeds) / DT
    assert accel.max() <= FOLLOWER.follower_accel_max_mps2 + 1e-9
    fwd, _, _ = FOLLOWER.robot.max_speeds_mps(FOLLOWER.timing.step_period_s)
    assert max(speeds) <= FOLLOWER.follower_speed_fraction * fwd + 1e-6


def test_a_force_inside_the_deadzone_does_not_move_the_follower() -> None:
    gen = WalkingPatternGenerator(FOLLOWER)
    for _ in range(400):
        ref = gen.update(np.array([1.5, 0.0, 0.0, 0.0, 0.0, 0.0]), f_world_follower=[0.2, 0.1])
    assert ref.walking  # the pull of 1.5 N starts the walk
    assert np.linalg.norm(gen.v_world_follower) == 0.0


@pytest.mark.parametrize(
    ("name", "value"),
    [
        ("follower_accel_max_mps2", 0.0),
        ("follower_speed_time_s", -1.0),
        ("follower_deadzone_n", -0.1),
        ("follower_moving_mps", float("nan")),
    ],
)
def test_bad_follower_parameters_name_themselves(name: str, value: float) -> None:
    with pytest.raises(InvalidValueError, match=name):
        dataclasses.replace(WalkingParams(), **{name: value})


def _lateral_speed(params: WalkingParams, f_world: np.ndarray) -> float:
    """Mean CoM velocity sideways from 4 s to 12 s under a constant pull [m/s]."""
    gen = WalkingPatternGenerator(params)
    y = []
    for _ in range(2400):
        ref = gen.update(np.r_[f_world, 0.0, 0.0, 0.0, 0.0])
        assert ref.qp.ok
        assert ref.zmp_bounds.violation_m(ref.p_world_zmp) < 1e-9
        y.append(ref.p_world_com[1])
    return (y[-1] - y[800]) / 8.0


def test_the_follower_walks_sideways_and_diagonally_without_turning() -> None:
    _, _, side = FOLLOWER.robot.max_speeds_mps(FOLLOWER.timing.step_period_s)
    bound = FOLLOWER.follower_speed_fraction * side
    # a partner pulling sideways, or at 30 deg: the feet stay parallel, the steps widen
    assert _lateral_speed(FOLLOWER, np.array([0.0, 3.0])) > 0.6 * bound
    assert _lateral_speed(FOLLOWER, np.array([2.6, 1.5])) > 0.6 * bound
    # eq. 17 weighed at every sample keeps the feet together under the same pull
    per_sample = dataclasses.replace(FOLLOWER, weights=MpcWeights())
    assert abs(_lateral_speed(per_sample, np.array([0.0, 3.0]))) < 0.01


@pytest.mark.parametrize(("damping", "mass", "speed"), [(30.0, 20.0, 0.2), (60.0, 5.0, 0.1)])
def test_solved_at_40_hz_the_follower_reacts_as_when_solved_every_tick(
    damping: float, mass: float, speed: float
) -> None:
    """The sampled mode (cocarry.run.runner.MPC_SOLVE_PERIOD_S tells what it did in the
    closed loop): the plan sampled between solves gives the partner the same pace, and
    its ZMP leaves the support by at most a few tenths of a millimetre (the wrench
    changes between solves)."""
    timing = dataclasses.replace(FOLLOWER.timing, solve_period_s=0.025)
    sampled = _walk_with_partner(
        dataclasses.replace(FOLLOWER, timing=timing), damping, mass, speed, 8.0
    )
    every = _walk_with_partner(FOLLOWER, damping, mass, speed, 8.0)
    t = every["t"]
    steady = (t > 4.0) & (t < 8.0)
    pace = sampled["v_human"][steady].mean()
    assert pace == pytest.approx(every["v_human"][steady].mean(), rel=0.005)
    # the reaction: the partner's speed over the start, tick by tick, within 3 mm/s
    start = t < 4.0
    assert np.abs(sampled["v_human"][start] - every["v_human"][start]).max() < 0.003
    assert sampled["violation"].max() < 2e-4
