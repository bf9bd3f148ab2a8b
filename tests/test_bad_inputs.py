"""Every bad input is refused before anything runs (issue 14, items 4 and 6).

Bad scenario files (each derived from the shipped stretcher by one edit, or
undecodable) and bad command-line arguments. Each case asserts a non-zero exit, a
line that names the file, key or argument and the valid range, and no traceback.
The simulation and the feasibility check are replaced by stubs that fail the test
if they are ever reached: nothing here may start a run.
"""

from __future__ import annotations

import dataclasses
import os
import subprocess
import sys
from collections.abc import Callable
from pathlib import Path

import pytest

from cocarry.carry.scenario import shipped_scenario_path
from cocarry.cli import main
from cocarry.run.settings import SettingError, apply_settings
from cocarry.wbc.controller import WbcParams
from cocarry.wpg.params import WalkingParams

REPO = Path(__file__).resolve().parents[1]
STRETCHER = shipped_scenario_path("stretcher").read_text(encoding="utf-8")


def _edit(old: str, new: str) -> Callable[[], bytes]:
    """The stretcher with the first ``old`` replaced by ``new``, as UTF-8 bytes."""

    def make() -> bytes:
        assert old in STRETCHER, old
        return STRETCHER.replace(old, new, 1).encode()

    return make


def _append(text: str) -> Callable[[], bytes]:
    """The stretcher with ``text`` added at its end."""
    return lambda: (STRETCHER + "\n" + text + "\n").encode()


def _raw(data: bytes) -> Callable[[], bytes]:
    return lambda: data


@pytest.fixture(autouse=True)
def _nothing_runs(monkeypatch: pytest.MonkeyPatch) -> None:
    """Fail the test if a case gets as far as the feasibility check or a simulation."""

    def started(*_args: object, **_kwargs: object) -> None:
        raise AssertionError("a bad input got past the checks: something started")

    import cocarry.run.cli
    import cocarry.wpg.cli

    monkeypatch.setattr(cocarry.run.cli, "require_feasible", started)
    monkeypatch.setattr(cocarry.run.cli, "CarryRun", started)
    monkeypatch.setattr(cocarry.wpg.cli, "simulate", started)


# ------------------------------------------------------------------ scenario files
# id -> (file contents, the key the error names, the valid range or option it shows)
BAD_FILES: dict[str, tuple[Callable[[], bytes], str, str]] = {
    # undecodable, malformed, oversized, deeply nested
    "binary": (_raw(bytes(range(256)) * 4), "<top level>", "UTF-8"),
    "utf16": (lambda: STRETCHER.encode("utf-16"), "<top level>", "UTF-8"),
    "latin1": (
        lambda: STRETCHER.replace("handles", "poignées").encode("latin-1"),
        "<top level>",
        "UTF-8",
    ),
    "nul-byte": (_edit('name = "stretcher"', 'name = "str\x00etcher"'), "<top level>", "TOML"),
    "not-toml": (_raw(b"name = \n[object\n"), "<top level>", "TOML"),
    "empty": (_raw(b""), "name", "missing field"),
    "too-large": (lambda: STRETCHER.encode() + b"#" * 1_100_000 + b"\n", "<top level>", "bytes"),
    "deep-arrays": (_append("deep = " + "[" * 5000 + "]" * 5000), "<top level>", "deeply"),
    "deep-gains": (_append("[gains.wpg." + ".".join(["a"] * 3000) + "]\nx = 1"), "", "deeply"),
    "5000-digit-int": (_edit("mass_kg = 1.325", "mass_kg = 1" + "0" * 5000), "", "digits"),
    "int-too-large-for-float": (
        _edit("mass_kg = 1.325", "mass_kg = 1" + "0" * 400),
        "object.mass_kg",
        "(0, 50] kg",
    ),
    # the object
    "mass-500kg": (_edit("mass_kg = 1.325", "mass_kg = 500.0"), "object.mass_kg", "(0, 50] kg"),
    "mass-zero": (_edit("mass_kg = 1.325", "mass_kg = 0"), "object.mass_kg", "(0, 50] kg"),
    "mass-negative": (_edit("mass_kg = 1.325", "mass_kg = -1.0"), "object.mass_kg", "(0, 50]"),
    "mass-nan": (_edit("mass_kg = 1.325", "mass_kg = nan"), "object.mass_kg", "(0, 50] kg"),
    "mass-inf": (_edit("mass_kg = 1.325", "mass_kg = inf"), "object.mass_kg", "(0, 50] kg"),
    "mass-string": (_edit("mass_kg = 1.325", 'mass_kg = "heavy"'), "object.mass_kg", "(0, 50]"),
    "mass-bool": (_edit("mass_kg = 1.325", "mass_kg = true"), "object.mass_kg", "(0, 50]"),
    "believed-mass": (
        _edit("mass_kg = 1.325", "mass_kg = 1.325\nbelieved_mass_kg = 80.0"),
        "object.believed_mass_kg",
        "(0, 50] kg",
    ),
    "object-underground": (
        _edit("position_m = [1.14, 0.0, 0.90]", "position_m = [1.14, 0.0, -1.0]"),
        "object.position_m[2]",
        "[0, 3] m",
    ),
    "object-far-away": (
        _edit("position_m = [1.14, 0.0, 0.90]", "position_m = [1e6, 0.0, 0.90]"),
        "object.position_m[0]",
        "[-20, 20] m",
    ),
    "object-position-inf": (
        _edit("position_m = [1.14, 0.0, 0.90]", "position_m = [inf, 0.0, 0.90]"),
        "object.position_m[0]",
        "[-20, 20] m",
    ),
    "object-position-size": (
        _edit("position_m = [1.14, 0.0, 0.90]", "position_m = [1.14, 0.0]"),
        "object.position_m",
        "list of 3 numbers",
    ),
    "object-yaw": (_edit("yaw_deg = 0.0", "yaw_deg = 1000.0"), "object.yaw_deg", "[-360, 360]"),
    # the grasp
    "squeeze-force": (
        _edit("squeeze_force_n = 5.0", "squeeze_force_n = 1e6"),
        "grasp.squeeze_force_n",
        "(0, 200] N",
    ),
    "release-above-squeeze": (
        _edit("release_force_n = 1.0", "release_force_n = 10.0"),
        "grasp.release_force_n",
        "(0, 5) N",
    ),
    "reach-tolerance": (
        _edit("reach_tolerance_m = 0.04", "reach_tolerance_m = 5.0"),
        "grasp.reach_tolerance_m",
        "(0, 0.2] m",
    ),
    "grasp-pose-far": (
        _edit("position_m = [-0.74, 0.25, 0.12]", "position_m = [-100.0, 0.25, 0.12]"),
        "grasp.pregrasp.left_grasp.position_m[0]",
        "[-2, 2] m",
    ),
    "grasp-rpy": (
        _edit("rpy_deg = [0.0, -55.0, 0.0]", "rpy_deg = [0.0, -720.0, 0.0]"),
        "grasp.pregrasp.left_grasp.rpy_deg[1]",
        "[-360, 360] deg",
    ),
    # the role
    "trigger-zero": (
        _edit("follower_trigger_force_n = 1.0", "follower_trigger_force_n = 0.0"),
        "role.follower_trigger_force_n",
        "(0, 300] N",
    ),
    "stop-delay": (
        _edit("follower_stop_delay_s = 0.5", "follower_stop_delay_s = 1e9"),
        "role.follower_stop_delay_s",
        "[0, 60] s",
    ),
    "leader-max-force": (
        _edit('default = "follower"', 'default = "follower"\nleader_max_force_n = 1e4'),
        "role.leader_max_force_n",
        "(0, 300] N",
    ),
    "switch-time": (
        _edit(
            "follower_stop_delay_s = 0.5",
            'follower_stop_delay_s = 0.5\n[[role.switch]]\ntime_s = 1e9\nrole = "follower"',
        ),
        "role.switch[0].time_s",
        "[0, 600] s",
    ),
    # the human
    "human-at-robot-origin": (
        _edit("position_m = [2.25, 0.0]", "position_m = [0.0, 0.0]"),
        "human.position_m",
        "within 0.8 m of [1.88, 0.00]",
    ),
    "human-heading": (
        _edit("heading_deg = 0.0\nweight_share", "heading_deg = 1e5\nweight_share"),
        "human.heading_deg",
        "[-360, 360] deg",
    ),
    "path-turn": (
        _edit("duration_s = 8.0", "duration_s = 8.0\nturn_deg = 720.0"),
        "human.path[0].turn_deg",
        "[-360, 360] deg",
    ),
    "weight-share": (
        _edit("weight_share = 0.5", "weight_share = 1.5"),
        "human.weight_share",
        "[0, 1]",
    ),
    "admittance-mass": (
        _edit("admittance_mass_kg = 5.0", "admittance_mass_kg = 0.0"),
        "human.admittance_mass_kg",
        "(0, 200] kg",
    ),
    "admittance-damping": (
        _edit("admittance_damping_n_s_per_m = 60.0", "admittance_damping_n_s_per_m = 1e7"),
        "human.admittance_damping_n_s_per_m",
        "(0, 2000] N s/m",
    ),
    "speed-5mps": (
        _edit("speed_mps = 0.1", "speed_mps = 5.0"),
        "human.path[0].speed_mps",
        "[0, 1] m/s",
    ),
    "speed-negative": (
        _edit("speed_mps = 0.1", "speed_mps = -0.1"),
        "human.path[0].speed_mps",
        "[0, 1] m/s",
    ),
    "segment-1e9s": (
        _edit("duration_s = 8.0", "duration_s = 1e9"),
        "human.path[0].duration_s",
        "(0, 600] s",
    ),
    "segment-zero": (
        _edit("duration_s = 8.0", "duration_s = 0.0"),
        "human.path[0].duration_s",
        "(0, 600] s",
    ),
    "path-total": (
        _edit("duration_s = 8.0", "duration_s = 599.0"),
        "human.path",
        "at most 600 s in all",
    ),
    "human-force": (
        _append("[[human.force]]\nforce_n = 1e5\nduration_s = 1.0"),
        "human.force[0].force_n",
        "[-300, 300] N",
    ),
    "human-force-duration-nan": (
        _append("[[human.force]]\nforce_n = 10.0\nduration_s = nan"),
        "human.force[0].duration_s",
        "(0, 600] s",
    ),
    # durations, timeouts, events, pushes, world, short version
    "carry-1e9s": (_edit("carry_s = 19.0", "carry_s = 1e9"), "durations.carry_s", "(0, 600] s"),
    "carry-zero": (_edit("carry_s = 19.0", "carry_s = 0"), "durations.carry_s", "(0, 600] s"),
    "settle-negative": (
        _edit("settle_s = 0.5", "settle_s = -1.0"),
        "durations.settle_s",
        "[0, 60] s",
    ),
    "timeout-zero": (
        _edit("pregrasp_s = 10.0", "pregrasp_s = 0.0"),
        "timeouts.pregrasp_s",
        "(0, 600] s",
    ),
    "timeout-huge": (
        _edit("release_s = 10.0", "release_s = 1e5"),
        "timeouts.release_s",
        "(0, 600] s",
    ),
    "lift-2m": (
        _edit("lift_height_m = 0.05", "lift_height_m = 2.0"),
        "lift_height_m",
        "(0, 0.5] m",
    ),
    "event-time": (
        _append('[[events]]\ntime_s = 1e9\nevent = "stop"'),
        "events[0].time_s",
        "[0, 3600] s",
    ),
    "event-name": (
        _append('[[events]]\ntime_s = 1.0\nevent = "explode"'),
        "events[0].event",
        "start, place",
    ),
    "push-force": (
        _append("[[pushes]]\ntime_s = 1.0\nduration_s = 0.2\nforce_n = 1e4"),
        "pushes[0].force_n",
        "[0, 500] N",
    ),
    "push-ramp": (
        _append("[[pushes]]\ntime_s = 1.0\nforce_n = 10.0\nramp_s = 1e3"),
        "pushes[0].ramp_s",
        "[0, 60] s",
    ),
    "friction-zero": (
        _append("[world]\nfloor_friction = 0.0"),
        "world.floor_friction",
        "[0.05, 3]",
    ),
    "time-scale": (_edit("time_scale = 0.3", "time_scale = 2.0"), "short.time_scale", "(0, 1]"),
    # names, unknown keys, units
    "name-parent-dir": (_edit('name = "stretcher"', 'name = "../escape"'), "name", "no '..'"),
    "name-absolute": (_edit('name = "stretcher"', 'name = "/tmp/escape"'), "name", "letters"),
    "name-empty": (_edit('name = "stretcher"', 'name = ""'), "name", "letters"),
    "name-space": (_edit('name = "stretcher"', 'name = "my run"'), "name", "letters"),
    "unknown-top-key": (_append('colour = "red"'), "colour", "unknown key"),
    "unknown-object-key": (
        _edit("mass_kg = 1.325", "mass_kg = 1.325\nmasss = 2.0"),
        "object.masss",
        "mass_kg",
    ),
    "wrong-unit": (_edit("mass_kg = 1.325", "mass_g = 1325"), "object.mass_g", "mass_kg"),
    "unknown-robot": (_edit('robot = "talos"', 'robot = "hal9000"'), "robot", "talos"),
    # gains, checked by the parameter set that receives each (cocarry run checks them)
    "gain-negative-damping": (
        _append("[gains.wpg]\nimpedance.damping_ns_per_m = -40.0"),
        "gains.wpg.impedance.damping_ns_per_m",
        "a finite number > 0",
    ),
    "gain-unknown": (_append("[gains.wbc]\nnosuch = 1.0"), "gains.wbc.nosuch", "valid: dt_s"),
    "gain-negative-stiffness": (
        _append("[gains.wbc]\ncom.stiffness = -1.0"),
        "gains.wbc.com.stiffness",
        ">= 0",
    ),
    "gain-predictor": (
        _append('[gains.wpg]\npredictor = "cubic"'),
        "gains.wpg.predictor",
        "constant",
    ),
    "gain-monitor-threshold": (
        _append("[gains.monitor]\nbrace_load = 1.5"),
        "gains.monitor.brace_load",
        "in (0, 1]",
    ),
    "gain-monitor-unknown": (
        _append("[gains.monitor]\nbrace = 0.5"),
        "gains.monitor.brace",
        "valid: enabled, brace_load",
    ),
    "gain-too-large-for-float": (
        _append("[gains.wpg]\nstart_force_n = 1" + "0" * 400),
        "gains.wpg.start_force_n",
        "finite",
    ),
}


@pytest.mark.parametrize("case", list(BAD_FILES))
def test_a_bad_scenario_file_is_refused_naming_file_key_and_range(
    case: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    make, key, valid = BAD_FILES[case]
    path = tmp_path / f"{case}.toml"
    path.write_bytes(make())
    code = main(["run", str(path), "--out", str(tmp_path / "out")])
    captured = capsys.readouterr()
    lines = [line for line in captured.err.splitlines() if line.strip()]
    assert code == 2, captured.err
    assert len(lines) == 1, captured.err
    assert str(path) in lines[0] and key in lines[0] and valid in lines[0], lines[0]
    assert "Traceback" not in captured.err + captured.out
    assert len(lines[0]) < 600, lines[0]
    assert not (tmp_path / "out").exists()


def test_the_shipped_scenarios_still_load_and_their_gains_pass() -> None:
    from cocarry.carry.scenario import load_scenario, scenario_names
    from cocarry.robot.robots import robot_names
    from cocarry.run.settings import check_scenario_gains, controller_defaults

    for name in scenario_names():
        for short in (False, True):
            scenario = load_scenario(name, short=short)
            check_scenario_gains(scenario.gains, scenario.source, controller_defaults())
    # and on every robot, for the hand grasps (the body grasps are refused on the smaller
    # robots by the feasibility check, before their settings are checked)
    for robot in robot_names():
        defaults = controller_defaults(robot)
        for name in scenario_names():
            scenario = load_scenario(name)
            if scenario.grasp.type == "hand":
                check_scenario_gains(scenario.gains, scenario.source, defaults)


# ------------------------------------------------------------ command-line arguments
def _write(tmp: Path, name: str, data: bytes) -> str:
    path = tmp / name
    path.write_bytes(data)
    return str(path)


# id -> (argv built from a temporary folder, the argument named, the range shown)
BAD_ARGUMENTS: dict[str, tuple[Callable[[Path], list[str]], str, str]] = {
    "run-duration-nan": (
        lambda t: ["run", "table", "--duration", "nan"],
        "--duration",
        "[0.1, 3600] s",
    ),
    "run-duration-inf": (
        lambda t: ["run", "table", "--duration", "inf"],
        "--duration",
        "[0.1, 3600]",
    ),
    "run-duration-negative": (
        lambda t: ["run", "table", "--duration", "-5"],
        "--duration",
        "[0.1, 3600] s",
    ),
    "run-duration-zero": (
        lambda t: ["run", "table", "--duration", "0"],
        "--duration",
        "[0.1, 3600]",
    ),
    "run-duration-tiny": (
        lambda t: ["run", "table", "--duration", "1e-9"],
        "--duration",
        "[0.1, 3600]",
    ),
    "run-duration-huge": (
        lambda t: ["run", "table", "--duration", "1e9"],
        "--duration",
        "[0.1, 3600]",
    ),
    "run-duration-text": (
        lambda t: ["run", "table", "--duration", "ten"],
        "--duration",
        "not a number",
    ),
    "run-seed-negative": (lambda t: ["run", "table", "--seed", "-1"], "--seed", "[0, 4294967295]"),
    "run-seed-huge": (
        lambda t: ["run", "table", "--seed", str(2**32)],
        "--seed",
        "[0, 4294967295]",
    ),
    "run-seed-real": (lambda t: ["run", "table", "--seed", "1.5"], "--seed", "not an integer"),
    "run-out-is-a-file": (
        lambda t: ["run", "table", "--out", _write(t, "file", b"x")],
        "--out",
        "is a file, not a folder",
    ),
    "run-out-under-a-file": (
        lambda t: ["run", "table", "--out", _write(t, "file", b"x") + "/sub"],
        "--out",
        "is a file",
    ),
    "run-robot": (lambda t: ["run", "table", "--robot", "hal9000"], "--robot", "talos"),
    "wpg-duration-nan": (
        lambda t: ["wpg", "--force", "x", "--duration", "nan"],
        "--duration",
        "[0.1, 3600] s",
    ),
    "wpg-speed-negative": (
        lambda t: ["wpg", "--force", "x", "--speed", "-1"],
        "--speed",
        "[0, 1] m/s",
    ),
    "wpg-leader-weight": (
        lambda t: ["wpg", "--force", "x", "--leader-weight", "2"],
        "--leader-weight",
        "[0, 1]",
    ),
    "wpg-noise-inf": (lambda t: ["wpg", "--force", "x", "--noise", "inf"], "--noise", "[0, 100] N"),
    "wpg-out-is-a-file": (
        lambda t: ["wpg", "--force", "x", "--out", _write(t, "file", b"x")],
        "--out",
        "is a file",
    ),
    "demo-duration-zero": (
        lambda t: ["demo", "hold", "--duration", "0"],
        "--duration",
        "[2, 600] s",
    ),
    "demo-pull-nan": (lambda t: ["demo", "hold", "--pull", "nan"], "--pull", "[-200, 200] N"),
    "campaign-runs-zero": (lambda t: ["campaign", "table", "--runs", "0"], "--runs", "[1, 100000]"),
    "campaign-jobs-zero": (
        lambda t: ["campaign", "table", "--runs", "1", "--jobs", "0"],
        "--jobs",
        "[1, 1024]",
    ),
    "campaign-seed-negative": (
        lambda t: ["campaign", "table", "--runs", "1", "--seed", "-1"],
        "--seed",
        "[0, 4294967295]",
    ),
    "bench-wpg-seconds": (
        lambda t: ["bench", "wpg", "--seconds", "nan"],
        "--seconds",
        "[0.1, 600] s",
    ),
    "bench-wbc-ticks": (lambda t: ["bench", "wbc", "--ticks", "0"], "--ticks", "[1, 1000000]"),
    "bench-wbc-warmup": (lambda t: ["bench", "wbc", "--warmup", "-1"], "--warmup", "[0, 1000000]"),
    "bench-sim-steps": (lambda t: ["bench", "sim", "--steps", "-5"], "--steps", "[1, 1000000]"),
    "bench-campaign-runs": (lambda t: ["bench", "campaign", "--runs", "0"], "--runs", "[1, 1000]"),
}


@pytest.mark.parametrize("case", list(BAD_ARGUMENTS))
def test_a_bad_argument_is_refused_naming_it_and_its_range(
    case: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    argv, argument, valid = BAD_ARGUMENTS[case]
    with pytest.raises(SystemExit) as exit_:
        main(argv(tmp_path))
    captured = capsys.readouterr()
    assert exit_.value.code == 2
    last = captured.err.strip().splitlines()[-1]
    assert f"argument {argument}" in last and valid in last, last
    assert "Traceback" not in captured.err + captured.out


# id -> (argv built from a temporary folder, what the one error line names)
REFUSED_AFTER_PARSING: dict[str, tuple[Callable[[Path], list[str]], tuple[str, ...]]] = {
    "run-no-such-file": (
        lambda t: ["run", str(t / "nosuch.toml")],
        ("nosuch.toml", "no such file"),
    ),
    "run-unknown-name": (lambda t: ["run", "hammock"], ("hammock", "valid: blend")),
    "run-a-folder": (lambda t: ["run", str(t)], ("a folder, not a scenario file",)),
    "run-name-too-long": (lambda t: ["run", "x" * 5000], ("characters", "unknown scenario name")),
    "run-default-out-is-a-file": (
        lambda t: ["run", "table"],
        ("output folder out/table is a file", "--out"),
    ),
    "wpg-binary-csv": (
        lambda t: ["wpg", "--force", _write(t, "binary.csv", bytes(range(256)) * 8)],
        ("binary file", "UTF-8"),
    ),
    "wpg-utf16-csv": (
        lambda t: ["wpg", "--force", _write(t, "utf16.csv", "t,fx,fy,fz,nx,ny\n".encode("utf-16"))],
        ("utf16 file", "UTF-8"),
    ),
    "wpg-nul-csv": (
        lambda t: ["wpg", "--force", _write(t, "nul.csv", b"t,fx,fy,fz,nx,ny\n0,1\x00,0,0,0,0\n")],
        ("nul line 2", "six numbers"),
    ),
    "wpg-infinite-csv": (
        lambda t: ["wpg", "--force", _write(t, "inf.csv", b"t,fx,fy,fz,nx,ny\n0,1e400,0,0,0,0\n")],
        ("profile values", "finite"),
    ),
    "wpg-unknown-profile": (
        lambda t: ["wpg", "--force", "nosuch"],
        ("nosuch", "valid force profiles"),
    ),
    "campaign-file-binary": (
        lambda t: ["campaign", "table", "--runs", "1", "--file", _write(t, "b.toml", b"\xff\xfe")],
        ("b.toml", "not UTF-8"),
    ),
    "campaign-file-deep": (
        lambda t: [
            "campaign",
            "table",
            "--runs",
            "1",
            "--file",
            _write(t, "d.toml", b"x = " + b"[" * 5000 + b"]" * 5000),
        ],
        ("d.toml", "nested too deeply"),
    ),
    "campaign-file-huge-integer": (
        lambda t: [
            "campaign",
            "table",
            "--runs",
            "1",
            "--file",
            _write(t, "i.toml", b"x = 1" + b"0" * 5000),
        ],
        ("i.toml", "digits"),
    ),
    "unknown-command": (lambda t: ["fly"], ("'fly'", "valid commands: run")),
    "report-no-folder": (lambda t: ["report", str(t / "nosuch")], ("nosuch: no such folder",)),
    "report-not-a-run": (lambda t: ["report", str(t)], ("no run.json", "cocarry run")),
    "report-foreign-record": (
        lambda t: ["report", str(Path(_write(t, "run.json", b'{"format": 7}')).parent)],
        ("record format 7", "format 1"),
    ),
    "report-undecodable-record": (
        lambda t: ["report", str(Path(_write(t, "run.json", b"\xff\xfe{")).parent)],
        ("run.json: unreadable",),
    ),
    "replay-not-mp4": (
        lambda t: ["replay", str(t), "--video", str(t / "x.gif")],
        ("x.gif", "expected an .mp4 file"),
    ),
    "replay-no-display": (lambda t: ["replay", str(t)], ("no display", "--video FILE")),
}


@pytest.mark.parametrize("case", list(REFUSED_AFTER_PARSING))
def test_a_bad_value_is_refused_in_one_line(
    case: str,
    tmp_path: Path,
    monkeypatch: pytest.MonkeyPatch,
    capsys: pytest.CaptureFixture[str],
) -> None:
    argv, needles = REFUSED_AFTER_PARSING[case]
    monkeypatch.chdir(tmp_path)
    for display in ("DISPLAY", "WAYLAND_DISPLAY"):  # a replay without --video needs one
        monkeypatch.delenv(display, raising=False)
    (tmp_path / "out").mkdir()
    (tmp_path / "out" / "table").write_text("a file where the output folder would go")
    code = main(argv(tmp_path))
    captured = capsys.readouterr()
    lines = [line for line in captured.err.splitlines() if line.strip()]
    assert code == 2, captured.err
    assert len(lines) <= 2 and all(n in lines[0] for n in needles), captured.err
    assert "Traceback" not in captured.err + captured.out


def test_an_unwritable_out_is_refused(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    locked = tmp_path / "locked"
    locked.mkdir()
    real_access = os.access
    monkeypatch.setattr(os, "access", lambda p, mode: Path(p) != locked and real_access(p, mode))
    with pytest.raises(SystemExit) as exit_:
        main(["run", "table", "--out", str(locked / "run")])
    assert exit_.value.code == 2
    last = capsys.readouterr().err.strip().splitlines()[-1]
    assert "argument --out" in last and f"({locked} is not)" in last, last


def test_every_numeric_gain_is_range_checked_by_its_parameter_set() -> None:
    """Every number of WalkingParams and WbcParams refuses -1e9 (all are magnitudes,
    periods or bounds within a metre)."""

    def leaves(params: object, prefix: str = ""):
        for f in dataclasses.fields(params):  # type: ignore[arg-type]
            value = getattr(params, f.name)
            if dataclasses.is_dataclass(value):
                yield from leaves(value, f"{prefix}{f.name}.")
            elif isinstance(value, int | float | tuple) and not isinstance(value, bool):
                yield prefix + f.name, value

    checked = 0
    for controller, params in (("wpg", WalkingParams()), ("wbc", WbcParams())):
        for name, value in leaves(params):
            if value == ():  # an empty override list (torque_limits): nothing to set
                continue
            with pytest.raises(SettingError):
                apply_settings(params, {name: -1e9}, controller)
            checked += 1
    assert checked > 60


# --------------------------------------------------------------- small fixes (item 6)
def test_version_comes_from_the_package_metadata(capsys: pytest.CaptureFixture[str]) -> None:
    from importlib import metadata

    assert main(["--version"]) == 0
    assert capsys.readouterr().out.strip() == f"cocarry {metadata.version('cocarry')}"


def test_the_progress_bar_is_quiet_when_stderr_is_not_a_terminal(
    capsys: pytest.CaptureFixture[str],
) -> None:
    from cocarry.run.cli import _progress

    _progress(1.0, 10.0)
    assert capsys.readouterr().err == ""


# --------------------------------------------------- for real: a process, no traceback
def _cocarry(*args: str, cwd: Path) -> subprocess.CompletedProcess[str]:
    env = {k: v for k, v in os.environ.items() if k not in ("MUJOCO_GL", "DISPLAY")}
    env["PYTHONPATH"] = str(REPO)
    return subprocess.run(
        [sys.executable, "-m", "cocarry", *args],
        capture_output=True,
        text=True,
        timeout=30,
        cwd=cwd,
        env=env,
        check=False,
    )


@pytest.mark.parametrize(
    ("case", "argv", "needle"),
    [
        ("binary-scenario", lambda t: ["run", _write(t, "b.toml", bytes(range(256)))], "UTF-8"),
        (
            "carry-1e9s",
            lambda t: ["run", _write(t, "c.toml", _edit("carry_s = 19.0", "carry_s = 1e9")())],
            "durations.carry_s",
        ),
        ("duration-nan", lambda t: ["run", "table", "--duration", "nan"], "--duration"),
        (
            "binary-csv",
            lambda t: ["wpg", "--force", _write(t, "b.csv", bytes(range(256)))],
            "UTF-8",
        ),
    ],
)
def test_a_process_refuses_bad_input_within_seconds_without_a_traceback(
    case: str, argv: Callable[[Path], list[str]], needle: str, tmp_path: Path
) -> None:
    result = _cocarry(*argv(tmp_path), cwd=tmp_path)
    assert result.returncode == 2, result.stderr
    assert needle in result.stderr and "Traceback" not in result.stderr, result.stderr
    assert not (tmp_path / "out").exists()


def test_mujoco_gl_is_egl_without_a_display_before_mujoco_is_imported(tmp_path: Path) -> None:
    code = (
        "import os, sys; import cocarry.cli; "
        "print(os.environ.get('MUJOCO_GL'), 'mujoco' in sys.modules)"
    )
    env = {k: v for k, v in os.environ.items() if k not in ("MUJOCO_GL", "DISPLAY")}
    env["PYTHONPATH"] = str(REPO)
    result = subprocess.run(
        [sys.executable, "-c", code],
        capture_output=True,
        text=True,
        timeout=30,
        cwd=tmp_path,
        env=env,
        check=True,
    )
    assert result.stdout.split() == ["egl", "False"]
