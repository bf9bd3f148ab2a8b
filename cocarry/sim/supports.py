"""What the carried object rests on before and after the carry: the world's supports.

The only interventions on the world are the ones a person would make: the trestle (or
the shelf's brackets) the object starts on is taken away once the object is lifted
(:meth:`cocarry.sim.world.World.remove_supports`), and brought back under it where the
carriers stop to put it down (:func:`bring_supports_back`). When is the carrying
loop's decision (the FSM's states); where and how high is this module's.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import pinocchio as pin

from cocarry.sim.objects import ObjectSpec
from cocarry.sim.world import Support, World

SUPPORT_HALF_WIDTH_M = 0.12
"""Half the side of the square pedestal of the ``"centre"`` layout [m]."""
SUPPORT_CLEARANCE_M = 0.05
"""Gap kept between a trestle put back under the object and the robot's soles [m]."""
PLACE_GAP_M = 0.01
"""Gap left under the carried object when the trestle is brought back to put it down on [m]."""
END_SUPPORT_SIZE_M = (0.06, 0.12, 0.10)
"""Depth (along the object's x), width and height of each bracket of the ``"ends"`` layout
[m]: small, to leave room for the robot's arm, which reaches under the object between and
below them."""


def object_bottom_m(obj: ObjectSpec, within_m: float | None = None) -> float:
    """Lowest point of a level object below its frame origin [m]; with ``within_m``, only
    of the parts above the square of that half-width around the origin (what a pedestal
    under the object's centre touches)."""
    lows = [
        part.xyz_m[2] - part.half_extent_m("z")
        for part in obj.parts
        if within_m is None or all(abs(part.xyz_m[i]) <= within_m for i in (0, 1))
    ]
    return float(min(lows)) if lows else 0.0


def support_reach_m(layout: str) -> float | None:
    """Half-width of what the supports of ``layout`` touch under the object (for
    :func:`object_bottom_m`): a centre pedestal its middle, end brackets anything [m]."""
    return SUPPORT_HALF_WIDTH_M if layout == "centre" else None


def _half_length_m(obj: ObjectSpec) -> float:
    """Half the object's extent along its x axis, centred on its frame [m] (the farther end)."""
    return max(abs(part.xyz_m[0]) + part.half_extent_m("x") for part in obj.parts)


def initial_supports(obj: ObjectSpec, T_world_object: pin.SE3, layout: str) -> tuple[Support, ...]:
    """What the object rests on at the start.

    ``"centre"``: one square pedestal from the floor to under the object's centre.
    ``"ends"``: two small brackets under the ends of its x axis, as on a shelf fixed to a
    wall, axis-aligned (use yaws that are multiples of 90 deg)."""
    x, y, z = (float(v) for v in T_world_object.translation)
    width = 2 * SUPPORT_HALF_WIDTH_M
    top = z + object_bottom_m(obj, support_reach_m(layout))
    if layout == "centre":
        return (Support((width, width, top), (x, y, top / 2)),)
    depth, across, height = END_SUPPORT_SIZE_M
    half_length = _half_length_m(obj) - depth / 2
    axis = T_world_object.rotation[:, 0]
    size = (depth, across, height) if abs(axis[0]) >= abs(axis[1]) else (across, depth, height)
    return tuple(
        Support(
            size,
            (x + sign * half_length * axis[0], y + sign * half_length * axis[1], top - height / 2),
        )
        for sign in (1.0, -1.0)
    )


def support_place_xy(
    p_world_target_xy: np.ndarray, p_world_soles_xy: Sequence[np.ndarray], sole_length_m: float
) -> np.ndarray:
    """Where the trestle is put back [m]: where the carriers mean to put the object down
    (``p_world_target_xy``), but clear of the robot's legs: moved away from the soles
    (their centres ``p_world_soles_xy``) along the line from their midpoint when it would
    be closer to a sole than ``SUPPORT_CLEARANCE_M`` plus the pedestal's and the sole's
    half-sizes."""
    p = np.array(p_world_target_xy, dtype=float)
    keep_out = SUPPORT_HALF_WIDTH_M + 0.5 * sole_length_m + SUPPORT_CLEARANCE_M
    away = p - np.mean(p_world_soles_xy, axis=0)
    away = away / max(float(np.linalg.norm(away)), 1e-9)
    for _ in range(50):
        if all(np.max(np.abs(p - sole)) >= keep_out for sole in p_world_soles_xy):
            break
        p = p + 0.01 * away
    return p


def bring_supports_back(
    world: World,
    layout: str,
    p_world_target_xy: np.ndarray,
    p_world_soles_xy: Sequence[np.ndarray],
    sole_length_m: float,
) -> None:
    """Put the supports back under the carried object, at :func:`support_place_xy`, set to
    its height minus ``PLACE_GAP_M``: whatever height the carriers hold it at, putting it
    down is then a short, gentle move onto a support under it. The height is that of what
    a pedestal touches (a stretcher's canvas, not its poles), never above the object's
    lowest point (a bucket swinging on its bar tilts)."""
    obj = world.object_spec
    assert obj is not None, "a world with supports carries an object"
    within = support_reach_m(layout)
    bottom = world.object_pose().translation[2] + object_bottom_m(obj, within)
    bottom = min(bottom, world.object_lowest_m(within))
    place = support_place_xy(p_world_target_xy, p_world_soles_xy, sole_length_m)
    world.bring_supports(place, bottom - PLACE_GAP_M)
