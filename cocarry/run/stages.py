"""Where a control tick's time goes: one wall-clock lap per stage of the loop (Fig. 4).

The stages, in the loop's order: ``sensing`` (reading the sensors, their noise, the
measured CoM and the wrist estimation), ``walking`` (the MPC iteration), ``fsm`` (the
sensed state and the FSM step), ``wbc_targets`` (the whole-body problem and targets of
the state), ``wbc_qp`` (the whole-body QP and its set-points), ``physics`` (the
simulation step, set-points in), ``logging`` (the end checks and the log row), and
``other`` (world events, progress). A tick's stages sum to its duration.
"""

from __future__ import annotations

import time

import numpy as np

STAGES: tuple[str, ...] = (
    "sensing",
    "walking",
    "fsm",
    "wbc_targets",
    "wbc_qp",
    "physics",
    "logging",
    "other",
)


class StageClock:
    """Per-tick durations of each stage [ms], in arrays grown as needed.

    Call :meth:`start` at the top of a tick, then :meth:`lap` with the name of the stage
    that just ended; the time since the previous lap is that stage's.
    """

    def __init__(self, ticks: int = 1024) -> None:
        self._ms = np.zeros((max(1, ticks), len(STAGES)))
        self._index = {stage: i for i, stage in enumerate(STAGES)}
        self._tick = -1
        self._last = 0.0

    def start(self) -> None:
        """A new tick begins."""
        self._tick += 1
        if self._tick == len(self._ms):
            self._ms = np.concatenate([self._ms, np.zeros_like(self._ms)])
        self._last = time.perf_counter()

    def lap(self, stage: str) -> None:
        """``stage`` just ended (its time adds to the stage's time of this tick)."""
        now = time.perf_counter()
        self._ms[self._tick, self._index[stage]] += (now - self._last) * 1e3
        self._last = now

    def per_tick_ms(self) -> dict[str, list[float]]:
        """Each stage's duration at each tick so far [ms]."""
        done = self._ms[: self._tick + 1]
        return {stage: done[:, i].tolist() for stage, i in self._index.items()}
