"""The centroidal observer recovers a push no wrist feels, from the feet and the momentum."""

import numpy as np
import pytest

from cocarry.control.posture import PostureHoldController
from cocarry.errors import InvalidValueError
from cocarry.estimation.centroidal_wrench import CentroidalWrenchObserver
from cocarry.robot import load_robot
from cocarry.sim.world import World, WorldConfig

PUSH_N = np.array([30.0, -20.0, 0.0])


def _standing_with_a_push_on_the_pelvis(seconds: float = 2.5) -> tuple[np.ndarray, np.ndarray]:
    """The observer's estimates before the push (at 1.4 s) and at the end (6,) each."""
    config = WorldConfig(robot="talos")
    robot = load_robot("talos")
    world = World(config)
    controller = PostureHoldController(robot, robot.q_reference)
    observer = CentroidalWrenchObserver(robot, config.control_period_s)
    base = world.model.body(world.elements.base_body).id
    before = np.zeros(6)
    for k in range(round(seconds / config.control_period_s)):
        t = k * config.control_period_s
        if t >= 1.5:
            world.data.xfrc_applied[base, :3] = PUSH_N  # at the pelvis's CoM
        world.send(controller.command())
        world.step()
        estimate = observer.update(world.read())
        if abs(t - 1.4) < 1e-9:
            before = estimate
        wrists = [np.linalg.norm(r.force_n) for r in world.read().wrists.values()]
    assert max(wrists) < 15.0  # the hands' own weight (12.6 N): no wrist feels the push
    return before, estimate


def test_the_observer_recovers_a_push_on_the_pelvis() -> None:
    before, after = _standing_with_a_push_on_the_pelvis()
    assert np.abs(before[:3]).max() < 1.0  # standing still: nothing external
    assert after[:3] == pytest.approx(PUSH_N, abs=1.5)
    # about the robot's CoM, the push on the pelvis (a few cm above it) has a moment
    # whose size is the offset times the force, and none about the vertical
    assert np.linalg.norm(after[3:5]) < 0.15 * np.linalg.norm(PUSH_N)
    assert after[5] == 0.0


def test_a_bad_gain_is_refused() -> None:
    robot = load_robot("talos")
    with pytest.raises(InvalidValueError, match="gain_1_s"):
        CentroidalWrenchObserver(robot, 0.005, gain_1_s=-1.0)
