"""``cocarry bench wpg [--json]``: time one MPC iteration (build + solve) per control tick.

Runs the online generator in closed loop for follower (10 N pull) and leader
(0.1 m/s, no partner) and reports the median and 99th percentile of the MPC
build + solve time measured inside :meth:`cocarry.wpg.mpc.WalkingMpc.solve`,
plus the whole per-tick update time. ``--predictors`` also compares the wrench
predictors' horizon error on the shipped profiles.
"""

from __future__ import annotations

import argparse
import json
import time

import numpy as np

from cocarry import arguments
from cocarry.wpg.params import WalkingParams
from cocarry.wpg.profiles import load_profile
from cocarry.wpg.roles import LeaderPath
from cocarry.wpg.standalone import make_generator, prediction_error_rms


def _time_role(role: str, seconds: float) -> dict:
    params = WalkingParams()
    path = LeaderPath.straight(0.1, 60.0) if role == "leader" else None
    gen = make_generator(role, params, path=path)
    profile = load_profile("constant_pull" if role == "follower" else "none")
    solve, tick = [], []
    walking_vars = set()
    for _ in range(round(seconds / params.timing.control_period_s)):
        h = profile.at(gen.t_s)
        start = time.perf_counter()
        ref = gen.update(h)
        tick.append(1e3 * (time.perf_counter() - start))
        if ref.walking:  # time the walking problem (with footsteps), not standing
            solve.append(ref.qp.solve_ms)
            walking_vars.add(ref.qp.n_variables)
    ms = np.array(solve)
    return {
        "median_ms": float(np.median(ms)),
        "p99_ms": float(np.percentile(ms, 99)),
        "update_median_ms": float(np.median(tick)),
        "iterations": len(ms),
        "variables": sorted(walking_vars),
    }


def _predictors() -> dict:
    out = {}
    for name in ("ramp_150", "pull_stop_pull", "constant_pull"):
        profile = load_profile(name)
        out[name] = {
            p: prediction_error_rms(profile, p, 16.0, noise_n=1.0) for p in ("constant", "linear")
        }
    return out


def main(argv: list[str]) -> int:
    """Run the benchmark; prints a table, or one JSON object with ``--json``."""
    parser = argparse.ArgumentParser(prog="cocarry bench wpg", description=__doc__)
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    parser.add_argument(
        "--seconds",
        type=arguments.real(0.1, 600.0, "s"),
        default=8.0,
        help="simulated time per role [s], in [0.1, 600]",
    )
    parser.add_argument("--predictors", action="store_true", help="also compare wrench predictors")
    args = parser.parse_args(argv)
    result: dict = {role: _time_role(role, args.seconds) for role in ("follower", "leader")}
    if args.predictors:
        result["predictors_rms_force_error_n"] = _predictors()
    if args.json:
        print(json.dumps(result))
        return 0
    print("walking MPC, build + solve per iteration (daqp), closed loop at 5 ms")
    for role in ("follower", "leader"):
        r = result[role]
        print(
            f"  {role:<9} median {r['median_ms']:.3f} ms  p99 {r['p99_ms']:.3f} ms  "
            f"(whole update {r['update_median_ms']:.3f} ms, {r['variables']} variables)"
        )
    if args.predictors:
        print("wrench predictors, RMS horizontal force error over the horizon [N] (noise 1 N)")
        for name, errs in result["predictors_rms_force_error_n"].items():
            print(f"  {name:<15} constant {errs['constant']:.2f}  linear {errs['linear']:.2f}")
    return 0
