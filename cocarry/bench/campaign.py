"""``cocarry bench campaign [--runs N] [--json]``: how a campaign scales with Ray workers.

The same N drawn variants (the shipped envelope, short runs, campaign seed 0, round
robin over every family the feasibility check accepts) are run once with one job and
once with two, each on a fresh local Ray cluster; it prints both wall times and their
ratio (the speed-up). The runs' outputs go to a temporary folder.
"""

from __future__ import annotations

import argparse
import json
import tempfile
import time
from pathlib import Path

from cocarry import arguments
from cocarry.campaign.cli import draw_variants, families_to_run
from cocarry.campaign.execute import RayPool, RunJob, warm_worker
from cocarry.campaign.spec import load_campaign


def _wall_s(jobs: int, work: list[RunJob]) -> tuple[float, int]:
    """Wall time of the runs on ``jobs`` workers [s], and how many completed."""
    pool = RayPool(jobs)
    try:
        start = time.perf_counter()
        rows = list(pool.run(work))
        wall = time.perf_counter() - start
    finally:
        pool.close()
    return wall, sum(r["outcome"] == "completed" for r in rows)


def main(argv: list[str]) -> int:
    """Run the benchmark and print its figures."""
    parser = argparse.ArgumentParser(prog="cocarry bench campaign", description=__doc__)
    parser.add_argument(
        "--runs",
        type=arguments.integer(1, 1000),
        default=20,
        help="runs per measurement, in [1, 1000]",
    )
    parser.add_argument("--json", action="store_true", help="print JSON")
    args = parser.parse_args(argv)
    families, _ = families_to_run(["all"], None)
    variants = draw_variants(load_campaign(), families, args.runs, 0, True, {})
    warm_worker()
    figures: dict[str, float] = {}
    with tempfile.TemporaryDirectory() as tmp:
        for jobs in (1, 2):
            work = [RunJob(v, str(Path(tmp) / f"jobs{jobs}")) for v in variants]
            wall, completed = _wall_s(jobs, work)
            figures[f"jobs{jobs}_wall_s"] = wall
            figures[f"jobs{jobs}_completed"] = completed
    figures["speedup"] = figures["jobs1_wall_s"] / figures["jobs2_wall_s"]
    figures["runs"] = args.runs
    if args.json:
        print(json.dumps(figures, indent=2))
    else:
        print(
            f"{args.runs} runs: 1 job {figures['jobs1_wall_s']:.1f} s, "
            f"2 jobs {figures['jobs2_wall_s']:.1f} s, speed-up {figures['speedup']:.2f}x"
        )
    return 0
