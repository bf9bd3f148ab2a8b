"""``cocarry live SCENARIO``: be the partner -- a person takes the simulated human's place.

Opens the MuJoCo viewer, throttled to real time. The keys drive the human's walking
intention and send the carrying FSM's events; Ctrl + right-drag with the mouse pulls the
selected body (double-click the object or the human's hand to select it), and the robot
feels it at its wrists. The keys are listed on screen (Tab and Shift+Tab show the
viewer's own panels). The viewer needs a display.

With ``--script KEYS.toml`` (or a shipped script's name: ``demo``) a timed script plays
the same inputs without a display, as fast as the machine runs (not throttled: for
tests and demos); ``--viewer`` shows it in the viewer, in real time.

The run writes the same record and outputs as ``cocarry run`` into ``--out``
(default ``out/live-SCENARIO``) and prints its summary, then how well the loop kept real
time (period and slack of each tick). The agents' bodies keep their start headings (a
turn key turns the direction of the walk, not the bodies).
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any

from cocarry.carry.feasibility import InfeasibleGraspError, require_feasible
from cocarry.carry.scenario import Scenario
from cocarry.errors import CocarryError
from cocarry.live.inputs import BINDINGS
from cocarry.live.script import Script, load_script, script_names
from cocarry.live.session import LiveSession, live_scenario
from cocarry.run.cli import (
    DURATION_MAX_S,
    EXIT_REFUSED,
    _checked_inputs,
    _print_summary,
    add_run_arguments,
    configure_logging,
)
from cocarry.run.interrupt import stop_on_signals
from cocarry.run.report import write_report
from cocarry.run.runner import CarryRun, RunOptions
from cocarry.sim.render import has_display

SCRIPT_MARGIN_S = 15.0
"""Simulated time a script's run has after the script's last input, for the robot to stop
and put the object down [s]."""


def _duration_s(scenario: Scenario, script: Script | None, asked_s: float | None) -> float:
    """The run's longest simulated time [s]: the asked one; with a script, the grasp's
    timeouts, the script and the placing's timeouts; otherwise the longest run."""
    if asked_s is not None:
        return asked_s
    if script is None:
        return DURATION_MAX_S
    t = scenario.timeouts
    grasp = scenario.durations.settle_s + t.pregrasp_s + t.squeeze_s + t.lift_s
    return grasp + script.end_s + SCRIPT_MARGIN_S + t.place_s + t.release_s


def _keys_help() -> str:
    return "keys:\n" + "\n".join(f"  {b.key:<6} {b.text}" for b in BINDINGS)


def _open_viewer(run: CarryRun, press: Callable[[int], None]) -> Any:
    import mujoco.viewer

    return mujoco.viewer.launch_passive(
        run.world.model,
        run.world.data,
        key_callback=press,
        show_left_ui=False,
        show_right_ui=False,
    )


def _print_realtime(summary: dict[str, float], throttled: bool) -> None:
    """How well the loop kept real time; unthrottled, only how long the ticks took."""
    if not summary:
        return
    line = (
        f"{summary['ticks']:.0f} ticks of 5 ms: period median {summary['period_median_ms']:.2f}"
        f" ms, p99 {summary['period_p99_ms']:.2f} ms"
    )
    if throttled:
        line += (
            f"; slack median {summary['slack_median_ms']:+.2f} ms, p1 "
            f"{summary['slack_p1_ms']:+.2f} ms, worst {summary['slack_min_ms']:+.1f} ms; late "
            f"ticks {100 * summary['late_fraction']:.1f} %; schedule restarts "
            f"{summary['rebases']:.0f}"
        )
        print(f"real time (throttled): {line}")
    else:
        print(f"real time (not throttled): {line}")


def main(argv: list[str]) -> int:
    """Run a scenario live (keys and mouse, or a script) and write its outputs."""
    parser = argparse.ArgumentParser(
        prog="cocarry live",
        description=__doc__,
        epilog=_keys_help(),
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    add_run_arguments(parser, "out/live-SCENARIO")
    parser.add_argument(
        "--script",
        help=f"timed inputs: a TOML file or a shipped script ({', '.join(script_names())})",
    )
    parser.add_argument(
        "--viewer", action="store_true", help="open the viewer with --script too (real time)"
    )
    parser.add_argument("--fast", action="store_true", help="do not throttle the viewer")
    args = parser.parse_args(argv)
    configure_logging(args.verbose)
    show = args.viewer or args.script is None
    try:
        if args.out is None:
            name = Path(args.scenario).stem
            args.out = Path("out") / f"live-{name}"
        scenario, out = _checked_inputs(args)
        script = load_script(args.script) if args.script is not None else None
        if show and not has_display():
            raise CocarryError(
                "the viewer needs a display (DISPLAY is not set); valid: a display, or "
                "--script KEYS.toml without --viewer for a headless run"
            )
    except CocarryError as err:
        print(f"cocarry live: {err}", file=sys.stderr)
        return 2
    out.mkdir(parents=True, exist_ok=True)
    try:
        require_feasible(scenario, args.robot)
    except InfeasibleGraspError as err:
        print(f"cocarry live: refused: {err}", file=sys.stderr)
        return EXIT_REFUSED
    options = RunOptions(
        robot=args.robot,
        duration_s=_duration_s(scenario, script, args.duration),
        short=args.short,
        record=out,
        seed=args.seed,
    )
    run = CarryRun(live_scenario(scenario), options)
    throttle = show and not args.fast
    session = LiveSession(run, script, throttle)
    if show:
        session.attach_viewer(_open_viewer(run, session.press))
        print(_keys_help())
    with stop_on_signals() as stop:
        try:
            result = run.run(
                stop=lambda: stop() or session.stopped(), before_tick=session.before_tick
            )
        finally:
            if session.viewer is not None:
                session.viewer.close()
        summary = write_report(result, out)
    _print_summary(summary)
    _print_realtime(session.clock.summary(), throttle)
    print(f"outputs: {out}/")
    if stop():
        return stop.exit_code
    if result.interrupted:  # the viewer's window was closed: the person ended the run
        return 0
    return 0 if summary["completed"] and not summary["fell"] else 1
