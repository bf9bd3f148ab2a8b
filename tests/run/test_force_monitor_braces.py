"""The dangerous-force monitor in the closed loop: a follower pushed sideways by its
partner harder than a single support holds stops following and braces, and stays up.

The case is the shipped table (short), with the partner pushing the table 35 N sideways
from 1 s into the carry, as the envelope campaigns do (``by = "partner"``: the human
pushes and keeps its course). On Talos that push uses 0.7 of a single support's ZMP
band (eq. 3). Without the monitor (``[gains.monitor] enabled = false``) this run falls
during its fourth single support (measured 2026-12-22: the CoM leaves its reference by
15 cm after the push ends, tilt 15 deg at 13.4 s); the README gives the figures.
"""

from pathlib import Path

import numpy as np
import pytest

from cocarry.carry.fsm import CarryState
from cocarry.carry.scenario import load_scenario, shipped_scenario_path
from cocarry.run.report import summarize
from cocarry.run.runner import CarryRun, RunOptions

_STATE = {str(state): i for i, state in enumerate(CarryState)}
"""The FSM state's index, as the run record logs it."""

PUSH = """
[[pushes]]
time_s = 1.0
force_n = 35.0
heading_deg = 90.0
ramp_s = 1.0
by = "partner"
"""


@pytest.fixture(scope="module")
def braced(tmp_path_factory: pytest.TempPathFactory) -> tuple[dict, list[dict], object]:
    text = (
        shipped_scenario_path("table")
        .read_text()
        .replace('name = "table"', 'name = "table-pushed-sideways"')
    )
    path: Path = tmp_path_factory.mktemp("scenario") / "table-pushed-sideways.toml"
    path.write_text(text + PUSH)
    run = CarryRun(load_scenario(path, short=True), RunOptions())
    result = run.run()
    return summarize(result), result.fsm_log, result


def test_the_pushed_follower_braces_before_any_fall_and_completes(braced) -> None:
    summary, fsm_log, _ = braced
    assert summary["completed"] is True and summary["fell"] is False
    assert summary["object_dropped"] is False
    monitor = [e for e in fsm_log if e["kind"] == "monitor"]
    assert monitor, "the monitor never acted"
    first = monitor[0]
    assert (first["source"], first["target"]) == ("follower", "brace")
    assert first["cause"].startswith("force monitor: brace, eq. 3 ZMP offset")
    # it stood: the walk stopped because of the brace, and no walk started while braced
    stops = [e for e in fsm_log if e["cause"] == "stop_walking: force monitor: bracing, standing"]
    assert len(stops) == 1 and stops[0]["time_s"] > first["time_s"]
    assert not any(
        e["kind"] == "transition"
        and e["cause"].startswith("start_walking")
        and e["time_s"] > first["time_s"]
        for e in fsm_log
    )
    assert "safe" not in summary["fsm_states"]


def test_while_braced_the_robot_holds_the_sideways_push_on_its_two_feet(braced) -> None:
    _, _, result = braced
    signals = result.signals
    push_y = signals.array("push")[:, 1]
    standing = signals.array("walking").ravel() < 0.5
    carrying = np.isin(signals.array("state").ravel(), [_STATE["hold_stand"]])
    held = standing & carrying & (push_y > 20.0)
    assert held.sum() * 0.005 > 0.5  # at least half a second standing under the push
    # the measured CoP stays inside the support, and the robot upright
    assert np.all(signals.array("zmp_in_support").ravel()[held] > 0.5)
    assert np.max(signals.array("tilt_deg").ravel()[held]) < 5.0


def test_a_leader_path_resumed_after_a_brace_skips_what_was_walked_before_it() -> None:
    from cocarry.carry.scenario import PathSegment
    from cocarry.run.runner import _leader_path

    segments = (
        PathSegment(0.1, 0.0, 2.0, 0.0),
        PathSegment(0.0, 0.0, 1.0, 0.0),
        PathSegment(0.1, 0.0, 4.0, 90.0),
    )
    path = _leader_path(segments, skip_s=4.0)  # 1 s into the turning segment
    (segment,) = path.segments
    assert segment.duration_s == pytest.approx(3.0)
    assert segment.heading_rad == pytest.approx(np.radians(22.5))
    assert segment.turn_rad == pytest.approx(np.radians(67.5))
    assert _leader_path(segments).segments[0].duration_s == pytest.approx(2.0)
    # all of it behind: a path that stands
    (still,) = _leader_path(segments, skip_s=10.0).segments
    assert still.speed_mps == 0.0
