"""Collaboration metrics and outcome classes, on signals whose answers are known."""

import numpy as np
import pytest

from cocarry.run.metrics import CARRY_STATES, collaboration_metrics, lag_s, outcome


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
