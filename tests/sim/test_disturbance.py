"""Pushes on the object: their time profile, and the world applies them from the carry start."""

import numpy as np
import pinocchio as pin
import pytest

from cocarry.errors import InvalidValueError
from cocarry.sim.disturbance import ObjectPush, push_force_n
from cocarry.sim.objects import get_object
from cocarry.sim.world import World, WorldConfig


def test_ramps_and_sums() -> None:
    a = ObjectPush(1.0, 3.0, (10.0, 0.0, 0.0), ramp_s=0.5)
    b = ObjectPush(2.0, 2.2, (0.0, 40.0, 0.0))
    assert push_force_n((a, b), 0.5) == pytest.approx([0, 0, 0])
    assert push_force_n((a, b), 1.25) == pytest.approx([5, 0, 0])
    assert push_force_n((a, b), 2.1) == pytest.approx([10, 40, 0])
    assert push_force_n((a, b), 2.75) == pytest.approx([5, 0, 0])
    assert push_force_n((a, b), 3.0) == pytest.approx([0, 0, 0])
    with pytest.raises(InvalidValueError):
        ObjectPush(1.0, 1.0, (1.0, 0.0, 0.0))
    with pytest.raises(InvalidValueError):
        ObjectPush(0.0, 1.0, (1.0, 0.0, 0.0), ramp_s=0.6)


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
