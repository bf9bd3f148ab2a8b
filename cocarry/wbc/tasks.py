"""Reusable objectives of the whole-body QP (paper Sec. V-B and V-C).

Each task is a small object holding its gains, weights and current reference;
:meth:`Task.cost` turns it into a :class:`~cocarry.wbc.qp.CostTerm` for the tick.
Operational-space tasks minimise the residual of eq. 29,

    || K (e_des - e) + B (ed_des - ed) + edd_des - (J qdd + Jd qd) ||^2,

which is the set-point objective (30) when ``ed_des = edd_des = 0``. Gains are
per axis; ``B = 2 sqrt(K)`` (critical damping) unless given.
"""

from __future__ import annotations

import abc
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Literal

import numba
import numpy as np
import pinocchio as pin

from cocarry.errors import InvalidValueError, require_choice
from cocarry.wbc.kinematics import FrameKinematics, KinematicState, log3
from cocarry.wbc.qp import CostTerm, QpLayout

FrameMode = Literal["pose", "position", "orientation"]
FRAME_MODES: tuple[FrameMode, ...] = ("pose", "position", "orientation")


def _per_axis(name: str, value: float | Sequence[float], n: int) -> np.ndarray:
    arr = np.broadcast_to(np.asarray(value, dtype=float), (n,)).copy()
    if not np.all(np.isfinite(arr)) or np.any(arr < 0):
        raise InvalidValueError(name, value, f"a finite number >= 0 or {n} of them")
    return arr


@dataclass(frozen=True)
class TaskGains:
    """Gains and weights of an operational-space or joint task (eq. 29, 30, 33).

    Attributes:
        stiffness: ``K`` per axis [1/s^2] (one number or one per axis).
        damping: ``B`` per axis [1/s]; None means ``2 sqrt(K)`` (critically damped).
        weight: Task weight ``w`` per axis [-] (one number or one per axis).
    """

    stiffness: float | tuple[float, ...] = 100.0
    damping: float | tuple[float, ...] | None = None
    weight: float | tuple[float, ...] = 1.0

    def __post_init__(self) -> None:
        for name in ("stiffness", "damping", "weight"):
            value = getattr(self, name)
            if value is None:
                continue
            arr = np.asarray(value, dtype=float)
            if arr.ndim > 1 or not np.all(np.isfinite(arr)) or np.any(arr < 0):
                raise InvalidValueError(name, value, "a finite number >= 0, or one per axis")

    def resolve(self, n: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(K, B, w)`` as arrays of length ``n``."""
        K = _per_axis("stiffness", self.stiffness, n)
        B = 2.0 * np.sqrt(K) if self.damping is None else _per_axis("damping", self.damping, n)
        return K, B, _per_axis("weight", self.weight, n)


@dataclass(frozen=True)
class PoseReference:
    """Desired trajectory of a frame at one instant (eq. 29); zeros make it a set-point (30).

    Attributes:
        T_world_target: Desired pose in the world [m, -].
        velocity: Desired ``[v; omega]`` of the origin, world axes [m/s, rad/s].
        acceleration: Desired ``[a; alpha]``, world axes [m/s^2, rad/s^2].
    """

    T_world_target: pin.SE3
    velocity: np.ndarray = field(default_factory=lambda: np.zeros(6))
    acceleration: np.ndarray = field(default_factory=lambda: np.zeros(6))
    p_world_target: np.ndarray = field(init=False, repr=False, compare=False)
    """Desired position [m] (converted once: every SE3 attribute access copies)."""
    R_world_target: np.ndarray = field(init=False, repr=False, compare=False)
    """Desired orientation (converted once)."""

    def __post_init__(self) -> None:
        object.__setattr__(self, "velocity", np.asarray(self.velocity, dtype=float))
        object.__setattr__(self, "acceleration", np.asarray(self.acceleration, dtype=float))
        object.__setattr__(self, "p_world_target", self.T_world_target.translation)
        # C order, as the plan's (cocarry.wbc.plan): one compilation of the residual kernel.
        R = np.ascontiguousarray(self.T_world_target.rotation)
        object.__setattr__(self, "R_world_target", R)

    def as_set_point(self) -> PoseReference:
        """The same pose with zero velocity and acceleration (eq. 30)."""
        return PoseReference(self.T_world_target)


@dataclass(frozen=True)
class PointReference:
    """Desired trajectory of a point (the CoM) at one instant.

    Attributes:
        position: Desired position in the world [m].
        velocity: Desired velocity [m/s].
        acceleration: Desired acceleration [m/s^2].
    """

    position: np.ndarray
    velocity: np.ndarray = field(default_factory=lambda: np.zeros(3))
    acceleration: np.ndarray = field(default_factory=lambda: np.zeros(3))

    def __post_init__(self) -> None:
        for name in ("position", "velocity", "acceleration"):
            object.__setattr__(self, name, np.asarray(getattr(self, name), dtype=float))

    def as_set_point(self) -> PointReference:
        """The same position with zero velocity and acceleration (eq. 30)."""
        return PointReference(self.position)


class Task(abc.ABC):
    """A weighted least-squares objective on ``x = [qdd; lambda]``.

    Attributes:
        name: Unique task name (appears in the problem's cost terms).
    """

    name: str

    @abc.abstractmethod
    def cost(self, kin: KinematicState, layout: QpLayout) -> CostTerm:
        """The task's cost term at the current tick."""


_ROWS: dict[FrameMode, slice] = {
    "pose": slice(0, 6),
    "position": slice(0, 3),
    "orientation": slice(3, 6),
}


@numba.njit(cache=True)
def _rotation_error(R_target, R):  # pragma: no cover
    """``log3(R_target R^T)``: orientation error in world axes [rad]."""
    E = np.empty((3, 3))
    for i in range(3):
        for j in range(3):
            E[i, j] = R_target[i, 0] * R[j, 0] + R_target[i, 1] * R[j, 1] + R_target[i, 2] * R[j, 2]
    return log3(E)


UPRIGHT_OWN_YAW = 1
"""A frame task's orientation target: the frame level, with its own yaw."""
UPRIGHT_HEADING = 2
"""A frame task's orientation target: the frame level, with its reference's yaw."""
UPRIGHT_MODES = (0, UPRIGHT_OWN_YAW, UPRIGHT_HEADING)


@numba.njit(cache=True)
def _upright(R):  # pragma: no cover
    """The rotation about the world z axis with the yaw of ``R`` (no roll, no pitch)."""
    yaw = np.arctan2(R[1, 0], R[0, 0])
    c, s = np.cos(yaw), np.sin(yaw)
    U = np.zeros((3, 3))
    U[0, 0], U[0, 1], U[1, 0], U[1, 1], U[2, 2] = c, -s, s, c, 1.0
    return U


@numba.njit(cache=True)
def _pose_residual(
    p_ref, R_ref, v_ref, a_ref, p, R, vel, drift, K, B, lo, hi, upright
):  # pragma: no cover
    """Rows ``lo:hi`` of eq. 29 for a frame, ``K e + B (v_ref - v) + a_ref - drift``.

    ``e = [p_ref - p; log3(R_ref R^T)]`` [m, rad]; ``K`` and ``B`` hold the gains
    of those rows only [1/s^2, 1/s]; result [m/s^2, rad/s^2]. ``upright`` (one of
    :data:`UPRIGHT_MODES`): 1, the target is the frame itself held level, ``p_ref =
    p`` and ``R_ref`` the frame's yaw alone (:func:`_upright`); 2, held level with the
    reference's yaw; 0, the reference as it is.
    """
    err = np.zeros(6)
    if lo < 3 and upright == 0:
        for i in range(3):
            err[i] = p_ref[i] - p[i]
    if hi > 3:
        if upright == 1:
            R_target = _upright(R)
        elif upright == 2:
            R_target = _upright(R_ref)
        else:
            R_target = R_ref
        err[3:] = _rotation_error(R_target, R)
    b = np.empty(hi - lo)
    for i in range(lo, hi):
        b[i - lo] = K[i - lo] * err[i] + B[i - lo] * (v_ref[i] - vel[i]) + a_ref[i] - drift[i]
    return b


@numba.njit(cache=True)
def _point_residual(K, B, p_ref, v_ref, a_ref, p, v, drift):  # pragma: no cover
    """eq. 29 for a point (the CoM): ``K (p_ref - p) + B (v_ref - v) + a_ref - drift`` [m/s^2]."""
    b = np.empty(3)
    for i in range(3):
        b[i] = K[i] * (p_ref[i] - p[i]) + B[i] * (v_ref[i] - v[i]) + a_ref[i] - drift[i]
    return b


def _frame_residual(
    kin_frame: FrameKinematics,
    ref: PoseReference,
    K: np.ndarray,
    B: np.ndarray,
    mode: FrameMode,
    upright: int = 0,
) -> np.ndarray:
    """Desired minus drift acceleration of eq. 29 for a frame task [m/s^2, rad/s^2].

    ``K`` and ``B`` hold the gains of the task's rows only (6, or 3 for the
    position or orientation rows), and so does the result.
    """
    rows = _ROWS[mode]
    return _pose_residual(
        ref.p_world_target,
        ref.R_world_target,
        ref.velocity,
        ref.acceleration,
        kin_frame.p_world_frame,
        kin_frame.R_world_frame,
        kin_frame.velocity,
        kin_frame.drift,
        K,
        B,
        rows.start,
        rows.stop,
        upright,
    )


class FrameTask(Task):
    """Tracking (29) or set-point (30) task on an operational frame.

    The frame is a cocarry frame (sole, grasp, surface, torso), or a frame
    rigidly attached to one (``T_frame_point``, e.g. the held object's frame).
    ``mode`` selects the position rows, the orientation rows or both; the
    orientation error is ``log3(R_des R^T)`` in world axes [rad]. With
    ``upright`` the task has no reference of its own: it holds the frame level,
    its yaw free (``R_des`` = the frame's yaw alone, zero velocity and
    acceleration; e.g. the torso). With ``heading`` it holds the frame level with
    the yaw of its reference, which the caller sets every tick (e.g. the pelvis
    facing the feet: a yaw moment at the hands then turns no floating base).
    """

    def __init__(
        self,
        name: str,
        frame: str,
        gains: TaskGains,
        mode: FrameMode = "pose",
        T_frame_point: pin.SE3 | None = None,
        upright: bool = False,
        heading: bool = False,
    ) -> None:
        self.name = name
        self.frame = frame
        self.mode: FrameMode = require_choice("frame task mode", mode, FRAME_MODES)  # type: ignore[assignment]
        self.K, self.B, self.w = gains.resolve(6)
        self.T_frame_point = T_frame_point
        self.upright = UPRIGHT_HEADING if heading else (UPRIGHT_OWN_YAW if upright else 0)
        """0: the reference as it is; :data:`UPRIGHT_OWN_YAW`, :data:`UPRIGHT_HEADING`."""
        self.reference: PoseReference | None = None
        self._rows = _ROWS[self.mode]
        self._K, self._B, self._w = self.K[self._rows], self.B[self._rows], self.w[self._rows]
        self._still = PoseReference(pin.SE3.Identity())  # zero velocity and acceleration

    def kinematics(self, kin: KinematicState) -> FrameKinematics:
        """The task frame's kinematics (offset applied)."""
        base = kin.frame(self.frame)
        return base if self.T_frame_point is None else base.offset(self.T_frame_point)

    def set_reference(self, reference: PoseReference) -> None:
        """Set the desired trajectory sample for the next ticks."""
        self.reference = reference

    def cost(self, kin: KinematicState, layout: QpLayout) -> CostTerm:
        frame = self.kinematics(kin)
        ref = self.reference
        if ref is None:
            ref = self._still if self.upright else PoseReference(frame.T_world_frame)
        b = _frame_residual(frame, ref, self._K, self._B, self.mode, self.upright)
        return CostTerm(self.name, frame.J[self._rows], b, self._w)


class ComTask(Task):
    """Tracking (29) or set-point (30) task on the centre of mass."""

    def __init__(self, gains: TaskGains, name: str = "com") -> None:
        self.name = name
        self.K, self.B, self.w = gains.resolve(3)
        self.reference: PointReference | None = None

    def set_reference(self, reference: PointReference) -> None:
        """Set the desired CoM trajectory sample."""
        self.reference = reference

    def cost(self, kin: KinematicState, layout: QpLayout) -> CostTerm:
        com = kin.com()
        ref = self.reference or PointReference(com.p_world_com)
        b = _point_residual(
            self.K,
            self.B,
            ref.position,
            ref.velocity,
            ref.acceleration,
            com.p_world_com,
            com.v_world_com,
            com.drift,
        )
        return CostTerm(self.name, com.J, b, self.w)


class PostureTask(Task):
    """Posture task (33): joint set-point ``q_des`` with zero velocity and acceleration.

    Acts on the actuated joints only (the floating base is left to the other tasks).
    """

    def __init__(self, gains: TaskGains, nv: int, q_des: np.ndarray, name: str = "posture") -> None:
        self.name = name
        n_joints = nv - 6
        self.K, self.B, self.w = gains.resolve(n_joints)
        self.q_des = np.array(q_des, dtype=float)
        self._A = np.eye(n_joints)
        self._model: pin.Model | None = None
        self._scalar_joints = False

    def set_reference(self, q_des: np.ndarray) -> None:
        """Set the desired configuration (full ``q``, base part ignored) [m, -, rad]."""
        self.q_des = np.array(q_des, dtype=float)

    def cost(self, kin: KinematicState, layout: QpLayout) -> CostTerm:
        if kin.model is not self._model:
            self._model, self._scalar_joints = kin.model, _scalar_joints(kin.model)
        if self._scalar_joints:  # then the joints' part of the difference is q_des - q
            err = self.q_des[7:] - kin.q[7:]
        else:
            err = pin.difference(kin.model, kin.q, self.q_des)[6:]
        b = self.K * err
        b -= self.B * kin.v[6:]
        return CostTerm(self.name, self._A, b, self.w, columns_start=6, diagonal=True)


def _scalar_joints(model: pin.Model) -> bool:
    """True for a free-flyer base and joints with one coordinate per velocity.

    (Revolute or prismatic, not continuous: ``pin.difference`` of those joints is
    then ``q1 - q0``.)
    """
    joints = list(model.joints)
    if len(joints) < 2 or joints[1].nq != 7 or joints[1].nv != 6:
        return False
    return all(j.nq == 1 and j.nv == 1 for j in joints[2:])


class ForceRegularisationTask(Task):
    """``||lambda||^2`` (eq. 35), weighted; it also picks one force split among the feet."""

    def __init__(self, weight: float, name: str = "force_regularisation") -> None:
        self.name = name
        self.weight = float(weight)
        self._terms: dict[tuple[int, int], CostTerm] = {}

    def cost(self, kin: KinematicState, layout: QpLayout) -> CostTerm:
        key = (layout.nv, layout.n_lambda)
        term = self._terms.get(key)
        if term is None:  # the term depends on the sizes only: built once per layout
            n = layout.n_lambda
            # eq. 35 has no 1/2: weight 2 w in the 0.5-scaled form.
            w = np.full(n, 2.0 * self.weight)
            term = CostTerm(self.name, np.eye(n), np.zeros(n), w, layout.nv, diagonal=True)
            self._terms[key] = term
        return term
