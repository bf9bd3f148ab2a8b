"""Runs that survive: Ctrl-C, SIGTERM and SIGKILL on a short run leave a summary that says
interrupted and a log that reaches the stop; a replay draws the logged object where it
was; two runs with the same seed write the same bytes; ``cocarry report`` rebuilds the
summary a run wrote, byte for byte."""

import json
import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from cocarry.run.record import read_log
from cocarry.run.replay import replay

SCENARIO = "bucket"
DT_S = 0.005
ENV = {**os.environ, "OPENBLAS_NUM_THREADS": "1", "MUJOCO_GL": "egl"}


def _cocarry(*args: str) -> list[str]:
    return [sys.executable, "-m", "cocarry.cli", *args]


def _start(out: Path, *extra: str) -> subprocess.Popen:
    return subprocess.Popen(
        _cocarry("run", SCENARIO, "--short", "--out", str(out), "-v", *extra),
        env=ENV,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )


def _wait_for_part(out: Path, index: int, process: subprocess.Popen) -> None:
    part = out / "log" / f"part-{index:05d}.parquet"
    deadline = time.monotonic() + 240
    while not part.exists():
        assert process.poll() is None, process.communicate()[1]
        assert time.monotonic() < deadline, "the run wrote no log"
        time.sleep(0.05)


@pytest.mark.parametrize(("number", "code"), [(signal.SIGINT, 130), (signal.SIGTERM, 143)])
def test_a_signal_stops_the_run_at_its_tick_and_the_report_is_written(
    tmp_path: Path, number: int, code: int
) -> None:
    out = tmp_path / "run"
    process = _start(out)
    _wait_for_part(out, 2, process)  # 3 s simulated: the bucket is being grasped
    process.send_signal(number)
    _, stderr = process.communicate(timeout=120)
    assert process.returncode == code, stderr
    assert "Traceback" not in stderr
    stop = re.search(r"t=([0-9.]+) s: the run was interrupted", stderr)
    assert stop, stderr
    summary = json.loads((out / "summary.json").read_text())
    assert summary["interrupted"] is True and summary["outcome"] == "interrupted"
    assert not summary["completed"] and not summary["fell"]
    t = read_log(out / "log").array("t")
    # the log reaches the tick at which the run stopped (its last row is the tick before)
    assert float(stop.group(1)) - DT_S - 0.01 <= t[-1] <= float(stop.group(1))
    assert t[-1] >= 3.0 - DT_S - 1e-9  # the ticks' times add up in floating point
    assert summary["sim_time_s"] == pytest.approx(t[-1] + DT_S)
    for plot in (
        "fig06_com_zmp.png",
        "fig11_wrists.png",
        "fig13_collaboration.png",
        "fig14_top_view.png",
        "fig15_torque_margins.png",
    ):
        assert (out / plot).stat().st_size > 10_000


def test_after_a_kill_the_report_is_rebuilt_from_the_log_left_behind(tmp_path: Path) -> None:
    out = tmp_path / "run"
    process = _start(out)
    _wait_for_part(out, 2, process)
    seen = len(list((out / "log").glob("part-*.parquet")))
    process.kill()
    process.communicate(timeout=60)
    assert process.returncode == -signal.SIGKILL
    assert not (out / "summary.json").exists()
    parts = len(list((out / "log").glob("part-*.parquet")))
    report = subprocess.run(
        _cocarry("report", str(out)), env=ENV, capture_output=True, text=True, timeout=120
    )
    assert report.returncode == 0, report.stderr
    summary = json.loads((out / "summary.json").read_text())
    assert summary["interrupted"] is True and summary["outcome"] == "interrupted"
    t = read_log(out / "log").array("t")
    # every simulated second is written when it ends, so at the kill the run was less than
    # a second past the log's end: ``parts`` seconds logged, the kill before ``parts + 1``
    assert parts >= seen >= 3
    assert len(t) == parts * round(1.0 / DT_S)
    assert summary["sim_time_s"] == pytest.approx(parts * 1.0)
    assert json.loads((out / "fsm_log.json").read_text())  # the grasp's transitions
    assert (out / "fig06_com_zmp.png").stat().st_size > 10_000


@pytest.fixture(scope="module")
def two_runs(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, Path]:
    folders = []
    for name in ("first", "second"):
        out = tmp_path_factory.mktemp(name)
        done = subprocess.run(
            _cocarry("run", SCENARIO, "--short", "--out", str(out), "--duration", "4"),
            env=ENV,
            capture_output=True,
            text=True,
            timeout=300,
        )
        assert done.returncode == 1, done.stderr  # 4 s: not completed, not fallen
        folders.append(out)
    return folders[0], folders[1]


def test_two_runs_with_the_same_seed_write_the_same_bytes(two_runs: tuple[Path, Path]) -> None:
    first, second = two_runs
    files = sorted(p.relative_to(first) for p in first.rglob("*") if p.is_file())
    assert Path("summary.json") in files and Path("log/part-00003.parquet") in files
    assert files == sorted(p.relative_to(second) for p in second.rglob("*") if p.is_file())
    for name in files:
        if name == Path("timing.json"):  # wall-clock times: the one file that differs
            continue
        assert (first / name).read_bytes() == (second / name).read_bytes(), name


def test_the_report_of_a_finished_run_is_the_summary_it_wrote(
    two_runs: tuple[Path, Path], tmp_path: Path
) -> None:
    first, _ = two_runs
    written = (first / "summary.json").read_bytes()
    done = subprocess.run(
        _cocarry("report", str(first), "--no-plots"),
        env=ENV,
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert done.returncode == 0, done.stderr
    assert (first / "summary.json").read_bytes() == written


def test_the_replay_draws_the_object_where_it_was_logged(
    two_runs: tuple[Path, Path], tmp_path: Path
) -> None:
    first, _ = two_runs
    video = tmp_path / "replay.mp4"
    result = replay(first, video=video)
    logged = read_log(first / "log")
    np.testing.assert_array_equal(result.t_s, logged.array("t"))
    error = np.linalg.norm(result.p_world_object_m - logged.array("object"), axis=1)
    assert np.max(error) < 1e-3
    assert result.frames == pytest.approx(4.0 * 30, abs=2)
    assert video.stat().st_size > 10_000
