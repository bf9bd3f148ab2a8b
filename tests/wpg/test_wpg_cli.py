"""``cocarry wpg`` and ``cocarry bench wpg`` end to end (short runs)."""

import json
from pathlib import Path

import numpy as np

from cocarry.wpg.cli import main
from cocarry.wpg.profiles import profile_names

KEYS = {
    "role",
    "duration_s",
    "steps",
    "distance_m",
    "com_velocity_mean_mps",
    "zmp_violation_max_m",
    "qp_failures",
    "solve_ms",
}


def test_shipped_profiles() -> None:
    assert {"constant_pull", "pull_stop_pull", "lateral_push", "ramp_150"} <= set(profile_names())


def test_wpg_command_writes_summary_and_plots(tmp_path: Path, capsys) -> None:
    assert (
        main(
            [
                "--role",
                "follower",
                "--force",
                "constant_pull",
                "--duration",
                "3",
                "--out",
                str(tmp_path),
            ]
        )
        == 0
    )
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert set(summary) >= KEYS and set(summary["solve_ms"]) == {"median", "p99"}
    assert summary["role"] == "follower" and summary["duration_s"] == 3.0
    assert summary["steps"] >= 2 and summary["qp_failures"] == 0
    assert summary["zmp_violation_max_m"] < 1e-9
    for name in ("com_zmp.png", "footsteps.png", "wrench.png"):
        assert (tmp_path / name).stat().st_size > 1000
    assert json.loads(capsys.readouterr().out)["role"] == "follower"


def test_wpg_command_accepts_a_csv_file(tmp_path: Path) -> None:
    csv = tmp_path / "push.csv"
    csv.write_text("t,fx,fy,fz,nx,ny\n0,0,0,-50,0,0\n1,0,6,-50,0,0\n")
    out = tmp_path / "out"
    code = main(
        ["--role", "blend", "--force", str(csv), "--duration", "2", "--out", str(out), "--no-plots"]
    )
    assert code == 0
    assert json.loads((out / "summary.json").read_text())["role"] == "blend"


def test_wpg_command_reports_bad_input_clearly(tmp_path: Path, capsys) -> None:
    assert main(["--force", "no_such_profile", "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert "no_such_profile" in err and "constant_pull" in err
    csv = tmp_path / "shove.csv"
    csv.write_text("t,fx,fy,fz,nx,ny\n0,500,0,0,0,0\n")
    assert main(["--force", str(csv), "--out", str(tmp_path / "x")]) == 2
    assert "max_lean_m" in capsys.readouterr().err
    bad = tmp_path / "bad.csv"
    bad.write_text("time,force\n0,1\n")
    assert main(["--force", str(bad), "--out", str(tmp_path / "y")]) == 2
    assert "header" in capsys.readouterr().err


def test_bench_json_has_both_roles(capsys) -> None:
    from cocarry.bench.wpg import main as bench

    assert bench(["--json", "--seconds", "1.5"]) == 0
    result = json.loads(capsys.readouterr().out)
    for role in ("follower", "leader"):
        assert (
            np.isfinite(result[role]["median_ms"])
            and result[role]["p99_ms"] >= result[role]["median_ms"]
        )
