"""The ``cocarry`` command line: one entry point, one module per subcommand.

Each subcommand lives in its own module exposing ``main(argv: list[str]) -> int``
with its own argument parser; this file only dispatches, so that importing the
CLI stays cheap and subcommands stay independent.
"""

from __future__ import annotations

import importlib
import os
import sys
from importlib import metadata

# Small dense matrices: multi-threaded BLAS is slower, about 5x on a loaded 2-core machine.
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
# MuJoCo picks its OpenGL backend when it is first imported (no subcommand has been yet):
# without a display, render off-screen with EGL, so that --video works headless.
if "MUJOCO_GL" not in os.environ and not os.environ.get("DISPLAY"):
    os.environ["MUJOCO_GL"] = "egl"

# subcommand -> (module, one-line help)
_COMMANDS: dict[str, tuple[str, str]] = {
    "run": ("cocarry.run.cli", "run a carrying scenario in simulation (grasp, lift, carry, place)"),
    "report": ("cocarry.run.cli_report", "rebuild a run's summary and plots from its folder"),
    "replay": ("cocarry.run.cli_replay", "draw a recorded run again (video or viewer)"),
    "robots": ("cocarry.robot.cli", "list the robot descriptions and their frames"),
    "live": ("cocarry.live.cli", "be the partner: drive the human with keys and mouse (viewer)"),
    "demo": ("cocarry.demos.cli", "simulation demos: the robot holding an object with a human"),
    "scenarios": ("cocarry.carry.cli", "list the carrying scenarios with their taxonomy class"),
    "wpg": ("cocarry.wpg.cli", "run the walking MPC alone under a wrench profile"),
    "campaign": ("cocarry.campaign.cli", "randomized variants of the scenarios on Ray"),
    "bench": ("cocarry.bench.cli", "benchmarks: wpg, wbc, sim"),
}


def _version() -> str:
    """The installed package's version (its metadata), or a note when it is not installed."""
    try:
        return metadata.version("cocarry")
    except metadata.PackageNotFoundError:
        return "unknown (not installed)"


def _usage() -> str:
    lines = ["usage: cocarry [--version] COMMAND [ARGS...]", "", "commands:"]
    lines += [f"  {name:<10} {text}" for name, (_, text) in _COMMANDS.items()]
    lines.append("\n`cocarry COMMAND --help` describes one command.")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    """Dispatch ``cocarry COMMAND ...`` to the command's module."""
    args = sys.argv[1:] if argv is None else argv
    if not args or args[0] in ("-h", "--help"):
        print(_usage())
        return 0
    if args[0] in ("-V", "--version"):
        print(f"cocarry {_version()}")
        return 0
    command, rest = args[0], args[1:]
    if command not in _COMMANDS:
        print(
            f"cocarry: unknown command {command!r}; valid commands: {', '.join(_COMMANDS)}",
            file=sys.stderr,
        )
        return 2
    module = importlib.import_module(_COMMANDS[command][0])
    return int(module.main(rest) or 0)


if __name__ == "__main__":
    sys.exit(main())
