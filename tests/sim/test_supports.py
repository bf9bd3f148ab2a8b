"""The world's supports: what the object starts on, where it is put back (sim.supports)."""

import numpy as np

from cocarry.carry.scenario import load_scenario
from cocarry.sim.objects import get_object
from cocarry.sim.supports import (
    SUPPORT_CLEARANCE_M,
    SUPPORT_HALF_WIDTH_M,
    initial_supports,
    object_bottom_m,
    support_place_xy,
)


def test_a_centre_pedestal_reaches_the_objects_underside_and_end_brackets_its_ends() -> None:
    sc = load_scenario("table")
    obj = get_object(sc.object.kind, sc.object.mass_kg)
    T = sc.object.T_world_object()
    (pedestal,) = initial_supports(obj, T, "centre")
    size, centre = np.array(pedestal.size_m), np.array(pedestal.p_world_m)
    # from the floor up to the lowest part above the pedestal
    assert centre[2] - size[2] / 2 == 0.0
    top = centre[2] + size[2] / 2
    assert top == T.translation[2] + object_bottom_m(obj, SUPPORT_HALF_WIDTH_M)
    assert np.allclose(centre[:2], T.translation[:2])
    brackets = initial_supports(obj, T, "ends")
    assert len(brackets) == 2
    ends = [np.array(b.p_world_m) for b in brackets]
    # one under each end of the object's x axis, symmetric about its centre
    assert np.allclose((ends[0] + ends[1])[:2] / 2, T.translation[:2])
    axis = T.rotation[:, 0]
    assert abs(float(np.dot(ends[0][:2] - ends[1][:2], axis[:2]))) > 0.5


def test_a_trestle_put_back_keeps_clear_of_the_soles() -> None:
    soles = [np.array([0.0, 0.1]), np.array([0.0, -0.1])]
    sole_length = 0.2
    keep_out = SUPPORT_HALF_WIDTH_M + 0.5 * sole_length + SUPPORT_CLEARANCE_M
    # far enough already: where the carriers want it
    far = np.array([0.6, 0.0])
    assert np.array_equal(support_place_xy(far, soles, sole_length), far)
    # too close to the feet: moved away from their midpoint until clear
    near = np.array([0.2, 0.02])
    placed = support_place_xy(near, soles, sole_length)
    assert all(np.max(np.abs(placed - s)) >= keep_out for s in soles)
    away = (near - np.mean(soles, axis=0)) / np.linalg.norm(near - np.mean(soles, axis=0))
    step = placed - near
    assert np.allclose(step / np.linalg.norm(step), away)
    assert np.linalg.norm(step) < keep_out


def test_object_bottom_within_a_pedestal_ignores_parts_outside_it() -> None:
    sc = load_scenario("stretcher")
    obj = get_object(sc.object.kind, sc.object.mass_kg)
    assert object_bottom_m(obj) <= object_bottom_m(obj, SUPPORT_HALF_WIDTH_M)
