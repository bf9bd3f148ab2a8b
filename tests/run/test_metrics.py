"""Collaboration metrics and outcome classes, on signals whose answers are known."""

import numpy as np
import pytest

from cocarry.run.metrics import (
    CARRY_STATES,
    collaboration_metrics,
    effort_metrics,
    effort_ranking,
    effort_ratio,
    lag_s,
    outcome,
    path_speed_mps,
    turn_metrics,
)


def _signals(n: int = 2000, dt: float = 0.005):
    t = np.arange(n) * dt
    state = np.full(n, CARRY_STATES[0], dtype=float)
    state[:100] = 0  # before the carry: not counted
    intent = np.zeros((n, 2))
    intent[:, 0] = 0.1
    vel = np.zeros((n, 2))
    vel[:, 0] = 0.08
    force = np.zeros((n, 3))
    force[:, 0] = 3.0
    force[:, 1] = 4.0  # |f_xy| = 5 N
    force[:100, 0] = 100.0
    com = np.zeros((n, 3))
    com[:, 0] = 0.08 * t
    margin = np.full(n, 0.03)
    margin[1500] = 0.004
    margin[10] = -0.5  # during the calibration: not counted
    return t, state, force, vel, intent, com, margin


def test_effort_work_speed_ratio_and_margin() -> None:
    t, state, force, vel, intent, com, margin = _signals()
    m = collaboration_metrics(t, state, force, vel, intent, com, margin, calibration_s=0.4)
    assert m.partner_effort_mean_n == pytest.approx(5.0)
    assert m.partner_effort_max_n == pytest.approx(5.0)
    carried_s = 1900 * 0.005
    assert m.partner_work_j == pytest.approx(3.0 * 0.08 * carried_s)
    assert m.partner_speed_ratio == pytest.approx(0.8)
    assert m.zmp_margin_min_m == pytest.approx(0.004)


def test_the_force_held_is_the_largest_carried_for_the_hold_time() -> None:
    t, state, force, vel, intent, com, margin = _signals(n=3000)
    force[:, :2] = 0.0
    force[100:, 0] = np.minimum(10.0 * (t[100:] - t[100]), 120.0)  # a ramp to 120 N at 12.5 s
    force[1000:1200, 0] = 80.0  # 80 N for 1 s only (shorter than HELD_S), at 5-6 s
    m = collaboration_metrics(t, state, force, vel, intent, com, margin, calibration_s=0.4)
    assert m.partner_force_held_n == pytest.approx(120.0)  # its last 2.5 s
    # the robot falls (leaves the carrying states) at 8 s: what it held before counts
    state[1600:] = 0
    m = collaboration_metrics(t, state, force, vel, intent, com, margin, calibration_s=0.4)
    # the 1.5 s before the fall: the ramp from 6.5 s on, 60 N at its start (the 80 N
    # second does not count: no 1.5 s window holds more than 55 N with it)
    assert m.partner_force_held_n == pytest.approx(force[1300, 0], abs=1e-6)


def test_lag_of_a_delayed_copy() -> None:
    dt = 0.005
    t = np.arange(3000) * dt
    lead = np.column_stack([np.sin(0.8 * t) + 0.3 * np.sin(2.1 * t), 0.2 * np.cos(1.3 * t)])
    delay = 120  # 0.6 s
    follow = np.vstack([np.repeat(lead[:1], delay, axis=0), lead[:-delay]])
    assert lag_s(lead, follow, dt) == pytest.approx(0.6, abs=0.03)
    assert lag_s(follow, lead, dt) == pytest.approx(-0.6, abs=0.03)
    assert np.isnan(lag_s(np.zeros((100, 2)), lead[:100], dt))


def test_no_carry_gives_no_partner_figures() -> None:
    t, state, force, vel, intent, com, margin = _signals()
    state[:] = 0
    m = collaboration_metrics(t, state, force, vel, intent, com, margin, calibration_s=0.4)
    assert np.isnan(m.partner_effort_mean_n) and np.isnan(m.partner_speed_ratio)
    assert m.zmp_margin_min_m == pytest.approx(0.004)


def test_outcome_classes() -> None:
    assert outcome(True, False, False, False) == "completed"
    assert outcome(False, True, True, False) == "fell"
    assert outcome(False, False, True, False) == "dropped"
    assert outcome(False, False, False, True) == "refused"
    assert outcome(False, False, False, False) == "timed_out"


def test_a_run_shorter_than_the_averaging_windows_is_plotted_and_measured(tmp_path) -> None:
    """0.5 s of log (100 ticks) against the 0.8 s windows: the plot and the metrics keep
    the log's length (a run stopped early by --duration or a signal)."""
    from cocarry.run.metrics import _moving_average
    from cocarry.run.report import plot_collaboration
    from cocarry.run.signals import Signals

    x = np.arange(100.0)[:, None]
    assert _moving_average(x, 160).shape == (100, 1)
    signals = Signals()
    for i in range(100):
        signals.add(
            t=0.005 * i,
            state=0.0,
            human_force=np.array([1.0, 0.0, 0.0]),
            push=np.zeros(2),
            com=np.array([0.001 * i, 0.0, 0.9]),
            human_intent=np.zeros(2),
            human_vel=np.zeros(2),
            zmp_margin=0.05,
        )
    plot_collaboration(signals, tmp_path / "fig13.png", "short")
    assert (tmp_path / "fig13.png").stat().st_size > 10_000


def _quat_xyzw(yaw_rad: np.ndarray) -> np.ndarray:
    return np.column_stack(
        [np.zeros_like(yaw_rad), np.zeros_like(yaw_rad), np.sin(yaw_rad / 2), np.cos(yaw_rad / 2)]
    )


def test_turn_metrics_unwrap_a_u_turn() -> None:
    n = 2001
    state = np.full(n, CARRY_STATES[0])
    state[:100] = 0  # before the carry: not counted
    turn = np.linspace(0.0, np.pi, n)
    turn[:100] = 0.0
    base = _quat_xyzw(np.pi * 0.9 + turn)  # crosses +-180 deg on the way
    lag = np.zeros(n)  # while carrying, the object lags by up to 6 deg, then not
    lag[100:] = np.radians(6.0) * np.sin(np.linspace(0.0, np.pi, n - 100))
    obj = _quat_xyzw(np.pi * 0.9 + turn - lag)
    # the partner turns 171 deg, its heading logged wrapped to (-pi, pi]: it jumps
    partner = np.remainder(np.pi * 0.5 + turn * 0.95 + np.pi, 2 * np.pi) - np.pi
    assert np.abs(np.diff(partner)).max() > np.pi
    m = turn_metrics(state, base, obj, partner)
    assert m.robot_turned_deg == pytest.approx(180.0 * (1 - 100 / 2000), abs=0.2)
    assert m.object_turned_deg == pytest.approx(m.robot_turned_deg, abs=1e-6)
    assert m.partner_turned_deg == pytest.approx(0.95 * m.robot_turned_deg, abs=0.2)
    assert m.heading_gap_deg == pytest.approx(0.05 * m.robot_turned_deg, abs=0.2)
    assert m.object_gap_max_deg == pytest.approx(6.0, abs=0.05)
    # no carry: NaN
    assert np.isnan(turn_metrics(np.zeros(n), base, obj, partner).robot_turned_deg)
    # without a partner (the report passes None): the partner's figures are NaN
    alone = turn_metrics(state, base, obj, None)
    assert np.isnan(alone.partner_turned_deg) and np.isnan(alone.heading_gap_deg)
    assert alone.robot_turned_deg == pytest.approx(m.robot_turned_deg)


def test_path_speed_follows_the_arc_not_the_displacement() -> None:
    # a half circle of radius 0.5 m at 0.1 m/s with a 3 cm sideways sway at the stride
    dt = 0.005
    t = np.arange(0.0, np.pi * 0.5 / 0.1, dt)
    angle = 0.1 * t / 0.5
    sway = 0.03 * np.sin(2 * np.pi * t / 1.6)
    r = 0.5 + sway
    p = np.column_stack([r * np.sin(angle), 0.5 - r * np.cos(angle)])
    walking = np.ones(len(t), bool)
    assert path_speed_mps(t, p, walking) == pytest.approx(0.1, rel=0.05)
    displacement = np.linalg.norm(p[-1] - p[0]) / (t[-1] - t[0])
    assert displacement < 0.07
    assert path_speed_mps(t, p, np.zeros(len(t), bool)) == 0.0


def test_effort_metrics_name_the_joint_held_at_its_limit() -> None:
    limits = np.array([10.0, 2.0, 50.0])
    tau = np.zeros((100, 3))
    tau[:, 0] = 5.0  # half its limit throughout
    tau[:40, 1] = -2.0  # at its (clipped) limit on 40 ticks
    tau[90:, 2] = 50.0  # at its limit on the last 10
    m = effort_metrics(tau, limits, ("hip", "wrist", "knee"))
    assert m.effort_ratio_max == pytest.approx(1.0)
    assert m.effort_saturated_fraction == pytest.approx(0.5)  # ticks 0-39 and 90-99
    assert m.effort_saturated_joint == "wrist"
    assert m.effort_saturated_joint_fraction == pytest.approx(0.4)
    quiet = effort_metrics(0.5 * tau, limits, ("hip", "wrist", "knee"))
    assert quiet.effort_saturated_fraction == 0.0 and quiet.effort_saturated_joint == ""
    assert quiet.effort_ratio_max == pytest.approx(0.5)


def test_effort_ranking_puts_the_most_often_saturated_joints_first() -> None:
    limits = np.array([10.0, 2.0, 50.0, 4.0])
    names = ("hip", "wrist", "knee", "elbow")
    tau = np.zeros((100, 4))
    tau[:, 0] = 9.0  # 0.9 of its limit throughout, never saturated
    tau[:40, 1] = -2.0  # saturated on 40 ticks
    tau[90:, 2] = 50.0  # on 10
    tau[:10, 3] = 4.0  # on 10 too: after the knee, in model order
    ratio = effort_ratio(tau, limits, names)
    assert [names[i] for i in effort_ranking(ratio)] == ["wrist", "knee", "elbow", "hip"]
    assert effort_metrics(tau, limits, names).effort_saturated_joint == "wrist"
    # no joint saturated: by the largest ratio (the knee and the elbow tie at 0.5)
    ratio = effort_ratio(0.5 * tau, limits, names)
    assert [names[i] for i in effort_ranking(ratio)] == ["wrist", "knee", "elbow", "hip"]
    ratio = effort_ratio(np.column_stack([tau[:, 0], 0.1 * tau[:, 1:]]), limits, names)
    assert [names[i] for i in effort_ranking(ratio)] == ["hip", "wrist", "knee", "elbow"]
