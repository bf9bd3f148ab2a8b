"""Headless video of a world (``MUJOCO_GL=egl`` on a machine without a display).

The camera looks at the midpoint of the robot base, the object and the human,
so that all three stay in view. Shadows and reflections are off: they cost
most of the rendering time on a CPU (llvmpipe).
"""

from __future__ import annotations

import os
from pathlib import Path
from types import TracebackType

import imageio.v2 as imageio
import mujoco
import numpy as np

from cocarry.sim.world import World


def has_display() -> bool:
    """Whether a window can be opened (an X or Wayland display is set)."""
    return bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))


class VideoRecorder:
    """Render frames of a world at a fixed rate and write them to an MP4 file."""

    def __init__(
        self,
        world: World,
        path: str | Path,
        fps: int = 30,
        width: int = 640,
        height: int = 480,
        azimuth_deg: float = 135.0,
        elevation_deg: float = -18.0,
        distance_m: float = 3.6,
    ) -> None:
        os.environ.setdefault("MUJOCO_GL", "egl")
        self.world = world
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self.fps = fps
        self._renderer = mujoco.Renderer(world.model, height=height, width=width)
        self._camera = mujoco.MjvCamera()
        self._camera.type = mujoco.mjtCamera.mjCAMERA_FREE
        self._camera.azimuth = azimuth_deg
        self._camera.elevation = elevation_deg
        self._camera.distance = distance_m
        self._writer = imageio.get_writer(
            self.path, fps=fps, codec="libx264", quality=7, macro_block_size=8
        )
        self._next_frame_s = 0.0
        self.frames = 0

    def _lookat(self) -> np.ndarray:
        w = self.world
        points = [w.data.xpos[w.model.body(w.elements.base_body).id]]
        if w.object_spec is not None:
            points.append(w.object_pose().translation)
        if w.human is not None:  # the avatar's body, as drawn (a replay moves only that)
            body = w.model.body("human").mocapid[0]
            points.append(np.append(w.data.mocap_pos[body][:2], 1.0))
        centre = np.mean(points, axis=0)
        centre[2] = 0.8
        return centre

    def capture(self) -> np.ndarray | None:
        """Render a frame if one is due at the world's current time; return it."""
        if self.world.time_s + 1e-9 < self._next_frame_s:
            return None
        self._next_frame_s += 1.0 / self.fps
        self._camera.lookat[:] = self._lookat()
        self._renderer.update_scene(self.world.data, camera=self._camera)
        self._renderer.scene.flags[mujoco.mjtRndFlag.mjRND_SHADOW] = False
        self._renderer.scene.flags[mujoco.mjtRndFlag.mjRND_REFLECTION] = False
        frame = self._renderer.render()
        self._writer.append_data(frame)
        self.frames += 1
        return frame

    def close(self) -> None:
        """Finish the file."""
        self._writer.close()
        self._renderer.close()

    def __enter__(self) -> VideoRecorder:
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        self.close()
