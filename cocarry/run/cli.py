"""``cocarry run SCENARIO``: grasp, lift, carry and place in MuJoCo with the simulated human.

SCENARIO is a shipped scenario name (``cocarry scenarios`` lists them) or the
path of a TOML file. The grasp postures are checked for kinematic feasibility
first; an infeasible scenario is refused with the explanation (exit code 3).

The run streams its record into the output folder while it runs (``run.json``, the
``log/`` Parquet parts, ``fsm_log.json``), then writes its summary and plots. Ctrl-C or
SIGTERM stop it at the current tick; it then writes ``summary.json`` with
``"interrupted": true`` and the plots of what ran, and exits with 130 or 143. After a
SIGKILL, ``cocarry report DIR`` rebuilds them from the log left behind.

Bad input -- a scenario file, a controller gain, a ``--duration`` or ``--seed`` out
of range, an ``--out`` that is a file or not writable -- is refused before anything
runs, in one line that names the file, key or argument and the valid range (exit
code 2).
"""

from __future__ import annotations

import argparse
import json
import logging
import sys
from pathlib import Path

from cocarry import arguments
from cocarry.carry.feasibility import InfeasibleGraspError, require_feasible
from cocarry.carry.scenario import Scenario, load_scenario
from cocarry.errors import CocarryError
from cocarry.robot.robots import robot_names
from cocarry.run.interrupt import stop_on_signals
from cocarry.run.report import write_report
from cocarry.run.runner import CarryRun, RunOptions
from cocarry.run.settings import check_scenario_gains, controller_defaults

EXIT_REFUSED = 3

DURATION_MIN_S = 0.1
"""Shortest ``--duration`` [s]: a few control ticks less would be no run at all."""
DURATION_MAX_S = 3600.0
"""Longest ``--duration`` [s]."""


def _checked_inputs(args: argparse.Namespace) -> tuple[Scenario, Path]:
    """The scenario and the output folder, every input checked before anything runs.

    Raises:
        CocarryError: a scenario file, a gain or the output folder that cannot be used.
    """
    scenario = load_scenario(args.scenario, short=args.short)
    check_scenario_gains(scenario.gains, scenario.source, controller_defaults())
    out = args.out or Path("out") / scenario.name
    problem = arguments.output_problem(out)
    if problem is not None:
        raise CocarryError(f"output folder {out} {problem}; valid: a writable folder (--out)")
    return scenario, out


def _progress(t_s: float, total_s: float) -> None:
    if not sys.stderr.isatty():
        return
    width = 30
    done = min(1.0, t_s / total_s) if total_s > 0 else 1.0
    bar = "#" * int(done * width) + "-" * (width - int(done * width))
    sys.stderr.write(f"\r[{bar}] {t_s:6.2f} / {total_s:.1f} s simulated")
    sys.stderr.flush()


def _print_summary(summary: dict[str, object]) -> None:
    width = max(len(k) for k in summary)
    for key, value in summary.items():
        if isinstance(value, float):
            shown = f"{value:.4g}"
        elif isinstance(value, dict):
            shown = ", ".join(f"{k} {v:.3g}" for k, v in value.items())
        elif isinstance(value, list):
            shown = " > ".join(str(v) for v in value)
        else:
            shown = str(value)
        print(f"{key:<{width}}  {shown}")


def add_run_arguments(parser: argparse.ArgumentParser, default_out: str) -> None:
    """The arguments every command that runs a scenario takes (``run``, ``live``)."""
    parser.add_argument("scenario", help="shipped scenario name or path of a TOML file")
    parser.add_argument("--robot", choices=robot_names(), help="robot (default: the scenario's)")
    parser.add_argument(
        "--duration",
        type=arguments.real(DURATION_MIN_S, DURATION_MAX_S, "s"),
        help=f"longest simulated time [s], in [{DURATION_MIN_S:g}, {DURATION_MAX_S:g}]",
    )
    parser.add_argument(
        "--out", type=arguments.output_folder, help=f"output folder (default: {default_out})"
    )
    parser.add_argument(
        "--seed", type=arguments.seed, default=0, help="seed of the sensor noise, in [0, 2^32)"
    )
    parser.add_argument("--short", action="store_true", help="the scenario's short (CI) version")
    parser.add_argument("-v", "--verbose", action="store_true", help="log FSM transitions")


def configure_logging(verbose: bool) -> None:
    """INFO (the FSM's transitions) with ``-v``, else warnings only."""
    logging.basicConfig(
        level=logging.INFO if verbose else logging.WARNING,
        format="%(levelname)s %(name)s: %(message)s",
    )


def main(argv: list[str]) -> int:
    """Run one scenario and write its outputs."""
    parser = argparse.ArgumentParser(prog="cocarry run", description=__doc__)
    add_run_arguments(parser, "out/SCENARIO")
    parser.add_argument("--video", action="store_true", help="write an MP4 of the run")
    args = parser.parse_args(argv)
    configure_logging(args.verbose)
    try:
        scenario, out = _checked_inputs(args)
    except CocarryError as err:
        print(f"cocarry run: {err}", file=sys.stderr)
        return 2
    out.mkdir(parents=True, exist_ok=True)
    try:
        require_feasible(scenario, args.robot)
    except InfeasibleGraspError as err:
        print(f"cocarry run: refused: {err}", file=sys.stderr)
        (out / "summary.json").write_text(
            json.dumps(
                {"scenario": scenario.name, "refused": str(err), "completed": False}, indent=2
            )
        )
        return EXIT_REFUSED
    try:  # against the robot's own figures and settings (the G1's feet distance, ...)
        defaults = controller_defaults(args.robot or scenario.robot)
        check_scenario_gains(scenario.gains, scenario.source, defaults)
    except CocarryError as err:
        print(f"cocarry run: {err}", file=sys.stderr)
        return 2
    options = RunOptions(
        robot=args.robot,
        duration_s=args.duration,
        short=args.short,
        video=out / f"{scenario.name}.mp4" if args.video else None,
        record=out,
        seed=args.seed,
    )
    try:  # the controllers' settings, the robot's with the scenario's on top
        run = CarryRun(scenario, options)
    except CocarryError as err:
        print(f"cocarry run: {err}", file=sys.stderr)
        return 2
    with stop_on_signals() as stop:
        result = run.run(progress=_progress, stop=stop)
        if sys.stderr.isatty():
            sys.stderr.write("\n")
        summary = write_report(result, out)
    _print_summary(summary)
    print(f"outputs: {out}/")
    if result.interrupted:
        return stop.exit_code
    return 0 if summary["completed"] and not summary["fell"] else 1
