"""The external wrench at the CoM from the feet's force sensors: a centroidal momentum observer.

The wrist sensors feel what the hands carry. In a body grasp (a box hugged against the
chest, a pipe on a shoulder) the object and the partner push on the chest, the forearms
or a shoulder, and the wrists feel nothing: a leader carrying that way walks blind to a
partner's sideways push, and the walking MPC's ZMP model (eq. 3) never leans against it.
The paper says it (Sec. VI-B: "force sensing is available only at the robot wrists, and
not at the other contact points (e.g., on the shoulder and chest)") and names force
estimation as future work (Sec. VII).

Every wrench on the robot other than gravity and the ground reaction changes its
centroidal momentum ``h_G = A_G(q) v`` (linear momentum, angular momentum about the CoM):

    dh_G/dt = [m g; 0] + sum_feet [f_i; (p_i - c) x f_i] + w_ext

with ``f_i`` the ground reaction of foot ``i`` at its centre of pressure ``p_i`` (what an
ankle F/T sensor or a pressure insole gives). The observer (a generalised-momentum
observer, written on the centroidal momentum) estimates ``w_ext`` without
differentiating the measured velocities:

    r_k = K (h_G(t_k) - h_G(t_0) - sum_{j<k} ([m g; 0] + w_feet_j + r_j) dt)

which is ``w_ext`` low-passed at ``K`` [1/s] (first order). The feet's free moments about
the vertical are not measured (only force and CoP): the yaw torque of the estimate is left
at zero.

Sign convention as :attr:`cocarry.estimation.wrist_ft.ExternalWrench.at_com`: the wrench
applied *on the robot*, world-aligned, about the CoM; carrying an object makes ``f_z``
negative.
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin

from cocarry.errors import require_positive
from cocarry.estimation.wrist_ft import GRAVITY_WORLD_M_S2
from cocarry.interface import RobotSensors
from cocarry.robot.model import RobotModel


class CentroidalWrenchObserver:
    """Estimates the external wrench at the CoM from the centroidal momentum and the feet.

    Args:
        robot: The robot model (its mass and centroidal momentum matrix).
        sample_period_s: Control period [s].
        gain_1_s: Observer gain ``K``: the estimate is the true wrench low-passed at
            ``K`` rad/s [1/s].
    """

    def __init__(self, robot: RobotModel, sample_period_s: float, gain_1_s: float = 10.0) -> None:
        self.robot = robot
        self.dt_s = require_positive("sample_period_s", sample_period_s)
        self.gain_1_s = require_positive("gain_1_s", gain_1_s)
        self._data = robot.model.createData()
        self._mass_kg = float(pin.computeTotalMass(robot.model))
        self._h0: np.ndarray | None = None
        self._integral = np.zeros(6)
        self._known_prev = np.zeros(6)
        self._r = np.zeros(6)  # the observer's residual, yaw torque included

    def _momentum(self, sensors: RobotSensors) -> tuple[np.ndarray, np.ndarray]:
        """``h_G`` (6,) [kg m/s, kg m^2/s] and the CoM (3,) [m] at the measured state."""
        model, data = self.robot.model, self._data
        pin.computeCentroidalMomentum(model, data, sensors.q, sensors.v)
        return np.asarray(data.hg.vector).copy(), data.com[0].copy()

    def _known_wrench(self, sensors: RobotSensors, p_com: np.ndarray) -> np.ndarray:
        """Gravity and the ground reactions at the CoM, ``[f; n]`` [N, N m]."""
        # on floats (the same operations as on 3-vectors, without numpy's per-call cost)
        fx, fy, fz = (self._mass_kg * GRAVITY_WORLD_M_S2).tolist()
        nx = ny = nz = 0.0
        cx, cy, cz = p_com.tolist()
        for foot in sensors.feet.values():
            ux, uy, uz = np.asarray(foot.force_world_n, dtype=float).tolist()
            fx, fy, fz = fx + ux, fy + uy, fz + uz
            px, py, pz = np.asarray(foot.cop_world_m, dtype=float).tolist()
            if math.isfinite(px) and math.isfinite(py) and math.isfinite(pz):
                dx, dy, dz = px - cx, py - cy, pz - cz  # (cop - c) x f
                nx, ny, nz = (
                    nx + (dy * uz - dz * uy),
                    ny + (dz * ux - dx * uz),
                    nz + (dx * uy - dy * ux),
                )
        return np.array([fx, fy, fz, nx, ny, nz])

    def update(self, sensors: RobotSensors) -> np.ndarray:
        """One tick: the estimated external wrench ``[f; n]`` at the CoM [N, N m] (6,)."""
        h, p_com = self._momentum(sensors)
        known = self._known_wrench(sensors, p_com)
        if self._h0 is None:
            self._h0 = h
        else:
            # the previous tick's known wrench and estimate held over the period
            self._integral += (self._known_prev + self._r) * self.dt_s
        self._known_prev = known
        self._r = self.gain_1_s * (h - self._h0 - self._integral)
        estimate = self._r.copy()
        estimate[5] = 0.0  # the feet's free yaw moments are not measured
        return estimate
