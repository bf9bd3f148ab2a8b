"""The shipped ``demo`` script played headless on the stretcher (``cocarry live --script``).

The script drives the partner as a person at the keys would: forward, stand, turn the
walking direction 30 deg to the left, forward again, stand, place. The robot must follow
(walk as far, after the partner's direction), keep its heading (the agents do not turn:
issue 12), complete the carry, and leave the outputs of ``cocarry run``.
"""

import json
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from cocarry.live.cli import main as live_main
from cocarry.run.cli import main as run_main
from cocarry.run.record import read_log


@pytest.fixture(scope="module")
def demo(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("live") / "demo"
    assert live_main(["stretcher", "--short", "--script", "demo", "--out", str(out)]) == 0
    return out


def _names(folder: Path) -> set[str]:
    return {p.name for p in folder.iterdir()} | {
        f"log/{p.suffix}" for p in (folder / "log").iterdir()
    }


def test_demo_completes_with_the_outputs_of_cocarry_run(demo: Path, tmp_path: Path) -> None:
    summary = json.loads((demo / "summary.json").read_text())
    assert summary["completed"] is True and summary["fell"] is False
    assert summary["qp_failures"] == 0
    ran = tmp_path / "run"
    # (a run of 0.5 s fails in its plots: fig13 gets 100 samples for 160 times)
    run_main(["stretcher", "--short", "--duration", "1.0", "--out", str(ran)])
    assert _names(demo) == _names(ran)
    assert json.loads((demo / "run.json").read_text())["scenario"]["name"] == "stretcher-short"


def test_demo_robot_follows_the_turned_walk_and_keeps_its_heading(demo: Path) -> None:
    s = read_log(demo / "log")
    carry_start = next(
        r["time_s"]
        for r in json.loads((demo / "fsm_log.json").read_text())
        if r["target"] == "hold_stand"
    )
    t, base, q = s.array("t"), s.array("base"), s.array("q")

    def at(carry_s: float) -> int:
        return int(np.searchsorted(t, carry_start + carry_s))

    # first leg (straight ahead, carry time 0.5-10 s), second leg (30 deg left, 10-19.5 s)
    first = base[at(10.0), :2] - base[at(0.0), :2]
    second = base[at(19.5), :2] - base[at(10.0), :2]
    assert first[0] > 0.3 and abs(first[1]) < 0.05
    assert second[0] > 0.3
    assert np.degrees(np.arctan2(second[1], second[0])) > 8.0  # after the partner, leftwards
    assert np.linalg.norm(base[-1, :2] - base[0, :2]) > 0.8
    # the partner's intention turned by 30 deg
    intent = s.array("human_intent")
    later = intent[at(12.0)]
    assert np.degrees(np.arctan2(later[1], later[0])) == pytest.approx(30.0, abs=1e-6)
    yaw = [
        np.degrees(pin.log3(pin.Quaternion(q[i, 3:7]).toRotationMatrix())[2])
        for i in range(0, len(t), 50)
    ]
    assert max(abs(y) for y in yaw) < 4.0  # the robot does not turn (issue 12)
