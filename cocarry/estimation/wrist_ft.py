"""Wrist force/torque processing, as on the paper's HRP-4 (Sec. VI-B).

Raw six-axis readings (:class:`cocarry.interface.WristReading`: the wrench the
arm applies to the hand, sensor frame) go through three stages:

1. **Low-pass filter**: a second-order Butterworth filter per channel at the
   control rate (configurable cut-off).
2. **Hand compensation**: the weight of the hand beyond the sensor, calibrated
   from readings with an empty hand (the paper: "each hand weighs 7 N"), is
   removed. The static balance of the hand gives the wrench that the *object
   and partner apply to the robot's hand*:
   ``f_ext = -(f_s - f_hand)``, ``n_ext = -(n_s - r_hand x f_hand)`` with
   ``f_hand = -m_hand g`` in the sensor frame.
3. **Wrench at the CoM** (the input of eq. 3): the external wrenches of all
   hands, moved to the robot's centre of mass in a world-aligned frame,
   ``h = [f; n]`` with ``f = sum f_i`` and ``n = sum (n_i + (p_i - c) x f_i)``.

Sign convention of ``h``: the wrench applied *on the robot* by the object and
the partner. Holding an object makes ``f_z`` negative; a partner ahead of the
robot (+x) pulling it forward makes ``f_x`` positive.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import pinocchio as pin
from scipy.signal import butter

from cocarry.errors import InvalidValueError
from cocarry.interface import RobotSensors, WristReading
from cocarry.robot.description import SIDES, Side
from cocarry.robot.model import RobotModel
from cocarry.spatial import skew

GRAVITY_WORLD_M_S2 = np.array([0.0, 0.0, -9.81])
CALIBRATION_RCOND = 0.05
"""Directions of the hand CoM fit whose singular value is below this fraction of the
largest keep the prior (a truncated least squares) [-]."""


class LowPassFilter:
    """Second-order Butterworth low-pass filter on a vector signal (direct form II)."""

    def __init__(self, cutoff_hz: float, sample_period_s: float, size: int) -> None:
        nyquist_hz = 0.5 / sample_period_s
        if not 0 < cutoff_hz < nyquist_hz:
            raise InvalidValueError(
                "cutoff_hz", cutoff_hz, f"in (0, {nyquist_hz:g}) Hz (the Nyquist rate)"
            )
        b, a = butter(2, cutoff_hz / nyquist_hz)
        self._b, self._a = np.asarray(b), np.asarray(a)
        # the coefficients as Python floats (the same products, no numpy scalar per use)
        self._b0, self._b1, self._b2 = (float(c) for c in b)
        self._a1, self._a2 = float(a[1]), float(a[2])
        # the internal state w one and two samples back, per channel (floats: a handful
        # of channels, where numpy's per-operation cost would dominate)
        self._w1, self._w2 = [0.0] * size, [0.0] * size
        self._primed = False

    def reset(self, value: np.ndarray) -> None:
        """Start at steady state on ``value`` (no start-up transient)."""
        # steady state of direct form II: w = x / sum(a)
        w = np.broadcast_to(np.asarray(value, dtype=float) / self._a.sum(), (len(self._w1),))
        self._w1, self._w2 = w.tolist(), w.tolist()
        self._primed = True

    def __call__(self, x: np.ndarray) -> np.ndarray:
        """Filter one sample."""
        if not self._primed:
            self.reset(x)
        a1, a2, b0, b1, b2 = self._a1, self._a2, self._b0, self._b1, self._b2
        past = list(zip(self._w1, self._w2, strict=True))
        x_now = np.asarray(x, dtype=float).tolist()
        w = [xi - a1 * w1 - a2 * w2 for xi, (w1, w2) in zip(x_now, past, strict=True)]
        y = [b0 * wi + b1 * w1 + b2 * w2 for wi, (w1, w2) in zip(w, past, strict=True)]
        self._w2, self._w1 = self._w1, w
        return np.array(y)


class SidewaysLowPass:
    """A world wrench ``[f; n]`` (6,) [N, N m] with its sideways force and its yaw torque,
    in a heading frame, low-passed (second-order Butterworth); the rest passes as it is.

    For the hand wrenches the whole-body dynamics get as known external wrenches: fed at
    the sensors' rate, their sideways part closed a loop through the arms that oscillated
    at about 4.6 Hz (10 N standard deviation) under a sideways push by the partner; the
    forward force must stay fast (a partner pushing or pulling 40 N along the heading).
    """

    def __init__(self, cutoff_hz: float, sample_period_s: float) -> None:
        self._filter = LowPassFilter(cutoff_hz, sample_period_s, 2)

    def __call__(self, w_world: np.ndarray, heading_rad: float) -> np.ndarray:
        """Filter one sample; ``heading_rad`` is the robot's heading (x forward) [rad]."""
        c, s = math.cos(heading_rad), math.sin(heading_rad)
        fx, fy, fz, nx, ny, nz = np.asarray(w_world, dtype=float).tolist()
        forward = c * fx + s * fy
        sideways = -s * fx + c * fy
        slow_sideways, slow_yaw = self._filter(np.array([sideways, nz])).tolist()
        return np.array(
            [c * forward - s * slow_sideways, s * forward + c * slow_sideways, fz, nx, ny, slow_yaw]
        )


@dataclass(frozen=True)
class HandLoad:
    """The hand beyond a wrist sensor, as calibrated.

    Attributes:
        mass_kg: Mass beyond the sensor [kg].
        com_sensor_m: Its centre of mass in the sensor frame [m].
        force_offset_n: Sensor force offset, sensor frame [N].
        torque_offset_nm: Sensor torque offset, sensor frame [N m].
    """

    mass_kg: float
    com_sensor_m: np.ndarray
    force_offset_n: np.ndarray
    torque_offset_nm: np.ndarray

    @property
    def weight_n(self) -> float:
        """Weight of the hand [N]."""
        return self.mass_kg * float(np.linalg.norm(GRAVITY_WORLD_M_S2))


def calibrate_hand_load(
    readings: Sequence[WristReading],
    R_world_sensor: Sequence[np.ndarray],
    with_offsets: bool = False,
    prior_com_sensor_m: np.ndarray | None = None,
) -> HandLoad:
    """Identify the hand beyond a sensor from static readings with an empty hand.

    Model: ``f_s = -m R^T g + f_0`` and ``n_s = r x f_hand + n_0``. With one
    orientation the mass and the CoM components across gravity are identified;
    with several distinct orientations everything is, and offsets may be
    identified too (``with_offsets``, needs at least three orientations).

    The CoM is fitted as a correction to ``prior_com_sensor_m`` (the robot model's
    hand, :func:`model_hand_load`; the origin without one) along the directions the
    readings excite (singular values above ``CALIBRATION_RCOND`` times the largest):
    a direction they barely excite keeps the prior. Standing still, the
    along-gravity direction is excited only by the robot's settling sway, and a
    plain least squares solution amplified the sensor noise there into CoMs 0.1 to
    0.8 m from the sensor, a different one for every noise seed (a torque error of
    several N m once the hand turns over the object).

    Args:
        readings: Filtered static readings, empty hand.
        R_world_sensor: Orientation of the sensor frame for each reading.
        with_offsets: Also identify constant force/torque offsets.
        prior_com_sensor_m: Prior CoM in the sensor frame [m], or None.
    """
    if len(readings) == 0 or len(readings) != len(R_world_sensor):
        raise InvalidValueError(
            "calibration samples", len(readings), "one orientation per reading, at least one"
        )
    if with_offsets and len(readings) < 3:
        raise InvalidValueError(
            "calibration samples", len(readings), ">= 3 orientations with offsets"
        )
    # force rows: f_s = [-R^T g, I] [m; f0]
    A_f, b_f = [], []
    for reading, R in zip(readings, R_world_sensor, strict=True):
        row = [(-R.T @ GRAVITY_WORLD_M_S2)[:, None]]
        if with_offsets:
            row.append(np.eye(3))
        A_f.append(np.hstack(row))
        b_f.append(reading.force_n)
    x_f = np.linalg.lstsq(np.vstack(A_f), np.concatenate(b_f), rcond=None)[0]
    mass = float(x_f[0])
    f0 = x_f[1:4] if with_offsets else np.zeros(3)
    # torque rows: n_s = -[f_hand]x r + n0
    A_n, b_n = [], []
    for reading, R in zip(readings, R_world_sensor, strict=True):
        f_hand = -mass * (R.T @ GRAVITY_WORLD_M_S2)
        row = [-skew(f_hand)]
        if with_offsets:
            row.append(np.eye(3))
        A_n.append(np.hstack(row))
        b_n.append(reading.torque_nm)
    A, b = np.vstack(A_n), np.concatenate(b_n)
    prior = np.zeros(A.shape[1])
    if prior_com_sensor_m is not None:
        prior[:3] = prior_com_sensor_m
    # the correction to the prior along the directions the readings excite
    x_n = prior + np.linalg.lstsq(A, b - A @ prior, rcond=CALIBRATION_RCOND)[0]
    return HandLoad(
        mass_kg=mass,
        com_sensor_m=x_n[:3],
        force_offset_n=f0,
        torque_offset_nm=x_n[3:6] if with_offsets else np.zeros(3),
    )


def model_hand_load(robot: RobotModel, side: Side) -> HandLoad:
    """The hand beyond ``side``'s wrist sensor as the robot model has it, at the
    reference configuration, without offsets.

    The links below the description's ``ft_link``: on the sensor's own joint, the
    inertias Pinocchio keeps on the fixed-joint frames (``ft_link``'s own one sits
    on the fixed-joint frame just above it); below a moving joint (the gripper's),
    that joint's subtree, whose inertias already hold its fixed links.
    """
    model, data = robot.model, robot.model.createData()
    pin.forwardKinematics(model, data, robot.q_reference)
    pin.updateFramePlacements(model, data)
    root = robot.frame_id(robot.description.hands[side].ft_link)
    sensor_joint = model.frames[root].parentJoint
    own = model.frames[root].parentFrame  # the fixed joint carrying ft_link's inertia

    def below(i: int) -> bool:
        while i != 0:
            if i == root:
                return True
            i = model.frames[i].parentFrame
        return False

    mass, moment = 0.0, np.zeros(3)
    for i, frame in enumerate(model.frames):
        if frame.type == pin.FrameType.FIXED_JOINT and frame.parentJoint == sensor_joint:
            if i == own or below(i):
                mass += frame.inertia.mass
                moment += frame.inertia.mass * data.oMf[i].act(frame.inertia.lever)
        elif frame.type == pin.FrameType.JOINT and below(i):
            for j in range(frame.parentJoint, model.njoints):
                if frame.parentJoint in model.supports[j]:
                    inertia = model.inertias[j]
                    mass += inertia.mass
                    moment += inertia.mass * data.oMi[j].act(inertia.lever)
    sensor = data.oMf[robot.frame_id(f"{side}_wrist_ft")]
    com = sensor.actInv(moment / mass) if mass > 0 else np.zeros(3)
    return HandLoad(mass, com, np.zeros(3), np.zeros(3))


def external_wrench_on_hand(
    reading: WristReading, R_world_sensor: np.ndarray, load: HandLoad
) -> np.ndarray:
    """Wrench the object and partner apply to the hand, sensor frame, about the sensor origin.

    Returns ``[f_ext (N), n_ext (N m)]`` (see the module docstring).
    """
    f_hand = -load.mass_kg * (R_world_sensor.T @ GRAVITY_WORLD_M_S2)
    # the same arithmetic on floats (numpy's per-call cost dominates on 3-vectors)
    hx, hy, hz = f_hand.tolist()
    rx, ry, rz = load.com_sensor_m.tolist()
    r_x_f = (ry * hz - rz * hy, rz * hx - rx * hz, rx * hy - ry * hx)  # com x f_hand
    forces = zip(reading.force_n.tolist(), load.force_offset_n.tolist(), (hx, hy, hz), strict=True)
    torques = zip(reading.torque_nm.tolist(), load.torque_offset_nm.tolist(), r_x_f, strict=True)
    f = [-(measured - offset - hand) for measured, offset, hand in forces]
    n = [-(measured - offset - hand) for measured, offset, hand in torques]
    return np.array(f + n)


def shift_wrench(
    wrench_world_at_p: np.ndarray, p_world_from_m: np.ndarray, p_world_to_m: np.ndarray
) -> np.ndarray:
    """Move a world-aligned wrench between points: ``n_to = n + (p_from - p_to) x f``."""
    fx, fy, fz, nx, ny, nz = wrench_world_at_p.tolist()
    dx, dy, dz = (p_world_from_m - p_world_to_m).tolist()
    # n + (p_from - p_to) x f, on floats
    return np.array(
        [fx, fy, fz, nx + (dy * fz - dz * fy), ny + (dz * fx - dx * fz), nz + (dx * fy - dy * fx)]
    )


@dataclass(frozen=True)
class ExternalWrench:
    """The processed wrist wrenches of one tick.

    Attributes:
        hands_world: Side -> external wrench on that hand, world-aligned, about the
            sensor origin [N, N m].
        p_world_sensor_m: Side -> sensor origin, world frame [m].
        at_com: ``h = [f; n]`` at the CoM, world-aligned (eq. 3's wrench) [N, N m].
        p_world_com_m: The CoM the wrench was moved to [m].
        filtered: Side -> the low-pass filtered raw reading (sensor frame, hand
            weight included), as the paper's Fig. 11 shows it.
    """

    hands_world: dict[Side, np.ndarray]
    p_world_sensor_m: dict[Side, np.ndarray]
    at_com: np.ndarray
    p_world_com_m: np.ndarray
    filtered: dict[Side, WristReading]


class WristWrenchEstimator:
    """Filters, compensates and moves the wrist F/T readings to the CoM every tick."""

    def __init__(
        self,
        robot: RobotModel,
        sample_period_s: float,
        cutoff_hz: float = 10.0,
        loads: dict[Side, HandLoad] | None = None,
    ) -> None:
        """
        Args:
            robot: The robot model (sensor frames, CoM).
            sample_period_s: Control period [s].
            cutoff_hz: Low-pass cut-off frequency [Hz].
            loads: Calibrated hands; None until :meth:`calibrate` is called.
        """
        self.robot = robot
        self._data = robot.model.createData()
        self._filters = {side: LowPassFilter(cutoff_hz, sample_period_s, 6) for side in SIDES}
        self._sensor_frames = {side: robot.frame_id(f"{side}_wrist_ft") for side in SIDES}
        self.loads: dict[Side, HandLoad] | None = loads

    def filtered(self, sensors: RobotSensors) -> dict[Side, WristReading]:
        """Low-pass filtered readings of this tick (updates the filters)."""
        out = {}
        for side in SIDES:
            raw = sensors.wrists[side]
            y = self._filters[side](np.concatenate([raw.force_n, raw.torque_nm]))
            out[side] = WristReading(force_n=y[:3], torque_nm=y[3:])
        return out

    def sensor_rotations(self, q: np.ndarray) -> dict[Side, np.ndarray]:
        """World orientation of each sensor frame at ``q`` (updates internal kinematics)."""
        pin.framesForwardKinematics(self.robot.model, self._data, q)
        return {
            side: self._data.oMf[fid].rotation.copy() for side, fid in self._sensor_frames.items()
        }

    def calibrate(
        self, samples: Sequence[RobotSensors], with_offsets: bool = False
    ) -> dict[Side, HandLoad]:
        """Calibrate both hands from static samples with empty hands (filtered first)."""
        per_side: dict[Side, tuple[list[WristReading], list[np.ndarray]]] = {
            s: ([], []) for s in SIDES
        }
        for sample in samples:
            readings = self.filtered(sample)
            rotations = self.sensor_rotations(sample.q)
            for side in SIDES:
                per_side[side][0].append(readings[side])
                per_side[side][1].append(rotations[side])
        self.loads = {
            side: calibrate_hand_load(
                r,
                R,
                with_offsets=with_offsets,
                prior_com_sensor_m=model_hand_load(self.robot, side).com_sensor_m,
            )
            for side, (r, R) in per_side.items()
        }
        return self.loads

    def update(self, sensors: RobotSensors) -> ExternalWrench:
        """Process one tick of readings into the external wrench at the CoM."""
        if self.loads is None:
            raise InvalidValueError(
                "WristWrenchEstimator.loads", None, "calibrated hand loads (call calibrate)"
            )
        readings = self.filtered(sensors)
        model, data = self.robot.model, self._data
        pin.forwardKinematics(model, data, sensors.q)
        # the CoM and the two sensor frames from those placements (centerOfMass(q) and
        # framesForwardKinematics would each run the pass again, or place every frame)
        p_com = np.array(pin.centerOfMass(model, data, pin.KinematicLevel.POSITION, False))
        hands, points = {}, {}
        h = np.zeros(6)
        for side in SIDES:
            T = pin.updateFramePlacement(model, data, self._sensor_frames[side])
            local = external_wrench_on_hand(readings[side], T.rotation, self.loads[side])
            world = np.concatenate([T.rotation @ local[:3], T.rotation @ local[3:]])
            hands[side] = world
            points[side] = T.translation.copy()
            h += shift_wrench(world, T.translation, p_com)
        return ExternalWrench(
            hands_world=hands,
            p_world_sensor_m=points,
            at_com=h,
            p_world_com_m=p_com,
            filtered=readings,
        )
