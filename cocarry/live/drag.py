"""Dragging with the mouse: the viewer's perturbation, made a force the robot feels.

In the MuJoCo viewer, double-click a body to select it, then Ctrl + right-drag pulls it
(Ctrl + left-drag rotates it). The viewer keeps that as an ``mjvPerturb``: the selected
body, and the reference point the mouse has moved the grab point to. This module turns
the perturbation into what the world applies:

* **the object** (a dynamic body): the viewer's spring from the grab point to the
  reference point (``mjv_applyPerturbForce``: the body's mass times the model's
  ``vis.map.stiffness`` per metre, with its damping) becomes
  :attr:`cocarry.sim.world.World.drag_wrench`, added to the partner's force at every
  physics step. The object is held at the robot's wrists: the wrist F/T sensors feel it.
* **the human's hand** (a mocap sphere): the reference point is where the hand is pulled
  to; the offset from its place on the body becomes
  :attr:`cocarry.sim.human.HumanPartner.hand_drag_m`, and the hand spring pulls the
  object after it.

A script's drag (:class:`Drag`) sets the same perturbation, so that a scripted drag goes
through the same path as the mouse (in the viewer, through the viewer's own perturbation).
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from cocarry.errors import UnknownNameError
from cocarry.sim.world import HUMAN_HAND_BODY, OBJECT_BODY, World

DRAG_BODIES: tuple[str, ...] = (OBJECT_BODY, HUMAN_HAND_BODY)
"""The bodies a drag moves (a drag on a robot link pushes the robot: the world leaves
the viewer's force on it untouched)."""


@dataclass(frozen=True)
class Drag:
    """A scripted drag, as the mouse makes one.

    Attributes:
        body: One of :data:`DRAG_BODIES`.
        offset_m: Where the grab point (the body's origin) is pulled to, from where it is
            now, world frame [m]. On the object this is a spring force of
            ``mass * vis.map.stiffness * offset`` (the viewer's, 100 /s^2 by default: 0.1 m
            on the 1.3 kg stretcher is 13 N); on the hand, the hand's displacement.
    """

    body: str
    offset_m: tuple[float, float, float]

    def __post_init__(self) -> None:
        if self.body not in DRAG_BODIES:
            raise UnknownNameError("drag body", self.body, DRAG_BODIES)


def set_perturbation(world: World, drag: Drag, pert: mujoco.MjvPerturb) -> None:
    """Set ``pert`` as the viewer does while the mouse pulls ``drag.body`` by ``offset_m``."""
    model, data = world.model, world.data
    body = model.body(drag.body).id
    offset = np.asarray(drag.offset_m, dtype=float)
    if drag.body == HUMAN_HAND_BODY and world.human is not None:
        origin = world.human.p_world_hand_m - world.human.hand_drag_m  # its place on the body
    else:
        origin = data.xpos[body].copy()
    pert.select = body
    pert.active = int(mujoco.mjtPertBit.mjPERT_TRANSLATE)
    pert.localpos[:] = 0.0
    pert.localmass = float(model.body_subtreemass[body])
    pert.refpos[:] = origin + offset
    pert.refselpos[:] = origin + offset


def clear_perturbation(pert: mujoco.MjvPerturb) -> None:
    """Let go (the mouse button released)."""
    pert.active = 0


def apply_perturbation(world: World, pert: mujoco.MjvPerturb, wrench: np.ndarray | None) -> None:
    """Make the perturbation ``pert`` the world's drag.

    Args:
        world: The world (its object drag and its partner's hand are set).
        pert: The perturbation (the viewer's, or one :func:`set_perturbation` made).
        wrench: The force and torque on the selected body if already computed from
            ``pert`` (the viewer's ``sync`` writes them into ``data.xfrc_applied``)
            [N, N m], or None to compute them here with the viewer's own function.
    """
    model, data = world.model, world.data
    active = bool(pert.active) and pert.select > 0
    selected = model.body(int(pert.select)).name if active else ""
    world.drag_wrench = np.zeros(6)
    if selected == OBJECT_BODY:
        if wrench is None:
            saved = data.xfrc_applied[pert.select].copy()
            data.xfrc_applied[pert.select] = 0.0
            mujoco.mjv_applyPerturbForce(model, data, pert)
            wrench = data.xfrc_applied[pert.select].copy()
            data.xfrc_applied[pert.select] = saved
        world.drag_wrench = np.array(wrench, dtype=float)
    human = world.human
    if human is None:
        return
    if selected == HUMAN_HAND_BODY:
        place = human.p_world_hand_m - human.hand_drag_m
        human.hand_drag_m = np.asarray(pert.refpos, dtype=float) - place
    else:
        human.hand_drag_m = np.zeros(3)
