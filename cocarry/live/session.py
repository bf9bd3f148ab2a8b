"""The live loop: a person's inputs drive the simulated human of a carrying run.

:class:`LiveSession` wraps a :class:`cocarry.run.runner.CarryRun` and runs it with its
per-tick hook (``CarryRun.run(before_tick=...)``). Before each control tick it

1. takes the inputs that are due: keys pressed in the viewer (queued by its key
   callback, which runs on the viewer's thread) and a script's timed inputs;
2. applies them: the walking :class:`cocarry.live.inputs.Intention` steers the human
   (:meth:`cocarry.sim.human.HumanPartner.steer`), FSM events are requested
   (:meth:`cocarry.carry.fsm.CarryFsm.request`);
3. turns the drag -- the viewer's mouse perturbation or a script's -- into the world's
   drag (:mod:`cocarry.live.drag`);
4. every ``VIEWER_PERIOD_TICKS`` ticks, draws the viewer (overlay, ``sync``);
5. waits for real time (:mod:`cocarry.live.realtime`).

The run writes its record and outputs as ``cocarry run`` does; the live mode adds none.
"""

from __future__ import annotations

import dataclasses
import queue
import threading
import time
from typing import Any

import mujoco
import numpy as np

from cocarry.carry.scenario import Scenario
from cocarry.errors import InvalidValueError
from cocarry.live.drag import apply_perturbation, clear_perturbation, set_perturbation
from cocarry.live.inputs import Intention, action_for_key
from cocarry.live.overlay import Status, keys_text, status_text
from cocarry.live.realtime import RealTimeClock
from cocarry.live.script import DRAG_ACTION, Script, ScriptInput
from cocarry.run.runner import CarryRun
from cocarry.sim.world import OBJECT_BODY

VIEWER_PERIOD_TICKS = 4
"""The viewer is drawn every this many control ticks (every 20 ms: 50 Hz) [-]."""
OVERLAY_PERIOD_S = 0.2
"""The overlay's texts are handed to the viewer this often, wall time [s]. The viewer's
``set_texts`` waits for its render thread to take them (a whole frame: 35-60 ms with
software OpenGL under Xvfb), so it is called from a thread of its own, never from the loop."""
LIVE_CARRY_S = 3600.0
"""The live scenario's carry time [s]: the robot does not put the object down on its own
after the scenario's carry time; the person says when (the ``place`` key)."""


def live_scenario(scenario: Scenario) -> Scenario:
    """The scenario as live mode runs it: the person replaces the partner's path and its
    scripted events, and decides when to place (no carry time limit)."""
    return dataclasses.replace(
        scenario,
        durations=dataclasses.replace(scenario.durations, carry_s=LIVE_CARRY_S),
        events=(),
    )


class LiveSession:
    """A person's inputs (keys, mouse, or a script) applied to a run before each tick.

    Args:
        run: The run (built from :func:`live_scenario`).
        script: Timed inputs, or None.
        throttle: Keep to real time.

    Attributes:
        viewer: The passive MuJoCo viewer (:meth:`attach_viewer`), or None (headless).
    """

    def __init__(self, run: CarryRun, script: Script | None, throttle: bool) -> None:
        self.run = run
        self.viewer: Any | None = None
        self.intention = Intention()
        self.clock = RealTimeClock(throttle)
        self.ticks = 0
        self._keys: queue.SimpleQueue[str] = queue.SimpleQueue()
        self._pending = list(script.inputs) if script is not None else []
        self._pert = mujoco.MjvPerturb()
        self._drag: ScriptInput | None = None
        self._drag_end_s = 0.0
        self._object = run.world.model.body(OBJECT_BODY).id
        self._texts = ("", "")  # the overlay's status, for its thread
        human = run.world.human
        if human is None:
            raise InvalidValueError("scenario", run.scenario.name, "a scenario with a partner")
        self.human = human
        human.steer(self.intention.v_world_mps())

    # ----------------------------------------------------------------- inputs
    def press(self, code: int) -> None:
        """The viewer's key callback (its own thread): queue the key's action, if it has one."""
        action = action_for_key(code)
        if action is not None:
            self._keys.put(action)

    def _apply(self, action: str) -> None:
        event = self.intention.apply(action)
        if event is not None:
            self.run.fsm.request(event)
        self.human.steer(self.intention.v_world_mps())

    def _take_script(self, t_s: float) -> None:
        carry_s = self.run.fsm.carry_time(t_s)
        while self._pending and carry_s is not None and self._pending[0].time_s <= carry_s:
            entry = self._pending.pop(0)
            if entry.action == DRAG_ACTION:
                self._drag, self._drag_end_s = entry, t_s + entry.duration_s
            else:
                self._apply(entry.action)
        if self._drag is not None and t_s >= self._drag_end_s:
            self._drag = None
            clear_perturbation(self.viewer.perturb if self.viewer is not None else self._pert)

    # -------------------------------------------------------------- the hook
    def before_tick(self, t_s: float) -> None:
        """Apply the inputs, draw the viewer, wait for real time (module docstring)."""
        self._take_script(t_s)
        while not self._keys.empty():
            self._apply(self._keys.get_nowait())
        world = self.run.world
        if self.viewer is None:
            if self._drag is not None and self._drag.drag is not None:
                set_perturbation(world, self._drag.drag, self._pert)
            apply_perturbation(world, self._pert, None)
        elif self.ticks % VIEWER_PERIOD_TICKS == 0:
            self._draw(t_s)
        self.ticks += 1
        self.clock.wait(t_s)

    def stopped(self) -> bool:
        """Whether the viewer window was closed."""
        return self.viewer is not None and not self.viewer.is_running()

    # ---------------------------------------------------------------- viewer
    def attach_viewer(self, viewer: Any) -> None:
        """Draw into ``viewer``: ``mujoco.viewer.launch_passive`` on the run's model and
        data, with :meth:`press` as its key callback. Its camera tracks the object."""
        self.viewer = viewer
        threading.Thread(target=self._show_texts, name="live-overlay", daemon=True).start()
        with viewer.lock():
            viewer.cam.type = mujoco.mjtCamera.mjCAMERA_TRACKING
            viewer.cam.trackbodyid = self._object
            viewer.cam.distance = 4.5
            viewer.cam.azimuth = 125.0
            viewer.cam.elevation = -20.0

    def _draw(self, t_s: float) -> None:
        """One frame: the scripted drag into the viewer's perturbation, the overlay, ``sync``
        (which applies the perturbation to the data), then the perturbation to the world."""
        viewer, world = self.viewer, self.run.world
        assert viewer is not None
        if self._drag is not None and self._drag.drag is not None:
            with viewer.lock():
                set_perturbation(world, self._drag.drag, viewer.perturb)
        self._texts = status_text(self.status(t_s))
        viewer.sync()
        # the viewer's sync cleared data.xfrc_applied and wrote its perturbation's force
        # there (on a dynamic body); the world overwrites the object's row every physics
        # step, so the force is read back now and added as the world's drag
        wrench = world.data.xfrc_applied[self._object].copy()
        apply_perturbation(world, viewer.perturb, wrench)

    def _show_texts(self) -> None:
        """The overlay thread: the latest status and the key list, every OVERLAY_PERIOD_S."""
        viewer = self.viewer
        keys = keys_text()
        while viewer is not None and viewer.is_running():
            texts = self._texts
            viewer.set_texts(
                [
                    (None, mujoco.mjtGridPos.mjGRID_TOPLEFT, *texts),
                    (
                        mujoco.mjtFontScale.mjFONTSCALE_100,
                        mujoco.mjtGridPos.mjGRID_BOTTOMLEFT,
                        *keys,
                    ),
                ]
            )
            time.sleep(OVERLAY_PERIOD_S)

    def status(self, t_s: float) -> Status:
        """The overlay's figures now."""
        fsm = self.run.fsm
        slacks = self.clock.slacks_ms
        return Status(
            time_s=t_s,
            tick=self.ticks,
            state=str(fsm.state),
            role=str(fsm.role),
            f_world_partner_n=self.human.force_on_object_n.copy(),
            f_world_drag_n=np.asarray(self.run.world.drag_wrench[:3]),
            intention=dataclasses.replace(self.intention),
            slack_ms=slacks[-1] if slacks else None,
        )
