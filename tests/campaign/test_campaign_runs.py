"""Campaign runs: a run that raises comes back as a crashed row, a refused family as
refused, and a small campaign on Ray (2 jobs, short runs) writes its table and
classifies every run."""

import contextlib
import csv
import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from cocarry.campaign.cli import draw_variants
from cocarry.campaign.execute import METRICS, RunJob, run_job
from cocarry.campaign.spec import load_campaign
from cocarry.run.metrics import OUTCOMES

ENVELOPE = load_campaign()


def test_a_run_that_raises_is_a_crashed_row_with_its_traceback(tmp_path, monkeypatch) -> None:
    from cocarry.run import runner

    def broken(self, progress=None):
        raise RuntimeError("injected defect")

    monkeypatch.setattr(runner.CarryRun, "run", broken)
    (v,) = draw_variants(ENVELOPE, ["bucket"], 1, 0, True, {})
    row = run_job(RunJob(v, str(tmp_path)))
    assert row["outcome"] == "crashed"
    assert "injected defect" in row["error"] and "Traceback" in row["error"]
    assert (tmp_path / "runs" / v.name / "traceback.txt").is_file()
    assert (tmp_path / "runs" / v.name / "variant.toml").read_text() == v.toml


def test_an_infeasible_family_is_refused_before_the_run(tmp_path) -> None:
    (v,) = draw_variants(ENVELOPE, ["side-carry"], 1, 0, True, {})
    row = run_job(RunJob(v, str(tmp_path)))
    assert row["outcome"] == "refused" and row["cause"]
    assert not (tmp_path / "runs" / v.name / "summary.json").exists()


def test_a_small_campaign_on_ray(tmp_path: Path) -> None:
    out = tmp_path / "campaign"
    env = {**os.environ, "OPENBLAS_NUM_THREADS": "1", "MUJOCO_GL": "egl"}
    cmd = [
        sys.executable,
        "-m",
        "cocarry.cli",
        "campaign",
        "bucket",
        "stretcher",
        "--runs",
        "2",
        "--jobs",
        "2",
        "--short",
        "--seed",
        "3",
        "--out",
        str(out),
    ]
    done = subprocess.run(cmd, capture_output=True, text=True, env=env, timeout=900)
    assert done.returncode == 0, done.stdout + done.stderr
    with (out / "runs.csv").open() as f:
        rows = list(csv.DictReader(f))
    assert [r["family"] for r in rows] == ["bucket", "stretcher"]
    for column in (
        "outcome",
        "seed",
        "p_partner_speed_mps",
        "p_push_heading_deg",
        "wall_time_s",
        "warm_s",
        *METRICS,
    ):
        assert column in rows[0], column
    assert all(r["outcome"] in OUTCOMES and r["outcome"] != "crashed" for r in rows)
    summary = json.loads((out / "campaign.json").read_text())
    for key in (
        "runs",
        "succeeded",
        "fell",
        "dropped",
        "refused",
        "timed_out",
        "crashed",
        "success_rate",
        "per_family",
        "envelope",
        "jobs",
        "wall_time_s",
    ):
        assert key in summary, key
    assert summary["runs"] == 2 and summary["crashed"] == 0 and summary["jobs"] == 2
    assert sum(summary[k] for k in ("succeeded", "fell", "dropped", "refused", "timed_out")) == 2
    # one warm-up per worker process, not per run
    assert summary["workers_warmed"] <= 2
    for failure in summary["failures"]:
        assert (out / "failures" / f"{failure['name']}.toml").is_file()
        assert failure["command"].startswith("cocarry run failures/")
        assert failure["name"] in (out / "failures" / "commands.txt").read_text()
    for r in rows:
        run = json.loads((out / "runs" / r["name"] / "summary.json").read_text())
        assert run["outcome"] == r["outcome"]
        if r["outcome"] == "completed":  # a completed carry moved the partner along
            assert run["partner_effort_mean_n"] is not None


@pytest.mark.parametrize(
    ("args", "needle"),
    [
        (["nosuch", "--runs", "2"], "unknown family 'nosuch'; valid: all,"),
        (["table", "--runs", "0"], "--runs 0 is not in [1, 100000]"),
        (["table", "--runs", "2", "--jobs", "x"], "--jobs 'x' is not an integer"),
        (["table", "--runs", "2", "--set", "wpg.predictor=cubic"], "'constant', 'linear'"),
        (["table", "--runs", "2", "--set", "predictor=linear"], "CONTROLLER.NAME=VALUE"),
        (["table", "--runs", "2", "--set", "monitor.brace_load=2"], "brace_load = 2.0: invalid"),
        (["table", "--runs", "2", "--file", "nosuch.toml"], "nosuch.toml: <top level>: no such"),
        (["table", "--runs", "2", "--seed", "-1"], "--seed: '-1' is out of range"),
        (["table"], "FAMILY... and --runs N are required"),
    ],
)
def test_bad_campaign_arguments_are_refused_before_anything_runs(args, needle, capsys) -> None:
    from cocarry.campaign.cli import main

    with (
        pytest.raises(SystemExit)
        if needle.startswith(("--", "FAMILY"))
        else contextlib.nullcontext()
    ):
        code = main(args)
        assert code == 2
    assert needle in capsys.readouterr().err


def test_monitor_settings_reach_every_variant() -> None:
    from cocarry.campaign.cli import _settings

    settings = _settings(["monitor.enabled=false", "wpg.predictor=linear"])
    assert settings["monitor"] == {"enabled": "false"}
    assert settings["wpg"] == {"predictor": "linear"}


def test_an_out_that_is_a_file_is_refused(tmp_path, capsys) -> None:
    from cocarry.campaign.cli import main

    target = tmp_path / "file"
    target.write_text("x")
    with pytest.raises(SystemExit) as exit_:
        main(["table", "--runs", "1", "--out", str(target)])
    assert exit_.value.code == 2
    assert "is a file, not a folder" in capsys.readouterr().err
