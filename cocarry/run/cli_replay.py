"""``cocarry replay DIR [--video FILE]``: draw a recorded run again, without simulating.

With ``--video`` the run is rendered to an MP4 (headless with ``MUJOCO_GL=egl``). Without
it, the run is shown in the MuJoCo viewer at real time, which needs a display.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from cocarry.errors import CocarryError
from cocarry.run.replay import replay
from cocarry.sim.render import has_display


def main(argv: list[str]) -> int:
    """Replay a run from its folder."""
    parser = argparse.ArgumentParser(prog="cocarry replay", description=__doc__)
    parser.add_argument("folder", type=Path, help="output folder of a `cocarry run`")
    parser.add_argument("--video", type=Path, help="MP4 file to write instead of the viewer")
    args = parser.parse_args(argv)
    if args.video is None and not has_display():
        print(
            "cocarry replay: no display (DISPLAY is not set): give --video FILE to render "
            "the run to an MP4",
            file=sys.stderr,
        )
        return 2
    if args.video is not None and args.video.suffix.lower() != ".mp4":
        print(f"cocarry replay: --video {args.video}: expected an .mp4 file", file=sys.stderr)
        return 2
    try:
        result = replay(args.folder, video=args.video, viewer=args.video is None)
    except CocarryError as err:
        print(f"cocarry replay: {err}", file=sys.stderr)
        return 2
    shown = f"{result.frames} frames to {args.video}" if args.video else "in the viewer"
    print(f"{args.folder}: {len(result.t_s)} ticks replayed, {shown}")
    return 0
