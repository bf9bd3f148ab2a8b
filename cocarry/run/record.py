"""A run's record: what it produced, streamed to its folder while it runs, and read back.

A run with a folder (``cocarry run``; not a campaign's runs) writes, before its first tick:

* ``run.json``: what was run: the scenario's source and TOML text, short or not, the
  robot, the run options and the control period (:func:`run_metadata`).

and while it runs, every simulated second (one block of :class:`Signals`):

* ``log/part-00000.parquet``, ``part-00001.parquet``...: the signal log, one Parquet
  file per block of rows, each written under a temporary name and renamed when complete,
  so that a run killed at any moment (even by SIGKILL) leaves every finished part
  readable. One row per control tick, one float64 column per scalar (vectors as
  ``name_0``...). Read it with ``pandas.read_parquet("out/NAME/log")`` or
  ``pyarrow.parquet.read_table("out/NAME/log")``; :func:`read_record` gives it back as
  :class:`Signals`. The columns are listed in :mod:`cocarry.run.report`.
* ``fsm_log.json``: the FSM's transitions and role changes so far, with their causes.

:class:`RunResult` holds what the run produced. It is made from the log, the FSM log and
how the run ended only (:func:`result_from_log`), by the runner at the end of a run and by
``cocarry report`` from a folder left behind, so that both give the same summary.
"""

from __future__ import annotations

import json
import os
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq

from cocarry.carry.fsm import CarryState
from cocarry.carry.scenario import Scenario, parse_scenario
from cocarry.errors import CocarryError
from cocarry.run.signals import Signals

RUN_FILE = "run.json"
LOG_DIR = "log"
FSM_FILE = "fsm_log.json"
FORMAT_VERSION = 1
"""Version of the record's layout (``run.json`` key ``format``)."""
_LAYOUT_KEY = b"cocarry.signals.layout"
_DONE_INDEX = list(CarryState).index(CarryState.DONE)


class RecordError(CocarryError, ValueError):
    """A folder that holds no readable run record."""


@dataclass(frozen=True)
class RunTiming:
    """Wall-clock figures of a run: they differ from one run to the next, so they are
    kept apart from the record (``timing.json``), which a rerun reproduces byte for byte.

    Attributes:
        wall_time_s: Wall-clock duration of the closed loop [s].
        wpg_solve_ms: Duration of each walking MPC solve (its QP) [ms].
        stages_ms: Each stage's duration at each tick (:mod:`cocarry.run.stages`) [ms].
    """

    wall_time_s: float
    wpg_solve_ms: list[float] = field(default_factory=list)
    stages_ms: dict[str, list[float]] = field(default_factory=dict)

    @property
    def wbc_tick_ms(self) -> list[float]:
        """Duration of each whole-body tick, targets and QP [ms]."""
        targets, qp = self.stages_ms.get("wbc_targets", []), self.stages_ms.get("wbc_qp", [])
        return [a + b for a, b in zip(targets, qp, strict=True)]


@dataclass
class RunResult:
    """Everything a run produced (the report turns it into files).

    Attributes:
        interrupted: The run was stopped before its end (Ctrl-C, SIGTERM, a kill).
        unstable: The physics diverged (non-finite state or a MuJoCo instability
            warning): the run stopped, and this is not a fall of the controller.
        timing: Wall-clock figures, or None for a run rebuilt from its folder.
        fsm_cause: Why the FSM last went to its safe state, or None if it never did.
    """

    scenario: Scenario
    robot: str
    signals: Signals
    fsm_log: list[dict[str, object]]
    fsm_states: list[str]
    completed: bool
    fell: bool
    object_dropped: bool
    sim_time_s: float
    steps: int
    qp_failures: int
    fallbacks: int
    object_weight_n: float
    refused: str | None = None
    fsm_cause: str | None = None
    interrupted: bool = False
    unstable: bool = False
    timing: RunTiming | None = None


def _last_safe_cause(records: Sequence[dict[str, object]]) -> str | None:
    """The cause of the FSM's last transition to its safe state, or None."""
    safe = [r for r in records if r["kind"] == "transition" and r["target"] == CarryState.SAFE]
    return str(safe[-1]["cause"]) if safe else None


def result_from_log(
    scenario: Scenario,
    robot: str,
    object_weight_n: float,
    signals: Signals,
    fsm_log: list[dict[str, object]],
    control_period_s: float,
    interrupted: bool,
    timing: RunTiming | None = None,
) -> RunResult:
    """What a run produced, from its log and FSM log only (module docstring).

    The log's ``fell``, ``unstable`` and ``dropped`` columns say how the last tick ended;
    ``sim_time_s`` is the end of the last logged tick [s].
    """
    n = len(signals)
    transitions = [r for r in fsm_log if r["kind"] == "transition"]
    states = [str(CarryState.START), *(str(r["target"]) for r in transitions)]
    completed = bool(n) and int(signals.array("state")[-1]) == _DONE_INDEX

    def last(name: str) -> bool:
        return bool(n) and bool(signals.array(name)[-1])

    return RunResult(
        scenario=scenario,
        robot=robot,
        signals=signals,
        fsm_log=fsm_log,
        fsm_states=states,
        completed=completed,
        fell=last("fell"),
        object_dropped=last("dropped") and not completed,
        sim_time_s=float(signals.array("t")[-1]) + control_period_s if n else 0.0,
        steps=int(np.sum(signals.array("touchdown"))) if n else 0,
        qp_failures=int(np.sum(1.0 - signals.array("wpg_ok")) + np.sum(signals.array("fallback")))
        if n
        else 0,
        fallbacks=int(np.sum(signals.array("fallback"))) if n else 0,
        object_weight_n=object_weight_n,
        fsm_cause=_last_safe_cause(fsm_log),
        interrupted=interrupted,
        unstable=last("unstable"),
        timing=timing,
    )


# ------------------------------------------------------------------ writing
def _write_atomic(path: Path, text: str) -> None:
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(text, encoding="utf-8")
    os.replace(tmp, path)


def run_metadata(scenario: Scenario, robot: str, short: bool, **options: Any) -> dict[str, Any]:
    """The content of ``run.json``: what is needed to rebuild the run's world and report.

    The scenario's TOML text is copied in when its source is a file, so that the record
    stays readable after the file is edited or removed.
    """
    source = Path(scenario.source)
    text = source.read_text(encoding="utf-8") if source.is_file() else None
    return {
        "format": FORMAT_VERSION,
        "scenario": {"name": scenario.name, "source": scenario.source, "text": text},
        "short": short,
        "robot": robot,
        "options": options,
    }


class RunRecord:
    """The folder a run streams its record into (module docstring).

    Args:
        folder: The run's output folder (created if needed). Parts of an earlier run
            there are removed at :meth:`begin`.
    """

    def __init__(self, folder: Path) -> None:
        self.folder = Path(folder)
        self.parts = 0

    @property
    def log_dir(self) -> Path:
        return self.folder / LOG_DIR

    def begin(self, metadata: dict[str, Any]) -> None:
        """Write ``run.json`` and empty the log folder (before the first tick)."""
        self.log_dir.mkdir(parents=True, exist_ok=True)
        for old in self.log_dir.glob("part-*"):
            old.unlink()
        for stale in ("summary.json", "timing.json", FSM_FILE):
            (self.folder / stale).unlink(missing_ok=True)
        _write_atomic(
            self.folder / RUN_FILE, json.dumps(metadata, indent=2, allow_nan=False) + "\n"
        )
        self.parts = 0

    def write_block(
        self,
        layout: dict[str, tuple[int, int]],
        names: Sequence[str],
        block: np.ndarray,
        fsm_log: list[dict[str, object]],
    ) -> None:
        """Write one block of the log as the next Parquet part, and the FSM log so far."""
        table = pa.Table.from_arrays(
            [pa.array(block[:, i]) for i in range(block.shape[1])], names=list(names)
        ).replace_schema_metadata({_LAYOUT_KEY: json.dumps(layout).encode()})
        final = self.log_dir / f"part-{self.parts:05d}.parquet"
        tmp = final.with_name(final.name + ".tmp")
        pq.write_table(
            table, tmp, compression="zstd", use_dictionary=False, use_byte_stream_split=True
        )
        os.replace(tmp, final)
        self.parts += 1
        self.write_fsm_log(fsm_log)

    def write_fsm_log(self, fsm_log: list[dict[str, object]]) -> None:
        """Write ``fsm_log.json``."""
        write_fsm_log(self.folder, fsm_log)


def write_fsm_log(folder: Path, fsm_log: list[dict[str, object]]) -> None:
    """Write a run's ``fsm_log.json`` into ``folder`` (whole, then renamed)."""
    _write_atomic(Path(folder) / FSM_FILE, json.dumps(fsm_log, indent=2) + "\n")


# ------------------------------------------------------------------ reading
@dataclass(frozen=True)
class RecordedRun:
    """A run's record read back from its folder.

    Attributes:
        metadata: ``run.json``.
        scenario: The scenario, parsed from the text ``run.json`` holds (shortened if the
            run was short).
        signals: The log, every complete part.
        fsm_log: The FSM log (empty if none was written).
        summary: ``summary.json`` if the run ended and wrote one, else None.
    """

    metadata: dict[str, Any]
    scenario: Scenario
    signals: Signals
    fsm_log: list[dict[str, object]]
    summary: dict[str, Any] | None


def read_log(log_dir: Path) -> Signals:
    """The signal log of a run from its Parquet parts (the unfinished ``.tmp`` is skipped)."""
    parts = sorted(Path(log_dir).glob("part-*.parquet"))
    if not parts:
        raise RecordError(f"{log_dir}: no log parts (part-*.parquet): the run logged nothing")
    tables = []
    for part in parts:
        try:
            tables.append(pq.read_table(part))
        except (OSError, pa.ArrowException) as err:
            raise RecordError(f"{part}: unreadable log part: {err}") from None
    metadata = tables[0].schema.metadata or {}
    if _LAYOUT_KEY not in metadata:
        raise RecordError(f"{parts[0]}: not a cocarry log part (no signal layout)")
    layout = json.loads(metadata[_LAYOUT_KEY])
    names = tables[0].column_names
    if any(t.column_names != names for t in tables):
        raise RecordError(f"{log_dir}: the parts do not have the same columns")
    table = np.column_stack(
        [np.concatenate([t.column(name).to_numpy() for t in tables]) for name in names]
    )
    return Signals.from_table(layout, names, table)


def read_record(folder: Path) -> RecordedRun:
    """Read a run's folder (:class:`RecordError` if it holds no readable record)."""
    folder = Path(folder)
    if not folder.is_dir():
        raise RecordError(f"{folder}: no such folder")
    run_file = folder / RUN_FILE
    if not run_file.is_file():
        raise RecordError(f"{folder}: no {RUN_FILE}: not the folder of a `cocarry run`")
    try:
        metadata = json.loads(run_file.read_text(encoding="utf-8"))
    except (UnicodeDecodeError, json.JSONDecodeError) as err:
        raise RecordError(f"{run_file}: unreadable: {err}") from None
    if metadata.get("format") != FORMAT_VERSION:
        raise RecordError(
            f"{run_file}: record format {metadata.get('format')!r}, this cocarry reads "
            f"format {FORMAT_VERSION}"
        )
    sc = metadata["scenario"]
    if sc.get("text") is None:
        raise RecordError(f"{run_file}: the scenario's text was not recorded")
    scenario = parse_scenario(sc["text"], sc["source"])
    if metadata.get("short"):
        scenario = scenario.shortened()
    fsm_file = folder / FSM_FILE
    fsm_log = json.loads(fsm_file.read_text(encoding="utf-8")) if fsm_file.is_file() else []
    summary_file = folder / "summary.json"
    summary = json.loads(summary_file.read_text()) if summary_file.is_file() else None
    return RecordedRun(metadata, scenario, read_log(folder / LOG_DIR), fsm_log, summary)
