"""The Pinocchio model (controllers) and the MuJoCo model (physics) are the same robot."""

import mujoco
import numpy as np
import pinocchio as pin
import pytest

from cocarry.robot import SIDES, load_robot, robot_names
from cocarry.sim.robot_spec import TINY_INERTIA_KG_M2
from cocarry.sim.world import World, WorldConfig


@pytest.fixture(scope="module", params=robot_names())
def world(request: pytest.FixtureRequest) -> World:
    return World(WorldConfig(robot=request.param))


def random_configuration(world: World, rng: np.random.Generator) -> np.ndarray:
    model = world.robot.model
    q = pin.randomConfiguration(
        model, np.maximum(model.lowerPositionLimit, -3), np.minimum(model.upperPositionLimit, 3)
    )
    q[:3] = rng.uniform(-1, 1, 3)
    q[3:7] = pin.Quaternion(pin.rpy.rpyToMatrix(*rng.uniform(-0.5, 0.5, 3))).coeffs()
    return q


def set_state(world: World, q: np.ndarray, v: np.ndarray) -> None:
    world.state_map.write_q(q, world.data.qpos)
    world.state_map.write_v(q, v, world.data.qvel)
    mujoco.mj_forward(world.model, world.data)


def robot_subtree_mass(world: World) -> float:
    return float(world.model.body_subtreemass[world.model.body(world.elements.base_body).id])


def test_total_mass(world: World) -> None:
    assert robot_subtree_mass(world) == pytest.approx(world.robot.mass_kg, rel=1e-9)


def test_state_round_trip(world: World) -> None:
    rng = np.random.default_rng(0)
    q = random_configuration(world, rng)
    v = rng.normal(size=world.robot.model.nv)
    set_state(world, q, v)
    q2 = world.state_map.q_from_mujoco(world.data.qpos)
    v2 = world.state_map.v_from_mujoco(world.data.qpos, world.data.qvel)
    np.testing.assert_allclose(q2, q, atol=1e-12)
    np.testing.assert_allclose(v2, v, atol=1e-12)


@pytest.mark.parametrize("seed", range(3))
def test_com_frames_mass_matrix_gravity(world: World, seed: int) -> None:
    rng = np.random.default_rng(seed)
    robot, model, data = world.robot, world.model, world.data
    q = random_configuration(world, rng)
    v = np.zeros(robot.model.nv)
    set_state(world, q, v)
    pdata = robot.model.createData()
    pin.framesForwardKinematics(robot.model, pdata, q)

    base = model.body(world.elements.base_body).id
    np.testing.assert_allclose(
        data.subtree_com[base], pin.centerOfMass(robot.model, pdata, q), atol=1e-9
    )

    for side in SIDES:
        grasp = pdata.oMf[robot.frame_id(f"{side}_grasp")]
        np.testing.assert_allclose(
            world.site_position(f"{side}_grasp"), grasp.translation, atol=1e-9
        )
        ft = pdata.oMf[robot.frame_id(f"{side}_wrist_ft")]
        sid = model.site(world.elements.ft_sites[side]).id
        np.testing.assert_allclose(data.site_xpos[sid], ft.translation, atol=1e-9)
        np.testing.assert_allclose(data.site_xmat[sid].reshape(3, 3), ft.rotation, atol=1e-9)
        sole = pdata.oMf[robot.frame_id(f"{side}_sole")]
        gid = model.geom(world.elements.foot_geoms[side]).id
        half_height = model.geom_size[gid][2]
        box_bottom = data.geom_xpos[gid] - data.geom_xmat[gid].reshape(3, 3)[:, 2] * half_height
        np.testing.assert_allclose(box_bottom, sole.translation, atol=1e-9)
        np.testing.assert_allclose(data.geom_xmat[gid].reshape(3, 3), sole.rotation, atol=1e-9)

    # qvel = T v maps the velocity conventions; M_pin = T' M_mj T and g_pin = T' bias_mj
    T = world.state_map.velocity_jacobian(q, model.nv)
    M_mj = np.zeros((model.nv, model.nv))
    mujoco.mj_fullM(model, data, M_mj)
    M_pin = pin.crba(robot.model, pdata, q)
    M_pin = np.triu(M_pin) + np.triu(M_pin, 1).T
    # MuJoCo needs an inertia on bodies that survive fusion: robot_spec gives the
    # Talos F/T tool links (mass, no inertia in the URDF) 1e-6 kg m^2 per axis.
    atol = 10 * TINY_INERTIA_KG_M2
    np.testing.assert_allclose(T.T @ M_mj @ T, M_pin, atol=atol)
    g_pin = pin.computeGeneralizedGravity(robot.model, pdata, q)
    np.testing.assert_allclose(T.T @ data.qfrc_bias, g_pin, atol=1e-8)


def test_every_actuated_joint_has_an_actuator(world: World) -> None:
    assert np.all(world.state_map.actuators >= 0)
    names = [world.model.actuator(a).name for a in world.state_map.actuators]
    assert names == list(load_robot(world.config.robot).joint_names)
