"""The benchmark's problem runs and solves on the fast path (no timing is asserted)."""

from __future__ import annotations

import json

import pytest

from cocarry.bench import wbc as bench
from cocarry.robot import RobotModel


def test_bench_problem_runs_without_peer(
    talos: RobotModel, capsys: pytest.CaptureFixture[str]
) -> None:
    assert bench.main(["--json", "--ticks", "20", "--warmup", "2", "--no-peer"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["fallbacks"] == 0
    assert out["paths"]["reduced"] == 20
    assert out["contact_fz_N"] == pytest.approx(talos.mass_kg * 9.81, rel=5e-3)
    assert out["peer"] is None and out["ratio"] is None
