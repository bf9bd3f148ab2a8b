"""Forces on the carried object from outside the pair: a bump, a gust, a third person.

A :class:`ObjectPush` is a horizontal force on the object over a time window, with
linear ramps at both ends; its clock starts with the carry
(:meth:`cocarry.sim.world.World.start_carry`). Who pushes:

* ``"environment"`` (a bump, a gust, a third person): the force acts at the object's
  centre of mass, on top of the partner's (``data.xfrc_applied``); the pair feels it
  through the object and both carriers may be pushed along;
* ``"partner"`` (a sustained sideways push or pull of the human's): the human's hand
  adds the force to its grip force, and the human's legs take its reaction
  (:attr:`cocarry.sim.human.HumanPartner.push_n`), so the partner keeps its course
  while it pushes.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from cocarry.errors import InvalidValueError, require_choice

PUSHERS: tuple[str, ...] = ("environment", "partner")
"""Who may push the object."""


@dataclass(frozen=True)
class ObjectPush:
    """One push.

    Attributes:
        start_s: Start, from the start of the carry [s].
        end_s: End, from the start of the carry [s].
        force_world_n: (3,) Force at full strength, world frame [N].
        ramp_s: Rise and fall time at each end [s] (0: a step).
        by: Who pushes: ``"environment"`` or ``"partner"`` (module docstring).
    """

    start_s: float
    end_s: float
    force_world_n: tuple[float, float, float]
    ramp_s: float = 0.0
    by: str = "environment"

    def __post_init__(self) -> None:
        if not self.end_s > self.start_s >= 0.0:
            raise InvalidValueError(
                "ObjectPush.end_s", self.end_s, f"> start_s = {self.start_s} >= 0 [s]"
            )
        if not 0.0 <= 2 * self.ramp_s <= self.end_s - self.start_s:
            raise InvalidValueError(
                "ObjectPush.ramp_s", self.ramp_s, "in [0, (end_s - start_s) / 2] [s]"
            )
        require_choice("pusher", self.by, PUSHERS)

    def scale(self, t_s: float) -> float:
        """Strength at ``t_s`` [s from the carry start], in [0, 1]."""
        if not self.start_s <= t_s < self.end_s:
            return 0.0
        if self.ramp_s <= 0.0:
            return 1.0
        return float(min(1.0, (t_s - self.start_s) / self.ramp_s, (self.end_s - t_s) / self.ramp_s))


def push_force_n(pushes: tuple[ObjectPush, ...], t_s: float, by: str) -> np.ndarray:
    """(3,) Sum of the pushes ``by`` the environment or the partner at ``t_s`` [s from
    the carry start], world frame [N]."""
    x = y = z = 0.0
    for push in pushes:
        s = push.scale(t_s) if push.by == by else 0.0
        if s > 0.0:
            fx, fy, fz = push.force_world_n
            x, y, z = x + s * fx, y + s * fy, z + s * fz
    return np.array([x, y, z])
