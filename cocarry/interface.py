"""The narrow interface between a robot (simulated or real) and the controllers.

A control tick reads one :class:`RobotSensors` and sends one :class:`JointCommand`;
nothing else crosses. The simulator implements it (:mod:`cocarry.sim.world`),
and so would a real robot's driver. Configurations and velocities use the
Pinocchio convention of :mod:`cocarry.robot.model`, joints in Pinocchio order.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from cocarry.robot.description import Side


@dataclass(frozen=True)
class WristReading:
    """One raw six-axis force/torque sample.

    Sign convention (as a real sensor mounted between arm and hand): the
    wrench that the arm applies to everything beyond the sensor (hand and
    held object), expressed in the sensor frame, torque about the sensor
    origin. At rest with an empty hand the force points up with the hand's
    weight.

    Attributes:
        force_n: Force in the sensor frame [N].
        torque_nm: Torque about the sensor origin, in the sensor frame [N m].
    """

    force_n: np.ndarray
    torque_nm: np.ndarray


@dataclass(frozen=True)
class FootReading:
    """Ground reaction under one foot, as an ankle F/T sensor or pressure insole gives it.

    Attributes:
        force_world_n: Total ground reaction force on the foot, world frame [N].
        cop_world_m: Centre of pressure on the ground, world frame [m]
            (NaN when the foot carries no load).
    """

    force_world_n: np.ndarray
    cop_world_m: np.ndarray


@dataclass(frozen=True)
class RobotSensors:
    """Everything a controller may read in one tick.

    Attributes:
        time_s: Time of the sample [s].
        q: Configuration (Pinocchio convention; base pose from the estimator).
        v: Velocity (Pinocchio convention).
        wrists: Side -> wrist F/T reading.
        feet: Side -> ground reaction under that foot.
    """

    time_s: float
    q: np.ndarray
    v: np.ndarray
    wrists: dict[Side, WristReading]
    feet: dict[Side, FootReading]


@dataclass
class JointCommand:
    """Set-points for the actuated joints (Pinocchio order).

    For position-controlled joints the servo computes
    ``tau = kp (q_set - q) + kv (v_set - qdot) + tau_ff``; for torque control
    only ``tau_ff`` is used.

    Attributes:
        q_set_rad: Joint position set-points [rad].
        v_set_rad_s: Joint velocity set-points [rad/s].
        tau_ff_nm: Feed-forward joint torques [N m].
    """

    q_set_rad: np.ndarray
    v_set_rad_s: np.ndarray = field(default_factory=lambda: np.zeros(0))
    tau_ff_nm: np.ndarray = field(default_factory=lambda: np.zeros(0))

    def __post_init__(self) -> None:
        n = len(self.q_set_rad)
        if len(self.v_set_rad_s) == 0:
            self.v_set_rad_s = np.zeros(n)
        if len(self.tau_ff_nm) == 0:
            self.tau_ff_nm = np.zeros(n)
