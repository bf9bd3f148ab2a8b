"""The hand wrenches the whole-body dynamics get as known external wrenches.

The wrist sensors measure what the object does to each hand. When both hands hold one
rigid object, part of it is internal (the squeeze between the hands, and any other pair
of equal and opposite wrenches the closed chain carries); only the net wrench moves the
robot, and which internal part rides on it is the controller's choice
(:func:`hand_wrenches_for_dynamics`).
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

from cocarry.estimation.wrist_ft import ExternalWrench, shift_wrench
from cocarry.robot.description import SIDES, Side
from cocarry.spatial import cross

COUPLE_MIN_SPAN_M = 0.05
"""Two holding hands closer than this [m] share the net moment as wrist torques: the
couple's forces grow as one over the span."""


def hand_wrenches_for_dynamics(
    wrench: ExternalWrench,
    holding: tuple[Side, ...],
    smooth: Callable[[str, np.ndarray], np.ndarray],
) -> dict[str, np.ndarray]:
    """The measured hand wrenches for the whole-body dynamics, internal forces removed.

    When both hands hold one rigid object, part of what they measure is the squeeze
    between them (equal and opposite). Compensating it in the torques would make
    each arm push back against the other and the squeeze grow (a positive feedback
    through the closed chain). Only the net wrench, which moves the robot, is kept,
    about the midpoint of the sensors, and passed through ``smooth(key, w)`` (the
    sideways low-pass, key ``"held"``). Which internal wrench rides on it is the
    controller's choice; it takes the one the arms can carry: the force shared
    equally, and the net moment's part across the line between the hands made by a
    couple of opposite forces at them, not by wrist torques (only the moment about
    that line is a torque, shared). A partner pushing the far end of a stretcher
    sideways by 20 N puts 30 N m of yaw on the hands: as torques, 15 N m a wrist,
    five times what Talos's ``arm_*_5`` joints hold, which the QP cannot give, and its
    own model of the robot then spun about the vertical; as a couple, 60 N along the
    poles at each hand (0.5 m apart).
    A hand that does not hold the object (one-hand and body grasps) keeps its own
    measured wrench, through ``smooth`` under its sensor's name.
    """
    wrenches = {
        f"{s}_wrist_ft": smooth(f"{s}_wrist_ft", wrench.hands_world[s].copy())
        for s in SIDES
        if s not in holding
    }
    if not holding:
        return wrenches
    points = [wrench.p_world_sensor_m[s] for s in holding]
    mid = sum(points[1:], points[0]) / len(points)  # their mean
    net = np.zeros(6)
    for s in holding:
        net += shift_wrench(wrench.hands_world[s], wrench.p_world_sensor_m[s], mid)
    net = smooth("held", net)
    n = len(holding)
    if n == 1:
        wrenches[f"{holding[0]}_wrist_ft"] = net
        return wrenches
    # two hands at mid +- r: forces F/2 +- f_c, torques M_line/2 each, with
    # 2 r x f_c = M_across (f_c = M_across x r / (2 |r|^2)); hands closer than
    # COUPLE_MIN_SPAN_M share the whole moment as torques (no lever for a couple)
    r = points[0] - mid
    r2 = float(r @ r)
    moment = net[3:]
    if 2.0 * math.sqrt(r2) < COUPLE_MIN_SPAN_M:
        along, couple = moment, np.zeros(3)
    else:
        along = (moment @ r) / r2 * r
        couple = cross(moment - along, r) / (2.0 * r2)
    share = (net[:3] / n).tolist()
    torque = (along / n).tolist()
    for sign, s in zip((1.0, -1.0), holding, strict=True):
        force = [f + sign * c for f, c in zip(share, couple.tolist(), strict=True)]
        wrenches[f"{s}_wrist_ft"] = np.array(force + torque)
    return wrenches
