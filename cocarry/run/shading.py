"""The walking phases shaded on the run's time plots (``fig06`` ... ``fig15``).

Every time plot of a run shades the ticks on which the robot walks while holding the
object (:data:`cocarry.run.metrics.WALKING_STATES`) in light grey, so that a figure reads
against the FSM's phases without a legend of its own.
"""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from cocarry.run.metrics import WALKING_STATES


def phase_shading(ax: plt.Axes, t_s: np.ndarray, state: np.ndarray) -> None:
    """Shade on ``ax`` the spans of time ``t_s`` [s] on which the FSM ``state`` (index in
    :class:`cocarry.carry.fsm.CarryState`) is a walking state."""
    walking = np.isin(state, WALKING_STATES)
    edges = np.flatnonzero(np.diff(np.r_[0, walking.astype(int), 0]))
    for start, end in zip(edges[::2], edges[1::2], strict=True):
        ax.axvspan(t_s[start], t_s[min(end, len(t_s) - 1)], color="0.92", lw=0)
