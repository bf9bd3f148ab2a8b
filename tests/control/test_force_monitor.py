"""The dangerous-force monitor: eq. 3's ZMP offset against the single-support band."""

from __future__ import annotations

import math

import numpy as np
import pytest

from cocarry.control.force_monitor import ForceMonitor, ForceMonitorParams
from cocarry.errors import InvalidValueError
from cocarry.wpg.params import GRAVITY_MPS2, RobotParams

ROBOT = RobotParams()  # Talos's figures
DT = 0.005


def _sideways(force_n: float) -> np.ndarray:
    return np.array([0.0, force_n, 0.0, 0.0, 0.0, 0.0])


def test_the_load_is_eq3s_offset_over_the_single_support_band() -> None:
    monitor = ForceMonitor(ROBOT)
    band_y = 0.5 * ROBOT.sole_width_m - ROBOT.zmp_margin_y_m
    load, (fwd, left) = monitor.load(_sideways(20.0), 0.0)
    # a horizontal force f at the CoM moves the ZMP by c_z f / (m g) (eq. 3)
    expected = ROBOT.com_height_m * 20.0 / (ROBOT.mass_kg * GRAVITY_MPS2)
    assert abs(left) == pytest.approx(expected, rel=1e-9)
    assert fwd == pytest.approx(0.0, abs=1e-12)
    assert load == pytest.approx(expected / band_y, rel=1e-9)
    # the same force along the feet is judged against the longer band
    load_x, _ = monitor.load(np.array([20.0, 0, 0, 0, 0, 0]), 0.0)
    assert load_x == pytest.approx(expected / (0.5 * ROBOT.sole_length_m - ROBOT.zmp_margin_x_m))
    assert load_x < load


def test_the_load_is_taken_in_the_feets_frame() -> None:
    monitor = ForceMonitor(ROBOT)
    # a world +x force on feet facing +y is sideways to them (to their right)
    load, (fwd, left) = monitor.load(np.array([20.0, 0, 0, 0, 0, 0]), math.pi / 2)
    load_side, _ = monitor.load(_sideways(20.0), 0.0)
    assert load == pytest.approx(load_side)
    assert left < 0.0 and fwd == pytest.approx(0.0, abs=1e-12)


def test_it_braces_after_the_confirmation_and_lets_go_after_the_release_time() -> None:
    params = ForceMonitorParams(brace_load=0.6, release_load=0.35, confirm_s=0.2, release_s=1.0)
    monitor = ForceMonitor(ROBOT, params)
    strong, weak = _sideways(30.0), _sideways(5.0)  # loads 0.84 and 0.14 on Talos
    t, braced_at, released_at, causes = 0.0, None, None, []
    for _ in range(int(3.0 / DT)):
        t += DT
        a = monitor.update(t, strong if t < 1.0 else weak, 0.0)
        if a.cause:
            causes.append(a.cause)
        if a.brace and braced_at is None:
            braced_at = t
        if braced_at is not None and not a.brace and released_at is None:
            released_at = t
    assert braced_at == pytest.approx(0.2, abs=2 * DT)
    assert released_at == pytest.approx(2.0, abs=2 * DT)
    assert len(causes) == 2
    assert (
        causes[0].startswith("force monitor: brace") and "0.84 of the single-support" in causes[0]
    )
    assert causes[1].startswith("force monitor: release")


def test_a_short_push_or_a_force_between_the_thresholds_changes_nothing() -> None:
    monitor = ForceMonitor(ROBOT)
    t = 0.0
    for k in range(int(2.0 / DT)):
        t += DT
        # 0.15 s above the brace load, then a force between the two thresholds
        h = _sideways(30.0) if k < int(0.15 / DT) else _sideways(17.0)
        assert not monitor.update(t, h, 0.0).brace
    # once braced, a force between the thresholds keeps it braced
    for _ in range(int(0.3 / DT)):
        t += DT
        monitor.update(t, _sideways(30.0), 0.0)
    assert monitor.bracing
    for _ in range(int(3.0 / DT)):
        t += DT
        assert monitor.update(t, _sideways(17.0), 0.0).brace


def test_a_force_beyond_the_leaders_bound_for_the_yield_time_is_reported() -> None:
    monitor = ForceMonitor(ROBOT, ForceMonitorParams(yield_s=0.5), leader_bound_n=30.0)
    pull = np.array([-35.0, 0.0, 0.0, 0.0, 0.0, 0.0])  # held back, within the band (0.54)
    t, first = 0.0, None
    for _ in range(int(1.0 / DT)):
        t += DT
        a = monitor.update(t, pull, 0.0)
        assert not a.brace
        if a.over_bound and first is None:
            first = t
            assert a.over_bound_cause == (
                "force monitor: yield, interaction force 35.0 N > the leader's bound 30.0 N "
                "for 0.50 s"
            )
    assert first == pytest.approx(0.5, abs=2 * DT)
    # a force at the bound, or beyond it only briefly, is not reported
    monitor = ForceMonitor(ROBOT, leader_bound_n=30.0)
    for k in range(int(2.0 / DT)):
        h = pull if k % 80 < 60 else np.zeros(6)  # beyond it for 0.3 s at a time
        assert not monitor.update(k * DT, h, 0.0).over_bound


def test_a_disabled_monitor_reports_the_load_and_never_braces() -> None:
    monitor = ForceMonitor(ROBOT, ForceMonitorParams(enabled=False), leader_bound_n=10.0)
    for k in range(400):
        a = monitor.update(k * DT, _sideways(40.0), 0.0)
        assert not a.brace and a.cause is None and not a.over_bound
    assert a.load > 1.0


@pytest.mark.parametrize(
    ("kwargs", "name"),
    [
        ({"brace_load": 0.0}, "brace_load"),
        ({"brace_load": 1.5}, "brace_load"),
        ({"release_load": 0.7}, "release_load"),
        ({"confirm_s": 0.0}, "confirm_s"),
        ({"release_s": -1.0}, "release_s"),
        ({"yield_s": 0.0}, "yield_s"),
    ],
)
def test_bad_thresholds_are_refused_by_name(kwargs: dict, name: str) -> None:
    with pytest.raises((InvalidValueError, ValueError), match=name):
        ForceMonitorParams(**kwargs)
