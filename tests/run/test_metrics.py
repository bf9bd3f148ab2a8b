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
