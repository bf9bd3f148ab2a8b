"""Collaboration metrics of a run and its outcome class.

What users of collaborative carrying report (DESIGN.md sec. 7): how hard the partner
works (its force and work on the object), whether the pair walks at the partner's
pace, how late the robot follows, and how close the robot came to losing balance.
Every metric is computed from the run's log (:class:`cocarry.run.signals.Signals`),
over the carrying states (standing or walking while holding after the lift). A metric
a run does not have (no carry, a partner that never intends to walk) is NaN, written
as null in ``summary.json``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from cocarry.carry.fsm import CarryState
from cocarry.errors import InvalidValueError
from cocarry.spatial import quat_yaw_rad

WALKING_STATES = [
    list(CarryState).index(s)
    for s in (CarryState.HOLD_WALK_DOUBLE, CarryState.HOLD_WALK_LEFT, CarryState.HOLD_WALK_RIGHT)
]
CARRY_STATES = [*WALKING_STATES, list(CarryState).index(CarryState.HOLD_STAND)]

OUTCOMES: tuple[str, ...] = (
    "completed",
    "fell",
    "dropped",
    "refused",
    "timed_out",
    "interrupted",
    "unstable",
    "crashed",
)
"""Outcome classes of a run: completed (the FSM reached ``done``); fell; dropped (the
object reached the floor while held); refused (infeasible before the run); timed_out
(an FSM state that never ended: a state timeout or the run's time limit); interrupted
(stopped from outside: Ctrl-C, SIGTERM, a kill); unstable (the physics diverged: a
simulation defect, not a fall); crashed (an exception: a defect)."""

INTENT_MIN_MPS = 1e-3
"""The partner intends to walk when its intended speed exceeds this [m/s]."""
LAG_MAX_S = 4.0
"""Longest lag the cross-correlation looks for [s]."""
HELD_S = 1.5
"""How long a force must be carried against to count as held [s]."""
VELOCITY_WINDOW_S = 0.8
"""Moving-average window of the robot's CoM velocity (one step: removes the sway) [s]."""


def outcome(
    completed: bool,
    fell: bool,
    dropped: bool,
    refused: bool,
    interrupted: bool = False,
    unstable: bool = False,
) -> str:
    """The outcome class (:data:`OUTCOMES`) of a run that did not raise."""
    if refused:
        return "refused"
    if unstable:
        return "unstable"
    if fell:
        return "fell"
    if dropped:
        return "dropped"
    if completed:
        return "completed"
    if interrupted:
        return "interrupted"
    return "timed_out"


class _Figures:
    """Named figures of a run, written into ``summary.json`` by name."""

    def as_dict(self) -> dict[str, float]:
        """The metrics by name."""
        return dict(self.__dict__)


@dataclass(frozen=True)
class CollaborationMetrics(_Figures):
    """How the pair carried.

    Attributes:
        partner_effort_mean_n: Mean horizontal force the human applies to the object
            while carrying [N].
        partner_effort_max_n: Largest such force [N].
        partner_work_j: Work of the human's horizontal force on its own motion while
            carrying, ``integral f_xy . v_body dt`` [J].
        partner_speed_ratio: The human's mean achieved speed over its mean intended
            speed, over the carrying ticks where it intends to walk [-].
        follower_lag_s: Delay of the robot's horizontal CoM velocity behind the human's,
            at the peak of their cross-correlation while carrying [s].
        zmp_margin_min_m: Smallest signed distance of the measured CoP inside the
            support polygon of the loaded soles after the hand calibration [m]
            (negative: it left the polygon).
        partner_force_held_n: Largest horizontal force of the human's that the robot
            carried against for :data:`HELD_S` without a break, its minimum over that
            time (the carry ends at a fall: the safe state is not a carrying state) [N].
    """

    partner_effort_mean_n: float
    partner_effort_max_n: float
    partner_work_j: float
    partner_speed_ratio: float
    follower_lag_s: float
    zmp_margin_min_m: float
    partner_force_held_n: float


def _moving_average(x: np.ndarray, n: int) -> np.ndarray:
    """Centred moving average of ``x`` (len, k) over ``n`` samples (edges shrink)."""
    if n <= 1 or len(x) == 0:
        return x
    kernel = np.ones(min(n, len(x)))  # longer than the signal, "same" would lengthen it
    counts = np.convolve(np.ones(len(x)), kernel, mode="same")
    return np.column_stack(
        [np.convolve(x[:, i], kernel, mode="same") / counts for i in range(x.shape[1])]
    )


def lag_s(v_lead: np.ndarray, v_follow: np.ndarray, dt_s: float) -> float:
    """Delay of ``v_follow`` (n, 2) behind ``v_lead`` (n, 2) [s]: the shift in
    [-LAG_MAX_S, LAG_MAX_S] that maximises their normalised cross-correlation (summed
    over both axes, means removed; negative: the follower is ahead); NaN when either
    hardly moves."""
    a = v_lead - v_lead.mean(axis=0)
    b = v_follow - v_follow.mean(axis=0)
    if len(a) < 4 or np.sum(a * a) < 1e-8 or np.sum(b * b) < 1e-8:
        return float("nan")
    n = len(a)
    max_shift = min(n // 2, round(LAG_MAX_S / dt_s))
    shifts = np.arange(-max_shift, max_shift + 1)
    scores = [
        float(np.sum(a[: n - k] * b[k:])) / (n - k)
        if k >= 0
        else float(np.sum(a[-k:] * b[: n + k])) / (n + k)
        for k in shifts
    ]
    return float(shifts[int(np.argmax(scores))]) * dt_s


def collaboration_metrics(
    t_s: np.ndarray,
    state: np.ndarray,
    human_force_n: np.ndarray,
    human_vel_mps: np.ndarray,
    human_intent_mps: np.ndarray,
    p_world_com_m: np.ndarray,
    zmp_margin_m: np.ndarray,
    calibration_s: float,
) -> CollaborationMetrics:
    """The metrics from the logged signals (one row per control tick).

    Args:
        t_s: (n,) time [s].
        state: (n,) FSM state index (:class:`cocarry.carry.fsm.CarryState` order).
        human_force_n: (n, >=2) the human's force on the object, world [N].
        human_vel_mps: (n, 2) the human's body velocity, world [m/s].
        human_intent_mps: (n, 2) its intended velocity, world [m/s].
        p_world_com_m: (n, >=2) measured CoM of the robot [m].
        zmp_margin_m: (n,) signed CoP margin in the support polygon [m] (NaN: no CoP).
        calibration_s: Time before which the margin is not counted [s].
    """
    nan = float("nan")
    carrying = np.isin(state, CARRY_STATES)
    margins = zmp_margin_m[(t_s >= calibration_s) & np.isfinite(zmp_margin_m)]
    margin_min = float(np.min(margins)) if margins.size else nan
    if not carrying.any() or len(t_s) < 2:
        return CollaborationMetrics(nan, nan, nan, nan, nan, margin_min, nan)
    dt = float(np.median(np.diff(t_s)))
    f_xy = human_force_n[:, :2]
    effort_all = np.linalg.norm(f_xy, axis=1)
    effort = effort_all[carrying]
    window = max(1, round(HELD_S / dt))
    held = nan
    if len(t_s) >= window:
        carried = np.where(carrying, effort_all, 0.0)  # a tick out of the carry breaks it
        held = float(np.max(np.lib.stride_tricks.sliding_window_view(carried, window).min(axis=1)))
    work = float(np.sum(np.sum(f_xy * human_vel_mps, axis=1)[carrying]) * dt)
    intent_speed = np.linalg.norm(human_intent_mps, axis=1)
    intends = carrying & (intent_speed > INTENT_MIN_MPS)
    ratio = nan
    if intends.any():
        achieved = np.linalg.norm(human_vel_mps, axis=1)[intends]
        ratio = float(np.mean(achieved) / np.mean(intent_speed[intends]))
    v_com = np.gradient(p_world_com_m[:, :2], t_s, axis=0)
    v_com = _moving_average(v_com, round(VELOCITY_WINDOW_S / dt))
    lag = lag_s(human_vel_mps[carrying], v_com[carrying], dt)
    return CollaborationMetrics(
        partner_effort_mean_n=float(np.mean(effort)),
        partner_effort_max_n=float(np.max(effort)),
        partner_work_j=work,
        partner_speed_ratio=ratio,
        follower_lag_s=lag,
        zmp_margin_min_m=margin_min,
        partner_force_held_n=held,
    )


STRIDE_S = 1.6
"""A gait cycle of two steps [s]: the window that removes the CoM's sway from its path
(two steps of the walking MPC's default timing, 0.7 s swing and 0.1 s transition; the
log does not carry the run's own step period, and a window off by a few tenths of a
second leaves only a fraction of the sway)."""


def path_speed_mps(t_s: np.ndarray, p_world_com_m: np.ndarray, walking: np.ndarray) -> float:
    """Mean speed along the CoM's path from the first walking tick to the last [m/s]: the
    length of the path of its moving average over a stride (:data:`STRIDE_S`, which takes
    out the sway) over the time. On a turning path it is the speed the walk kept, where
    the net displacement over the time would read less (0 for a U-turn back to the start).
    0 without a walk."""
    idx = np.flatnonzero(walking)
    if idx.size < 2 or t_s[idx[-1]] <= t_s[idx[0]]:
        return 0.0
    first, last = int(idx[0]), int(idx[-1])
    dt = float(np.median(np.diff(t_s)))
    window = max(1, round(STRIDE_S / dt)) if dt > 0.0 else 1
    smooth = _moving_average(p_world_com_m[:, :2], window)[first : last + 1]
    length = float(np.sum(np.linalg.norm(np.diff(smooth, axis=0), axis=1)))
    return length / float(t_s[last] - t_s[first])


@dataclass(frozen=True)
class TurnMetrics(_Figures):
    """How far the pair turned while carrying, from the first carrying tick to the last.

    Headings are unwrapped, so a U-turn is 180 deg, not 0. For a pair that walks straight
    every figure is near 0.

    Attributes:
        robot_turned_deg: The robot's measured base yaw change [deg].
        partner_turned_deg: The partner's facing change [deg] (NaN: no partner).
        object_turned_deg: The held object's yaw change [deg].
        heading_gap_deg: ``|robot_turned - partner_turned|`` at the end [deg]: the pair
            faces as it did relative to each other when it is within a few degrees.
        object_gap_max_deg: Largest ``|object's yaw change - robot's yaw change|`` while
            carrying [deg]: the object turns with the robot when it is small.
    """

    robot_turned_deg: float
    partner_turned_deg: float
    object_turned_deg: float
    heading_gap_deg: float
    object_gap_max_deg: float


def _yaw_deg(quat_xyzw: np.ndarray) -> np.ndarray:
    """Unwrapped yaw [deg] of (n, 4) quaternions (x, y, z, w)."""
    x, y, z, w = quat_xyzw.T
    return np.degrees(np.unwrap(quat_yaw_rad(x, y, z, w)))


def turn_metrics(
    state: np.ndarray,
    base_quat_xyzw: np.ndarray,
    object_quat_xyzw: np.ndarray,
    partner_heading_rad: np.ndarray | None,
) -> TurnMetrics:
    """The turn figures from the logged signals (one row per control tick).

    Args:
        state: (n,) FSM state index (:class:`cocarry.carry.fsm.CarryState` order).
        base_quat_xyzw: (n, 4) the measured floating base's orientation.
        object_quat_xyzw: (n, 4) the object's orientation.
        partner_heading_rad: (n,) the partner's facing [rad], or None (no partner).
    """
    nan = float("nan")
    carrying = np.flatnonzero(np.isin(state, CARRY_STATES))
    if carrying.size < 2:
        return TurnMetrics(nan, nan, nan, nan, nan)
    first, last = int(carrying[0]), int(carrying[-1])
    robot = _yaw_deg(base_quat_xyzw[first : last + 1])
    obj = _yaw_deg(object_quat_xyzw[first : last + 1])
    robot_turned = float(robot[-1] - robot[0])
    gap = (obj - obj[0]) - (robot - robot[0])
    partner_turned = nan
    if partner_heading_rad is not None:
        partner = np.degrees(np.unwrap(partner_heading_rad[first : last + 1]))
        partner_turned = float(partner[-1] - partner[0])
    return TurnMetrics(
        robot_turned_deg=robot_turned,
        partner_turned_deg=partner_turned,
        object_turned_deg=float(obj[-1] - obj[0]),
        heading_gap_deg=abs(robot_turned - partner_turned),
        object_gap_max_deg=float(np.max(np.abs(gap))),
    )


SATURATED_RATIO = 0.999
"""A joint torque at least this fraction of its effort limit counts as saturated [-]."""


@dataclass(frozen=True)
class EffortMetrics(_Figures):
    """How hard the joints pushed against their effort limits (the URDF's), from the
    logged actuator torques. The simulator clips each actuator to its limit, so a torque
    never exceeds it: a saturated joint is one that asked for more and got the limit.

    Attributes:
        effort_ratio_max: Largest ``|tau| / limit`` over the joints and the ticks [-].
        effort_saturated_fraction: Fraction of the ticks on which some joint is
            saturated (``|tau| >= SATURATED_RATIO limit``) [-].
        effort_saturated_joint: The joint saturated on the most ticks ("" when none).
        effort_saturated_joint_fraction: The fraction of the ticks it is saturated on [-].
    """

    effort_ratio_max: float
    effort_saturated_fraction: float
    effort_saturated_joint: str
    effort_saturated_joint_fraction: float


def effort_ratio(
    tau_nm: np.ndarray, limit_nm: np.ndarray, joint_names: tuple[str, ...]
) -> np.ndarray:
    """``|tau| / limit`` of (n, joints) logged torques against per-joint limits [N m]
    (each limit must be positive) [-]."""
    _require_positive(limit_nm, joint_names)
    return np.abs(tau_nm) / limit_nm


def _require_positive(limit_nm: np.ndarray, joint_names: tuple[str, ...]) -> None:
    for joint, limit in zip(joint_names, limit_nm, strict=True):
        if not limit > 0.0:
            raise InvalidValueError(f"effort limit of {joint}", float(limit), "> 0 N m")


def effort_ranking(ratio: np.ndarray) -> np.ndarray:
    """The joints' indices nearest their limits first, from (n, joints) ``|tau| / limit``:
    the joints saturated on more ticks first (among equally often saturated ones, model
    order), then the joints never saturated by their largest ratio. Its first joint is
    :class:`EffortMetrics`'s ``effort_saturated_joint`` when some joint saturates."""
    if ratio.shape[0] == 0:
        return np.arange(ratio.shape[1])
    fraction = np.mean(ratio >= SATURATED_RATIO, axis=0)
    never = np.where(fraction > 0.0, 0.0, -np.max(ratio, axis=0))
    return np.lexsort((never, -fraction))  # stable: ties keep model order


def effort_metrics(
    tau_nm: np.ndarray, limit_nm: np.ndarray, joint_names: tuple[str, ...]
) -> EffortMetrics:
    """The effort figures of (n, joints) logged torques against per-joint limits [N m]."""
    ratio = effort_ratio(tau_nm, limit_nm, joint_names)  # checks the limits
    if tau_nm.size == 0:
        return EffortMetrics(0.0, 0.0, "", 0.0)
    saturated = ratio >= SATURATED_RATIO
    per_joint = np.mean(saturated, axis=0)
    worst = int(effort_ranking(ratio)[0])
    return EffortMetrics(
        effort_ratio_max=float(np.max(ratio)),
        effort_saturated_fraction=float(np.mean(np.any(saturated, axis=1))),
        effort_saturated_joint=joint_names[worst] if per_joint[worst] > 0.0 else "",
        effort_saturated_joint_fraction=float(per_joint[worst]),
    )
