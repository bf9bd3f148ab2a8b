"""The carrying FSM (Fig. 2) driven through whole carries by a synthetic world."""

from __future__ import annotations

import dataclasses
from collections.abc import Callable

import pytest

from cocarry.carry.fsm import (
    STATE_SPECS,
    TRANSITIONS,
    WBC_PROBLEMS,
    CarryFsm,
    CarryState,
    FsmOutput,
    SensedState,
    WpgMode,
)
from cocarry.carry.scenario import PathSegment, Role, Scenario, ScriptedEvent, load_scenario
from cocarry.errors import UnknownNameError

S = CarryState
DT = 0.005  # control period [s]
HOLD_WALK = (S.HOLD_WALK_DOUBLE, S.HOLD_WALK_LEFT, S.HOLD_WALK_RIGHT)


class FakeWorld:
    """Kinematic stand-in for the closed loop: grasp frames converge, forces build, feet alternate.

    ``pull`` gives the partner's horizontal force [N] as a function of the carry time [s]
    (None before the carry starts).
    """

    def __init__(
        self,
        scenario: Scenario,
        pull: Callable[[float | None], float] = lambda t: 0.0,
        qp_fails_at: float | None = None,
        fall_risk_at: float | None = None,
        reach_speed_mps: float = 0.2,
        brace: Callable[[float | None], bool] = lambda t: False,
        over_bound: Callable[[float | None], bool] = lambda t: False,
    ) -> None:
        self.s = scenario
        self.brace = brace
        self.over_bound = over_bound
        self.t = 0.0
        self.pull = pull
        self.qp_fails_at = qp_fails_at
        self.fall_risk_at = fall_risk_at
        self.reach_speed = reach_speed_mps
        frames = scenario.grasp.frames
        self.distance = dict.fromkeys(frames, 0.2)
        self.force = dict.fromkeys(frames, 0.0)
        self.height = 0.0
        self.phase_time = 0.0
        self.phase_index = 0  # 0 double, 1 left, 2 double, 3 right
        self.walking = False
        self.steps = 0
        self.target = None
        self.approach_start: float | None = None

    def sense(self, out: FsmOutput | None, fsm: CarryFsm) -> SensedState:
        if out is not None:
            self._advance(out)
        self.t += DT
        carry = fsm.carry_time(self.t)
        support = ("double", "left", "double", "right")[self.phase_index]
        return SensedState(
            time_s=self.t,
            contact_force_n=dict(self.force),
            target_distance_m=dict(self.distance),
            interaction_force_n=(self.pull(carry), 0.0),
            support=support,  # type: ignore[arg-type]
            walking=self.walking,
            object_height_m=self.height,
            # a trestle at the start height: it carries the object once it is back down
            support_force_n=self.s.object.weight_n
            if fsm.state == S.HOLD_PLACE and self.height <= 0.005
            else 0.0,
            wbc_ok=not (self.qp_fails_at is not None and self.t >= self.qp_fails_at),
            fall_risk=self.fall_risk_at is not None and self.t >= self.fall_risk_at,
            force_brace=self.brace(carry),
            force_cause="test: the monitor's cause" if self.brace(carry) else None,
            force_over_bound=self.over_bound(carry),
            force_over_bound_cause="test: the monitor's yield" if self.over_bound(carry) else None,
        )

    def _advance(self, out: FsmOutput) -> None:
        if out.grasp_targets != self.target:  # new targets: frames start 10 cm away
            self.target = out.grasp_targets
            self.distance = dict.fromkeys(self.distance, 0.10)
        if out.grasp_targets is not None:
            for f in self.distance:
                self.distance[f] = max(0.0, self.distance[f] - self.reach_speed * DT)
        for f in self.force:
            if out.state == S.SQUEEZE:
                self.force[f] = min(10.0, self.force[f] + 40.0 * DT)
            elif out.state == S.RELEASE:
                self.force[f] = max(0.0, self.force[f] - 40.0 * DT)
        if out.holding:
            step = 0.05 * DT
            self.height += max(-step, min(step, out.object_lift_m - self.height))
        durations = (0.1, 0.7, 0.1, 0.7)
        in_double = self.phase_index in (0, 2)
        if out.wpg.mode == WpgMode.WALKING and (out.wpg.brace or self._reference_done(out)):
            # a leader's reference is over, or it braces (its path stands still): the WPG
            # stands by itself
            stepping = False
        else:
            stepping = out.wpg.mode == WpgMode.WALKING
        if stepping or not in_double:
            self.walking = True
            self.phase_time += DT
            if self.phase_time >= durations[self.phase_index]:
                self.phase_time = 0.0
                if not in_double:
                    self.steps += 1
                self.phase_index = (self.phase_index + 1) % 4
                if not stepping and self.phase_index in (0, 2):
                    self.walking = False
        else:
            self.walking = False

    def _reference_done(self, out: FsmOutput) -> bool:
        if out.wpg.reference == "approach":
            if self.approach_start is None:
                self.approach_start = self.t
            total = sum(seg.duration_s for seg in self.s.approach_path)
            return self.t - self.approach_start >= total
        if out.wpg.reference == "carry" and out.wpg.role == Role.LEADER:
            t = out.wpg.carry_time_s or 0.0
            start = 0.0
            for seg in self.s.leader_path:
                if seg.speed_mps > 0 and t < start + seg.duration_s:
                    return False
                start += seg.duration_s
            return True
        return False


def run(fsm: CarryFsm, world: FakeWorld, t_max: float, until: S = S.DONE) -> list[FsmOutput]:
    outputs: list[FsmOutput] = []
    out = None
    while world.t < t_max and fsm.state != until:
        out = fsm.step(world.sense(out, fsm))
        outputs.append(out)
    return outputs


def transitions(fsm: CarryFsm) -> list[tuple[str, str, str]]:
    return [(e.source, e.target, e.cause) for e in fsm.log if e.kind == "transition"]


def test_every_state_declares_a_known_wbc_problem_and_wpg_mode() -> None:
    assert set(STATE_SPECS) == set(CarryState)
    for state, spec in STATE_SPECS.items():
        assert spec.wbc_problem in WBC_PROBLEMS, state
        assert (spec.support is not None) == (
            spec.wbc_problem.endswith("single") or spec.wbc_problem == "single_support"
        )
    assert STATE_SPECS[S.HOLD_WALK_LEFT].wbc_problem == "hold_walk_single"
    assert STATE_SPECS[S.HOLD_LIFT].wbc_problem == "hold_lift"
    assert STATE_SPECS[S.HOLD_PLACE].wbc_problem == "hold_place"
    assert STATE_SPECS[S.SAFE].wbc_problem == "safe"
    # every state but done and safe can reach safe through the table
    reachable_safe = set().union(*(t.sources for t in TRANSITIONS if t.target == S.SAFE))
    assert reachable_safe == set(CarryState) - {S.DONE, S.SAFE}


def _stretcher_pull(scenario: Scenario) -> Callable[[float | None], float]:
    """Pull 3 N while the partner walks, 0.2 N while it stops, 0.4 N for 1 s before it walks."""
    path = scenario.human.path

    def pull(carry: float | None) -> float:
        if carry is None:
            return 0.0
        if carry < 1.0:
            return 0.4  # below the 1 N trigger: the robot must wait
        t = carry - 1.0
        for seg in path:
            if t < seg.duration_s:
                return 3.0 if seg.speed_mps > 0 else 0.2
            t -= seg.duration_s
        return 0.2

    return pull


@pytest.fixture(scope="module")
def follower_run() -> tuple[CarryFsm, FakeWorld, list[FsmOutput]]:
    scenario = load_scenario("stretcher", short=True)
    fsm = CarryFsm(scenario)
    world = FakeWorld(scenario, pull=_stretcher_pull(scenario))
    outputs = run(fsm, world, t_max=60.0)
    return fsm, world, outputs


def test_follower_full_carry_visits_fig2_in_order(follower_run) -> None:
    fsm, world, _ = follower_run
    assert fsm.done
    v = fsm.visited
    order = [S.START, S.PREGRASP, S.SQUEEZE, S.HOLD_LIFT, S.HOLD_STAND, S.HOLD_WALK_DOUBLE]
    assert v[: len(order)] == order
    assert v[-4:] == [S.HOLD_STAND, S.HOLD_PLACE, S.RELEASE, S.DONE]
    assert {S.HOLD_WALK_LEFT, S.HOLD_WALK_RIGHT} <= set(v)
    assert S.SAFE not in v
    assert world.steps >= 2
    causes = transitions(fsm)
    assert causes[0][2].startswith("settled")
    assert "pregrasp poses reached" in causes[1][2]
    assert "contact forces" in causes[2][2] and ">= 5.0 N" in causes[2][2]
    assert "object lifted" in causes[3][2]
    assert all(e.time_s > 0 for e in fsm.log)


def test_follower_walks_only_once_the_partner_pulls_above_1_newton(follower_run) -> None:
    fsm, _, _ = follower_run
    start = next(e for e in fsm.log if e.source == "hold_stand" and e.target == "hold_walk_double")
    assert "partner pulls" in start.cause and "> 1.00 N" in start.cause
    carry_at_start = fsm.carry_time(start.time_s)
    assert carry_at_start is not None and carry_at_start >= 1.0  # not during the 0.4 N second


def test_follower_pauses_when_the_partner_stops_and_resumes(follower_run) -> None:
    fsm, _, _ = follower_run
    stops = [e for e in fsm.log if e.target == "hold_stand" and "partner stopped" in e.cause]
    starts = [e for e in fsm.log if e.target == "hold_walk_double" and "partner pulls" in e.cause]
    assert len(stops) >= 1 and len(starts) >= 2
    assert starts[0].time_s < stops[0].time_s < starts[1].time_s
    # the pause starts within the stop delay + one step after the pull drops
    scenario = fsm.scenario
    stop_carry = 1.0 + scenario.human.path[0].duration_s
    pause_carry = fsm.carry_time(stops[0].time_s)
    assert pause_carry is not None
    assert stop_carry < pause_carry < stop_carry + scenario.role.follower_stop_delay_s + 1.0


def test_outputs_match_the_state_table(follower_run) -> None:
    _, _, outputs = follower_run
    for out in outputs:
        spec = STATE_SPECS[out.state]
        assert out.wbc_problem == spec.wbc_problem
        assert out.wpg.mode == spec.wpg_mode
        assert out.wpg.role == Role.FOLLOWER
    walking = [o for o in outputs if o.state == S.HOLD_WALK_LEFT]
    assert walking and all(o.support == "left" and o.holding for o in walking)
    lifts = {o.object_lift_m for o in outputs if o.state == S.HOLD_STAND}
    assert lifts == {0.05}
    assert all(o.object_lift_m == 0.0 for o in outputs if o.state == S.HOLD_PLACE)


def test_qp_failure_moves_to_safe_holding_still_and_resume_returns() -> None:
    scenario = load_scenario("stretcher", short=True)
    fsm = CarryFsm(scenario)
    world = FakeWorld(scenario, pull=lambda t: 3.0, qp_fails_at=None)
    run(fsm, world, t_max=30.0, until=S.HOLD_WALK_LEFT)
    assert fsm.state == S.HOLD_WALK_LEFT
    world.qp_fails_at = world.t + 0.1
    outputs = run(fsm, world, t_max=world.t + 1.0, until=S.SAFE)
    assert fsm.state == S.SAFE
    entry = fsm.log[-1]
    assert "QP failure" in entry.cause and entry.source in ("hold_walk_left", "hold_walk_double")
    out = fsm.step(world.sense(outputs[-1], fsm))
    assert out.wbc_problem == "safe" and out.holding and out.wpg.mode == WpgMode.HALT
    # resume is refused while the QP still fails, accepted once it recovers
    fsm.request("resume")
    fsm.step(world.sense(out, fsm))
    assert fsm.state == S.SAFE
    world.qp_fails_at = None
    fsm.request("resume")
    fsm.step(world.sense(out, fsm))
    assert fsm.state == S(entry.source) and "resume" in fsm.log[-1].cause


def test_fall_risk_and_stop_event_move_to_safe() -> None:
    scenario = load_scenario("bucket", short=True)
    fsm = CarryFsm(scenario)
    run(fsm, FakeWorld(scenario, fall_risk_at=1.0), t_max=5.0, until=S.SAFE)
    assert fsm.state == S.SAFE and "fall risk" in fsm.log[-1].cause
    fsm = CarryFsm(scenario)
    world = FakeWorld(scenario)
    run(fsm, world, t_max=5.0, until=S.SQUEEZE)
    fsm.request("stop")
    run(fsm, world, t_max=world.t + 0.1, until=S.SAFE)
    assert fsm.state == S.SAFE and fsm.log[-1].cause.startswith("stop: human input")
    assert fsm.log[-1].source == "squeeze"


def test_unreachable_pregrasp_times_out_to_safe() -> None:
    scenario = load_scenario("table", short=True)
    fsm = CarryFsm(scenario)
    world = FakeWorld(scenario, reach_speed_mps=0.0)  # the frames never get there
    run(fsm, world, t_max=20.0, until=S.SAFE)
    assert fsm.visited == [S.START, S.PREGRASP, S.SAFE]
    entry = fsm.log[-1]
    assert entry.cause.startswith("timeout")
    assert entry.time_s - fsm.log[-2].time_s == pytest.approx(
        scenario.timeouts.pregrasp_s, abs=2 * DT
    )


def test_leader_walks_its_path_without_force_then_places() -> None:
    scenario = load_scenario("shoulder-box", short=True)
    fsm = CarryFsm(scenario)
    world = FakeWorld(scenario)
    run(fsm, world, t_max=60.0)
    assert fsm.done
    start = next(e for e in fsm.log if e.source == "hold_stand")
    assert start.target == "hold_walk_double" and "leading" in start.cause
    stop = [e for e in fsm.log if e.target == "hold_stand" and "no reference motion" in e.cause]
    assert stop, transitions(fsm)
    path_end = sum(s.duration_s for s in scenario.leader_path)
    carry_stop = fsm.carry_time(stop[0].time_s)
    assert carry_stop is not None and carry_stop >= path_end
    place = next(e for e in fsm.log if e.target == "hold_place")
    assert "reference path completed" in place.cause


def test_role_switch_is_logged_and_the_robot_then_leads() -> None:
    scenario = load_scenario("role-switch", short=True)
    fsm = CarryFsm(scenario)
    human_stop = scenario.human.path[0].duration_s
    world = FakeWorld(scenario, pull=lambda t: 3.0 if t is not None and t < human_stop else 0.1)
    outputs = run(fsm, world, t_max=60.0)
    assert fsm.done
    (role_entry,) = [e for e in fsm.log if e.kind == "role"]
    assert (role_entry.source, role_entry.target) == ("follower", "leader")
    switch_carry = fsm.carry_time(role_entry.time_s)
    assert switch_carry == pytest.approx(scenario.role.switches[0].time_s, abs=2 * DT)
    # the switch comes mid-walk: the robot walks on as the leader and stops when its
    # own reference path is done
    stops = [e for e in fsm.log if e.target == "hold_stand" and e.time_s > role_entry.time_s]
    assert stops and "leading (leader)" in stops[0].cause
    roles = [o.wpg.role for o in outputs if o.wpg.carry_time_s is not None]
    assert roles[0] == Role.FOLLOWER and roles[-1] == Role.LEADER


def _pushed_leader(
    brace: Callable[[float | None], bool] = lambda t: False,
) -> tuple[CarryFsm, list[FsmOutput]]:
    """The shoulder-box leader, its partner pushing 35 N from 1 to 3 s of the carry, which
    the monitor finds beyond the leader's bound (and braces as ``brace`` says)."""
    scenario = load_scenario("shoulder-box", short=True)
    fsm = CarryFsm(scenario)
    world = FakeWorld(
        scenario,
        pull=lambda t: 0.0 if t is None else (35.0 if 1.0 <= t < 3.0 else 0.1),
        brace=brace,
        over_bound=lambda t: t is not None and 1.0 <= t < 3.0,
    )
    return fsm, run(fsm, world, t_max=60.0)


def test_a_leader_pushed_beyond_its_bound_yields_and_follows() -> None:
    fsm, outputs = _pushed_leader()
    assert fsm.done
    (entry,) = [e for e in fsm.log if e.kind == "role"]
    assert (entry.source, entry.target) == ("leader", "follower")
    assert entry.cause == "test: the monitor's yield"
    carry = fsm.carry_time(entry.time_s)
    assert carry == pytest.approx(1.0, abs=2 * DT)
    # it follows for the rest of the carry, and places on the carry time, not the path
    after = [
        o.wpg.role for o in outputs if o.wpg.carry_time_s is not None and o.wpg.carry_time_s > carry
    ]
    assert after and all(role == Role.FOLLOWER for role in after)
    place = next(e for e in fsm.log if e.target == "hold_place")
    assert place.cause.startswith("place: carry time")


def test_a_braced_leader_does_not_yield() -> None:
    fsm, _ = _pushed_leader(brace=lambda t: t is not None and 0.8 <= t < 3.0)
    assert not [e for e in fsm.log if e.kind == "role"]
    assert [(e.source, e.target) for e in fsm.log if e.kind == "monitor"] == [
        ("leader", "brace"),
        ("brace", "leader"),
    ]


def test_a_braced_follower_stops_walking_stands_and_then_follows_again() -> None:
    scenario = load_scenario("stretcher")  # a carry of 32 s
    fsm = CarryFsm(scenario)
    # the partner pulls 5 N for 8 s of the carry; the monitor braces from 2 to 4 s
    world = FakeWorld(
        scenario,
        pull=lambda t: 0.0 if t is None else (5.0 if t < 8.0 else 0.2),
        brace=lambda t: t is not None and 2.0 <= t < 4.0,
    )
    outputs = run(fsm, world, t_max=60.0)
    monitor = [e for e in fsm.log if e.kind == "monitor"]
    assert [(e.source, e.target) for e in monitor] == [("follower", "brace"), ("brace", "follower")]
    assert monitor[0].cause == "test: the monitor's cause"
    start = fsm.carry_start_s
    assert start is not None
    assert monitor[0].time_s == pytest.approx(start + 2.0, abs=2 * DT)
    # braced: the walking request says so, and the robot comes to stand in double support
    braced = [o for o in outputs if o.wpg.brace]
    assert braced and all(o.state in (S.HOLD_STAND, *HOLD_WALK) for o in braced)
    stood = [
        e
        for e in fsm.log
        if e.kind == "transition" and e.cause == "stop_walking: force monitor: bracing, standing"
    ]
    assert len(stood) == 1 and start + 2.0 <= stood[0].time_s < start + 4.0
    # it does not start walking while braced, whatever the pull, and walks on after
    restarts = [
        e.time_s
        for e in fsm.log
        if e.kind == "transition"
        and e.cause.startswith("start_walking")
        and e.time_s > stood[0].time_s
    ]
    assert restarts and restarts[0] >= monitor[1].time_s
    assert fsm.done


def test_walking_states_of_an_approach_precede_the_grasp() -> None:
    base = load_scenario("bucket", short=True)
    scenario = dataclasses.replace(base, approach_path=(PathSegment(0.1, 0.0, 2.0),))
    fsm = CarryFsm(scenario)
    run(fsm, FakeWorld(scenario), t_max=10.0, until=S.PREGRASP)
    v = fsm.visited
    assert v[:3] == [S.START, S.WALK_DOUBLE, S.WALK_LEFT] and v[-1] == S.PREGRASP
    assert S.WALK_RIGHT in v
    assert "approach path done" in fsm.log[-1].cause
    assert fsm.log[-1].time_s >= 2.0


def test_scripted_place_event_ends_the_carry_early() -> None:
    base = load_scenario("stretcher", short=True)
    scenario = dataclasses.replace(base, events=(ScriptedEvent(time_s=4.0, event="place"),))
    fsm = CarryFsm(scenario)
    run(fsm, FakeWorld(scenario, pull=lambda t: 3.0), t_max=60.0)
    assert fsm.done
    place = next(e for e in fsm.log if e.target == "hold_place")
    assert "human input: place" in place.cause and place.time_s >= 4.0
    carry_at_place = fsm.carry_time(place.time_s)
    assert carry_at_place is not None and carry_at_place < scenario.durations.carry_s


def test_unknown_event_names_the_valid_ones() -> None:
    fsm = CarryFsm(load_scenario("table"))
    with pytest.raises(UnknownNameError) as err:
        fsm.request("jump")
    assert "place" in str(err.value) and "resume" in str(err.value)


def test_human_lead_request_overrides_the_role() -> None:
    fsm = CarryFsm(load_scenario("table"))
    fsm.request("lead")
    out = fsm.step(SensedState(time_s=0.005))
    assert out.wpg.role == Role.LEADER
    assert fsm.log[-1].kind == "role" and fsm.log[-1].cause == "human input: lead"


def test_log_records_are_plain_dicts(follower_run) -> None:
    fsm, _, _ = follower_run
    records = fsm.log_records()
    assert len(records) == len(fsm.log)
    assert set(records[0]) == {"time_s", "kind", "source", "target", "cause"}
    assert records[-1]["target"] == "done"


def _pull_from_path(scenario: Scenario) -> Callable[[float | None], float]:
    """3 N while the partner's intention moves, 0.2 N otherwise (a crude partner)."""

    def pull(carry: float | None) -> float:
        if carry is None:
            return 0.0
        t = carry
        for seg in scenario.human.path:
            if t < seg.duration_s:
                return 3.0 if seg.speed_mps > 0 else 0.2
            t -= seg.duration_s
        return 0.2

    return pull


@pytest.mark.parametrize(
    "name",
    [
        "table",
        "stretcher",
        "bucket",
        "shoulder-box",
        "front-wrap-box",
        "role-switch",
        "sustained-force",
    ],
)
@pytest.mark.parametrize("short", [True, False])
def test_every_shipped_scenario_completes_in_the_synthetic_world(name: str, short: bool) -> None:
    scenario = load_scenario(name, short=short)
    fsm = CarryFsm(scenario)
    world = FakeWorld(scenario, pull=_pull_from_path(scenario))
    run(fsm, world, t_max=120.0)
    assert fsm.done, transitions(fsm)[-3:]
    assert S.SAFE not in fsm.visited
    assert fsm.visited[:5] == [S.START, S.PREGRASP, S.SQUEEZE, S.HOLD_LIFT, S.HOLD_STAND]
    walks = name != "sustained-force"
    assert (world.steps > 0) == walks


class TrestleWorld(FakeWorld):
    """The object comes down onto a trestle 3 cm above where it was picked up: it stops
    there, and the trestle's load cell reads its weight."""

    TOP_M = 0.03

    def sense(self, out: FsmOutput | None, fsm: CarryFsm) -> SensedState:
        sensed = super().sense(out, fsm)
        on_it = fsm.state == S.HOLD_PLACE and self.height <= self.TOP_M
        if fsm.state == S.HOLD_PLACE:
            self.height = max(self.height, self.TOP_M)
        return dataclasses.replace(
            sensed,
            object_height_m=self.height,
            support_force_n=self.s.object.weight_n if on_it else 0.0,
        )


def test_placing_ends_when_the_support_takes_the_weight() -> None:
    scenario = load_scenario("stretcher", short=True)
    fsm = CarryFsm(scenario)
    world = TrestleWorld(scenario, pull=_stretcher_pull(scenario))
    run(fsm, world, t_max=60.0)
    assert fsm.done
    placed = next(e for e in fsm.log if e.target == "release")
    assert "the support carries" in placed.cause
    # not before the object reached the trestle: 3 cm above its start, not back down
    assert "30.0 mm above its start" in placed.cause
