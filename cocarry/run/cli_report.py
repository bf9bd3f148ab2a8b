"""``cocarry report DIR``: the summary and plots of a run, made again from its record.

DIR is the output folder of a ``cocarry run``. The summary and the plots are rebuilt from
the log and the FSM log alone, without simulating: after a run was killed (SIGKILL, a
power cut: the log holds every simulated second that was finished), or to plot a finished
run again. A folder without ``summary.json`` is a run that never ended: its summary says
``"interrupted": true``. ``timing.json`` is left as the run wrote it (a killed run has none).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from cocarry.errors import CocarryError
from cocarry.run.record import read_record, result_from_log
from cocarry.run.report import write_report
from cocarry.sim.objects import get_object


def main(argv: list[str]) -> int:
    """Rebuild a run's summary and plots from its folder."""
    parser = argparse.ArgumentParser(prog="cocarry report", description=__doc__)
    parser.add_argument("folder", type=Path, help="output folder of a `cocarry run`")
    parser.add_argument("--no-plots", action="store_true", help="the summary only")
    args = parser.parse_args(argv)
    try:
        record = read_record(args.folder)
    except CocarryError as err:
        print(f"cocarry report: {err}", file=sys.stderr)
        return 2
    sc = record.scenario
    ended = record.summary is not None and not record.summary.get("interrupted", True)
    result = result_from_log(
        sc,
        record.metadata["robot"],
        get_object(sc.object.kind, sc.object.mass_kg).weight_n,
        record.signals,
        record.fsm_log,
        float(record.metadata["options"]["control_period_s"]),
        interrupted=not ended,
    )
    summary = write_report(result, args.folder, plots=not args.no_plots)
    state = "interrupted" if result.interrupted else str(summary["outcome"])
    print(
        f"{args.folder}: {sc.name} on {result.robot}, {state}, {result.sim_time_s:.2f} s "
        f"simulated, {result.steps} steps; summary and plots rewritten"
    )
    return 0
