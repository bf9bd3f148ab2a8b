"""Closed-loop carrying runs (issue 4): the shipped scenarios in MuJoCo, short versions
(front-wrap-box's full one: its short walk would not show a walk that runs away), and
the safe state reached by human input and by a lasting QP failure.

Each test runs a whole scenario (grasp, lift, carry, place, release) and asserts
on its summary: physics and outcomes, not "it ran".
"""

import dataclasses

import numpy as np
import pytest

from cocarry.carry.feasibility import InfeasibleGraspError, require_feasible
from cocarry.carry.fsm import CarryState
from cocarry.carry.scenario import ScriptedEvent, load_scenario
from cocarry.robot import load_robot
from cocarry.run.metrics import SATURATED_RATIO
from cocarry.run.report import summarize
from cocarry.run.runner import QP_FAILURE_S, CarryRun, RunOptions, RunResult


@pytest.fixture(scope="module")
def stretcher() -> tuple[RunResult, dict]:
    result = CarryRun(load_scenario("stretcher", short=True), RunOptions()).run()
    return result, summarize(result)


def test_stretcher_follower_completes_without_falling(stretcher: tuple[RunResult, dict]) -> None:
    _, summary = stretcher
    assert summary["completed"] is True
    assert summary["fell"] is False
    assert summary["object_dropped"] is False
    assert summary["zmp_in_support_fraction"] >= 0.99
    assert summary["fsm_states"][:5] == ["start", "pregrasp", "squeeze", "hold_lift", "hold_stand"]
    assert summary["fsm_states"][-3:] == ["hold_place", "release", "done"]
    assert summary["steps"] >= 4


def test_stretcher_follower_walks_only_when_pulled(stretcher: tuple[RunResult, dict]) -> None:
    result, _ = stretcher
    starts = [
        e
        for e in result.fsm_log
        if e["target"] == str(CarryState.HOLD_WALK_DOUBLE)
        and e["source"] == str(CarryState.HOLD_STAND)
    ]
    assert starts and all("partner pulls" in str(e["cause"]) for e in starts)
    s = result.signals
    pull = np.linalg.norm(s.array("pull"), axis=1)
    state = s.array("state")
    first_walk = int(np.argmax(state == list(CarryState).index(CarryState.HOLD_WALK_DOUBLE)))
    # the paper's trigger: walking starts once the pull exceeds 1 N
    assert pull[first_walk - 1] > 1.0 or pull[first_walk] > 1.0
    # and the robot stood, not stepping, before the carry started
    assert not np.any(s.array("walking")[: first_walk - 10])


def test_stretcher_load_is_shared_and_follows_the_human(stretcher: tuple[RunResult, dict]) -> None:
    result, summary = stretcher
    # the paper measured about half of the weight on the robot (Sec. VI-B)
    assert 0.3 <= summary["load_share_robot"] <= 0.7
    # the robot ended up where the human led it: forward, as far as the object moved
    s = result.signals
    carried = s.array("object")[-1, 0] - s.array("object")[0, 0]
    assert carried > 0.1
    assert summary["distance_walked_m"] > 0.5 * carried


def test_stretcher_follower_is_not_dragged(stretcher: tuple[RunResult, dict]) -> None:
    _, summary = stretcher
    # the partner walks near its intended pace (against the paper's 100 N s/m damper a
    # 60 N s/m partner reaches 0.375 of it; the short run's 2.4 s walks are mostly the
    # start), pulling a few newtons at most
    assert summary["partner_speed_ratio"] >= 0.6
    assert summary["partner_effort_mean_n"] <= 5.0


def test_side_carry_is_refused_before_the_run() -> None:
    with pytest.raises(InfeasibleGraspError) as err:
        require_feasible(load_scenario("side-carry"))
    assert "side-carry" in str(err.value)


def _run(name: str, short: bool = True) -> tuple[RunResult, dict]:
    result = CarryRun(load_scenario(name, short=short), RunOptions()).run()
    return result, summarize(result)


def test_table_follower_completes() -> None:
    _, summary = _run("table")
    assert summary["completed"] is True and summary["fell"] is False
    assert summary["object_dropped"] is False
    assert summary["zmp_in_support_fraction"] >= 0.99
    assert 0.3 <= summary["load_share_robot"] <= 0.7
    assert summary["qp_failures"] == 0


def test_role_switch_mid_walk_then_leads_backwards() -> None:
    result, summary = _run("role-switch")
    assert summary["completed"] is True and summary["fell"] is False
    switch = next(e for e in result.fsm_log if e["kind"] == "role" and e["target"] == "leader")
    s = result.signals
    t, state = s.array("t"), s.array("state")
    k = int(np.searchsorted(t, float(switch["time_s"])))
    walking = [
        list(CarryState).index(c)
        for c in (
            CarryState.HOLD_WALK_DOUBLE,
            CarryState.HOLD_WALK_LEFT,
            CarryState.HOLD_WALK_RIGHT,
        )
    ]
    assert state[k] in walking  # the switch happens mid-walk
    com_ref = s.array("com_ref")[:, :2]
    jumps = np.linalg.norm(np.diff(com_ref, axis=0), axis=1)
    # continuous CoM reference: no step larger than a 0.2 m/s motion covers in one tick
    assert np.max(jumps[k - 40 : k + 40]) < 0.2 * 0.005
    # after the switch the robot leads backwards (the short path: 0.02 m/s for 3 s, of
    # which the leader's tracking (eq. 19) covers part before the run ends)
    x_switch = com_ref[k, 0]
    x_min_after = float(np.min(com_ref[k:, 0]))
    forward_peak = float(np.max(com_ref[k:, 0]))
    assert x_min_after < forward_peak - 0.02
    assert x_switch - 0.15 < x_min_after


def test_sustained_pushes_and_pulls_are_balanced() -> None:
    result, summary = _run("sustained-force")
    assert summary["completed"] is True and summary["fell"] is False
    assert summary["zmp_in_support_fraction"] >= 0.99
    # the partner pulled and pushed up to 40 N, and the wrist sensors saw it at the CoM
    h_x = result.signals.array("h")[:, 0]
    assert np.max(h_x) > 35.0 and np.min(h_x) < -35.0


def test_bucket_one_hand_follower_completes_and_shares_the_load() -> None:
    result, summary = _run("bucket")
    assert summary["completed"] is True and summary["fell"] is False
    assert summary["object_dropped"] is False
    assert summary["zmp_in_support_fraction"] >= 0.99
    assert summary["steps"] >= 4
    # one robot hand and one human hand on the bar: about half each
    assert 0.3 <= summary["load_share_robot"] <= 0.7
    # put down on the trestle, not let go in the air: the trestle took the weight
    placed = next(e for e in result.fsm_log if e["target"] == str(CarryState.RELEASE))
    assert "support carries" in str(placed["cause"]) or "back down" in str(placed["cause"])


def test_shoulder_box_leader_completes_at_its_path_speed() -> None:
    """The shoulder-box scenario end to end: grasped with the shoulder, lifted by standing
    up, carried as leader at the path's speed, put down on its brackets, released."""
    result, summary = _run("shoulder-box")
    sc = result.scenario
    assert summary["completed"] is True
    assert summary["fell"] is False and summary["object_dropped"] is False
    assert summary["zmp_in_support_fraction"] >= 0.99
    assert summary["fallbacks"] == 0
    states = summary["fsm_states"]
    for state in ("squeeze", "hold_lift", "hold_walk_right", "hold_place", "release", "done"):
        assert state in states
    assert "safe" not in states
    # the leader walks its own path, its length within 10 %, the human following, and
    # the interaction force stays inside the leader's bounds. (Its mean speed from the
    # first walking tick to the last counts the stop: 0.079 m/s on a 0.1 m/s path since
    # a walk no longer stops late in a swing, which takes one step more to stop in this
    # 4-step walk; 0.093 m/s on the full 11-step one.)
    length = sum(abs(s.speed_mps) * s.duration_s for s in sc.leader_path)
    assert abs(summary["distance_walked_m"] - length) <= 0.1 * length
    speed = max(abs(s.speed_mps) for s in sc.leader_path)
    assert summary["mean_walking_speed_mps"] >= 0.7 * speed
    assert summary["max_interaction_force_n"] <= sc.role.leader_max_force_n
    assert summary["leader_fraction"] > 0.99
    # the wrists do not carry a body grasp's load: no share is claimed
    assert summary["load_share_robot"] is None
    placed = next(e for e in result.fsm_log if e["target"] == str(CarryState.RELEASE))
    assert "support carries" in str(placed["cause"])
    # issue 16: no joint torque at its effort limit, from the logged actuator torques (the
    # only shipped short scenario where none saturates; measured 0.64 of the limit at most)
    _assert_no_joint_saturates(result)
    assert summary["effort_saturated_fraction"] == 0.0


def _assert_no_joint_saturates(result: RunResult) -> None:
    """Every logged ``|tau|`` stays under SATURATED_RATIO of its joint's effort limit."""
    robot = load_robot(result.robot)
    ratio_max = np.max(np.abs(result.signals.array("tau")) / robot.effort_limits_nm, axis=0)
    saturated = {
        robot.joint_names[i]: round(float(ratio_max[i]), 3)
        for i in np.flatnonzero(ratio_max >= SATURATED_RATIO)
    }
    assert not saturated, f"joints at their effort limits (largest |tau| / limit): {saturated}"


def test_the_partner_spring_turned_on_couples_while_carrying_and_the_leader_completes() -> None:
    """The partner's spring in the ZMP model (off by default) turned on by a scenario's
    [gains.wpg]: the generator couples it while the robot holds the box, the shoulder-box
    leader still walks its path and completes, and after the release it is uncoupled."""
    sc = load_scenario("shoulder-box", short=True)
    gains = {"wpg": {"partner_stiffness.lateral_n_per_m": 400.0}, "wbc": {}}
    run = CarryRun(dataclasses.replace(sc, gains=gains), RunOptions())
    assert run.wpg.params.partner_stiffness.lateral_n_per_m == 400.0
    coupled_ticks = 0
    original = run.wpg.update

    def counting_update(*args, **kwargs):
        nonlocal coupled_ticks
        coupled_ticks += run.wpg.partner_coupled
        return original(*args, **kwargs)

    run.wpg.update = counting_update
    result = run.run()
    summary = summarize(result)
    assert summary["completed"] is True and summary["fell"] is False
    assert summary["object_dropped"] is False
    length = sum(abs(s.speed_mps) * s.duration_s for s in sc.leader_path)
    assert abs(summary["distance_walked_m"] - length) <= 0.1 * length
    assert coupled_ticks * run.dt > 2.0  # [s] coupled over the carry
    assert run.wpg.partner_coupled is False  # released


def test_front_wrap_box_hugs_lifts_leads_and_places() -> None:
    """front-wrap-box end to end, its full version (18 s simulated; the short one's three
    steps would not show a walk that runs away after seven): the chest and both forearms
    press the box, it comes up with them, the robot leads its 0.8 m path at the path's
    speed and puts it down."""
    result, summary = _run("front-wrap-box", short=False)
    sc = result.scenario
    assert summary["completed"] is True
    assert summary["fell"] is False and summary["object_dropped"] is False
    assert summary["zmp_in_support_fraction"] >= 0.99
    assert summary["fallbacks"] == 0
    assert "safe" not in summary["fsm_states"]
    assert summary["steps"] >= 8
    speed = max(abs(s.speed_mps) for s in sc.leader_path)
    assert abs(summary["mean_walking_speed_mps"] - speed) <= 0.1 * speed
    assert summary["max_interaction_force_n"] <= sc.role.leader_max_force_n
    assert summary["leader_fraction"] > 0.99
    squeezed = next(e for e in result.fsm_log if e["target"] == str(CarryState.HOLD_LIFT))
    assert "at every grasp frame" in str(squeezed["cause"])
    placed = next(e for e in result.fsm_log if e["target"] == str(CarryState.RELEASE))
    assert "support carries" in str(placed["cause"])
    # no wrist feels a hugged box; the centroidal observer on the feet does: while
    # walking, the wrench at the CoM carries the robot's share of its weight (15 N, the
    # partner holding the other half) and the partner it drags behind
    walking = result.signals.array("walking").ravel() > 0
    h = result.signals.array("h")[walking].mean(axis=0)
    weight = sc.object.mass_kg * 9.81
    assert -weight < h[2] < -0.25 * weight
    assert h[0] < 0.0


def test_front_wrap_uturn_leads_a_u_turn_and_the_partner_turns_with_it() -> None:
    """The robot leads a 180 deg arc with the box hugged (issue 12): its body, the box and
    the partner who follows all turn by it, and the walk keeps its pace along the arc."""
    result, summary = _run("front-wrap-uturn")
    sc = result.scenario
    assert summary["completed"] is True
    assert summary["fell"] is False and summary["object_dropped"] is False
    assert summary["zmp_in_support_fraction"] >= 0.99
    assert summary["fallbacks"] == 0 and "safe" not in summary["fsm_states"]
    turn = sum(seg.turn_deg for seg in sc.leader_path)
    assert turn == pytest.approx(180.0)
    # the robot faces where its path turned it (within 10 deg), and so does its partner
    assert abs(summary["robot_turned_deg"] - turn) <= 10.0
    assert summary["heading_gap_deg"] <= 10.0
    # the box turned with the robot all along (no slip in the arms)
    assert abs(summary["object_turned_deg"] - summary["robot_turned_deg"]) <= 5.0
    assert summary["object_gap_max_deg"] <= 10.0
    # the pace along the arc: the short path walks 0.1 m/s, its start and stop included
    # (12 % under on this short version, 8 % on the full one)
    assert 0.085 <= summary["mean_path_speed_mps"] <= 0.105
    assert summary["max_interaction_force_n"] <= sc.role.leader_max_force_n
    # the partner walked round with it: it ends on the far side of the start
    body = result.signals.array("human_body")
    assert body[-1, 0] < body[0, 0] - 1.0


def test_a_stop_halts_the_leader_mid_walk_and_resume_walks_on() -> None:
    """Human input "stop" mid-walk sends the FSM to its safe state: the leader stops at
    the end of its step and stands (it does not walk on along its path); "resume" takes
    it back, and the carry completes."""
    stop_s, resume_s = 6.8, 9.5  # the short shoulder-box walks from about 5.8 s
    sc = load_scenario("shoulder-box", short=True)
    sc = dataclasses.replace(
        sc, events=(ScriptedEvent(stop_s, "stop"), ScriptedEvent(resume_s, "resume"))
    )
    result = CarryRun(sc, RunOptions()).run()
    summary = summarize(result)
    safe = next(e for e in result.fsm_log if e["target"] == str(CarryState.SAFE))
    assert "stop" in str(safe["cause"]) and safe["source"].startswith("hold_walk")
    s = result.signals
    t, walking, com = s.array("t"), s.array("walking"), s.array("com")
    halted = (t > stop_s + 1.0) & (t < resume_s)  # the step under way has ended
    assert not np.any(walking[halted])
    assert np.ptp(com[halted, 0]) < 0.02  # standing, not drifting along the path
    assert np.any(walking[t > resume_s])
    assert summary["completed"] is True and summary["fell"] is False
    assert summary["object_dropped"] is False


def test_a_lasting_qp_failure_sends_the_fsm_to_its_safe_state() -> None:
    """The whole-body QP failing mid-walk (its fallback command injected for 0.2 s) is a
    QP failure once it lasts QP_FAILURE_S: the FSM goes to its safe state, the walk
    halts, and the robot stands without falling."""
    run = CarryRun(load_scenario("shoulder-box", short=True), RunOptions(duration_s=10.0))
    step = run.wbc.step
    fail_from_s, fail_to_s = 6.8, 7.0

    def failing(problem, targets=None, measured=None):
        if fail_from_s <= run.world.time_s < fail_to_s:
            return run.wbc._fallback(problem, None, "injected by the test")
        return step(problem, targets, measured)

    run.wbc.step = failing  # type: ignore[method-assign]
    result = run.run()
    safe = next(e for e in result.fsm_log if e["target"] == str(CarryState.SAFE))
    assert "whole-body QP failure" in str(safe["cause"])
    assert fail_from_s + QP_FAILURE_S - 0.01 <= float(safe["time_s"]) <= fail_to_s
    t, walking = result.signals.array("t"), result.signals.array("walking")
    assert not np.any(walking[t > fail_to_s + 1.0])
    assert result.fell is False and result.completed is False


def test_blend_role_walks_with_its_partner() -> None:
    """The blended role (eq. 47) in closed loop: both carriers mean to walk forward; the
    robot walks with the partner, the interaction force within the leader's bound."""
    result, summary = _run("blend")
    assert summary["completed"] is True and summary["fell"] is False
    assert summary["zmp_in_support_fraction"] >= 0.99
    assert result.fsm_log and any(str(e["target"]) == "hold_walk_double" for e in result.fsm_log)
    s = result.signals
    assert s.array("object")[-1, 0] - s.array("object")[0, 0] > 0.15
    assert summary["max_interaction_force_n"] <= load_scenario("blend").role.leader_max_force_n
    assert summary["partner_effort_mean_n"] < 10.0


def test_the_top_view_draws_every_footstep_on_the_floor(
    stretcher: tuple[RunResult, dict], tmp_path
) -> None:
    from cocarry.run.topview import footsteps, plot_top_view
    from cocarry.sim.objects import get_object

    result, summary = stretcher
    soles = footsteps(result.signals, result.robot)
    touchdowns = int(np.sum(result.signals.array("touchdown") > 0.5))
    assert touchdowns >= summary["steps"]
    assert len(soles) == 2 * (1 + touchdowns)  # both soles at the start and each landing
    assert max(abs(p[2]) for _, p, _ in soles) < 0.01  # every drawn sole on the floor
    # the follower walked forward after its partner: the last soles ahead of the first
    assert soles[-1][1][0] - soles[0][1][0] > 0.5 * summary["distance_walked_m"]
    out = tmp_path / "top.png"
    plot_top_view(result.signals, result.robot, get_object("stretcher"), out, "stretcher")
    assert out.stat().st_size > 10_000
