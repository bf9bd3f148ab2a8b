"""The run's signal log: one row per control tick, kept in preallocated blocks.

:class:`Signals` is filled once per tick by the runner (:meth:`Signals.add`) and read by
the metrics, the plots and the replay (:meth:`Signals.array`). Every value is a float64;
a vector signal ``x`` of size n becomes the columns ``x_0`` ... ``x_{n-1}``. The first
tick fixes the columns; a later tick that names a signal the first did not is a defect
and raises.

Rows are written into a block of :attr:`Signals.block_rows` ticks allocated once; a
full block is handed to the log's ``sink`` (the run's folder streams it to disk, one
Parquet file per block: :mod:`cocarry.run.record`), then kept for the end of the run.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np

from cocarry.errors import InvalidValueError, UnknownNameError

BlockSink = Callable[[Sequence[str], np.ndarray], None]
"""Receives the column names and one finished block of rows (rows x columns)."""


class Signals:
    """Every logged signal, one row per control tick.

    Args:
        block_rows: Rows per block; the sink receives one block at a time (200 ticks of
            5 ms: one simulated second).
        sink: Called with each finished block (and the last, partial one on
            :meth:`close`), or None to keep the log in memory only.
    """

    def __init__(self, block_rows: int = 200, sink: BlockSink | None = None) -> None:
        if block_rows < 1:
            raise InvalidValueError("Signals block_rows", block_rows, "an integer >= 1")
        self.block_rows = block_rows
        self.sink = sink
        self._layout: dict[str, tuple[int, int]] = {}  # signal -> (first column, width)
        self._names: list[str] = []
        self._block: np.ndarray | None = None
        self._row = 0
        self._blocks: list[np.ndarray] = []
        self._table: np.ndarray | None = None  # every row, stacked; reset by add()

    # ------------------------------------------------------------ writing
    def add(self, **values: float | np.ndarray) -> None:
        """Append one tick (the first call fixes the signals and their sizes)."""
        if self._block is None:
            self._define(values)
        assert self._block is not None
        row = self._block[self._row]
        layout = self._layout
        for name, value in values.items():
            try:
                start, width = layout[name]
            except KeyError:
                raise UnknownNameError("signal", name, layout, "the log's first tick") from None
            if width == 1:
                row[start] = value
            else:
                row[start : start + width] = value
        self._row += 1
        self._table = None
        if self._row == self.block_rows:
            self._finish_block()

    def _define(self, values: dict[str, float | np.ndarray]) -> None:
        column = 0
        for name, value in values.items():
            width = int(np.size(value))
            self._layout[name] = (column, width)
            self._names += [name] if width == 1 else [f"{name}_{i}" for i in range(width)]
            column += width
        self._block = np.full((self.block_rows, column), np.nan)

    def _finish_block(self) -> None:
        assert self._block is not None
        block = self._block[: self._row].copy()
        self._blocks.append(block)
        if self.sink is not None and len(block):
            self.sink(self._names, block)
        self._block.fill(np.nan)
        self._row = 0

    def close(self) -> None:
        """Hand the last, partial block to the sink (the end of the run)."""
        if self._block is not None and self._row:
            self._finish_block()

    @classmethod
    def from_table(
        cls, layout: dict[str, tuple[int, int]], names: Sequence[str], table: np.ndarray
    ) -> Signals:
        """A log read back from disk: its :attr:`layout`, its column ``names`` and its
        rows (rows x columns)."""
        table = np.asarray(table, dtype=float)
        if table.ndim != 2 or table.shape[1] != len(names):
            raise InvalidValueError("Signals table", table.shape, f"rows x {len(names)} columns")
        signals = cls(block_rows=max(1, len(table)))
        signals._layout = {k: (int(a), int(b)) for k, (a, b) in layout.items()}
        signals._names = list(names)
        signals._blocks = [table]
        return signals

    # ------------------------------------------------------------ reading
    @property
    def layout(self) -> dict[str, tuple[int, int]]:
        """Each signal's first column and width."""
        return dict(self._layout)

    @property
    def names(self) -> list[str]:
        """The column names, in order."""
        return list(self._names)

    def __len__(self) -> int:
        return sum(len(b) for b in self._blocks) + self._row

    def table(self) -> np.ndarray:
        """Every row so far (rows x columns)."""
        if self._table is None:
            parts = list(self._blocks)
            if self._block is not None and self._row:
                parts.append(self._block[: self._row])
            width = len(self._names)
            self._table = np.concatenate(parts) if parts else np.zeros((0, width))
        return self._table

    def has(self, name: str) -> bool:
        """Whether ``name`` is a logged signal."""
        return name in self._layout

    def array(self, name: str) -> np.ndarray:
        """One signal over the run: a vector for a scalar signal, rows x size otherwise."""
        if name not in self._layout:
            raise UnknownNameError("signal", name, self._layout)
        start, width = self._layout[name]
        table = self.table()
        return table[:, start].copy() if width == 1 else table[:, start : start + width].copy()
