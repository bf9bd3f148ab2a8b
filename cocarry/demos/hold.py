"""The robot stands holding an object with both hands; the human holds the far end.

This is the simulation world's end-to-end check (no walking, no whole-body
QP): wrist sensors calibrated with empty hands, the object held by two grasp
holds, the human supporting its share and optionally pulling (it then walks
away at ``pull / B_h`` against the standing robot, so that its steady force is
the pull). Every control tick: read sensors, estimate the external wrench at
the CoM, hold the posture with a static feed-forward, step the world.
"""

from __future__ import annotations

import time
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from cocarry.control.posture import PostureHoldController
from cocarry.errors import CocarryError, InvalidValueError
from cocarry.estimation.wrist_ft import HandLoad, WristWrenchEstimator
from cocarry.robot.description import SIDES, Side
from cocarry.robot.model import RobotModel, base_tilt_deg, load_robot
from cocarry.sim.human import HumanParams, PathSegment
from cocarry.sim.objects import get_object
from cocarry.sim.render import VideoRecorder
from cocarry.sim.scenes import hold_position_m, two_hand_hold
from cocarry.sim.world import HumanSetup, World, WorldConfig


@dataclass(frozen=True)
class HoldSummary:
    """Averages over the last second of a hold run (units in the names)."""

    robot: str
    object: str
    duration_s: float
    object_weight_n: float
    human_vertical_force_n: float
    robot_share_n: float
    wrist_vertical_sum_n: float
    share_error_n: float
    human_pull_x_n: float
    wrench_at_com: list[float]
    hand_weights_n: dict[str, float]
    max_tilt_deg: float
    base_drift_m: float
    real_time_factor: float


def calibrate_hands(
    robot: RobotModel,
    q: np.ndarray,
    config: WorldConfig,
    settle_s: float = 1.0,
    sample_s: float = 1.0,
) -> dict[Side, HandLoad]:
    """Calibrate the wrist sensors: the robot stands at ``q`` with empty hands."""
    world = World(config, q_initial=q)
    controller = PostureHoldController(robot, q)
    estimator = WristWrenchEstimator(robot, config.control_period_s)
    samples = []
    ticks_settle = round(settle_s / config.control_period_s)
    for i in range(ticks_settle + round(sample_s / config.control_period_s)):
        world.send(controller.command())
        world.step()
        if i >= ticks_settle:
            samples.append(world.read())
    return estimator.calibrate(samples)


def run_hold(
    robot_name: str = "talos",
    object_name: str = "box",
    duration_s: float = 5.0,
    pull_n: float = 0.0,
    video: Path | None = None,
) -> HoldSummary:
    """Run the holding demo and return its summary (see the module docstring)."""
    if not duration_s >= 2.0:
        raise InvalidValueError("duration_s", duration_s, ">= 2 s (the last second is averaged)")
    robot = load_robot(robot_name)
    obj = get_object(object_name)
    config = WorldConfig(robot=robot_name)
    scene = two_hand_hold(robot, obj, hold_position_m(robot))
    loads = calibrate_hands(robot, scene.q, config)
    params = HumanParams()
    path = (
        (PathSegment(pull_n / params.admittance_damping_n_s_per_m, 0.0, duration_s + 1.0),)
        if pull_n
        else ()
    )
    world = World(config, obj, scene.T_world_object, HumanSetup(params, path), q_initial=scene.q)
    for grasp in scene.grasps:
        world.grasp(grasp, require_contact=False)
    human = world.human
    if human is None:
        raise CocarryError("the hold demo's world was built without its human")
    controller = PostureHoldController(robot, scene.q)
    estimator = WristWrenchEstimator(robot, config.control_period_s, loads=loads)
    recorder = VideoRecorder(world, video) if video is not None else None
    ticks = round(duration_s / config.control_period_s)
    last = round(1.0 / config.control_period_s)
    wrist_z, human_f, h_com, tilts = [], [], [], []
    base0 = world.read().q[:3].copy()
    drift = 0.0
    start = time.perf_counter()
    for i in range(ticks):
        sensors = world.read()
        wrench = estimator.update(sensors)
        world.send(controller.command({f"{s}_wrist_ft": wrench.hands_world[s] for s in SIDES}))
        world.step()
        if recorder is not None:
            recorder.capture()
        tilts.append(base_tilt_deg(sensors.q))
        drift = max(drift, float(np.linalg.norm(sensors.q[:2] - base0[:2])))
        if i >= ticks - last:
            wrist_z.append(-sum(wrench.hands_world[s][2] for s in SIDES))
            human_f.append(human.force_on_object_n.copy())
            h_com.append(wrench.at_com)
    wall = time.perf_counter() - start
    if recorder is not None:
        recorder.close()
    human_mean = np.mean(human_f, axis=0)
    share = obj.weight_n - float(human_mean[2])
    wrist_sum = float(np.mean(wrist_z))
    return HoldSummary(
        robot=robot_name,
        object=object_name,
        duration_s=duration_s,
        object_weight_n=obj.weight_n,
        human_vertical_force_n=float(human_mean[2]),
        robot_share_n=share,
        wrist_vertical_sum_n=wrist_sum,
        share_error_n=wrist_sum - share,
        human_pull_x_n=float(human_mean[0]),
        wrench_at_com=[float(x) for x in np.mean(h_com, axis=0)],
        hand_weights_n={s: loads[s].weight_n for s in SIDES},
        max_tilt_deg=max(tilts),
        base_drift_m=drift,
        real_time_factor=duration_s / wall,
    )


def summary_dict(summary: HoldSummary) -> dict:
    """The summary as a JSON-ready dict."""
    return asdict(summary)
