"""Wrench prediction over the MPC horizon.

The paper holds the last measurement over the whole preview (``f_N = ... = f_0``).
:class:`LinearPredictor` fits a line to the recent measurements and extrapolates
it, with the slope faded out over the horizon so that noise does not run away.
Select one with :func:`make_predictor` (``"constant"`` or ``"linear"``).
"""

from __future__ import annotations

from collections import deque
from typing import Protocol

import numpy as np

from cocarry.errors import require_choice, require_positive
from cocarry.wpg.model import FloatArray

PREDICTORS = ("constant", "linear")


class WrenchPredictor(Protocol):
    """Predicts the wrench at the CoM ``h = [f; n]`` (6,) [N, N m] at future times."""

    def update(self, t_s: float, h_world_com: FloatArray) -> None:
        """Record the wrench measured at time t [s]."""

    def predict(self, t_s: FloatArray) -> FloatArray:
        """Predicted wrenches (len(t), 6) at the absolute times t [s]."""

    def reset(self) -> None:
        """Forget the history."""


class ConstantPredictor:
    """The paper's predictor: the last measurement held over the horizon."""

    def __init__(self) -> None:
        self._last = np.zeros(6)

    def update(self, t_s: float, h_world_com: FloatArray) -> None:
        self._last = np.asarray(h_world_com, dtype=float).copy()

    def predict(self, t_s: FloatArray) -> FloatArray:
        return np.repeat(self._last[None, :], len(t_s), axis=0)

    def reset(self) -> None:
        self._last = np.zeros(6)


class LinearPredictor:
    """Least-squares line through the measurements of the last ``window_s``,
    extrapolated with its slope faded as ``exp(-dt / fade_s)``.

    The prediction at ``t_now + dt`` is ``h_fit(t_now) + slope * fade_s *
    (1 - exp(-dt / fade_s))``: a ramp is followed for about ``fade_s``, then
    held, so a slope estimated from noise cannot grow without bound.

    Attributes:
        window_s: Length of the fitted history [s].
        fade_s: Time constant of the slope fading [s].
    """

    def __init__(self, window_s: float = 0.3, fade_s: float = 1.0) -> None:
        self.window_s = require_positive("window_s", window_s)
        self.fade_s = require_positive("fade_s", fade_s)
        self._t: deque[float] = deque()
        self._h: deque[FloatArray] = deque()

    def update(self, t_s: float, h_world_com: FloatArray) -> None:
        self._t.append(float(t_s))
        self._h.append(np.asarray(h_world_com, dtype=float).copy())
        while self._t and self._t[0] < t_s - self.window_s - 1e-12:
            self._t.popleft()
            self._h.popleft()

    def _fit(self) -> tuple[float, FloatArray, FloatArray]:
        t_now = self._t[-1]
        if len(self._t) < 3:
            return t_now, self._h[-1], np.zeros(6)
        t = np.fromiter(self._t, float, len(self._t)) - t_now
        h = np.array(self._h)
        t_mean = t.mean()
        dt = t - t_mean
        slope = dt @ (h - h.mean(axis=0)) / (dt @ dt)
        level = h.mean(axis=0) - slope * t_mean  # fitted value at t_now
        return t_now, level, slope

    def predict(self, t_s: FloatArray) -> FloatArray:
        times = np.asarray(t_s, dtype=float)
        if not self._t:
            return np.zeros((len(times), 6))
        t_now, level, slope = self._fit()
        ahead = np.maximum(times - t_now, 0.0)
        gain = self.fade_s * (1.0 - np.exp(-ahead / self.fade_s))
        return level + np.outer(gain, slope)

    def reset(self) -> None:
        self._t.clear()
        self._h.clear()


def make_predictor(name: str) -> WrenchPredictor:
    """A predictor by name: ``"constant"`` (paper) or ``"linear"``."""
    require_choice("wrench predictor", name, PREDICTORS)
    if name == "constant":
        return ConstantPredictor()
    return LinearPredictor()
