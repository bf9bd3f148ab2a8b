"""The hold demo on every robot: it stands with the box, sharing its weight with the human,
where its description says an object held in both hands sits."""

import pytest

from cocarry.demos.hold import run_hold


@pytest.mark.parametrize("name", ["g1", "romeo"])  # Talos: tests/sim/test_wrist_ft.py
def test_the_robot_stands_holding_the_box_and_feels_its_share(name: str) -> None:
    summary = run_hold(name, "box", duration_s=3.0)
    assert summary.max_tilt_deg < 3.0 and summary.base_drift_m < 0.05
    # about half of the box's weight, and the wrists measure what the robot carries
    assert 0.3 < summary.robot_share_n / summary.object_weight_n < 0.7
    assert abs(summary.share_error_n) < 1.0
