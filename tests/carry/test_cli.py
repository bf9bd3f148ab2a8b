"""`cocarry scenarios`: listing and checking."""

from pathlib import Path

from cocarry.carry.cli import main
from cocarry.carry.scenario import scenario_names, shipped_scenario_path


def test_listing_shows_class_object_grasp_and_role(capsys) -> None:
    assert main([]) == 0
    out = capsys.readouterr().out
    for name in scenario_names():
        assert name in out
    line = next(ln for ln in out.splitlines() if ln.startswith("stretcher"))
    assert "hand/far/front-back" in line and "13 N" in line and "follower" in line
    line = next(ln for ln in out.splitlines() if ln.startswith("role-switch"))
    assert "follower -> leader at 19.5 s" in line


def test_check_refuses_side_carry_with_an_explanation(capsys) -> None:
    assert main(["--check", "side-carry"]) == 1
    out = capsys.readouterr().out
    assert "INFEASIBLE" in out and "kinematically infeasible" in out


def test_check_accepts_a_feasible_user_file(tmp_path: Path, capsys) -> None:
    path = tmp_path / "mine.toml"
    path.write_text(shipped_scenario_path("table").read_text())
    assert main(["--check", str(path)]) == 0
    assert "feasible on talos" in capsys.readouterr().out


def test_check_reports_an_invalid_file(tmp_path: Path, capsys) -> None:
    path = tmp_path / "bad.toml"
    path.write_text(shipped_scenario_path("table").read_text().replace("carry_s", "carry_min"))
    assert main(["--check", str(path)]) == 1
    err = capsys.readouterr().err
    assert str(path) in err and "durations.carry_min" in err and "carry_s" in err


def test_path_prints_the_shipped_file(capsys) -> None:
    assert main(["--path", "bucket"]) == 0
    assert capsys.readouterr().out.strip().endswith("bucket.toml")
    assert main(["--path", "hammock"]) == 1


def test_fsm_table_is_printed(capsys) -> None:
    assert main(["--fsm"]) == 0
    out = capsys.readouterr().out
    assert "hold_walk_left" in out and "hold_walk_single" in out
    assert "-> safe" in out and "qp_failure" in out and "partner" not in out
