"""Keeping the live loop to real time, and measuring how well it keeps it.

Before each control tick the loop waits until the wall clock has caught up with the
simulated time (when ``throttle``). The figures are per tick: the *period* is the wall
time from the end of one wait to the start of the next (the tick's work, viewer included),
the *slack* the time left before the tick was due when it was ready (positive: it waited
that long; negative: it was late). A loop that fell more than ``REBASE_S`` behind (a
stall: the window dragged, the machine busy) starts its schedule again from now rather
than rushing through the backlog.
"""

from __future__ import annotations

import time

import numpy as np

REBASE_S = 0.2
"""Lateness after which the schedule restarts from now [s]."""


class RealTimeClock:
    """Waits for real time before each tick and records the period and slack.

    Args:
        throttle: Wait for the wall clock (False: run as fast as possible, still measured).
    """

    def __init__(self, throttle: bool) -> None:
        self.throttle = throttle
        self.periods_ms: list[float] = []
        self.slacks_ms: list[float] = []
        self.rebases = 0
        self._t0_s: float | None = None
        self._wall0_s = 0.0
        self._released_s = 0.0

    def wait(self, t_s: float) -> None:
        """Before the tick at simulated time ``t_s`` [s]: record, then wait until it is due."""
        now = time.perf_counter()
        if self._t0_s is None:
            self._t0_s, self._wall0_s = t_s, now
        else:
            slack = self._wall0_s + (t_s - self._t0_s) - now
            self.periods_ms.append(1e3 * (now - self._released_s))
            self.slacks_ms.append(1e3 * slack)
            if self.throttle and slack > 0.0:
                time.sleep(slack)
            elif self.throttle and slack < -REBASE_S:
                self._wall0_s -= slack
                self.rebases += 1
        self._released_s = time.perf_counter()

    def summary(self) -> dict[str, float]:
        """Period and slack (median, p99 and worst) [ms], the fraction of late ticks [-]
        and the real-time factor of the run (simulated over wall time) [-]."""
        if not self.periods_ms:
            return {}
        period = np.asarray(self.periods_ms)
        slack = np.asarray(self.slacks_ms)
        return {
            "ticks": float(period.size),
            "period_median_ms": float(np.median(period)),
            "period_p99_ms": float(np.percentile(period, 99)),
            "slack_median_ms": float(np.median(slack)),
            "slack_p1_ms": float(np.percentile(slack, 1)),
            "slack_min_ms": float(np.min(slack)),
            "late_fraction": float(np.mean(slack < 0.0)),
            "rebases": float(self.rebases),
        }
