"""``cocarry bench loop [--json] [SCENARIO...]``: the closed loop's speed, stage by stage.

Runs the short versions of the shipped scenarios (or the ones named), without video, one
after the other in this process, after one warm-up of the compiled kernels. For each:
its outcome, its real-time factor (simulated time over the loop's wall-clock time) and
the time per tick of each stage of the loop (:mod:`cocarry.run.stages`), median and p99.
A scenario the feasibility check refuses is listed as refused. The JSON has
``scenarios.NAME.real_time_factor`` and ``scenarios.NAME.stages_ms.STAGE.median`` /
``.p99``, and ``min_real_time_factor`` over the scenarios that ran.
"""

from __future__ import annotations

import argparse
import json
import sys

import numpy as np

from cocarry.campaign.execute import warm_worker
from cocarry.carry.feasibility import check_feasibility
from cocarry.carry.scenario import load_scenario, scenario_names
from cocarry.errors import CocarryError
from cocarry.run.report import json_ready, summarize
from cocarry.run.runner import CarryRun, RunOptions
from cocarry.run.stages import STAGES


def _stats(values: list[float]) -> dict[str, float]:
    arr = np.asarray(values, dtype=float)
    return {"median": float(np.median(arr)), "p99": float(np.percentile(arr, 99))}


def bench_scenario(name: str, robot: str | None) -> dict[str, object]:
    """One scenario's short run: outcome, real-time factor, per-stage times [ms]."""
    scenario = load_scenario(name, short=True)
    report = check_feasibility(scenario, robot or scenario.robot)
    if not report.feasible:
        return {"outcome": "refused"}
    result = CarryRun(scenario, RunOptions(robot=robot, short=True), feasibility=report).run()
    timing = result.timing
    assert timing is not None
    stages = timing.stages_ms
    tick = np.sum([stages[s] for s in STAGES], axis=0).tolist()
    return {
        "outcome": summarize(result)["outcome"],
        "sim_time_s": result.sim_time_s,
        "wall_time_s": timing.wall_time_s,
        "real_time_factor": result.sim_time_s / timing.wall_time_s,
        "tick_ms": _stats(tick),
        "stages_ms": {s: _stats(stages[s]) for s in STAGES},
    }


def _table(results: dict[str, dict[str, object]]) -> str:
    head = f"{'scenario':<16} {'outcome':<10} {'RTF':>5} {'tick':>6} " + " ".join(
        f"{s:>11}" for s in STAGES
    )
    lines = [head, "  (median ms per tick; p99 on the second line)"]
    for name, r in results.items():
        if "stages_ms" not in r:
            lines.append(f"{name:<16} {r['outcome']!s:<10}")
            continue
        stages = r["stages_ms"]
        assert isinstance(stages, dict)
        tick = r["tick_ms"]
        assert isinstance(tick, dict)
        lines.append(
            f"{name:<16} {r['outcome']!s:<10} {r['real_time_factor']:5.2f} "
            f"{tick['median']:6.3f} " + " ".join(f"{stages[s]['median']:11.3f}" for s in STAGES)
        )
        lines.append(
            f"{'':<16} {'':<10} {'':>5} {tick['p99']:6.3f} "
            + " ".join(f"{stages[s]['p99']:11.3f}" for s in STAGES)
        )
    return "\n".join(lines)


def main(argv: list[str]) -> int:
    """Run the benchmark."""
    parser = argparse.ArgumentParser(prog="cocarry bench loop", description=__doc__)
    parser.add_argument("scenarios", nargs="*", help="shipped names (default: all)")
    parser.add_argument("--robot", help="robot (default: each scenario's)")
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    args = parser.parse_args(argv)
    names = args.scenarios or scenario_names()
    unknown = [n for n in names if n not in scenario_names()]
    if unknown:
        print(
            f"cocarry bench loop: unknown scenario {unknown[0]!r}; valid scenarios: "
            f"{', '.join(scenario_names())}",
            file=sys.stderr,
        )
        return 2
    warm_worker()
    results: dict[str, dict[str, object]] = {}
    for name in names:
        try:
            results[name] = bench_scenario(name, args.robot)
        except CocarryError as err:
            print(f"cocarry bench loop: {name}: {err}", file=sys.stderr)
            return 2
        if not args.json:
            print(f"{name}: done", file=sys.stderr)
    ran = [float(r["real_time_factor"]) for r in results.values() if "real_time_factor" in r]  # type: ignore[arg-type]
    out = {"scenarios": results, "min_real_time_factor": min(ran) if ran else None}
    if args.json:
        print(json.dumps(json_ready(out)))
    else:
        print(_table(results))
        if ran:
            print(f"slowest: {min(ran):.2f}x real time")
    return 0
