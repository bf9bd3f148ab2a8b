"""Carried objects (mass, inertia) and grasps made from contact, held by welds, released."""

import numpy as np
import pinocchio as pin
import pytest

from cocarry.control.posture import PostureHoldController
from cocarry.errors import InvalidValueError, UnknownNameError
from cocarry.robot import load_robot
from cocarry.sim.objects import Part, get_object, object_names
from cocarry.sim.scenes import two_hand_hold
from cocarry.sim.world import Support, World, WorldConfig

PAPER_WEIGHTS_N = {"box": 15.0, "stretcher": 13.0, "bucket": 8.0}


@pytest.mark.parametrize("name", object_names())
def test_object_mass_and_inertia_reach_mujoco(name: str) -> None:
    obj = get_object(name)
    if name in PAPER_WEIGHTS_N:
        assert obj.weight_n == pytest.approx(PAPER_WEIGHTS_N[name])
    inertia = obj.inertia_kg_m2()
    assert np.all(np.linalg.eigvalsh(inertia) > 0)
    world = World(WorldConfig(), obj, pin.SE3(np.eye(3), np.array([2.0, 0.0, 0.5])))
    body = world.model.body("object").id
    assert world.model.body_mass[body] == pytest.approx(obj.mass_kg)
    principal = np.sort(world.model.body_inertia[body])
    np.testing.assert_allclose(principal, np.sort(np.linalg.eigvalsh(inertia)), rtol=1e-6)


def test_box_inertia_formula() -> None:
    part = Part("box", (0.6, 0.3, 0.2))
    np.testing.assert_allclose(
        np.diag(part.inertia_about_own_centre(12.0)),
        [0.3**2 + 0.2**2, 0.6**2 + 0.2**2, 0.6**2 + 0.3**2],
    )


def test_non_positive_mass_is_refused() -> None:
    with pytest.raises(InvalidValueError, match=r"mass_kg.*-1.0"):
        get_object("box", mass_kg=-1.0)
    with pytest.raises(InvalidValueError, match="mass_kg"):
        get_object("stretcher", mass_kg=0.0)


def test_unknown_object_lists_the_catalogue() -> None:
    with pytest.raises(UnknownNameError) as err:
        get_object("piano")
    assert "piano" in str(err.value) and "stretcher" in str(err.value)


def test_squeeze_makes_the_grasp_and_release_drops_the_object() -> None:
    robot = load_robot("talos")
    obj = get_object("box")
    p_object = (0.55, 0.0, 0.95)
    pregrasp = two_hand_hold(robot, obj, p_object, clearance_m=0.15)
    squeeze = two_hand_hold(robot, obj, p_object, clearance_m=0.0)
    # the box rests on a pedestal, its bottom at the hands' height minus half its height
    top = p_object[2] - obj.parts[0].size_m[2] / 2
    pedestal = Support((0.3, 0.3, top), (p_object[0] + 0.05, 0.0, top / 2))
    world = World(
        WorldConfig(), obj, pregrasp.T_world_object, q_initial=pregrasp.q, supports=(pedestal,)
    )
    controller = PostureHoldController(robot, pregrasp.q)
    for _ in range(100):
        world.send(controller.command())
        world.step()
    assert not any(world.grasp(g) for g in pregrasp.grasps)  # no contact, no grasp
    held: dict[str, float] = {}
    ticks = 200
    for i in range(ticks + 100):
        alpha = min(1.0, i / ticks)
        controller.q_posture = (1 - alpha) * pregrasp.q + alpha * squeeze.q
        world.send(controller.command())
        world.step()
        for g in pregrasp.grasps:
            link = next(p.link for p in world.grasp_points() if p.name == g)
            force = world.contact_force_with_object(link)
            if g not in held and world.grasp(g):
                held[g] = force
        if len(held) == 2:
            break
    assert set(held) == set(pregrasp.grasps)
    assert all(f >= 2.0 for f in held.values())
    z_held = world.object_pose().translation[2]
    for g in pregrasp.grasps:
        world.release(g)
        assert not world.is_held(g)
    # move the hands apart again: the box stays on its pedestal, it is not carried
    controller.q_posture = pregrasp.q
    for _ in range(200):
        world.send(controller.command())
        world.step()
    assert world.object_pose().translation[2] == pytest.approx(z_held, abs=0.02)
    assert world.robot_floor_contacts() == []


def test_held_object_stays_with_the_hands() -> None:
    robot = load_robot("talos")
    obj = get_object("box")
    scene = two_hand_hold(robot, obj)
    world = World(WorldConfig(), obj, scene.T_world_object, q_initial=scene.q)
    for g in scene.grasps:
        assert world.grasp(g, require_contact=False)
    controller = PostureHoldController(robot, scene.q)
    for _ in range(200):
        world.send(controller.command())
        world.step()
    # without a human the robot carries the whole box: it does not fall, it sags a little
    drop = scene.T_world_object.translation[2] - world.object_pose().translation[2]
    assert 0.0 <= drop < 0.03
    for g in scene.grasps:
        world.release(g)
    for _ in range(300):
        world.send(controller.command())
        world.step()
    assert world.object_pose().translation[2] < 0.3  # released, it fell to the floor


def test_support_force_and_trestle_brought_back_at_a_height() -> None:
    obj = get_object("carton")
    p_object = (0.6, 0.0, 0.80)
    top = p_object[2] - obj.parts[0].size_m[2] / 2
    pedestal = Support((0.24, 0.24, top), (p_object[0], 0.0, top / 2))
    T = pin.SE3(np.eye(3), np.array(p_object))
    world = World(WorldConfig(), obj, T, supports=(pedestal,))
    controller = PostureHoldController(load_robot("talos"), load_robot("talos").q_reference)
    for _ in range(100):
        world.send(controller.command())
        world.step()
    # the pedestal carries the box's weight
    assert world.support_force_n() == pytest.approx(obj.weight_n, rel=0.05)
    # taken away, the box falls; brought back 5 cm lower (it sinks into the floor), it
    # catches the box there
    world.remove_supports()
    world.step()
    assert world.support_force_n() == 0.0
    world.bring_supports(np.array([p_object[0], 0.0]), top_m=top - 0.05)
    for _ in range(400):
        world.send(controller.command())
        world.step()
    z = world.object_pose().translation[2]
    assert z == pytest.approx(p_object[2] - 0.05, abs=0.005)
    assert world.support_force_n() == pytest.approx(obj.weight_n, rel=0.05)
