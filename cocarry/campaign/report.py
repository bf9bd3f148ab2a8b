"""What a campaign leaves behind.

Files in the campaign folder:

* ``runs.csv``: one row per run, in run order: ``family``, ``index``, ``name``,
  ``seed``, every drawn parameter (``p_NAME``), ``outcome``
  (:data:`cocarry.run.metrics.OUTCOMES`), ``cause`` (why the FSM went safe, or why
  the run was refused), the metrics of :data:`cocarry.campaign.execute.METRICS`,
  ``wall_time_s``, ``worker`` (process id), ``warm_s`` (the worker's one-time warm-up,
  on its first run) and ``error`` (a crash's traceback). Read it with
  ``pandas.read_csv``.
* ``campaign.json``: the counts per outcome, ``success_rate`` (completed over all
  runs), ``per_family`` {name: {runs, success_rate, outcomes}}, the ``envelope`` (the
  declared distributions), the controller ``settings``, ``jobs``, ``wall_time_s``, and
  ``failures`` (name, family, outcome, cause and the command that reruns it).
* ``success_vs_parameters.png``: the success rate against each drawn parameter.
* ``failures/NAME.toml``: the variant of every run that did not complete; the command
  ``cocarry run failures/NAME.toml --seed N`` reruns it alone (``failures/commands.txt``
  lists them, to run from that folder).
* ``runs/NAME/``: each run's variant, ``summary.json``, ``fsm_log.json`` and log.
"""

from __future__ import annotations

import csv
import json
import math
import shutil
from collections import Counter
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from cocarry.run.metrics import OUTCOMES
from cocarry.run.report import json_ready

BINS = 5
"""Bins of a real-valued parameter in the success plots."""


def _cell(value: Any) -> str:
    if isinstance(value, float):
        return "" if math.isnan(value) else f"{value:.9g}"
    return str(value)


def write_runs_csv(rows: Sequence[Mapping[str, Any]], path: Path) -> None:
    """``runs.csv``, rows in run order, columns in the first row's order."""
    if not rows:
        path.write_text("")
        return
    columns = list(rows[0])
    for row in rows[1:]:
        columns += [c for c in row if c not in columns]
    with path.open("w", newline="", encoding="utf-8") as f:
        writer = csv.writer(f)
        writer.writerow(columns)
        for row in rows:
            writer.writerow([_cell(row.get(c, "")) for c in columns])


def _rate(rows: Sequence[Mapping[str, Any]]) -> float:
    return sum(r["outcome"] == "completed" for r in rows) / len(rows) if rows else float("nan")


def summarize_campaign(
    rows: Sequence[Mapping[str, Any]],
    *,
    name: str,
    envelope: Mapping[str, Any],
    settings: Mapping[str, Any],
    jobs: int,
    wall_time_s: float,
    short: bool,
    seed: int,
) -> dict[str, Any]:
    """``campaign.json``'s content."""
    counts = Counter(r["outcome"] for r in rows)
    families: dict[str, list[Mapping[str, Any]]] = {}
    for r in rows:
        families.setdefault(r["family"], []).append(r)
    return {
        "campaign": name,
        "seed": seed,
        "short": short,
        "runs": len(rows),
        "succeeded": counts.get("completed", 0),
        "fell": counts.get("fell", 0),
        "dropped": counts.get("dropped", 0),
        "refused": counts.get("refused", 0),
        "timed_out": counts.get("timed_out", 0),
        "crashed": counts.get("crashed", 0),
        "success_rate": _rate(rows),
        "per_family": {
            family: {
                "runs": len(fr),
                "success_rate": _rate(fr),
                "outcomes": {o: sum(r["outcome"] == o for r in fr) for o in OUTCOMES},
            }
            for family, fr in sorted(families.items())
        },
        "envelope": dict(envelope),
        "settings": dict(settings),
        "jobs": jobs,
        "wall_time_s": wall_time_s,
        "run_wall_time_s_median": float(np.median([r["wall_time_s"] for r in rows]))
        if rows
        else float("nan"),
        "workers_warmed": sum(1 for r in rows if r.get("warm_s", 0.0) > 0.0),
        "failures": [
            {
                "name": r["name"],
                "family": r["family"],
                "outcome": r["outcome"],
                "cause": r["cause"],
                "command": f"cocarry run failures/{r['name']}.toml --seed {r['seed']}",
            }
            for r in rows
            if r["outcome"] != "completed"
        ],
    }


def plot_success(rows: Sequence[Mapping[str, Any]], parameters: Sequence[str], path: Path) -> None:
    """Success rate against each drawn parameter: per value for integers and choices,
    per bin for real numbers; the number of runs above each bar."""
    varied = [p for p in parameters if len({r[f"p_{p}"] for r in rows}) > 1]
    if not varied or not rows:
        return
    cols = 3
    lines = math.ceil(len(varied) / cols)
    fig, axes = plt.subplots(lines, cols, figsize=(12, 2.6 * lines), squeeze=False)
    ok = np.array([r["outcome"] == "completed" for r in rows])
    for ax, p in zip(axes.flat, varied, strict=False):
        x = np.array([float(r[f"p_{p}"]) for r in rows])
        distinct = np.unique(x)
        if len(distinct) <= 8:
            centres, width = (
                distinct,
                0.8 * float(np.min(np.diff(distinct))) if len(distinct) > 1 else 1.0,
            )
            groups = [x == v for v in distinct]
        else:
            edges = np.linspace(x.min(), x.max(), BINS + 1)
            centres = 0.5 * (edges[1:] + edges[:-1])
            width = 0.9 * (edges[1] - edges[0])
            index = np.clip(np.digitize(x, edges[1:-1]), 0, BINS - 1)
            groups = [index == i for i in range(BINS)]
        rates = [float(ok[g].mean()) if g.any() else np.nan for g in groups]
        ax.bar(centres, rates, width=width, color="C2", alpha=0.8)
        for c, g, r in zip(centres, groups, rates, strict=True):
            if g.any():
                ax.text(c, min(r, 1.0) + 0.02, str(int(g.sum())), ha="center", fontsize=7)
        ax.set_ylim(0, 1.15)
        ax.set_xlabel(p, fontsize=8)
        ax.set_ylabel("success", fontsize=8)
        ax.grid(alpha=0.3)
    for ax in list(axes.flat)[len(varied) :]:
        ax.axis("off")
    fig.suptitle(f"success rate against each parameter ({len(rows)} runs, {ok.mean():.1%})")
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


def write_campaign(
    rows: Sequence[Mapping[str, Any]],
    out: Path,
    summary: Mapping[str, Any],
    parameters: Sequence[str],
) -> None:
    """Every campaign file into ``out`` (module docstring); ``rows`` in run order."""
    write_runs_csv(rows, out / "runs.csv")
    (out / "campaign.json").write_text(
        json.dumps(json_ready(dict(summary)), indent=2, allow_nan=False)
    )
    plot_success(rows, parameters, out / "success_vs_parameters.png")
    failures = out / "failures"
    commands = []
    for r in rows:
        if r["outcome"] == "completed":
            continue
        failures.mkdir(exist_ok=True)
        variant = out / "runs" / r["name"] / "variant.toml"
        if variant.is_file():
            shutil.copyfile(variant, failures / f"{r['name']}.toml")
        commands.append(f"# {r['name']}: {r['outcome']} {r['cause']}".rstrip())
        commands.append(f"cocarry run {r['name']}.toml --seed {r['seed']} --out {r['name']}")
    if commands:
        (failures / "commands.txt").write_text("\n".join(commands) + "\n", encoding="utf-8")
