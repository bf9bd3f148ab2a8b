"""The carrying finite-state machine (paper Sec. II-B, Fig. 2).

Each state is a subtask; each state declares the walking-generator mode it needs
(:class:`WpgRequest`) and the whole-body problem it needs, by name from
:data:`WBC_PROBLEMS` (paper eq. 41-46, plus ``safe``). The runner feeds the
machine one :class:`SensedState` per control tick and reads one
:class:`FsmOutput` back; it never decides transitions itself.

States (:class:`CarryState`)::

    start --(settled / "start")--> [walk_double <-> walk_left / walk_right] --> pregrasp
    pregrasp --(targets reached)--> squeeze --(contact forces)--> hold_lift
    hold_lift --(object lifted)--> hold_stand            (the carry starts here)
    hold_stand <-> hold_walk_double <-> hold_walk_left / hold_walk_right
    hold_stand --(path done / carry time / "place")--> hold_place
    hold_place --(object down)--> release --(contacts open)--> done
    any active state --(QP failure / fall risk / "stop" / timeout)--> safe --("resume")--> back

``hold_stand`` is the hold-walk state of a robot standing in double support
without stepping: a follower waiting for its partner to pull (the paper's 1 N
trigger) or pausing when the partner stops (the paper's Fig. 10), a leader
before its path starts or after it ends. Walking single-support states follow
the support phase that the walking generator reports (``"left"``: the left foot
supports, the right foot swings).

Every transition is a row of :data:`TRANSITIONS`; a guard returns the cause as a
string when it fires. Only the first firing row applies on a tick. Every
transition and role change is appended to :attr:`CarryFsm.log` with its time
and cause. The machine never raises at run time: it only reads numbers.
"""

from __future__ import annotations

import dataclasses
import enum
import logging
import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Literal

from cocarry.carry.scenario import EVENTS, Role, Scenario
from cocarry.errors import UnknownNameError

logger = logging.getLogger(__name__)

SupportPhase = Literal["double", "left", "right"]
SUPPORT_PHASES: tuple[str, ...] = ("double", "left", "right")

WBC_PROBLEMS: tuple[str, ...] = (
    "double_support",  # (41)
    "single_support",  # (42)
    "pregrasp",  # (43)
    "squeeze",  # (43)
    "release",  # (43)
    "hold_lift",  # (44)
    "hold_place",  # (44)
    "hold_walk_double",  # (45)
    "hold_walk_single",  # (46)
    "safe",  # stand still, holding still if holding
)
"""Names of the whole-body problems the states ask for (paper eq. 41-46, plus ``safe``)."""


class CarryState(enum.StrEnum):
    """States of the carrying FSM (Fig. 2)."""

    START = "start"
    WALK_DOUBLE = "walk_double"
    WALK_LEFT = "walk_left"
    WALK_RIGHT = "walk_right"
    PREGRASP = "pregrasp"
    SQUEEZE = "squeeze"
    HOLD_LIFT = "hold_lift"
    HOLD_STAND = "hold_stand"
    HOLD_WALK_DOUBLE = "hold_walk_double"
    HOLD_WALK_LEFT = "hold_walk_left"
    HOLD_WALK_RIGHT = "hold_walk_right"
    HOLD_PLACE = "hold_place"
    RELEASE = "release"
    DONE = "done"
    SAFE = "safe"


class WpgMode(enum.StrEnum):
    """What the walking pattern generator must do."""

    STANDING = "standing"
    """Keep the CoM over the feet, no steps (the follower stays compliant)."""
    WALKING = "walking"
    """Step, following the role's objective (leader (20), follower (17), blend (47))."""
    HALT = "halt"
    """Stop walking as soon as the step timing allows and stand, whatever the role (the
    safe state: a leader does not keep walking its path)."""


@dataclass(frozen=True)
class StateSpec:
    """What one state asks of the controllers.

    Attributes:
        wbc_problem: One of :data:`WBC_PROBLEMS`.
        wpg_mode: Standing, walking, or halted (the safe state).
        holding: Whether the object is held (hold constraints 44-46 on).
        grasp_targets: Which grasp poses the grasp frames are servoed to
            (``"pregrasp"``, ``"squeeze"``) or None.
        support: Support foot of a single-support state, else None.
        reference: Reference path of a walking state: ``"approach"`` or ``"carry"``.
    """

    wbc_problem: str
    wpg_mode: WpgMode
    holding: bool = False
    grasp_targets: str | None = None
    support: Literal["left", "right"] | None = None
    reference: str | None = None


_STANDING = WpgMode.STANDING
_WALKING = WpgMode.WALKING
STATE_SPECS: Mapping[CarryState, StateSpec] = MappingProxyType(
    {
        CarryState.START: StateSpec("double_support", _STANDING),
        CarryState.WALK_DOUBLE: StateSpec("double_support", _WALKING, reference="approach"),
        CarryState.WALK_LEFT: StateSpec(
            "single_support", _WALKING, support="left", reference="approach"
        ),
        CarryState.WALK_RIGHT: StateSpec(
            "single_support", _WALKING, support="right", reference="approach"
        ),
        CarryState.PREGRASP: StateSpec("pregrasp", _STANDING, grasp_targets="pregrasp"),
        CarryState.SQUEEZE: StateSpec("squeeze", _STANDING, grasp_targets="squeeze"),
        CarryState.HOLD_LIFT: StateSpec("hold_lift", _STANDING, holding=True),
        CarryState.HOLD_STAND: StateSpec(
            "hold_walk_double", _STANDING, holding=True, reference="carry"
        ),
        CarryState.HOLD_WALK_DOUBLE: StateSpec(
            "hold_walk_double", _WALKING, holding=True, reference="carry"
        ),
        CarryState.HOLD_WALK_LEFT: StateSpec(
            "hold_walk_single", _WALKING, holding=True, support="left", reference="carry"
        ),
        CarryState.HOLD_WALK_RIGHT: StateSpec(
            "hold_walk_single", _WALKING, holding=True, support="right", reference="carry"
        ),
        CarryState.HOLD_PLACE: StateSpec("hold_place", _STANDING, holding=True),
        CarryState.RELEASE: StateSpec("release", _STANDING, grasp_targets="pregrasp"),
        CarryState.DONE: StateSpec("double_support", _STANDING),
        CarryState.SAFE: StateSpec("safe", WpgMode.HALT),
    }
)
"""State -> what it asks of the WPG and the WBC."""


@dataclass(frozen=True)
class SensedState:
    """Everything the FSM reads on one control tick.

    Attributes:
        time_s: Time since the start of the run [s].
        contact_force_n: Grasp frame -> normal contact force between it and the object [N].
        target_distance_m: Grasp frame -> distance to its current grasp target [m]
            (the target of :attr:`FsmOutput.grasp_targets`; ignored when None).
        wrist_force_n: Side -> filtered wrist force, hand weight compensated,
            world frame [N] (logged by the runner; not used by the guards).
        interaction_force_n: Horizontal interaction force at the CoM, world (x, y) [N].
        support: Support phase reported by the walking generator.
        walking: Whether the walking generator is stepping.
        object_height_m: Height of the object above its start [m].
        support_force_n: Normal force between the object and the support it is put
            down on (a load cell in the trestle, or the carriers' feel) [N].
        wbc_ok: False when the whole-body QP failed or returned its fallback.
        fall_risk: True when a balance monitor flags a fall risk.
        follower_moving: True while the walking generator's follower impedance
            still moves (in step with its partner, a light damper needs little
            force): a follower does not stop then, whatever the force.
        force_brace: True while the dangerous-force monitor
            (:mod:`cocarry.control.force_monitor`) says the partner's force is more
            than a walk can hold: the robot stands and leans against it, whatever
            its role.
        force_cause: The monitor's reason on a tick where it starts or stops
            bracing, else None (logged).
        force_over_bound: True when the monitor finds the partner's force beyond the
            leader's bound for long enough: a leader yields.
        force_over_bound_cause: The monitor's reason for that, with the numbers.
    """

    time_s: float
    contact_force_n: Mapping[str, float] = field(default_factory=dict)
    target_distance_m: Mapping[str, float] = field(default_factory=dict)
    wrist_force_n: Mapping[str, tuple[float, float, float]] = field(default_factory=dict)
    interaction_force_n: tuple[float, float] = (0.0, 0.0)
    support: SupportPhase = "double"
    walking: bool = False
    object_height_m: float = 0.0
    support_force_n: float = 0.0
    wbc_ok: bool = True
    fall_risk: bool = False
    follower_moving: bool = False
    force_brace: bool = False
    force_cause: str | None = None
    force_over_bound: bool = False
    force_over_bound_cause: str | None = None

    @property
    def interaction_force_norm_n(self) -> float:
        """Norm of the horizontal interaction force [N]."""
        return math.hypot(*self.interaction_force_n)


@dataclass(frozen=True)
class WpgRequest:
    """What the walking generator must do this tick.

    Attributes:
        mode: Standing or walking.
        role: The robot's role now.
        leader_weight: Weight of the leader objective for a blended role [-].
        reference: ``"approach"``, ``"carry"`` or None: which scenario path the
            leader objective tracks.
        carry_time_s: Time since the start of the carry [s], None before it.
        brace: Whether the robot braces against the partner's force: it stands
            (a leader's path waits), whatever ``role`` (the role it takes up again).
    """

    mode: WpgMode
    role: Role
    leader_weight: float
    reference: str | None
    carry_time_s: float | None
    brace: bool = False


@dataclass(frozen=True)
class LogEntry:
    """One logged FSM event.

    Attributes:
        time_s: Time of the event [s].
        kind: ``"transition"``, ``"role"``, or ``"monitor"`` (the dangerous-force
            monitor starts or stops bracing: source and target are the role and
            ``"brace"``).
        source: State (or role) before.
        target: State (or role) after.
        cause: Why, with the numbers that triggered it.
    """

    time_s: float
    kind: Literal["transition", "role", "monitor"]
    source: str
    target: str
    cause: str


@dataclass(frozen=True)
class FsmOutput:
    """What the controllers must do this tick.

    Attributes:
        state: The active state (after this tick's transition, if any).
        wbc_problem: Name of the whole-body problem (:data:`WBC_PROBLEMS`).
        wpg: The walking generator's request.
        holding: Whether hold constraints are on.
        grasp_targets: Grasp poses the frames are servoed to, or None.
        support: Support foot of a single-support state, or None.
        object_lift_m: Height above its start the held object frame is servoed to [m].
        entries: Log entries made on this tick.
    """

    state: CarryState
    wbc_problem: str
    wpg: WpgRequest
    holding: bool
    grasp_targets: str | None
    support: str | None
    object_lift_m: float
    entries: tuple[LogEntry, ...]


Guard = Callable[["CarryFsm", SensedState], str | None]


@dataclass(frozen=True)
class Transition:
    """One row of the transition table.

    Attributes:
        sources: States the row applies in.
        target: State entered when the guard fires; None for "the state before safe".
        name: Short name of the trigger.
        guard: Returns the cause when the transition fires, else None.
    """

    sources: frozenset[CarryState]
    target: CarryState | None
    name: str
    guard: Guard


# ---------------------------------------------------------------------- guards
def _qp_failure(fsm: CarryFsm, s: SensedState) -> str | None:
    return None if s.wbc_ok else "whole-body QP failure (fallback command)"


def _fall_risk(fsm: CarryFsm, s: SensedState) -> str | None:
    return "fall risk flagged by the balance monitor" if s.fall_risk else None


def _stop_event(fsm: CarryFsm, s: SensedState) -> str | None:
    return "human input: stop" if fsm._take_event("stop") else None


def _timeout(fsm: CarryFsm, s: SensedState) -> str | None:
    limit = fsm.timeout_s(fsm.state)
    elapsed = s.time_s - fsm.state_entry_s
    if limit is None or elapsed <= limit:
        return None
    return f"timeout: {fsm.state} not done after {elapsed:.2f} s (limit {limit:.2f} s)"


def _resume(fsm: CarryFsm, s: SensedState) -> str | None:
    if not fsm._take_event("resume"):
        return None
    if not s.wbc_ok or s.fall_risk:
        logger.warning("resume ignored at %.3f s: WBC failing or fall risk", s.time_s)
        return None
    return f"human input: resume to {fsm.state_before_safe}"


def _settled(fsm: CarryFsm, s: SensedState) -> str | None:
    if fsm._take_event("start"):
        return "human input: start"
    settle = fsm.scenario.durations.settle_s
    if s.time_s - fsm.state_entry_s >= settle:
        return f"settled standing for {settle:.2f} s"
    return None


def _settled_with_approach(fsm: CarryFsm, s: SensedState) -> str | None:
    return _settled(fsm, s) if fsm.scenario.approach_path else None


def _support_is(phase: str) -> Guard:
    def guard(fsm: CarryFsm, s: SensedState) -> str | None:
        return f"walking generator reports support {phase!r}" if s.support == phase else None

    guard.__name__ = f"support_{phase}"
    return guard


def _approach_done(fsm: CarryFsm, s: SensedState) -> str | None:
    total = sum(seg.duration_s for seg in fsm.scenario.approach_path)
    elapsed = s.time_s - fsm.approach_start_s
    if elapsed >= total and not s.walking and s.support == "double":
        return f"approach path done ({total:.2f} s) and standing"
    return None


def _pregrasp_reached(fsm: CarryFsm, s: SensedState) -> str | None:
    return _targets_reached(fsm, s, "pregrasp")


def _targets_reached(fsm: CarryFsm, s: SensedState, what: str) -> str | None:
    tol = fsm.scenario.grasp.reach_tolerance_m
    frames = fsm.scenario.grasp.frames
    distances = [s.target_distance_m.get(f, math.inf) for f in frames]
    worst = max(distances)
    if worst <= tol:
        return (
            f"{what} poses reached (largest distance {worst * 1000:.1f} mm <= {tol * 1000:.1f} mm)"
        )
    return None


def _squeezed(fsm: CarryFsm, s: SensedState) -> str | None:
    need = fsm.scenario.grasp.squeeze_force_n
    forces = [s.contact_force_n.get(f, 0.0) for f in fsm.scenario.grasp.frames]
    if min(forces) >= need:
        return f"contact forces {_fmt(forces)} N >= {need:.1f} N at every grasp frame"
    return None


def _lifted(fsm: CarryFsm, s: SensedState) -> str | None:
    target = fsm.scenario.lift_height_m
    # at least half the lift, whatever the reach tolerance (a loose one would end it at once)
    tol = min(fsm.scenario.grasp.reach_tolerance_m, 0.5 * target)
    if s.object_height_m >= target - tol:
        return f"object lifted {s.object_height_m * 100:.1f} cm (target {target * 100:.1f} cm)"
    return None


def _role_leads(fsm: CarryFsm) -> bool:
    """Whether the robot's role leads (a leader, or a blend weighted to lead)."""
    role = fsm.role
    return role == Role.LEADER or (role == Role.BLEND and fsm.scenario.role.leader_weight >= 0.5)


def _leads(fsm: CarryFsm) -> bool:
    """Whether the robot leads now: its role leads, or it braces (a still path)."""
    return fsm.bracing or _role_leads(fsm)


def _leader_path_left(fsm: CarryFsm, s: SensedState) -> bool:
    """Whether the leader reference path has a moving segment still ahead (never while
    bracing: the braced robot's path stands still)."""
    t = fsm.carry_time(s.time_s)
    if t is None or fsm.bracing:
        return False
    start = 0.0
    for seg in fsm.scenario.leader_path:
        end = start + seg.duration_s
        if seg.speed_mps > 0 and t < end:
            return True
        start = end
    return False


def _leader_path_done(fsm: CarryFsm, s: SensedState) -> bool:
    t = fsm.carry_time(s.time_s)
    total = sum(seg.duration_s for seg in fsm.scenario.leader_path)
    return t is not None and t >= total


RESTART_AFTER_STOP_S = 1.0
"""Shortest stand between a stop and the next start of a carrying walk [s]."""


def _start_walking(fsm: CarryFsm, s: SensedState) -> str | None:
    if fsm.pending("place"):
        return None
    if s.walking or (fsm.stops > 0 and s.time_s - fsm.state_entry_s < RESTART_AFTER_STOP_S):
        # the walking generator is still finishing its stop, or has only just stood:
        # restarting at once made a follower chatter around the trigger and fall
        return None
    if _leads(fsm):
        if _leader_path_left(fsm, s):
            return f"leading ({fsm.role}): reference path under way"
        return None
    trigger = fsm.scenario.role.follower_trigger_force_n
    force = s.interaction_force_norm_n
    if force > trigger:
        return f"partner pulls: interaction force {force:.2f} N > {trigger:.2f} N"
    return None


def _stop_walking(fsm: CarryFsm, s: SensedState) -> str | None:
    if fsm.pending("place"):
        return "human input: place (stop stepping first)"
    if fsm.bracing:
        return None if s.walking else "force monitor: bracing, standing"
    if _leads(fsm):
        if not _leader_path_left(fsm, s) and not s.walking:
            return f"leading ({fsm.role}): no reference motion left, standing"
        return None
    threshold = fsm.scenario.role.follower_stop_force_n
    delay = fsm.scenario.role.follower_stop_delay_s
    since = fsm.low_force_since_s
    if since is not None and s.time_s - since >= delay and not s.follower_moving:
        return (
            f"partner stopped: interaction force {s.interaction_force_norm_n:.2f} N "
            f"< {threshold:.2f} N for {s.time_s - since:.2f} s"
        )
    return None


def _place(fsm: CarryFsm, s: SensedState) -> str | None:
    standing = s.time_s - fsm.state_entry_s
    settle = fsm.scenario.durations.place_settle_s
    if fsm._take_event("place"):
        return "human input: place"
    if standing < settle or s.walking:
        return None
    if not fsm.bracing and _leads(fsm) and _leader_path_done(fsm, s):
        # (a braced robot stands on a path that stands still: not the end of its own)
        return f"reference path completed, standing {standing:.2f} s"
    carry = fsm.carry_time(s.time_s)
    limit = fsm.scenario.durations.carry_s
    quiet = s.interaction_force_norm_n <= fsm.scenario.role.follower_trigger_force_n
    if carry is not None and carry >= limit and quiet:
        return f"carry time {carry:.2f} s >= {limit:.2f} s, standing {standing:.2f} s"
    return None


PLACED_LOAD_FRACTION = 0.3
"""Placing ends when the support under the object carries this fraction of its weight [-]."""


def _placed(fsm: CarryFsm, s: SensedState) -> str | None:
    """The support carries the object (a part of its weight): it can be let go."""
    weight = fsm.scenario.object.controller_weight_n
    if s.support_force_n >= PLACED_LOAD_FRACTION * weight:
        return (
            f"the support carries {s.support_force_n:.1f} N of the object's {weight:.1f} N "
            f"(object {s.object_height_m * 1000:.1f} mm above its start)"
        )
    return None


def _released(fsm: CarryFsm, s: SensedState) -> str | None:
    limit = fsm.scenario.grasp.release_force_n
    forces = [s.contact_force_n.get(f, 0.0) for f in fsm.scenario.grasp.frames]
    if max(forces) > limit:
        return None
    reached = _targets_reached(fsm, s, "release")
    if reached is None:
        return None
    return f"contacts open (forces {_fmt(forces)} N <= {limit:.1f} N), {reached}"


def _fmt(values: list[float]) -> str:
    return "[" + ", ".join(f"{v:.1f}" for v in values) + "]"


S = CarryState
_ACTIVE = frozenset(set(S) - {S.DONE, S.SAFE})
_HOLD_WALK = frozenset({S.HOLD_WALK_DOUBLE, S.HOLD_WALK_LEFT, S.HOLD_WALK_RIGHT})
_BRACE_STATES = _HOLD_WALK | {S.HOLD_STAND}
"""Where the robot braces against a dangerous force: carrying, standing or walking."""

TRANSITIONS: tuple[Transition, ...] = (
    # safety first: any active state
    Transition(_ACTIVE, S.SAFE, "qp_failure", _qp_failure),
    Transition(_ACTIVE, S.SAFE, "fall_risk", _fall_risk),
    Transition(_ACTIVE, S.SAFE, "stop", _stop_event),
    Transition(_ACTIVE, S.SAFE, "timeout", _timeout),
    Transition(frozenset({S.SAFE}), None, "resume", _resume),
    # start: walk to the object first if the scenario says so
    Transition(frozenset({S.START}), S.WALK_DOUBLE, "settled_approach", _settled_with_approach),
    Transition(frozenset({S.START}), S.PREGRASP, "settled", _settled),
    # walking without the object (Fig. 2, left)
    Transition(frozenset({S.WALK_DOUBLE}), S.WALK_LEFT, "support_left", _support_is("left")),
    Transition(frozenset({S.WALK_DOUBLE}), S.WALK_RIGHT, "support_right", _support_is("right")),
    Transition(
        frozenset({S.WALK_LEFT, S.WALK_RIGHT}),
        S.WALK_DOUBLE,
        "support_double",
        _support_is("double"),
    ),
    Transition(frozenset({S.WALK_DOUBLE}), S.PREGRASP, "approach_done", _approach_done),
    # grasp
    Transition(frozenset({S.PREGRASP}), S.SQUEEZE, "pregrasp_reached", _pregrasp_reached),
    Transition(frozenset({S.SQUEEZE}), S.HOLD_LIFT, "squeezed", _squeezed),
    Transition(frozenset({S.HOLD_LIFT}), S.HOLD_STAND, "lifted", _lifted),
    # carrying walk
    Transition(
        frozenset({S.HOLD_STAND, S.HOLD_WALK_DOUBLE}),
        S.HOLD_WALK_LEFT,
        "support_left",
        _support_is("left"),
    ),
    Transition(
        frozenset({S.HOLD_STAND, S.HOLD_WALK_DOUBLE}),
        S.HOLD_WALK_RIGHT,
        "support_right",
        _support_is("right"),
    ),
    Transition(
        frozenset({S.HOLD_WALK_LEFT, S.HOLD_WALK_RIGHT}),
        S.HOLD_WALK_DOUBLE,
        "support_double",
        _support_is("double"),
    ),
    Transition(frozenset({S.HOLD_STAND}), S.HOLD_PLACE, "place", _place),
    Transition(frozenset({S.HOLD_STAND}), S.HOLD_WALK_DOUBLE, "start_walking", _start_walking),
    Transition(frozenset({S.HOLD_WALK_DOUBLE}), S.HOLD_STAND, "stop_walking", _stop_walking),
    # place and release
    Transition(frozenset({S.HOLD_PLACE}), S.RELEASE, "placed", _placed),
    Transition(frozenset({S.RELEASE}), S.DONE, "released", _released),
)
"""The transition table, in priority order (the first row whose guard fires wins)."""


@dataclass(frozen=True)
class FsmParameters:
    """Timeouts of the states that have one [s] (taken from the scenario by default).

    Attributes:
        timeouts_s: State -> longest time in it before going safe [s].
    """

    timeouts_s: Mapping[CarryState, float]

    @staticmethod
    def from_scenario(scenario: Scenario) -> FsmParameters:
        """Timeouts from a scenario's ``[timeouts]`` table."""
        t = scenario.timeouts
        walk = t.approach_s
        return FsmParameters(
            MappingProxyType(
                {
                    S.WALK_DOUBLE: walk,
                    S.WALK_LEFT: walk,
                    S.WALK_RIGHT: walk,
                    S.PREGRASP: t.pregrasp_s,
                    S.SQUEEZE: t.squeeze_s,
                    S.HOLD_LIFT: t.lift_s,
                    S.HOLD_PLACE: t.place_s,
                    S.RELEASE: t.release_s,
                }
            )
        )


class CarryFsm:
    """The carrying FSM of one scenario.

    Usage per control tick: ``out = fsm.step(sensed)``; ``fsm.request("place")``
    at any time for human input (a keypress or an API call). Scripted events of
    the scenario are requested automatically when their time comes.

    Attributes:
        scenario: The scenario being run.
        state: The active state.
        log: Every transition and role change so far, in order.
        visited: States entered, in order (the initial state first).
    """

    def __init__(self, scenario: Scenario, params: FsmParameters | None = None) -> None:
        self.scenario = scenario
        self.params = params or FsmParameters.from_scenario(scenario)
        self.state = CarryState.START
        self.state_entry_s = 0.0
        self.state_before_safe = CarryState.START
        self.approach_start_s = 0.0
        self.carry_start_s: float | None = None
        self.low_force_since_s: float | None = None
        self.log: list[LogEntry] = []
        self.visited: list[CarryState] = [CarryState.START]
        self._events: list[str] = []
        self._script = list(scenario.events)
        self._role_override: Role | None = None
        self._role = scenario.role.default
        self._held_when_safe = False
        self.stops = 0
        self.bracing = False

    # ---------------------------------------------------------------- inputs
    def request(self, event: str) -> None:
        """Queue a human-input event (one of :data:`cocarry.carry.scenario.EVENTS`).

        ``lead`` and ``follow`` switch the role at once; the others are consumed
        by the transition they trigger (``place`` waits until the robot stands).
        """
        if event not in EVENTS:
            raise UnknownNameError("event", event, EVENTS)
        self._events.append(event)

    def pending(self, event: str) -> bool:
        """Whether ``event`` is queued and not yet consumed."""
        return event in self._events

    def _take_event(self, event: str) -> bool:
        if event in self._events:
            self._events.remove(event)
            return True
        return False

    # --------------------------------------------------------------- queries
    @property
    def role(self) -> Role:
        """The robot's role now."""
        return self._role

    def carry_time(self, time_s: float) -> float | None:
        """Time since the start of the carry [s], or None before it."""
        return None if self.carry_start_s is None else time_s - self.carry_start_s

    def timeout_s(self, state: CarryState) -> float | None:
        """Timeout of a state [s], or None if it has none."""
        return self.params.timeouts_s.get(state)

    def log_records(self) -> list[dict[str, object]]:
        """The log as plain dicts (time_s, kind, source, target, cause), for JSON or pandas."""
        return [dataclasses.asdict(entry) for entry in self.log]

    @property
    def done(self) -> bool:
        """Whether the final state is reached."""
        return self.state == CarryState.DONE

    # ------------------------------------------------------------------ step
    def step(self, sensed: SensedState) -> FsmOutput:
        """Advance one control tick with this tick's sensed values."""
        t = sensed.time_s
        while self._script and self._script[0].time_s <= t:
            self.request(self._script.pop(0).event)
        entries: list[LogEntry] = []
        self._update_role(t, entries)
        self._update_yield(sensed, entries)
        self._update_brace(sensed, entries)
        self._update_low_force(sensed)
        for row in TRANSITIONS:
            if self.state not in row.sources:
                continue
            cause = row.guard(self, sensed)
            if cause is None:
                continue
            target = row.target if row.target is not None else self.state_before_safe
            entries.append(self._enter(target, t, f"{row.name}: {cause}"))
            break
        return self._output(t, tuple(entries))

    def _enter(self, target: CarryState, t: float, cause: str) -> LogEntry:
        source = self.state
        if target == CarryState.SAFE:
            self.state_before_safe = source
            self._held_when_safe = STATE_SPECS[source].holding
        if source == CarryState.HOLD_LIFT and target == CarryState.HOLD_STAND:
            self.carry_start_s = t
        if source == CarryState.HOLD_WALK_DOUBLE and target == CarryState.HOLD_STAND:
            self.stops += 1
        if target == CarryState.WALK_DOUBLE and source == CarryState.START:
            self.approach_start_s = t
        self.state = target
        self.state_entry_s = t
        self.visited.append(target)
        entry = LogEntry(t, "transition", str(source), str(target), cause)
        self.log.append(entry)
        log = logger.warning if target == CarryState.SAFE else logger.info
        log("%.3f s: %s -> %s (%s)", t, source, target, cause)
        return entry

    def _update_role(self, t: float, entries: list[LogEntry]) -> None:
        cause = None
        for event, role in (("lead", Role.LEADER), ("follow", Role.FOLLOWER)):
            if self._take_event(event):
                self._role_override = role
                cause = f"human input: {event}"
        if self._role_override is not None:
            role = self._role_override
        else:
            carry = self.carry_time(t)
            role = self.scenario.role.role_at(carry if carry is not None else 0.0)
            if role != self._role:
                cause = f"scheduled switch at carry time {carry or 0.0:.2f} s"
        if role != self._role:
            self._record(entries, LogEntry(t, "role", str(self._role), str(role), cause or ""))
            self._role = role

    def _update_yield(self, s: SensedState, entries: list[LogEntry]) -> None:
        """A leader whose partner pushes or pulls harder than its bound (the monitor's
        ``force_over_bound``: eq. 21's ``leader_max_force_n``, for long enough) yields: it
        follows for the rest of the carry (a ``lead`` request makes it lead again). A
        braced robot does not yield: it already stands against a force it cannot walk
        under."""
        if not (_role_leads(self) and s.force_over_bound):
            return
        if self.bracing or self.state not in _BRACE_STATES:
            return
        cause = s.force_over_bound_cause or "force monitor: yield"
        entry = LogEntry(s.time_s, "role", str(self._role), str(Role.FOLLOWER), cause)
        self._record(entries, entry, logging.WARNING)
        self._role_override = self._role = Role.FOLLOWER

    def _update_brace(self, s: SensedState, entries: list[LogEntry]) -> None:
        """Follow the dangerous-force monitor while the robot holds the object in a carry
        (standing or walking); elsewhere a brace ends at once."""
        carrying = self.state in _BRACE_STATES
        brace = s.force_brace and carrying
        if brace == self.bracing:
            return
        self.bracing = brace
        if brace or carrying:
            cause = s.force_cause or "force monitor: " + ("brace" if brace else "release")
        else:
            cause = f"force monitor: release, the robot no longer carries ({self.state})"
        source, target = (str(self._role), "brace") if brace else ("brace", str(self._role))
        self._record(entries, LogEntry(s.time_s, "monitor", source, target, cause), logging.WARNING)

    def _record(self, entries: list[LogEntry], entry: LogEntry, level: int = logging.INFO) -> None:
        """Log a role change or a brace: in the FSM's log, this tick's entries, and the
        Python log."""
        self.log.append(entry)
        entries.append(entry)
        logger.log(
            level,
            "%.3f s: %s %s -> %s (%s)",
            entry.time_s,
            entry.kind,
            entry.source,
            entry.target,
            entry.cause,
        )

    def _update_low_force(self, s: SensedState) -> None:
        if s.interaction_force_norm_n < self.scenario.role.follower_stop_force_n:
            if self.low_force_since_s is None:
                self.low_force_since_s = s.time_s
        else:
            self.low_force_since_s = None

    def _output(self, t: float, entries: tuple[LogEntry, ...]) -> FsmOutput:
        spec = STATE_SPECS[self.state]
        holding = spec.holding or (self.state == CarryState.SAFE and self._held_when_safe)
        if self.state in (S.HOLD_LIFT, S.HOLD_STAND, S.SAFE) or self.state in _HOLD_WALK:
            lift = self.scenario.lift_height_m
        else:
            lift = 0.0
        return FsmOutput(
            state=self.state,
            wbc_problem=spec.wbc_problem,
            wpg=WpgRequest(
                mode=spec.wpg_mode,
                role=self._role,
                leader_weight=self.scenario.role.leader_weight,
                reference=spec.reference,
                carry_time_s=self.carry_time(t),
                brace=self.bracing,
            ),
            holding=holding,
            grasp_targets=spec.grasp_targets,
            support=spec.support,
            object_lift_m=lift,
            entries=entries,
        )
