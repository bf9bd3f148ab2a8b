"""``cocarry run SCENARIO``: grasp, lift, carry and place in MuJoCo with the simulated human.

SCENARIO is a shipped scenario name (``cocarry scenarios`` lists them) or the
path of a TOML file. The grasp postures are checked for kinematic feasibility
first; an infeasible scenario is refused with the explanation (exit code 3).

The run streams its record into the output folder while it runs (``run.json``, the
``log/`` Parquet parts, ``fsm_log.json``), then writes its summary and plots. Ctrl-C or
SIGTERM stop it at the current tick; it then writes ``summary.json`` with
``"interrupted": true`` and the plots of what ran, and exits with 130 or 143. After a
SIGKILL, ``cocarry report DIR`` rebuilds them from the log left behind.
"""

from __future__ import annotations

import argparse
import json
import logging
import sys
from pathlib import Path

from cocarry.carry.feasibility import InfeasibleGraspError, require_feasible
from cocarry.carry.scenario import load_scenario
from cocarry.errors import CocarryError
from cocarry.robot.robots import robot_names
from cocarry.run.interrupt import stop_on_signals
from cocarry.run.report import write_report
from cocarry.run.runner import CarryRun, RunOptions

EXIT_REFUSED = 3


def _progress(t_s: float, total_s: float) -> None:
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


def main(argv: list[str]) -> int:
    """Run one scenario and write its outputs."""
    parser = argparse.ArgumentParser(prog="cocarry run", description=__doc__)
    parser.add_argument("scenario", help="shipped scenario name or path of a TOML file")
    parser.add_argument("--robot", choices=robot_names(), help="robot (default: the scenario's)")
    parser.add_argument("--duration", type=float, help="longest simulated time [s]")
    parser.add_argument("--out", type=Path, help="output folder (default: out/SCENARIO)")
    parser.add_argument("--seed", type=int, default=0, help="seed of the sensor noise")
    parser.add_argument("--video", action="store_true", help="write an MP4 of the run")
    parser.add_argument("--short", action="store_true", help="the scenario's short (CI) version")
    parser.add_argument("-v", "--verbose", action="store_true", help="log FSM transitions")
    args = parser.parse_args(argv)
    logging.basicConfig(
        level=logging.INFO if args.verbose else logging.WARNING,
        format="%(levelname)s %(name)s: %(message)s",
    )
    try:
        scenario = load_scenario(args.scenario, short=args.short)
    except CocarryError as err:
        print(f"cocarry run: {err}", file=sys.stderr)
        return 2
    out = args.out or Path("out") / scenario.name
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
    options = RunOptions(
        robot=args.robot,
        duration_s=args.duration,
        short=args.short,
        video=out / f"{scenario.name}.mp4" if args.video else None,
        record=out,
        seed=args.seed,
    )
    with stop_on_signals() as stop:
        result = CarryRun(scenario, options).run(progress=_progress, stop=stop)
        sys.stderr.write("\n")
        summary = write_report(result, out)
    _print_summary(summary)
    print(f"outputs: {out}/")
    if result.interrupted:
        return stop.exit_code
    return 0 if summary["completed"] and not summary["fell"] else 1
