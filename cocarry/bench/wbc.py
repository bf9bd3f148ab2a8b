"""``cocarry bench wbc``: time per control tick of the whole-body QP against a C++ peer.

Problem (the same on both sides): Talos in double support, CoM set-point 2 cm
to the left, posture task, the torso's and the pelvis's orientation tasks
(upright), the two grasp frames held together (hold constraint), torque, joint
position and velocity limits. (``--peer-without-upright`` drops the two
orientation tasks on the peer's side only, as the benchmark had it first.) The
contact models differ: cocarry's are the paper's friction-cone generator weights
(eq. 24), PlaCo's its planar contacts. One tick is build + solve + integration
(eq. 34). The peer is PlaCo's ``DynamicsSolver`` running in
its own virtual environment (PlaCo pins an older Pinocchio), created on first
use under ``<checkout>/.venv-peers/placo`` with ``python3.11 -m venv`` and pip;
it runs as a subprocess that answers "tick" requests with its own measured
tick time, alternating tick by tick with cocarry's in the same run.
"""

from __future__ import annotations

import os

# Small dense matrices: multi-threaded BLAS only adds spin-waiting (5x slower on a
# loaded 2-core machine). Must be set before numpy is first imported.
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")

import argparse
import json
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pinocchio as pin

from cocarry import arguments
from cocarry.robot import assets, load_robot
from cocarry.wbc import PointReference, WbcParams, WbcTargets, WholeBodyController
from cocarry.wbc.states import StateProblem, foot_contact

PLACO_VERSION = "0.10.2"
COM_SHIFT_M = np.array([0.0, 0.02, 0.0])
_PEER_SCRIPT = Path(__file__).with_name("wbc_placo_peer.py")


def peer_venv_dir() -> Path:
    """Where the peer's virtual environment lives (``.venv-peers/placo`` in the checkout)."""
    return Path(__file__).resolve().parents[2] / ".venv-peers" / "placo"


def ensure_placo_venv() -> Path:
    """Create PlaCo's virtual environment if needed; returns its Python interpreter."""
    venv = peer_venv_dir()
    python = venv / "bin" / "python"
    probe = [str(python), "-c", "import placo"]
    if python.exists() and subprocess.run(probe, capture_output=True).returncode == 0:
        return python
    print(f"cocarry bench wbc: creating PlaCo's environment in {venv}", file=sys.stderr)
    venv.parent.mkdir(parents=True, exist_ok=True)
    subprocess.run(["python3.11", "-m", "venv", str(venv)], check=True)
    pip = [str(venv / "bin" / "pip"), "install", "--quiet", f"placo=={PLACO_VERSION}"]
    subprocess.run(pip, check=True, stdout=sys.stderr)
    return python


class PlacoPeer:
    """The PlaCo subprocess: one "tick" request, one measured tick time back."""

    name = f"placo {PLACO_VERSION}"

    def __init__(self, python: Path, setup: dict) -> None:
        self.proc = subprocess.Popen(
            [str(python), str(_PEER_SCRIPT)],
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            text=True,
        )
        self._send(json.dumps(setup))
        if not json.loads(self._read()).get("ready"):
            raise RuntimeError("PlaCo peer did not start")

    def _send(self, line: str) -> None:
        assert self.proc.stdin is not None
        self.proc.stdin.write(line + "\n")
        self.proc.stdin.flush()

    def _read(self) -> str:
        assert self.proc.stdout is not None
        line = self.proc.stdout.readline()
        if not line:
            raise RuntimeError("PlaCo peer exited")
        return line

    def tick(self) -> tuple[float, float]:
        """One peer tick: its own measured time [s] and its vertical contact force [N]."""
        self._send("tick")
        answer = json.loads(self._read())
        return float(answer["t"]), float(answer["fz"])

    def close(self) -> None:
        self._send("quit")
        self.proc.wait(timeout=10)


def _bench_problem() -> StateProblem:
    return StateProblem(
        "bench:double_support_hold",
        "set_point",
        (foot_contact("left"), foot_contact("right")),
        holds=("left_grasp", "right_grasp"),
    )


def _peer_uprights(robot, params: WbcParams) -> list[dict]:
    """The upright tasks for the peer, as ours: the torso's and the floating base's
    links, each with its gain and (roll/pitch) weight."""
    model = robot.model
    root = next(f.name for f in model.frames if f.parentJoint == 1 and f.type == pin.FrameType.BODY)
    tasks = []
    for link, gains in ((robot.description.torso.parent, params.torso), (root, params.base)):
        K, _, w = gains.resolve(6)
        if w[3] > 0:
            tasks.append({"frame": link, "weight": float(w[3]), "kp": float(K[3])})
    return tasks


def run(ticks: int, warmup: int, with_peer: bool, fast: bool, peer_upright: bool = True) -> dict:
    """Run the benchmark; returns the summary (times in ms).

    ``peer_upright``: give the peer the torso and pelvis orientation tasks cocarry's
    problem has (without them the peer solves a smaller problem).
    """
    robot = load_robot("talos")
    ctrl = WholeBodyController(robot, WbcParams(fast=fast))
    problem = _bench_problem()
    com_target = robot.com(robot.q_reference) + COM_SHIFT_M
    targets = WbcTargets(com=PointReference(com_target))
    peer = None
    if with_peer:
        foot = robot.description.feet["left"]
        setup = {
            "urdf": str(assets.robot_file(robot.description.urdf)),
            "q": robot.q_reference.tolist(),
            "dt": ctrl.params.dt_s,
            "mu": ctrl.params.friction.mu,
            "foot": [foot.length_m, foot.width_m],
            "com_target": com_target.tolist(),
            "uprights": _peer_uprights(robot, ctrl.params) if peer_upright else [],
        }
        peer = PlacoPeer(ensure_placo_venv(), setup)
    ours, theirs, fallbacks, paths = [], [], 0, {"plain": 0, "reduced": 0}
    fz, fz_peer = float("nan"), float("nan")
    try:
        for k in range(warmup + ticks):
            t0 = time.perf_counter()
            res = ctrl.step(problem, targets)
            dt = time.perf_counter() - t0
            t_peer, fz_peer = peer.tick() if peer is not None else (float("nan"), float("nan"))
            if k >= warmup:
                ours.append(dt)
                theirs.append(t_peer)
                fallbacks += int(res.fallback)
                if res.solution is not None:
                    paths[res.solution.path] += 1
                fz = float(sum(w[2] for w in res.contact_wrenches.values()))
    finally:
        if peer is not None:
            peer.close()
    ms = 1e3 * np.array(ours)
    summary: dict[str, object] = {
        "robot": "talos",
        "problem": problem.name,
        "ticks": ticks,
        "median_ms": float(np.median(ms)),
        "p99_ms": float(np.percentile(ms, 99)),
        "fallbacks": fallbacks,
        "paths": paths,
        "contact_fz_N": fz,
        "peer_contact_fz_N": fz_peer if peer is not None else None,
        "peer": PlacoPeer.name if peer is not None else None,
        "peer_upright_tasks": peer_upright if peer is not None else None,
        "peer_median_ms": None,
        "peer_p99_ms": None,
        "ratio": None,
    }
    if peer is not None:
        pms = 1e3 * np.array(theirs)
        peer_median = float(np.median(pms))
        summary["peer_median_ms"] = peer_median
        summary["peer_p99_ms"] = float(np.percentile(pms, 99))
        summary["ratio"] = float(np.median(ms)) / peer_median
    return summary


def main(argv: list[str]) -> int:
    """``cocarry bench wbc [--json] [--ticks N] [--no-peer] [--plain]``."""
    parser = argparse.ArgumentParser(prog="cocarry bench wbc", description=__doc__.split("\n")[0])
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    parser.add_argument(
        "--ticks",
        type=arguments.integer(1, 1_000_000),
        default=2000,
        help="timed ticks (default 2000), in [1, 10^6]",
    )
    parser.add_argument(
        "--warmup",
        type=arguments.integer(0, 1_000_000),
        default=200,
        help="untimed ticks first, in [0, 10^6]",
    )
    parser.add_argument("--no-peer", action="store_true", help="time cocarry only")
    parser.add_argument("--plain", action="store_true", help="plain QP path (no elimination)")
    parser.add_argument(
        "--peer-without-upright",
        action="store_true",
        help="leave the orientation tasks out of the peer's problem (a smaller problem)",
    )
    args = parser.parse_args(argv)
    summary = run(
        args.ticks,
        args.warmup,
        not args.no_peer,
        fast=not args.plain,
        peer_upright=not args.peer_without_upright,
    )
    if args.json:
        print(json.dumps(summary))
        return 0
    print(f"whole-body QP, {summary['robot']}, {summary['problem']}, {args.ticks} ticks")
    print(f"  cocarry: median {summary['median_ms']:.3f} ms, p99 {summary['p99_ms']:.3f} ms")
    if summary["peer"]:
        print(
            f"  {summary['peer']}: median {summary['peer_median_ms']:.3f} ms, "
            f"p99 {summary['peer_p99_ms']:.3f} ms"
        )
        print(f"  ratio cocarry / peer (median): {summary['ratio']:.2f}")
        print(
            f"  vertical contact force, last tick: cocarry {summary['contact_fz_N']:.1f} N, "
            f"peer {summary['peer_contact_fz_N']:.1f} N"
        )
    return 0
