"""Sustained forces (ref. [33]), the carried weight of eq. 3, and bad inputs."""

import logging

import numpy as np
import pytest
from wpg_helpers import assert_steps_in_bounds

import cocarry.wpg.mpc as mpc_module
from cocarry.errors import InvalidValueError
from cocarry.wpg import LeaderPath, VelocitySegment, WalkingParams
from cocarry.wpg.profiles import ForceProfile, constant_profile, load_profile
from cocarry.wpg.standalone import make_generator, simulate, summarise

PARAMS = WalkingParams()


def test_force_growing_to_150_n_is_held_in_balance() -> None:
    profile = load_profile("ramp_150")
    assert profile.h[:, 0].max() == 150.0
    log = simulate(make_generator("follower", PARAMS), profile, 18.0)
    summary = summarise(log, PARAMS.robot.max_lean_m)
    assert log.wrench[-1, 0] == pytest.approx(150.0)
    assert summary["qp_failures"] == 0
    assert not summary["balance_lost"]
    # the ZMP stays in its box (margins included) with the true, ramping force
    assert summary["zmp_violation_max_m"] < 1e-3
    # under 150 N the CoM trails the ZMP by about c_z f / (m g) (eq. 3)
    lean = PARAMS.robot.com_height_m * 150.0 / (PARAMS.robot.mass_kg * 9.81)
    late = log.t_s > 16.0
    gap = (log.p_world_zmp_measured - log.p_world_com)[late, 0].mean()
    assert gap == pytest.approx(lean, rel=0.15)
    assert_steps_in_bounds(log, PARAMS.robot)


def _standing_push(f_z: float) -> tuple[float, float]:
    """Max ZMP excursion and steady CoM lean of a standing robot pushed by 40 N."""
    still = LeaderPath((VelocitySegment(0.0, 0.0, 1.0),))
    gen = make_generator("leader", PARAMS, path=still)
    knots = np.array([0.0, 0.5, 0.6, 5.0])
    h = np.zeros((4, 6))
    h[:, 2] = f_z
    h[2:, 0] = 40.0
    log = simulate(gen, ForceProfile("push", knots, h), 5.0)
    assert log.qp_failures == 0 and log.zmp_violation_measured_m.max() < 1e-3
    centre = log.box_centre[0, 0]
    return float(np.abs(log.p_world_zmp_measured[:, 0] - centre).max()), float(
        centre - log.p_world_com[-1, 0]
    )


def test_a_carried_weight_reduces_the_zmp_shift_of_a_horizontal_force() -> None:
    shift_free, lean_free = _standing_push(0.0)
    shift_loaded, lean_loaded = _standing_push(-300.0)  # a 30 kg load on the robot
    weight = PARAMS.robot.mass_kg * 9.81
    assert lean_free == pytest.approx(0.87 * 40.0 / weight, rel=0.05)
    assert lean_loaded == pytest.approx(0.87 * 40.0 / (weight + 300.0), rel=0.05)
    assert lean_loaded < 0.8 * lean_free
    assert shift_loaded < shift_free


def test_a_force_no_zmp_can_balance_is_rejected_at_setup() -> None:
    too_strong = constant_profile(np.array([400.0, 0, 0, 0, 0, 0]), name="shove")
    with pytest.raises(InvalidValueError, match="max_lean_m"):
        too_strong.check_balanceable(PARAMS.robot)
    lifting = constant_profile(np.array([0.0, 0, 1000.0, 0, 0, 0]), name="lift")
    with pytest.raises(InvalidValueError, match="fz"):
        lifting.check_balanceable(PARAMS.robot)
    load_profile("ramp_150").check_balanceable(PARAMS.robot)  # ref. [33] is fine


def test_online_updates_flag_bad_wrenches_and_never_raise(caplog) -> None:
    gen = make_generator("follower", PARAMS)
    with caplog.at_level(logging.WARNING):
        ref = gen.update(np.array([400.0, 0, 0, 0, 0, 0]))
        assert "not balanceable" in ref.qp.reason
        ref = gen.update(np.array([np.nan, 0, 0, 0, 0, 0]))
        assert "unusable wrench" in ref.qp.reason
        ref = gen.update(np.array([0, 0, 2000.0, 0, 0, 0]))
        assert "lifts the robot" in ref.qp.reason
    assert ref.qp.ok and np.all(np.isfinite(ref.p_world_com))
    assert any("wrench" in r.message for r in caplog.records)


def test_a_failed_qp_gives_a_flagged_fallback_from_the_previous_plan(monkeypatch, caplog) -> None:
    gen = make_generator("follower", PARAMS)
    refs = [gen.update(np.array([10.0, 0, 0, 0, 0, 0])) for _ in range(300)]
    real = mpc_module.daqp.solve

    def failing(*args, **kwargs):
        x, fval, _, info = real(*args, **kwargs)
        return x, fval, -1, info

    monkeypatch.setattr(mpc_module.daqp, "solve", failing)
    with caplog.at_level(logging.WARNING):
        bad = [gen.update(np.array([10.0, 0, 0, 0, 0, 0])) for _ in range(10)]
    assert all(r.qp.fallback and not r.qp.ok and "infeasible" in r.qp.status for r in bad)
    assert "previous plan" in caplog.text
    monkeypatch.setattr(mpc_module.daqp, "solve", real)
    good = gen.update(np.array([10.0, 0, 0, 0, 0, 0]))
    assert good.qp.ok and not good.qp.fallback
    # the fallback continued the last plan: no jump in the CoM reference
    p = np.array([r.p_world_com for r in [*refs[-3:], *bad, good]])
    v = np.array([r.v_world_com for r in [*refs[-3:], *bad, good]])
    assert np.abs(np.diff(p, axis=0)).max() < 0.5 * PARAMS.timing.control_period_s
    assert np.abs(np.diff(v, axis=0)).max() < 2.0 * PARAMS.timing.control_period_s


def test_an_error_inside_the_mpc_is_a_flagged_fallback_too(monkeypatch) -> None:
    gen = make_generator("follower", PARAMS)
    for _ in range(100):
        gen.update(np.array([10.0, 0, 0, 0, 0, 0]))

    def broken(*args, **kwargs):
        raise np.linalg.LinAlgError("singular")

    monkeypatch.setattr(gen.mpc, "solve", broken)
    ref = gen.update(np.array([10.0, 0, 0, 0, 0, 0]))
    assert ref.qp.fallback and "singular" in ref.qp.reason
    assert np.all(np.isfinite(ref.p_world_com))


def test_a_fast_growing_vertical_load_never_breaks_the_linear_predictor() -> None:
    gen = make_generator("follower", PARAMS, predictor="linear")
    for k in range(200):  # f_z ramps up at 2 m g per second: extrapolation past m g
        ref = gen.update(np.array([5.0, 0, 2.0 * 885.0 * min(k * 0.005, 0.2), 0, 0, 0]))
    assert np.all(np.isfinite(ref.p_world_com)) and ref.qp.ok


def test_an_infeasible_qp_names_the_zmp_constraints_it_cannot_meet() -> None:
    from cocarry.wpg.mpc import WalkingMpc
    from cocarry.wpg.timing import SupportBox

    gen = make_generator("follower", PARAMS)
    calls = []
    solve = gen.mpc.solve

    def spy(*args, **kwargs):
        calls.append(args)
        return solve(*args, **kwargs)

    gen.mpc.solve = spy
    for _ in range(3):
        gen.update(np.zeros(6))
    args = list(calls[-1])
    # the next tick's ZMP 1 m to the side, while the next sample's stays under the feet:
    # both depend on the first jerk only, so no jerk satisfies both
    args[7] = SupportBox(np.array([0.0, 1.0]), 0.0, 0.001, 0.001)
    result = WalkingMpc(PARAMS).solve(*args)
    assert not result.ok and "infeasible" in result.status
    assert result.diagnosis and any("next tick" in d or "sample 1 " in d for d in result.diagnosis)
    assert "violated if softened" in result.status


def _sideways(force_n: float, ramp_s: float) -> ForceProfile:
    """A sideways force on a standing robot, ramped in over ``ramp_s`` (0: at once)."""
    t = np.array([0.0, max(ramp_s, 1e-3), 30.0])
    h = np.zeros((3, 6))
    h[1:, 1] = force_n
    return ForceProfile(name="sideways", t_s=t, h=h)


@pytest.mark.parametrize(
    ("force_n", "ramp_s", "steps"), [(60.0, 0.0, False), (150.0, 3.0, False), (200.0, 0.0, True)]
)
def test_a_standing_robot_steps_only_when_no_lean_can_hold_the_force(force_n, ramp_s, steps):
    """A standing leader with no path (it does not mean to walk) under a sideways force.
    A steady force is held by leaning (eq. 3: 0.87 m x 150 N / 885 N = 15 cm of lean),
    60 N even at once; 200 N at once moves the point that would hold the DCM still out
    of the stance faster than a lean follows, and it steps toward the force."""
    gen = make_generator("leader", PARAMS, path=LeaderPath.straight(0.0, 30.0))
    log = simulate(gen, _sideways(force_n, ramp_s), 5.0)
    assert log.qp_failures == 0
    assert bool(log.touchdowns) is steps
    if steps:  # the left foot, on the side the force pushes to, lands farther out
        outward = [p.y_m for _, side, p in log.touchdowns if side == "left"]
        assert max(outward) > log.initial_feet["left"].y_m + 0.05
        assert gen._outside_stance() is None  # and its feet now hold it
    else:  # it leaned into the force, its ZMP within the stance
        assert log.p_world_com[-1, 1] < -0.5 * 0.87 * force_n / (PARAMS.robot.mass_kg * 9.81)
        assert log.zmp_violation_measured_m[round(1.0 / 0.005) :].max() < 1e-6
