"""``cocarry scenarios``: list the carrying scenarios, or check one.

``cocarry scenarios`` prints every shipped scenario with its taxonomy class,
object, grasp and default role. ``cocarry scenarios --check NAME_OR_FILE``
validates a scenario (a shipped name or a user's TOML file) and runs the
kinematic feasibility check of its grasp postures; it exits with 1 when the
scenario is invalid or infeasible. ``--path NAME`` prints a shipped file's path,
to copy it and edit it. ``--fsm`` prints the carrying FSM: each state's WPG mode
and WBC problem, and the transition table in priority order.
"""

from __future__ import annotations

import argparse
import sys

from cocarry.carry.feasibility import check_feasibility
from cocarry.carry.fsm import STATE_SPECS, TRANSITIONS
from cocarry.carry.scenario import (
    Role,
    Scenario,
    ScenarioError,
    load_scenario,
    scenario_names,
    shipped_scenario_path,
)
from cocarry.errors import CocarryError
from cocarry.run.settings import SettingError, check_scenario_gains, controller_defaults


def _role_text(s: Scenario) -> str:
    text = str(s.role.default)
    if s.role.default == Role.BLEND:
        text += f" ({s.role.leader_weight:.2f} leader)"
    for switch in s.role.switches:
        text += f" -> {switch.role} at {switch.time_s:g} s"
    return text


def _list() -> int:
    rows = [("scenario", "class (grasp/proximity/robot-human view)", "object", "grasp", "role")]
    for name in scenario_names():
        s = load_scenario(name)
        rows.append(
            (
                name,
                s.taxonomy.label(),
                f"{s.object.kind} {s.object.weight_n:.0f} N",
                f"{s.grasp.type}: {', '.join(s.grasp.frames)}",
                _role_text(s),
            )
        )
    widths = [max(len(r[i]) for r in rows) for i in range(len(rows[0]))]
    for i, row in enumerate(rows):
        print("  ".join(cell.ljust(w) for cell, w in zip(row, widths, strict=True)).rstrip())
        if i == 0:
            print("  ".join("-" * w for w in widths))
    return 0


def _fsm() -> int:
    print("states (WPG mode, WBC problem):")
    for state, spec in STATE_SPECS.items():
        extra = " holding" if spec.holding else ""
        print(f"  {state:<17} {spec.wpg_mode:<9} {spec.wbc_problem}{extra}")
    print("transitions (first firing row wins):")
    for row in TRANSITIONS:
        sources = "any active" if len(row.sources) > 3 else ", ".join(sorted(row.sources))
        target = row.target or "state before safe"
        print(f"  {sources:<34} -> {target:<17} on {row.name}")
    return 0


def _check(name_or_path: str, robot: str | None) -> int:
    try:
        scenario = load_scenario(name_or_path)
        check_scenario_gains(scenario.gains, scenario.source, controller_defaults())
    except (ScenarioError, SettingError) as err:
        print(f"invalid scenario: {err}", file=sys.stderr)
        return 1
    print(f"{scenario.name}: valid ({scenario.source})")
    print(f"  class {scenario.taxonomy.label()}, matches the initial geometry")
    report = check_feasibility(scenario, robot)
    print(f"  feasibility on {report.robot}:")
    for check in report.postures:
        frames = ", ".join(
            f"{r.frame} {r.position_error_m * 1000:.1f} mm / {r.orientation_error_deg:.1f} deg"
            for r in check.residuals
        )
        verdict = "ok" if check.feasible else "INFEASIBLE"
        print(f"    {check.posture:<9} {verdict:<10} {frames}")
        print(f"              CoM {check.com_margin_m * 100:.1f} cm inside the support box")
        if check.joints_at_limits:
            print(f"              at limits: {', '.join(check.joints_at_limits)}")
        if check.self_collisions:
            print(f"              collisions: {', '.join(map(str, check.self_collisions))}")
    print(report.explanation)
    return 0 if report.feasible else 1


def main(argv: list[str]) -> int:
    """Entry point of ``cocarry scenarios``."""
    parser = argparse.ArgumentParser(prog="cocarry scenarios", description=__doc__.split("\n")[0])
    group = parser.add_mutually_exclusive_group()
    group.add_argument(
        "--check", metavar="NAME_OR_FILE", help="validate a scenario and check its grasp postures"
    )
    group.add_argument("--path", metavar="NAME", help="print the file of a shipped scenario")
    group.add_argument("--fsm", action="store_true", help="print the carrying FSM's table")
    parser.add_argument("--robot", help="check on another robot than the scenario's")
    args = parser.parse_args(argv)
    try:
        if args.check:
            return _check(args.check, args.robot)
        if args.fsm:
            return _fsm()
        if args.path:
            print(shipped_scenario_path(args.path))
            return 0
        return _list()
    except CocarryError as err:
        print(f"cocarry scenarios: {err}", file=sys.stderr)
        return 1
