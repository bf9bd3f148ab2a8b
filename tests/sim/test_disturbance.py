"""Pushes on the object: their time profile, and the world applies them from the carry start."""

import numpy as np
import pinocchio as pin
import pytest

from cocarry.errors import InvalidValueError, UnknownNameError
from cocarry.sim.disturbance import ObjectPush, push_force_n
from cocarry.sim.objects import get_object
from cocarry.sim.world import World, WorldConfig


def test_ramps_and_sums() -> None:
    a = ObjectPush(1.0, 3.0, (10.0, 0.0, 0.0), ramp_s=0.5)
    b = ObjectPush(2.0, 2.2, (0.0, 40.0, 0.0))
    env = "environment"
    assert push_force_n((a, b), 0.5, env) == pytest.approx([0, 0, 0])
    assert push_force_n((a, b), 1.25, env) == pytest.approx([5, 0, 0])
    assert push_force_n((a, b), 2.1, env) == pytest.approx([10, 40, 0])
    assert push_force_n((a, b), 2.75, env) == pytest.approx([5, 0, 0])
    assert push_force_n((a, b), 3.0, env) == pytest.approx([0, 0, 0])
    assert push_force_n((a, b), 2.1, "partner") == pytest.approx([0, 0, 0])
    with pytest.raises(InvalidValueError):
        ObjectPush(1.0, 1.0, (1.0, 0.0, 0.0))
    with pytest.raises(InvalidValueError):
        ObjectPush(0.0, 1.0, (1.0, 0.0, 0.0), ramp_s=0.6)
    with pytest.raises(UnknownNameError):
        ObjectPush(0.0, 1.0, (1.0, 0.0, 0.0), by="robot")


def test_a_partner_push_reaches_the_object_and_the_partner_keeps_its_course() -> None:
    """The human's hand adds the push to its grip force; its body does not feel the
    reaction: standing still (no intention), against a grip that does not move, it
    stays where it is while the object gets the 30 N."""
    from cocarry.sim.human import HumanParams, HumanPartner

    grip = np.array([1.0, 0.0, 0.9])
    human = HumanPartner(HumanParams(), (), grip, np.pi, object_mass_kg=2.0)
    human.start(0.0)
    human.push_n = np.array([0.0, 30.0, 0.0])
    body = human.p_world_body_m.copy()
    for k in range(1000):  # 1 s
        force = human.step(k * 1e-3, 1e-3, grip, np.zeros(3))
    assert force[1] == pytest.approx(30.0, abs=1e-6)
    assert np.linalg.norm(human.p_world_body_m - body) < 1e-9


def test_a_push_moves_a_free_object_by_its_impulse() -> None:
    """A 20 N push for 0.2 s on a box resting on nothing: it gains 4 N s of momentum."""
    box = get_object("box", 2.0)
    T = pin.SE3(np.eye(3), np.array([2.0, 0.0, 1.0]))
    push = ObjectPush(0.1, 0.3, (20.0, 0.0, 0.0))
    world = World(WorldConfig(), box, T, pushes=(push,))
    x0 = world.object_pose().translation[0]
    for _ in range(20):  # 0.1 s: no carry yet, no push
        world.step()
    assert world.object_pose().translation[0] == pytest.approx(x0, abs=1e-6)
    world.start_carry(world.time_s)
    for _ in range(60):  # 0.3 s from the carry start, falling freely (not yet on the floor)
        world.step()
    # the push's 0.2 s (0.1 to 0.3 s from the carry start) at 10 m/s^2: 0.2 m
    moved = world.object_pose().translation[0] - x0
    assert moved == pytest.approx(0.2, rel=0.05)
    world.step()
    assert np.linalg.norm(world.push_n) == 0.0  # over
