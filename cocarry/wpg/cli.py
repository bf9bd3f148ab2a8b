"""``cocarry wpg``: run the walking MPC alone, in closed loop on its own model.

    cocarry wpg --role {follower,leader,blend} --force FILE.csv|PROFILE --duration S --out DIR

Writes ``DIR/summary.json`` and plots (``com_zmp.png``, ``footsteps.png``,
``wrench.png``). ``--force`` takes a CSV path (columns ``t,fx,fy,fz,nx,ny``) or
the name of a shipped profile (``--list-profiles``).
"""

from __future__ import annotations

import argparse
import json
import logging
import sys

from cocarry import arguments
from cocarry.errors import CocarryError
from cocarry.wpg.params import WalkingParams
from cocarry.wpg.predictors import PREDICTORS
from cocarry.wpg.profiles import load_profile, profile_names
from cocarry.wpg.report import write_plots
from cocarry.wpg.roles import ROLE_NAMES, LeaderPath
from cocarry.wpg.standalone import make_generator, simulate, summarise


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="cocarry wpg", description="Run the walking MPC alone under a wrench profile."
    )
    parser.add_argument("--role", choices=ROLE_NAMES, default="follower")
    parser.add_argument("--force", help="CSV file (t,fx,fy,fz,nx,ny) or shipped profile name")
    parser.add_argument(
        "--duration",
        type=arguments.real(0.1, 3600.0, "s"),
        default=10.0,
        help="simulated time [s], in [0.1, 3600]",
    )
    parser.add_argument(
        "--out", type=arguments.output_folder, default="out/wpg", help="output folder"
    )
    parser.add_argument(
        "--leader-weight",
        type=arguments.real(0.0, 1.0),
        default=0.5,
        help="leader share for --role blend, in [0, 1]",
    )
    parser.add_argument(
        "--speed",
        type=arguments.real(0.0, 1.0, "m/s"),
        default=0.1,
        help="leader reference speed [m/s] (heading 0), in [0, 1]",
    )
    parser.add_argument("--predictor", choices=PREDICTORS, default="constant")
    parser.add_argument(
        "--noise",
        type=arguments.real(0.0, 100.0, "N"),
        default=0.0,
        help="force sensor noise std [N], in [0, 100]",
    )
    parser.add_argument("--no-plots", action="store_true")
    parser.add_argument("--list-profiles", action="store_true", help="list shipped profiles")
    return parser


def main(argv: list[str]) -> int:
    """Entry point of ``cocarry wpg``; returns the exit code."""
    args = _parser().parse_args(argv)
    if args.list_profiles:
        print("\n".join(profile_names()))
        return 0
    if args.force is None:
        print("cocarry wpg: --force FILE.csv or a profile name is required", file=sys.stderr)
        print(f"shipped profiles: {', '.join(profile_names())}", file=sys.stderr)
        return 2
    logging.basicConfig(level=logging.ERROR, format="%(name)s: %(message)s")
    params = WalkingParams()
    try:
        profile = load_profile(args.force)
        profile.check_balanceable(params.robot)
        path = LeaderPath.straight(args.speed, max(args.duration, 1.0))
        generator = make_generator(
            args.role,
            params,
            leader_weight=args.leader_weight if args.role == "blend" else None,
            path=path if args.role != "follower" else None,
            predictor=args.predictor,
        )
        log = simulate(generator, profile, args.duration, noise_n=args.noise)
    except CocarryError as err:
        print(f"cocarry wpg: {err}", file=sys.stderr)
        return 2
    summary = summarise(log, params.robot.max_lean_m)
    summary["profile"] = profile.name
    summary["predictor"] = args.predictor
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "summary.json").write_text(json.dumps(summary, indent=2) + "\n")
    if not args.no_plots:
        write_plots(log, params.robot, args.out)
    print(json.dumps(summary, indent=2))
    failed = summary["qp_failures"] > 0 or summary["balance_lost"]
    if failed:
        print(
            "cocarry wpg: the run was not balanced (see qp_failures, balance_lost)", file=sys.stderr
        )
    return 1 if failed else 0
