"""Each robot stands 10 s on its reference posture under joint position control."""

import numpy as np
import pytest

from cocarry.control.posture import PostureHoldController
from cocarry.robot import SIDES, load_robot, robot_names
from cocarry.robot.model import base_tilt_deg
from cocarry.sim.world import World, WorldConfig


@pytest.mark.parametrize("name", robot_names())
def test_stands_ten_seconds(name: str) -> None:
    robot = load_robot(name)
    world = World(WorldConfig(robot=name))
    controller = PostureHoldController(robot, robot.q_reference)
    p0 = world.read().q[:3].copy()
    max_tilt, max_drift = 0.0, 0.0
    for _ in range(round(10.0 / world.config.control_period_s)):
        world.send(controller.command())
        world.step()
        q = world.read().q
        max_tilt = max(max_tilt, base_tilt_deg(q))
        max_drift = max(max_drift, float(np.linalg.norm(q[:2] - p0[:2])))
    sensors = world.read()
    assert max_tilt < 2.0
    assert max_drift < 0.02
    assert world.robot_floor_contacts() == []
    # the feet carry the whole weight
    total_fz = sum(sensors.feet[s].force_world_n[2] for s in SIDES)
    assert total_fz == pytest.approx(robot.mass_kg * 9.81, rel=1e-3)


def test_a_diverging_simulation_is_reported_as_unstable(tmp_path, monkeypatch) -> None:
    monkeypatch.chdir(tmp_path)  # MuJoCo writes its warning to MUJOCO_LOG.TXT here
    world = World(WorldConfig(robot="talos"))
    assert world.instability() is None
    world.step()
    assert world.instability() is None
    world.data.qvel[6:] = 1e30  # joint speeds no physics survives
    world.step()
    problem = world.instability()
    assert problem is not None and "mjWARN_BADQVEL" in problem
