"""The top view of a run (``fig14_top_view.png``): where the pair went, seen from above.

Both agents' paths (the robot's measured CoM, the human's body), every footstep the
robot landed (its sole's outline where the foot touched down, from the logged joint
configuration), the object's outline every ``OBJECT_EVERY_S`` while it is held, and the
headings at the start and the end. A turn, a corner or a sideways drift reads at a
glance, which the time plots of the paper's figures do not show.
"""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
import pinocchio as pin

from cocarry.robot import SIDES, load_robot
from cocarry.run.metrics import CARRY_STATES
from cocarry.run.signals import Signals
from cocarry.sim.objects import ObjectSpec

OBJECT_EVERY_S = 2.0
"""Time between two drawn outlines of the held object [s]."""


def _rectangle(centre: np.ndarray, yaw_rad: float, half_x: float, half_y: float) -> np.ndarray:
    """The closed outline (5, 2) of a rectangle in the plane [m]."""
    c, s = np.cos(yaw_rad), np.sin(yaw_rad)
    corners = np.array([[1, 1], [-1, 1], [-1, -1], [1, -1], [1, 1]]) * [half_x, half_y]
    return centre[:2] + corners @ np.array([[c, s], [-s, c]])


def object_outline_m(spec: ObjectSpec) -> tuple[np.ndarray, float, float]:
    """The horizontal bounding box of an object in its own frame: centre (2,), half
    lengths along x and y [m]."""
    lo = np.min(
        [
            [p.xyz_m[0] - p.half_extent_m("x"), p.xyz_m[1] - p.half_extent_m("y")]
            for p in spec.parts
        ],
        axis=0,
    )
    hi = np.max(
        [
            [p.xyz_m[0] + p.half_extent_m("x"), p.xyz_m[1] + p.half_extent_m("y")]
            for p in spec.parts
        ],
        axis=0,
    )
    return 0.5 * (lo + hi), 0.5 * float(hi[0] - lo[0]), 0.5 * float(hi[1] - lo[1])


def footsteps(signals: Signals, robot_name: str) -> list[tuple[str, np.ndarray, float]]:
    """The soles on the ground at the start and at every touchdown: (side, sole centre
    (3,) [m], yaw [rad]), from the logged configuration (both soles at each touchdown:
    the one that landed and the stance it joins, drawn again where it stands)."""
    robot = load_robot(robot_name)
    q = signals.array("q")
    ticks = [0, *np.flatnonzero(signals.array("touchdown").ravel() > 0.5).tolist()]
    out: list[tuple[str, np.ndarray, float]] = []
    for i in ticks if len(q) else []:
        for side in SIDES:
            T = robot.frame_pose(q[i], f"{side}_sole")
            out.append((side, T.translation, float(pin.rpy.matrixToRpy(T.rotation)[2])))
    return out


def plot_top_view(
    signals: Signals, robot_name: str, spec: ObjectSpec | None, path: Path, title: str
) -> None:
    """Write the top view (see the module docstring) to ``path``."""
    robot = load_robot(robot_name)
    t = signals.array("t").ravel()
    state = signals.array("state").ravel()
    fig, ax = plt.subplots(figsize=(8, 7))
    foot = robot.description.feet["left"]
    for side, p, yaw in footsteps(signals, robot_name):
        outline = _rectangle(p, yaw, 0.5 * foot.length_m, 0.5 * foot.width_m)
        colour = "C0" if side == "left" else "C9"
        ax.plot(outline[:, 0], outline[:, 1], color=colour, lw=0.8, alpha=0.8)
    com = signals.array("com")
    ax.plot(com[:, 0], com[:, 1], "C0", lw=1.5, label="robot CoM (measured)")
    human = signals.array("human_body")
    if np.any(human):
        ax.plot(human[:, 0], human[:, 1], "C1", lw=1.5, label="human body")
        heading = signals.array("human_heading").ravel()
        for i in (0, len(t) - 1):
            ax.annotate(
                "",
                xy=human[i] + 0.25 * np.array([np.cos(heading[i]), np.sin(heading[i])]),
                xytext=human[i],
                arrowprops={"arrowstyle": "->", "color": "C1"},
            )
    if spec is not None:
        centre, half_x, half_y = object_outline_m(spec)
        held = np.isin(state, CARRY_STATES)
        position, quat = signals.array("object"), signals.array("object_quat")
        last = -np.inf
        for k in np.flatnonzero(held):
            if t[k] - last < OBJECT_EVERY_S - 1e-9:
                continue
            last = t[k]
            R = pin.Quaternion(quat[k]).toRotationMatrix()
            yaw = float(np.arctan2(R[1, 0], R[0, 0]))
            middle = position[k] + R @ np.r_[centre, 0.0]
            outline = _rectangle(middle, yaw, half_x, half_y)
            ax.plot(outline[:, 0], outline[:, 1], "C2", lw=1.0, alpha=0.7)
        ax.plot([], [], "C2", label=f"object every {OBJECT_EVERY_S:g} s while held")
    ax.plot([], [], "C0", lw=0.8, alpha=0.8, label="footsteps (left dark, right light)")
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, loc="best")
    ax.set_title(title + ": top view")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
