"""One campaign run, and the Ray tasks that run many of them.

:func:`run_job` is one run from its variant file to its table row, in whatever
process it is called: it writes the variant, checks feasibility, runs the closed
loop, writes the run's summary and log into ``OUT/runs/NAME/`` and returns the row.
An exception inside the run comes back as a ``crashed`` row carrying its traceback
(``Exception`` only: an interrupt or an exit still stops the worker).

:class:`RayPool` runs jobs as Ray tasks, one task a run: ``ray.init()`` starts a local
cluster with ``jobs`` CPUs, or ``address`` joins an existing cluster (then every node
needs cocarry installed, and ``out`` must be a folder every node can write, a shared
file system). At most ``jobs`` tasks are in flight. Each worker process warms the
compiled whole-body kernels once, on its first task (:func:`warm_worker`), not per run,
and says how long that took in its first row (``warm_s``).
"""

from __future__ import annotations

import os
import time
import traceback
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from cocarry.campaign.variants import Variant
from cocarry.carry.feasibility import FeasibilityReport, check_feasibility
from cocarry.carry.scenario import Scenario, parse_scenario

METRICS: tuple[str, ...] = (
    "steps",
    "distance_walked_m",
    "mean_walking_speed_mps",
    "max_interaction_force_n",
    "zmp_in_support_fraction",
    "partner_effort_mean_n",
    "partner_effort_max_n",
    "partner_work_j",
    "partner_speed_ratio",
    "follower_lag_s",
    "zmp_margin_min_m",
    "fallbacks",
    "sim_time_s",
)
"""The summary figures every row carries (:func:`cocarry.run.report.summarize`)."""


@dataclass(frozen=True)
class RunJob:
    """What a worker needs for one run.

    Attributes:
        variant: The drawn variant (its scenario file and seed).
        out_dir: The campaign folder (the run writes into ``runs/NAME/`` below it).
        robot: Robot name, or None for the scenario's.
    """

    variant: Variant
    out_dir: str
    robot: str | None = None


_WARM_S: float | None = None
"""How long this process took to warm its compiled kernels [s] (None: not yet)."""
_FEASIBILITY: dict[tuple[str, str | None], FeasibilityReport] = {}
"""Feasibility per family and robot in this process: variants change no geometry."""


def warm_worker() -> float:
    """Load (or compile) the whole-body QP's numba kernels once in this process, by
    solving one standing tick; the time it took the first time [s], 0 afterwards."""
    global _WARM_S
    if _WARM_S is not None:
        return 0.0
    t0 = time.perf_counter()
    from cocarry.robot.model import load_robot
    from cocarry.wbc.controller import WbcTargets, WholeBodyController
    from cocarry.wbc.states import double_support
    from cocarry.wbc.tasks import PointReference

    robot = load_robot("talos")
    wbc = WholeBodyController(robot)
    wbc.reset(robot.q_reference)
    wbc.step(double_support(), WbcTargets(com=PointReference(robot.com(robot.q_reference))))
    _WARM_S = time.perf_counter() - t0
    return _WARM_S


def _feasibility(job: RunJob, scenario: Scenario) -> FeasibilityReport:
    key = (job.variant.family, job.robot)
    if key not in _FEASIBILITY:
        _FEASIBILITY[key] = check_feasibility(scenario, job.robot)
    return _FEASIBILITY[key]


def _row(job: RunJob, worker: int, warm_s: float) -> dict[str, Any]:
    """A run's row before the run: what was drawn, and a crash until it says otherwise."""
    v = job.variant
    return {
        "family": v.family,
        "index": v.index,
        "name": v.name,
        "seed": v.seed,
        **{f"p_{k}": x for k, x in v.values.items()},
        "outcome": "crashed",
        "cause": "",
        **dict.fromkeys(METRICS, float("nan")),
        "wall_time_s": float("nan"),
        "worker": worker,
        "warm_s": warm_s,
        "error": "",
    }


def run_job(job: RunJob) -> dict[str, Any]:
    """Run one variant; its table row (module docstring)."""
    from cocarry.run.report import write_report
    from cocarry.run.runner import CarryRun, RunOptions

    t0 = time.perf_counter()
    warm = warm_worker()
    v = job.variant
    folder = Path(job.out_dir) / "runs" / v.name
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / "variant.toml"
    path.write_text(v.toml, encoding="utf-8")
    row = _row(job, worker=os.getpid(), warm_s=warm)
    try:
        scenario = parse_scenario(v.toml, str(path))
        report = _feasibility(job, scenario)
        if not report.feasible:
            row["outcome"] = "refused"
            row["cause"] = report.explanation
        else:
            options = RunOptions(robot=job.robot, seed=v.seed)
            result = CarryRun(scenario, options, feasibility=report).run()
            summary = write_report(result, folder, plots=False)
            row["outcome"] = summary["outcome"]
            row["cause"] = summary["outcome_cause"] or ""
            for key in METRICS:
                value = summary.get(key)
                row[key] = float("nan") if value is None else value
    except Exception:
        row["outcome"] = "crashed"
        row["error"] = traceback.format_exc()
        (folder / "traceback.txt").write_text(row["error"], encoding="utf-8")
    row["wall_time_s"] = time.perf_counter() - t0 - warm
    return row


class RayPool:
    """Runs jobs as Ray tasks (module docstring).

    Args:
        jobs: Most tasks in flight (and the local cluster's CPUs).
        address: An existing cluster to join, or None for a local one.
    """

    def __init__(self, jobs: int, address: str | None = None) -> None:
        import ray

        self._ray = ray
        self.jobs = jobs
        env = {
            "OPENBLAS_NUM_THREADS": "1",
            "MUJOCO_GL": os.environ.get("MUJOCO_GL", "egl"),
        }
        common: dict[str, Any] = {
            "include_dashboard": False,
            "log_to_driver": False,  # each run's messages stay in its own outputs
            "runtime_env": {"env_vars": env},
            "configure_logging": False,
        }
        if address is None:
            ray.init(num_cpus=jobs, **common)
        else:
            ray.init(address=address, **common)
        self._task = ray.remote(num_cpus=1)(run_job)

    def run(
        self, work: list[RunJob], on_row: Callable[[dict[str, Any]], None] | None = None
    ) -> Iterator[dict[str, Any]]:
        """Submit every job (at most ``jobs`` in flight); rows in completion order."""
        ray = self._ray
        pending = list(reversed(work))
        running: dict[Any, RunJob] = {}
        while pending or running:
            while pending and len(running) < self.jobs:
                job = pending.pop()
                running[self._task.remote(job)] = job
            done, _ = ray.wait(list(running), num_returns=1)
            for ref in done:
                job = running.pop(ref)
                try:
                    row = ray.get(ref)
                except ray.exceptions.RayError:
                    # the worker died (out of memory, killed): the run crashed
                    row = _row(job, worker=-1, warm_s=0.0)
                    row["cause"] = "worker lost"
                    row["error"] = traceback.format_exc()
                if on_row is not None:
                    on_row(row)
                yield row

    def close(self) -> None:
        """Stop the local cluster (or leave the joined one)."""
        self._ray.shutdown()
