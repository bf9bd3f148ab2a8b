"""``cocarry demo hold``: the robot holding an object with the human at the other end."""

from __future__ import annotations

import argparse
import json

from cocarry import arguments
from cocarry.demos.hold import run_hold, summary_dict
from cocarry.robot.robots import DEFAULT_ROBOT, robot_names
from cocarry.sim.objects import object_names


def main(argv: list[str]) -> int:
    """Run a demo and write its summary (and video) into ``--out``."""
    parser = argparse.ArgumentParser(prog="cocarry demo", description=__doc__)
    parser.add_argument("demo", choices=["hold"])
    parser.add_argument("--robot", default=DEFAULT_ROBOT, choices=robot_names())
    parser.add_argument("--object", default="box", choices=object_names())
    parser.add_argument(
        "--duration",
        type=arguments.real(2.0, 600.0, "s"),
        default=5.0,
        help="simulated time [s], in [2, 600] (the last second is averaged)",
    )
    parser.add_argument(
        "--pull",
        type=arguments.real(-200.0, 200.0, "N"),
        default=0.0,
        help="human's steady pull along +x [N], in [-200, 200]",
    )
    parser.add_argument(
        "--out", type=arguments.output_folder, default="out/hold", help="output folder"
    )
    parser.add_argument("--video", action="store_true", help="write an MP4 of the run")
    args = parser.parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=True)
    video = args.out / "hold.mp4" if args.video else None
    summary = summary_dict(run_hold(args.robot, args.object, args.duration, args.pull, video))
    (args.out / "summary.json").write_text(json.dumps(summary, indent=2))
    width = max(len(k) for k in summary)
    for key, value in summary.items():
        shown = f"{value:.3f}" if isinstance(value, float) else value
        print(f"{key:<{width}}  {shown}")
    if video is not None:
        print(f"video: {video}")
    return 0
