"""Leader (eq. 19-22), blend (eq. 47) and role switching."""

import itertools

import numpy as np
import pytest
from wpg_helpers import assert_steps_in_bounds, max_jump

from cocarry.wpg import LeaderPath, VelocitySegment, WalkingParams
from cocarry.wpg.profiles import constant_profile, load_profile
from cocarry.wpg.standalone import make_generator, simulate

PARAMS = WalkingParams()


@pytest.fixture(scope="module")
def alone():
    path = LeaderPath.straight(0.1, 30.0)
    return simulate(make_generator("leader", PARAMS, path=path), load_profile("none"), 10.0)


def test_leader_walks_at_the_reference_speed_without_a_partner(alone) -> None:
    log = alone
    window = (log.t_s >= 2.6) & (log.t_s < 10.0)  # after the start, whole steps
    v = log.v_world_com[window].mean(axis=0)
    assert v[0] == pytest.approx(0.1, rel=0.05)
    assert abs(v[1]) < 0.005
    assert log.qp_failures == 0
    assert log.zmp_violation_m.max() < 1e-9
    # alone, the leader barely relies on a wrench it would not get (eq. 21)
    assert log.zmp_violation_measured_m.max() < 1e-3
    assert_steps_in_bounds(log, PARAMS.robot)


@pytest.mark.parametrize("resist_n", [-20.0, -80.0])
def test_resisting_partner_keeps_the_wrench_variables_in_bounds(resist_n: float) -> None:
    path = LeaderPath.straight(0.1, 30.0)
    gen = make_generator("leader", PARAMS, path=path)
    log = simulate(gen, constant_profile(np.array([resist_n, 0, -100.0, 0, 0, 0])), 4.0)
    bounds = PARAMS.wrench_bounds
    wrench = log.leader_wrench  # [n_y, f_x, n_x, f_y]
    assert np.all(np.isfinite(wrench))
    assert np.abs(wrench[:, [1, 3]]).max() <= bounds.force_n + 1e-6
    assert np.abs(wrench[:, [0, 2]]).max() <= bounds.torque_nm + 1e-6
    assert log.qp_failures == 0
    assert log.zmp_violation_m.max() < 1e-9
    fx = wrench[len(wrench) // 2 :, 1]
    if resist_n > -bounds.force_n:  # within bounds: the model keeps the partner's force
        assert np.median(fx) == pytest.approx(resist_n, abs=2.0)
    else:  # beyond: saturated at the bound
        assert np.median(fx) == pytest.approx(-bounds.force_n, abs=1e-3)


def test_a_braced_leaders_model_takes_the_whole_force_beyond_its_bounds() -> None:
    """Braced (the force monitor), the wrench bounds hold the felt wrench: the model's
    ZMP is eq. 3's with the partner's 80 N, as the robot's, not with 40 N."""
    gen = make_generator("leader", PARAMS, path=LeaderPath.straight(0.0, 30.0))
    gen.braced = True
    log = simulate(gen, constant_profile(np.array([-80.0, 0, -100.0, 0, 0, 0])), 4.0)
    fx = log.leader_wrench[len(log.leader_wrench) // 2 :, 1]
    assert np.median(fx) == pytest.approx(-80.0, abs=1.0)
    assert log.qp_failures == 0
    assert log.zmp_violation_measured_m[round(2.0 / 0.005) :].max() < 1e-6
    gen.braced = False
    assert not gen.mpc.bounds_hold_prediction


@pytest.fixture(scope="module")
def switch():
    """Follower pulled at 10 N for 6 s, then leader going back 0.2 m in 10 s (paper Fig. 12)."""
    gen = make_generator("follower", PARAMS)
    profile = load_profile("constant_pull")
    first = simulate(gen, profile, 6.0, keep_references=True)
    p_switch = first.p_world_com[-1].copy()
    gen.set_role("leader", path=LeaderPath((VelocitySegment(-0.02, 0.0, 10.0),)))
    second = simulate(gen, profile, 12.0, keep_references=True)
    return first, second, p_switch


def test_role_switch_mid_walk_keeps_the_com_reference_continuous(switch) -> None:
    first, second, _ = switch
    dt = PARAMS.timing.control_period_s
    p = np.vstack((first.p_world_com, second.p_world_com))
    v = np.vstack((first.v_world_com, second.v_world_com))
    a = np.vstack((first.a_world_com, second.a_world_com))
    i = len(first.t_s)
    # across the switch tick, the same bounds as anywhere else
    assert np.abs(p[i] - p[i - 1]).max() < 0.5 * dt
    assert np.abs(v[i] - v[i - 1]).max() < 2.0 * dt
    assert max_jump(a[i - 5 : i + 5]) < 5.0 * max_jump(a[: i - 5])
    assert first.qp_failures == 0 and second.qp_failures == 0
    assert second.zmp_violation_m.max() < 1e-9
    assert second.references[0].role == "leader"


def test_leader_after_the_switch_follows_its_path_back(switch) -> None:
    _, second, p_switch = switch
    # the path ends 0.2 m behind the switch point; the robot stops near it
    final = second.p_world_com[-1]
    assert final[0] - p_switch[0] == pytest.approx(-0.2, abs=0.06)
    assert second.references[-1].mode == "standing"


def test_blend_lies_between_follower_and_leader() -> None:
    path = LeaderPath.straight(0.04, 30.0)
    profile = load_profile("constant_pull")  # the follower alone would walk at 0.1 m/s
    log = simulate(make_generator("blend", PARAMS, leader_weight=0.5, path=path), profile, 8.0)
    window = (log.t_s >= 4.0) & (log.t_s < 8.0)
    v = log.v_world_com[window, 0].mean()
    assert 0.045 < v < 0.095
    assert log.qp_failures == 0
    assert log.zmp_violation_m.max() < 1e-9


def test_leader_stops_where_its_path_stops_and_walks_again() -> None:
    path = LeaderPath(
        (
            VelocitySegment(0.1, 0.0, 4.0),
            VelocitySegment(0.0, 0.0, 5.0),  # a stop
            VelocitySegment(0.1, 0.0, 4.0),
        )
    )
    log = simulate(make_generator("leader", PARAMS, path=path), load_profile("none"), 14.0)
    landed = np.array([t for t, _, _ in log.touchdowns])
    assert np.sum(landed < 4.5) >= 4 and np.sum(landed > 8.0) >= 4
    # stands during the stop (a foot past half its swing when the path's end comes into
    # view lands where the plan has it, then the stop step: by 5.0 s)
    assert not np.any((landed > 5.05) & (landed < 7.4))
    pause = (log.t_s > 6.2) & (log.t_s < 7.2)
    assert np.abs(log.v_world_com[pause]).max() < 0.01
    assert log.p_world_com[pause, 0].mean() == pytest.approx(0.4, abs=0.03)
    assert log.qp_failures == 0 and log.zmp_violation_m.max() < 1e-9


def test_leader_turns_its_feet_with_the_path_turn_not_with_its_direction() -> None:
    # 3 s straight, then a quarter circle to the left in 7 s: the facing turns with it
    path = LeaderPath(
        (VelocitySegment(0.1, 0.0, 3.0), VelocitySegment(0.1, 0.0, 7.0, turn_rad=np.pi / 2))
    )
    log = simulate(make_generator("leader", PARAMS, path=path), load_profile("none"), 11.0)
    yaws = np.array([pose.yaw_rad for _, _, pose in log.touchdowns])
    limit = PARAMS.robot.max_turn_per_step_rad
    assert np.all(np.abs(np.diff(np.concatenate(([0.0], yaws)))) <= limit + 1e-12)
    assert yaws[-1] == pytest.approx(np.pi / 2, abs=1e-9)
    # the CoM went round the arc: radius 0.7 / (pi / 2) = 0.446 m about (0.3, 0.446)
    radius = 0.7 / (np.pi / 2)
    end = path.sample(np.array([10.0]), np.zeros(2)).p_world_com[0]
    assert end == pytest.approx([0.3 + radius, radius], abs=1e-9)
    assert log.p_world_com[-1, :2] == pytest.approx(end + log.p_world_com[0, :2], abs=0.05)
    assert log.qp_failures == 0 and log.zmp_violation_m.max() < 1e-9
    assert_steps_in_bounds(log, PARAMS.robot)  # in each rotated preceding-foot frame


def test_a_sideways_path_walks_sideways_without_turning() -> None:
    # a carry's leader walks where the path goes and keeps facing its partner
    path = LeaderPath((VelocitySegment(0.04, np.pi / 2, 6.0),))
    log = simulate(make_generator("leader", PARAMS, path=path), load_profile("none"), 8.5)
    yaws = np.array([pose.yaw_rad for _, _, pose in log.touchdowns])
    assert len(yaws) >= 6 and np.all(yaws == 0.0)
    # sideways steps are short (the feet distance bounds): it lags the 0.24 m path
    assert 0.12 < log.p_world_com[-1, 1] - log.p_world_com[0, 1] < 0.26
    assert np.abs(log.p_world_com[:, 0]).max() < 0.01
    assert log.qp_failures == 0 and log.zmp_violation_m.max() < 1e-9


def test_a_halted_leader_stops_and_its_path_waits_until_resumed() -> None:
    """The safe state's halt: a leader stops at the end of its step and stands, its path
    clock stopped; after resume it walks on at the path's speed, with no jump."""
    path = LeaderPath.straight(0.1, 30.0)
    gen = make_generator("leader", PARAMS, path=path)
    profile = load_profile("none")
    walking = simulate(gen, profile, 4.0)
    gen.halt()
    halted = simulate(gen, profile, 4.0, keep_references=True)
    gen.resume()
    resumed = simulate(gen, profile, 6.0, keep_references=True)
    assert walking.qp_failures == halted.qp_failures == resumed.qp_failures == 0
    # within two steps' time the feet are side by side and the CoM comes to rest
    step_s = PARAMS.timing.single_support_s + PARAMS.timing.transition_s
    late = halted.t_s >= halted.t_s[0] + 2.0 * step_s + 1.0
    assert not any(r.walking for r, keep in zip(halted.references, late, strict=True) if keep)
    assert np.abs(halted.v_world_com[late]).max() < 0.005
    assert halted.zmp_violation_m.max() < 1e-9
    # resumed: the path goes on from where it stopped, continuously
    dt = PARAMS.timing.control_period_s
    p = np.vstack((halted.p_world_com, resumed.p_world_com))
    assert np.abs(np.diff(p, axis=0)).max() < 0.5 * dt
    window = resumed.t_s >= resumed.t_s[0] + 2.0
    assert resumed.v_world_com[window, 0].mean() == pytest.approx(0.1, rel=0.1)
    assert any(r.walking for r in resumed.references)


def _stop_and_go(params: WalkingParams):
    """A leader at 0.18 m/s that stops dead after 0.9 s, for 1.6 s, then walks on."""
    path = LeaderPath(
        (
            VelocitySegment(0.18, 0.0, 0.9),
            VelocitySegment(0.0, 0.0, 1.6),
            VelocitySegment(0.18, 0.0, 0.9),
        )
    )
    return simulate(make_generator("leader", params, path=path), load_profile("none"), 6.0)


def test_a_fast_leader_stops_only_once_it_can() -> None:
    """The walk stops (feet side by side) only when the CoM's capture offset fits the
    final stance: otherwise it keeps stepping while it slows down, its ZMP in bounds."""
    log = _stop_and_go(PARAMS)
    omega = np.sqrt(9.81 / PARAMS.robot.com_height_m)
    speed = np.linalg.norm(log.v_world_com, axis=1)
    standing = np.array([s == "double" for s in log.support])
    assert log.zmp_violation_m.max() < 1e-6
    assert log.qp_failures == 0
    # whenever the walk has stopped (double support after the last landing of a walk),
    # the CoM is slow enough to be caught over the feet
    last_landing = max(t for t, _, _ in log.touchdowns)
    rest = (log.t_s > last_landing + 0.2) & standing
    assert rest.any()
    assert (
        speed[rest].max() / omega <= PARAMS.stop_capture_fraction * PARAMS.robot.zmp_half_length_m
    )
    assert speed[-1] < 0.01  # at rest at the end


def _stop_offsets_m(log) -> list[float]:
    """Largest capture offset |v| / omega while standing after each stop of a walk [m]."""
    omega = np.sqrt(9.81 / PARAMS.robot.com_height_m)
    speed = np.linalg.norm(log.v_world_com, axis=1)
    standing = np.array([s == "double" for s in log.support])
    times = [t for t, _, _ in log.touchdowns] + [np.inf]
    out = []
    for t0, t1 in itertools.pairwise(times):
        rest = standing & (log.t_s > t0 + 0.2) & (log.t_s < t1)
        if rest.any() and t1 - t0 > 0.85:  # a stop, not the transition of a step
            out.append(float(speed[rest].max() / omega))
    return out


def test_without_the_capture_check_the_walk_stops_fast() -> None:
    """With the check all but off, the walk stops after two steps with the CoM's capture
    offset beyond the bound: what tipped a shoulder-box leader over its final stance."""
    import dataclasses

    bound = PARAMS.stop_capture_fraction * PARAMS.robot.zmp_half_length_m
    unchecked = _stop_offsets_m(
        _stop_and_go(dataclasses.replace(PARAMS, stop_capture_fraction=100.0))
    )
    checked = _stop_offsets_m(_stop_and_go(PARAMS))
    assert max(unchecked) > bound
    assert checked and max(checked) <= bound
