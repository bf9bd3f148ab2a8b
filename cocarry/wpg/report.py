"""Plots of a standalone run: CoM, ZMP with its bounds, footsteps, wrench.

Uses matplotlib's Agg backend (no display needed). Only :mod:`cocarry.wpg.cli`
and benchmarks call it.
"""

from __future__ import annotations

import math
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
from matplotlib.patches import Rectangle

from cocarry.wpg.params import RobotParams
from cocarry.wpg.standalone import SimulationLog


def _box_limits(log: SimulationLog, axis: int) -> tuple:
    """World-axis extent of the ZMP box at each tick (exact for boxes aligned
    with the world, conservative when rotated)."""
    import numpy as np

    c, s = np.abs(np.cos(log.box_yaw)), np.abs(np.sin(log.box_yaw))
    hx, hy = log.box_half[:, 0], log.box_half[:, 1]
    half = c * hx + s * hy if axis == 0 else s * hx + c * hy
    return log.box_centre[:, axis] - half, log.box_centre[:, axis] + half


def write_plots(log: SimulationLog, robot: RobotParams, out_dir: Path) -> list[Path]:
    """Write ``com_zmp.png``, ``footsteps.png`` and ``wrench.png`` into ``out_dir``."""
    out_dir.mkdir(parents=True, exist_ok=True)
    paths = []
    fig, axes = plt.subplots(2, 1, figsize=(10, 7), sharex=True)
    for axis, ax in enumerate(axes):
        lo, hi = _box_limits(log, axis)
        ax.fill_between(log.t_s, lo, hi, color="0.85", label="ZMP bounds")
        ax.plot(log.t_s, log.p_world_com[:, axis], label="CoM")
        ax.plot(log.t_s, log.p_world_zmp[:, axis], label="ZMP (model)")
        ax.set_ylabel(f"{'xy'[axis]} [m]")
        ax.legend(loc="upper left")
        ax.grid(True, alpha=0.3)
    axes[-1].set_xlabel("t [s]")
    fig.suptitle(f"{log.role}: CoM and ZMP")
    paths.append(out_dir / "com_zmp.png")
    fig.savefig(paths[-1], dpi=110)
    plt.close(fig)

    fig, ax = plt.subplots(figsize=(10, 5))
    feet = [(0.0, side, pose) for side, pose in log.initial_feet.items()] + list(log.touchdowns)
    for _, side, pose in feet:
        w, h = robot.sole_length_m, robot.sole_width_m
        dx = -0.5 * w * math.cos(pose.yaw_rad) + 0.5 * h * math.sin(pose.yaw_rad)
        dy = -0.5 * w * math.sin(pose.yaw_rad) - 0.5 * h * math.cos(pose.yaw_rad)
        colour = "tab:blue" if side == "left" else "tab:red"
        ax.add_patch(
            Rectangle(
                (pose.x_m + dx, pose.y_m + dy),
                w,
                h,
                angle=math.degrees(pose.yaw_rad),
                facecolor=colour,
                edgecolor=colour,
                alpha=0.25,
            )
        )
    ax.plot(log.p_world_com[:, 0], log.p_world_com[:, 1], label="CoM")
    ax.plot(log.p_world_zmp[:, 0], log.p_world_zmp[:, 1], label="ZMP", alpha=0.7)
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.legend(loc="upper left")
    ax.set_title(f"{log.role}: footsteps (left blue, right red)")
    ax.autoscale_view()
    paths.append(out_dir / "footsteps.png")
    fig.savefig(paths[-1], dpi=110)
    plt.close(fig)

    fig, ax = plt.subplots(figsize=(10, 4))
    for i, name in enumerate(("fx", "fy", "fz")):
        ax.plot(log.t_s, log.wrench[:, i], label=f"{name} [N]")
    if log.role != "follower":
        ax.plot(log.t_s, log.leader_wrench[:, 1], "--", label="planned fx [N]")
        ax.plot(log.t_s, log.leader_wrench[:, 3], "--", label="planned fy [N]")
    ax.set_xlabel("t [s]")
    ax.legend(loc="upper left")
    ax.grid(True, alpha=0.3)
    ax.set_title("wrench at the CoM")
    paths.append(out_dir / "wrench.png")
    fig.savefig(paths[-1], dpi=110)
    plt.close(fig)
    return paths
