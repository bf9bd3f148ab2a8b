"""``cocarry bench sim``: cost of one MuJoCo physics step and of one 5 ms control period.

Prints medians over repeated blocks for Talos alone and Talos holding the box
with the human partner (the carrying world); with ``--json`` one JSON object.
"""

from __future__ import annotations

import argparse
import json
import time

import mujoco
import numpy as np

from cocarry import arguments
from cocarry.robot.model import load_robot
from cocarry.robot.robots import robot_names
from cocarry.sim.human import HumanParams
from cocarry.sim.objects import get_object
from cocarry.sim.scenes import hold_position_m, two_hand_hold
from cocarry.sim.world import HumanSetup, World, WorldConfig


def _median_step_us(world: World, blocks: int, steps: int) -> dict[str, float]:
    times = []
    for _ in range(blocks):
        start = time.perf_counter()
        for _ in range(steps):
            mujoco.mj_step(world.model, world.data)
        times.append((time.perf_counter() - start) / steps)
    period = []
    for _ in range(blocks):
        start = time.perf_counter()
        for _ in range(steps // world.config.substeps):
            world.step()
        period.append((time.perf_counter() - start) / (steps // world.config.substeps))
    return {
        "mj_step_median_us": float(np.median(times) * 1e6),
        "control_period_median_us": float(np.median(period) * 1e6),
        "real_time_factor_physics_only": float(world.config.control_period_s / np.median(period)),
    }


def main(argv: list[str]) -> int:
    """Run the benchmark."""
    parser = argparse.ArgumentParser(prog="cocarry bench sim", description=__doc__)
    parser.add_argument("--robot", default="talos", choices=robot_names())
    parser.add_argument(
        "--blocks", type=arguments.integer(1, 100), default=7, help="timed blocks, in [1, 100]"
    )
    parser.add_argument(
        "--steps",
        type=arguments.integer(1, 1_000_000),
        default=1000,
        help="physics steps per block, in [1, 10^6]",
    )
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args(argv)
    robot = load_robot(args.robot)
    alone = World(WorldConfig(robot=args.robot))
    obj = get_object("box")
    scene = two_hand_hold(robot, obj, hold_position_m(robot))
    carrying = World(
        WorldConfig(robot=args.robot), obj, scene.T_world_object, HumanSetup(HumanParams()), scene.q
    )
    for g in scene.grasps:
        carrying.grasp(g, require_contact=False)
    result = {
        "robot": args.robot,
        "robot_alone": _median_step_us(alone, args.blocks, args.steps),
        "robot_object_human": _median_step_us(carrying, args.blocks, args.steps),
    }
    if args.json:
        print(json.dumps(result))
    else:
        for world_name in ("robot_alone", "robot_object_human"):
            r = result[world_name]
            assert isinstance(r, dict)
            print(
                f"{world_name:<20} mj_step {r['mj_step_median_us']:7.1f} us   "
                f"5 ms period {r['control_period_median_us']:7.1f} us   "
                f"physics alone {r['real_time_factor_physics_only']:5.1f}x real time"
            )
    return 0
