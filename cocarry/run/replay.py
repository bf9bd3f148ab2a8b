"""A run drawn again from its record, without simulating: to a video, or in the viewer.

The record's ``sim_qpos_*``, ``sim_mocap_*`` and ``supports_on`` columns are MuJoCo's own
state at each tick (:class:`cocarry.sim.world.PhysicsState`); the world is rebuilt from
``run.json`` (the same scenario text and robot), put in each logged state and drawn.
Nothing is integrated, so the replay shows exactly what was simulated.
"""

from __future__ import annotations

import time
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from cocarry.run.record import RecordedRun, RecordError, read_record
from cocarry.run.runner import build_world
from cocarry.sim.world import PhysicsState, World

VIEWER_PERIOD_S = 1.0 / 60.0
"""The viewer is redrawn at most this often, in simulated time [s] (a screen's rate)."""


@dataclass(frozen=True)
class Replay:
    """What a replay drew.

    Attributes:
        t_s: Time of each logged tick [s].
        p_world_object_m: The object's position in the replayed world at each tick [m]
            (MuJoCo's kinematics of the logged state: it matches the logged ``object``).
        frames: Video frames written (0 without a video).
    """

    t_s: np.ndarray
    p_world_object_m: np.ndarray
    frames: int


def _states(record: RecordedRun, world: World) -> Iterator[tuple[float, PhysicsState]]:
    s = record.signals
    qpos, pos, quat = s.array("sim_qpos"), s.array("sim_mocap_pos"), s.array("sim_mocap_quat")
    m = world.model
    expected = {"sim_qpos": m.nq, "sim_mocap_pos": 3 * m.nmocap, "sim_mocap_quat": 4 * m.nmocap}
    for name, values in (("sim_qpos", qpos), ("sim_mocap_pos", pos), ("sim_mocap_quat", quat)):
        width = values.shape[1] if values.ndim == 2 else 1
        if width != expected[name]:
            raise RecordError(
                f"the log's {name} has {width} columns, the rebuilt world needs "
                f"{expected[name]}: the record was made by another version of the scene"
            )
    on = s.array("supports_on")
    for i, t in enumerate(s.array("t")):
        yield float(t), PhysicsState(qpos[i], pos[i], quat[i], bool(on[i]))


def replay(folder: Path, video: Path | None = None, viewer: bool = False) -> Replay:
    """Draw the run recorded in ``folder`` again: into ``video`` (MP4), or in the MuJoCo
    viewer at real time (``viewer``, which needs a display; it returns once the window is
    closed), or neither (a check).

    Raises:
        RecordError: The folder holds no readable record, or one of another scene.
    """
    record = read_record(folder)
    world = build_world(record.scenario, record.metadata["robot"])
    recorder = None
    if video is not None:
        from cocarry.sim.render import VideoRecorder

        recorder = VideoRecorder(world, video)
    handle = None
    if viewer:
        import mujoco.viewer

        handle = mujoco.viewer.launch_passive(world.model, world.data)
    times, positions = [], []
    next_sync_s = 0.0
    start = time.perf_counter()
    try:
        for t, state in _states(record, world):
            world.show(state, t)
            times.append(t)
            positions.append(world.object_pose().translation.copy())
            if recorder is not None:
                recorder.capture()
            if handle is not None and t >= next_sync_s:
                if not handle.is_running():
                    break
                handle.sync()
                next_sync_s = t + VIEWER_PERIOD_S
                lag = t - (time.perf_counter() - start)
                if lag > 0:
                    time.sleep(lag)
        if handle is not None and handle.is_running():
            print("replay done: close the viewer window to exit", flush=True)
            while handle.is_running():  # the last frame stays until the window is closed
                time.sleep(0.05)
    finally:
        if recorder is not None:
            recorder.close()
        # the passive viewer is not closed from here: closing it from the program raced
        # with its render thread under Xvfb (GLXBadDrawable, then a hang); the window's
        # own close button ends it cleanly
    return Replay(np.array(times), np.array(positions), recorder.frames if recorder else 0)
