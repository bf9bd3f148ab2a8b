"""How the robot is put into MuJoCo: actuators, self-collision exclusions, foot contacts."""

import mujoco
import numpy as np
import pytest

from cocarry.control.posture import PostureHoldController
from cocarry.errors import UnknownNameError
from cocarry.interface import JointCommand
from cocarry.robot import SIDES, load_robot
from cocarry.sim.world import World, WorldConfig


def test_position_actuators_are_effort_limited() -> None:
    world = World(WorldConfig())
    robot = world.robot
    for joint, act in zip(robot.joint_names, world.state_map.actuators, strict=True):
        effort = robot.model.effortLimit[robot.idx_v(joint)]
        np.testing.assert_allclose(world.model.actuator_forcerange[act], [-effort, effort])
        assert world.model.actuator_gainprm[act, 0] == robot.description.gains_for(joint).kp


def test_torque_mode_stands_on_static_torques_plus_damping() -> None:
    """Torque actuators: the static torques hold the robot, joint damping settles it."""
    world = World(WorldConfig(actuators="torque"))
    robot = world.robot
    controller = PostureHoldController(robot, robot.q_reference)
    for _ in range(200):
        sensors = world.read()
        command = controller.command()
        kp = np.array([robot.description.gains_for(j).kp for j in robot.joint_names])
        kd = np.array([robot.description.gains_for(j).kd for j in robot.joint_names])
        tau = command.tau_ff_nm + kp * (command.q_set_rad - sensors.q[7:]) - kd * sensors.v[6:]
        world.send(JointCommand(q_set_rad=command.q_set_rad, tau_ff_nm=tau))
        world.step()
    for act in world.state_map.actuators:
        assert world.model.actuator_ctrllimited[act]
    assert abs(world.read().q[2] - robot.q_reference[2]) < 0.01
    assert world.robot_floor_contacts() == []


def test_no_self_contact_at_the_reference_posture_and_only_feet_on_the_floor() -> None:
    world = World(WorldConfig())
    assert world.model.nexclude > 0  # the SRDF pairs
    mujoco.mj_forward(world.model, world.data)
    feet = {world.model.geom(world.elements.foot_geoms[s]).id for s in SIDES}
    floor = world.model.geom("floor").id
    for i in range(world.data.ncon):
        contact = world.data.contact[i]
        assert floor in (contact.geom1, contact.geom2)
        assert {contact.geom1, contact.geom2} - {floor} <= feet


def test_bad_actuator_mode_and_period() -> None:
    with pytest.raises(UnknownNameError, match="velocity"):
        WorldConfig(actuators="velocity")  # type: ignore[arg-type]
    with pytest.raises(Exception, match="control_period_s"):
        WorldConfig(control_period_s=0.0025, timestep_s=0.001)
    with pytest.raises(UnknownNameError, match="hrp4"):
        load_robot("hrp4")


def test_a_foot_contact_time_constant_from_the_description_reaches_the_simulator() -> None:
    """The G1's description asks for a 5 ms foot contact (MuJoCo's default is 20 ms):
    its soles' boxes carry it, with a priority over the floor's, and standing it sinks
    under a fifth of a millimetre into the floor; Talos keeps the default."""
    world = World(WorldConfig(robot="g1"))
    model = world.model
    for side in SIDES:
        geom = model.geom(world.elements.foot_geoms[side])
        tc = world.robot.description.feet[side].contact_time_constant_s
        assert tc == 0.005
        np.testing.assert_allclose(geom.solref, [tc, 1.0])
        assert geom.priority[0] > model.geom("floor").priority[0]
    q_set = world.robot.q_reference[7:]
    for _ in range(400):
        world.send(JointCommand(q_set_rad=q_set))
        world.step()
    depth_m = max(-world.data.contact[i].dist for i in range(world.data.ncon))
    assert 0.0 < depth_m < 2e-4
    talos = World(WorldConfig())
    geom = talos.model.geom(talos.elements.foot_geoms["left"])
    np.testing.assert_allclose(geom.solref, [0.02, 1.0])
