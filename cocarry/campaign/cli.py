"""``cocarry campaign FAMILY... --runs N``: randomized variants of the scenarios, on Ray.

FAMILY is a shipped scenario name, or ``all`` for every shipped scenario the
feasibility check accepts. N variants are drawn (round robin over the families) from
the campaign file's distributions (the shipped ``envelope`` unless ``--file``), each
run as one Ray task, locally (``ray.init()`` with ``--jobs`` CPUs) or on the cluster
at ``--address``. One campaign seed draws every variant, so a campaign is reproducible
and every variant reruns alone: ``cocarry run DIR/failures/NAME.toml --seed N``.
``--set wpg.NAME=VALUE`` (repeatable) overrides a controller setting in every variant,
to compare two settings on the same drawn variants. The outputs are described in
:mod:`cocarry.campaign.report`.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
import tomllib
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from cocarry import arguments
from cocarry.campaign.execute import RayPool, RunJob, warm_worker
from cocarry.campaign.report import summarize_campaign, write_campaign
from cocarry.campaign.spec import PARAMETERS, CampaignSpec, load_campaign
from cocarry.campaign.variants import Variant, shortened_data, variant_toml
from cocarry.carry.feasibility import check_feasibility
from cocarry.carry.scenario import load_scenario, scenario_names, shipped_scenario_path
from cocarry.errors import CocarryError
from cocarry.robot.robots import robot_names
from cocarry.run.settings import (
    CONTROLLERS,
    SettingError,
    apply_settings,
    controller_defaults,
    parse_assignment,
)

MAX_RUNS = 100_000
"""Most runs one campaign may ask for."""


def _positive_int(text: str, name: str, maximum: int) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{name} {text!r} is not an integer") from None
    if not 1 <= value <= maximum:
        raise argparse.ArgumentTypeError(f"{name} {value} is not in [1, {maximum}]")
    return value


def families_to_run(names: list[str], robot: str | None) -> tuple[list[str], dict[str, str]]:
    """The families to run, and the shipped ones ``all`` left out (name -> why)."""
    shipped = scenario_names()
    unknown = [n for n in names if n != "all" and n not in shipped]
    if unknown:
        raise CocarryError(f"unknown family {unknown[0]!r}; valid: all, {', '.join(shipped)}")
    if "all" not in names:
        return list(dict.fromkeys(names)), {}
    families, excluded = [], {}
    for name in shipped:
        report = check_feasibility(load_scenario(name), robot)
        if report.feasible:
            families.append(name)
        else:
            excluded[name] = report.explanation.splitlines()[0] if report.explanation else ""
    return families, excluded


def _settings(assignments: list[str]) -> dict[str, dict[str, float | str]]:
    """``--set`` values by controller, checked now against the default parameters."""
    settings: dict[str, dict[str, float | str]] = {c: {} for c in CONTROLLERS}
    for text in assignments:
        controller, name, value = parse_assignment(text)
        settings[controller][name] = value
    for controller, params in controller_defaults().items():
        apply_settings(params, settings[controller], controller)
    return settings


def draw_variants(
    spec: CampaignSpec,
    families: list[str],
    runs: int,
    seed: int,
    short: bool,
    settings: Mapping[str, Mapping[str, float | str]],
) -> list[Variant]:
    """The campaign's variants: run ``i`` varies ``families[i % len(families)]`` with
    values drawn from a generator seeded by ``(seed, i)`` (the same variant whatever
    the number of runs)."""
    data = {
        f: tomllib.loads(shipped_scenario_path(f).read_text(encoding="utf-8")) for f in families
    }
    if short:
        data = {f: shortened_data(d) for f, d in data.items()}
    scales = {f: load_scenario(f).short_time_scale if short else 1.0 for f in families}
    variants = []
    for i in range(runs):
        family = families[i % len(families)]
        values = spec.draw(np.random.default_rng([seed, i]))
        name = f"{family}-{i:04d}"
        shown = ", ".join(f"{k} {v:.4g}" for k, v in values.items())
        description = (
            f"Variant {i} of {family}, drawn by campaign {spec.name!r} with seed {seed}"
            f"{' (short)' if short else ''}: {shown}."
        )
        toml = variant_toml(
            data[family], name, description, values, spec.walk_s * scales[family], settings
        )
        variants.append(Variant(family, i, name, values, int(values.get("noise_seed", 0)), toml))
    return variants


class Progress:
    """Runs done, successes so far and the time left, on stderr when it is a terminal."""

    def __init__(self, total: int) -> None:
        self.total = total
        self.done = self.ok = 0
        self.start = time.perf_counter()
        self.live = sys.stderr.isatty()

    def __call__(self, row: Mapping[str, Any]) -> None:
        self.done += 1
        self.ok += row["outcome"] == "completed"
        if not self.live:
            return
        elapsed = time.perf_counter() - self.start
        eta = elapsed / self.done * (self.total - self.done)
        width = 30
        filled = int(width * self.done / self.total)
        sys.stderr.write(
            f"\r[{'#' * filled}{'-' * (width - filled)}] {self.done}/{self.total} runs, "
            f"{self.ok} completed, ETA {eta / 60:.1f} min "
        )
        sys.stderr.flush()

    def close(self) -> None:
        if self.live:
            sys.stderr.write("\n")


def _print_parameters() -> None:
    for p in PARAMETERS.values():
        kind = "integer" if p.integer else "real"
        print(f"{p.name:<28} {kind:<8} [{p.low:g}, {p.high:g}]  {p.doc}")


def main(argv: list[str]) -> int:
    """Run a campaign and write its outputs."""
    parser = argparse.ArgumentParser(prog="cocarry campaign", description=__doc__)
    parser.add_argument("families", nargs="*", help="shipped scenario names, or all")
    parser.add_argument(
        "--runs", type=lambda t: _positive_int(t, "--runs", MAX_RUNS), help="number of runs"
    )
    parser.add_argument(
        "--jobs",
        type=lambda t: _positive_int(t, "--jobs", 1024),
        default=os.cpu_count() or 1,
        help="runs in parallel (default: this machine's CPUs)",
    )
    parser.add_argument(
        "--address",
        help="Ray cluster to join, e.g. auto (one started here with `ray start --head`) "
        "or HOST:PORT (default: a local cluster of --jobs CPUs)",
    )
    parser.add_argument(
        "--seed",
        type=arguments.seed,
        default=0,
        help="campaign seed (draws every variant), in [0, 2^32)",
    )
    parser.add_argument(
        "--out", type=arguments.output_folder, help="output folder (default: out/campaign-NAME)"
    )
    parser.add_argument("--short", action="store_true", help="the families' short walking time")
    parser.add_argument("--file", help="campaign file or shipped name (default: envelope)")
    parser.add_argument("--robot", choices=robot_names(), help="robot (default: the scenario's)")
    parser.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="CONTROLLER.NAME=VALUE",
        help="controller setting for every run, e.g. wpg.predictor=linear (repeatable)",
    )
    parser.add_argument(
        "--parameters", action="store_true", help="list the parameters a campaign may vary"
    )
    args = parser.parse_args(argv)
    if args.parameters:
        _print_parameters()
        return 0
    if not args.families or args.runs is None:
        parser.error("FAMILY... and --runs N are required")
    try:
        spec = load_campaign(args.file)
        settings = _settings(args.set)
        families, excluded = families_to_run(args.families, args.robot)
    except (CocarryError, SettingError) as err:
        print(f"cocarry campaign: {err}", file=sys.stderr)
        return 2
    if not families:
        print("cocarry campaign: no family the feasibility check accepts", file=sys.stderr)
        return 2
    out = args.out or Path("out") / f"campaign-{spec.name}"
    problem = arguments.output_problem(out)
    if problem is not None:
        print(f"cocarry campaign: --out {out} {problem}", file=sys.stderr)
        return 2
    out.mkdir(parents=True, exist_ok=True)
    if not os.access(out, os.W_OK):
        print(f"cocarry campaign: --out {out} is not writable", file=sys.stderr)
        return 2
    variants = draw_variants(spec, families, args.runs, args.seed, args.short, settings)
    for name, why in excluded.items():
        print(f"left out: {name} (refused by the feasibility check: {why})")
    print(
        f"campaign {spec.name!r}: {args.runs} runs of {', '.join(families)} "
        f"on {args.jobs} jobs -> {out}/"
    )
    start = time.perf_counter()
    warm_worker()  # compile once here, so that the workers only load the cache
    try:
        pool = RayPool(args.jobs, args.address)
    except ConnectionError as err:
        where = args.address or "a local cluster"
        print(f"cocarry campaign: cannot join the Ray cluster at {where}: {err}", file=sys.stderr)
        return 2
    progress = Progress(len(variants))
    try:
        jobs = [RunJob(v, str(out.resolve()), args.robot) for v in variants]
        rows = sorted(pool.run(jobs, on_row=progress), key=lambda r: r["index"])
    finally:
        progress.close()
        pool.close()
    wall = time.perf_counter() - start
    summary = summarize_campaign(
        rows,
        name=spec.name,
        envelope={**spec.envelope(), "walk_s": spec.walk_s},
        settings={k: v for k, v in settings.items() if v},
        jobs=args.jobs,
        wall_time_s=wall,
        short=args.short,
        seed=args.seed,
    )
    summary["excluded_families"] = excluded
    write_campaign(rows, out, summary, list(spec.parameters))
    print(
        f"{summary['runs']} runs in {wall:.0f} s: success {summary['success_rate']:.1%} "
        f"(completed {summary['succeeded']}, fell {summary['fell']}, dropped "
        f"{summary['dropped']}, refused {summary['refused']}, timed out "
        f"{summary['timed_out']}, crashed {summary['crashed']})"
    )
    for family, f in summary["per_family"].items():
        print(f"  {family:<16} {f['runs']:>4} runs  success {f['success_rate']:.1%}")
    print(f"outputs: {out}/")
    return 0 if summary["crashed"] == 0 else 1
