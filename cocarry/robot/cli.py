"""``cocarry robots``: list registered robots with their mass, operational frames and own
controller settings."""

from __future__ import annotations

import argparse

from cocarry.robot.model import load_robot
from cocarry.robot.robots import robot_names


def main(argv: list[str]) -> int:
    """Print one block per registered robot."""
    parser = argparse.ArgumentParser(prog="cocarry robots", description=__doc__)
    parser.parse_args(argv)
    for name in robot_names():
        robot = load_robot(name)
        frames = ", ".join(robot.description.operational_frames())
        print(f"{name}: {robot.mass_kg:.2f} kg, {len(robot.joint_names)} joints, frames: {frames}")
        own = robot.description.controller_settings
        if own:
            settings = ", ".join(
                f"{c}.{k}={v}" for c, table in own.items() for k, v in table.items()
            )
            print(f"  own controller settings: {settings}")
    return 0
