"""One tick of Pinocchio work: the kinematic and dynamic terms every task and constraint reads.

:class:`KinematicState` runs Pinocchio once per control tick at ``(q, v)`` and
caches what the whole-body QP needs: the joint-space inertia ``H`` and the
nonlinear effects ``C qd + tau_g`` of eq. 38, the frame Jacobians ``J_e`` of
eq. 27 and the drift terms ``Jd_e qd`` of eq. 28 (the acceleration a frame has
when ``qdd = 0``). Tasks and constraints never call Pinocchio themselves.

Per tick, Pinocchio computes ``H``, the nonlinear effects, the joint Jacobian
of the whole model and its time derivative (world axes, at the world origin)
and the CoM terms; the frames' Jacobians, velocities and drifts are then
shifted to the frame origins by one compiled call (:func:`_frames_world`) for
all the frames the previous tick read, each frame's pose placed from its
parent joint's. A frame read for the first time is computed on its own.
The CoM's drift comes from the joints' accelerations at ``qdd = 0`` that the
first pass leaves in ``data.a``. :meth:`KinematicState.update_dynamics` runs
the Pinocchio passes alone (the fast tick's plan, :mod:`cocarry.wbc.plan`,
places its frames itself from ``data``).

Conventions: every frame Jacobian is expressed at the frame origin with world
axes (``LOCAL_WORLD_ALIGNED``): rows 0-2 give the linear velocity of the origin
in the world frame [m/s], rows 3-5 the angular velocity in the world frame
[rad/s]. Drift terms are *classical* accelerations (the second derivative of
the origin's world position [m/s^2] and the angular acceleration [rad/s^2]).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numba
import numpy as np
import pinocchio as pin

from cocarry.robot import RobotModel
from cocarry.spatial import cross, skew


@numba.njit(cache=True)
def log3(R):  # pragma: no cover
    """Rotation vector (axis times angle, angle in [0, pi]) of a rotation matrix [rad].

    Compiled, so that the tasks' and holds' compiled residuals can use it. The
    angle is ``atan2(sin, cos)`` from the skew and trace parts (accurate over
    the whole range); near pi the axis comes from the symmetric part
    ``(R + R^T) / 2 = cos I + (1 - cos) a a^T``, its sign from the skew part.
    """
    out = np.empty(3)
    wx, wy, wz = R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]  # 2 sin(angle) axis
    c = min(max(0.5 * (R[0, 0] + R[1, 1] + R[2, 2] - 1.0), -1.0), 1.0)
    s = 0.5 * np.sqrt(wx * wx + wy * wy + wz * wz)
    angle = np.arctan2(s, c)
    if c > -0.9:
        # angle / (2 sin(angle)), its series below 1e-4 rad.
        k = 0.5 + angle * angle / 12.0 if angle < 1e-4 else 0.5 * angle / s
        out[0], out[1], out[2] = k * wx, k * wy, k * wz
        return out
    i = 0
    if R[1, 1] > R[i, i]:
        i = 1
    if R[2, 2] > R[i, i]:
        i = 2
    one_c = 1.0 - c
    a_i = np.sqrt(max((R[i, i] - c) / one_c, 0.0))
    for j in range(3):
        out[j] = a_i if j == i else (R[i, j] + R[j, i]) / (2.0 * one_c * a_i)
    if out[0] * wx + out[1] * wy + out[2] * wz < 0.0:
        angle = -angle
    for j in range(3):
        out[j] *= angle
    return out


class FrameKinematics:
    """Pose, velocity, Jacobian and drift of one operational frame at the current tick.

    Read-only by convention (built once per tick and shared by every task and
    constraint that reads the frame; a plain slotted class because it is built
    several times per 5 ms tick).

    Attributes:
        p_world_frame: Origin of the frame in the world [m].
        R_world_frame: Orientation of the frame in the world.
        velocity: Spatial velocity ``[v; omega]`` of the origin, world axes [m/s, rad/s].
        J: Jacobian (6 x nv), ``velocity = J @ qd`` (eq. 27), world axes.
        drift: Classical acceleration at ``qdd = 0``, ``Jd @ qd`` (eq. 28)
            [m/s^2, rad/s^2], world axes.
    """

    __slots__ = ("J", "R_world_frame", "drift", "p_world_frame", "velocity")

    def __init__(
        self,
        p_world_frame: np.ndarray,
        R_world_frame: np.ndarray,
        velocity: np.ndarray,
        J: np.ndarray,
        drift: np.ndarray,
    ) -> None:
        self.p_world_frame = p_world_frame
        self.R_world_frame = R_world_frame
        self.velocity = velocity
        self.J = J
        self.drift = drift

    @property
    def T_world_frame(self) -> pin.SE3:
        """Pose of the frame in the world [m, -] (a new SE3 at every access)."""
        return pin.SE3(self.R_world_frame, self.p_world_frame)

    def offset(self, T_frame_point: pin.SE3) -> FrameKinematics:
        """Kinematics of a frame rigidly attached to this one (e.g. the held object's frame)."""
        R = self.R_world_frame
        r_world = R @ T_frame_point.translation
        omega = self.velocity[3:]
        J = self.J.copy()
        J[:3] -= skew(r_world) @ self.J[3:]
        velocity = self.velocity.copy()
        velocity[:3] += cross(omega, r_world)
        drift = self.drift.copy()
        drift[:3] += cross(self.drift[3:], r_world) + cross(omega, cross(omega, r_world))
        return FrameKinematics(
            self.p_world_frame + r_world, R @ T_frame_point.rotation, velocity, J, drift
        )


@numba.njit(cache=True)
def _frames_world(J0, dJ0, v, Ts, masks):  # pragma: no cover
    """Jacobians (27), velocities and drifts (28) of frames at their origins, world axes.

    ``J0`` and ``dJ0`` are Pinocchio's joint Jacobian of the whole model at the
    world origin (world axes, ``data.J``) and its time derivative (``data.dJ``);
    ``Ts`` the frames' homogeneous poses; ``masks[f]`` the columns of the joints
    that support frame ``f``. On those columns ``J_lin = J0_lin + J0_ang x p``
    (``p``: the frame origin), ``velocity = J v``; the spatial acceleration at
    the world origin at ``qdd = 0`` is ``a0 = dJ0 v``, so the origin's classical
    acceleration is ``a0_lin + alpha x p + omega x v_p`` and the drift
    ``[a0_lin + alpha x p + omega x v_p; alpha]``.
    Returns ``(J, velocity, drift, p, R)`` stacked over the frames (k x 6 x nv,
    k x 6, k x 6, k x 3, k x 3 x 3); ``Ts`` (at least k x 4 x 4) may be longer
    than ``masks`` (padding).
    """
    k, nv = masks.shape[0], v.size
    J = np.zeros((k, 6, nv))
    vel = np.zeros((k, 6))
    drift = np.zeros((k, 6))
    P = np.empty((k, 3))
    R = np.empty((k, 3, 3))
    a0 = np.zeros(6)
    for f in range(k):
        T = Ts[f]
        px, py, pz = T[0, 3], T[1, 3], T[2, 3]
        for i in range(3):
            P[f, i] = T[i, 3]
            for j in range(3):
                R[f, i, j] = T[i, j]
        a0[:] = 0.0
        for c in range(nv):
            if not masks[f, c]:
                continue
            wx, wy, wz = J0[3, c], J0[4, c], J0[5, c]
            J[f, 0, c] = J0[0, c] + wy * pz - wz * py
            J[f, 1, c] = J0[1, c] + wz * px - wx * pz
            J[f, 2, c] = J0[2, c] + wx * py - wy * px
            J[f, 3, c] = wx
            J[f, 4, c] = wy
            J[f, 5, c] = wz
            vc = v[c]
            for i in range(6):
                vel[f, i] += J[f, i, c] * vc
                a0[i] += dJ0[i, c] * vc
        ax, ay, az = a0[3], a0[4], a0[5]
        ox, oy, oz = vel[f, 3], vel[f, 4], vel[f, 5]
        vx, vy, vz = vel[f, 0], vel[f, 1], vel[f, 2]
        drift[f, 0] = a0[0] + (ay * pz - az * py) + (oy * vz - oz * vy)
        drift[f, 1] = a0[1] + (az * px - ax * pz) + (oz * vx - ox * vz)
        drift[f, 2] = a0[2] + (ax * py - ay * px) + (ox * vy - oy * vx)
        drift[f, 3] = ax
        drift[f, 4] = ay
        drift[f, 5] = az
    return J, vel, drift, P, R


@dataclass(slots=True)
class ComKinematics:
    """Centre of mass at the current tick (read-only by convention, built every tick).

    Attributes:
        p_world_com: CoM position [m].
        v_world_com: CoM velocity [m/s].
        J: CoM Jacobian (3 x nv).
        drift: CoM acceleration at ``qdd = 0`` [m/s^2].
    """

    p_world_com: np.ndarray
    v_world_com: np.ndarray
    J: np.ndarray
    drift: np.ndarray


class KinematicState:
    """The robot's state at one tick and everything Pinocchio computes from it.

    Call :meth:`update` once per tick; the getters then read cached values.
    Frames are addressed by cocarry names (resolved once through the robot).

    Attributes:
        q: Configuration [m, -, rad] (Pinocchio layout, quaternion x, y, z, w).
        v: Generalised velocity [m/s, rad/s] (base twist in the base frame).
        H: Joint-space inertia matrix (nv x nv), symmetric [kg, kg m, kg m^2].
        nle: Nonlinear effects ``C qd + tau_g`` of eq. 38 [N, N m].
    """

    def __init__(self, robot: RobotModel) -> None:
        self.robot = robot
        self.model = robot.model
        self.data = robot.model.createData()
        nv = self.model.nv
        self.q = robot.q_reference.copy()
        self.v = np.zeros(nv)
        self.H = np.zeros((nv, nv))
        self.nle = np.zeros(nv)
        self._frame_ids: dict[str, int] = {}
        self._supports: dict[str, np.ndarray] = {}
        self._stacked_supports: dict[tuple[str, ...], np.ndarray] = {}
        self._frames: dict[str, FrameKinematics] = {}
        self._batch: tuple[str, ...] = ()
        self._batch_masks = np.zeros((0, nv), dtype=bool)
        self._batch_ids: tuple[int, ...] = ()
        self._com: ComKinematics | None = None

    def frame_id(self, name: str) -> int:
        """Pinocchio id of a frame, resolved once (unknown names list the valid ones)."""
        fid = self._frame_ids.get(name)
        if fid is None:
            fid = self._frame_ids[name] = self.robot.frame_id(name)
        return fid

    def support_mask(self, name: str) -> np.ndarray:
        """Columns of ``qd`` that move a frame: its parent joint's supporting joints (nv,)."""
        mask = self._supports.get(name)
        if mask is None:
            model = self.model
            mask = np.zeros(model.nv, dtype=bool)
            for j in model.supports[model.frames[self.frame_id(name)].parentJoint]:
                joint = model.joints[j]
                if joint.nv > 0:
                    mask[joint.idx_v : joint.idx_v + joint.nv] = True
            self._supports[name] = mask
        return mask

    def support_masks(self, names: tuple[str, ...]) -> np.ndarray:
        """:meth:`support_mask` of several frames, stacked (k x nv; made once per tuple)."""
        masks = self._stacked_supports.get(names)
        if masks is None:
            masks = np.array([self.support_mask(n) for n in names]).reshape(len(names), -1)
            self._stacked_supports[names] = masks
        return masks

    def update(self, q: np.ndarray, v: np.ndarray) -> None:
        """Run Pinocchio at ``(q, v)``: inertia, nonlinear effects, Jacobians, drifts.

        The frames read at the previous tick are computed here in one batch;
        others on first use.
        """
        names = tuple(self._frames)
        self.update_dynamics(q, v)
        if names:
            if names != self._batch:
                self._batch = names
                self._batch_masks = self.support_masks(names)
                self._batch_ids = tuple([self.frame_id(n) for n in names])
            frames = self._compute(self._batch_ids, self._batch_masks)
            self._frames = dict(zip(names, frames, strict=True))

    def update_dynamics(self, q: np.ndarray, v: np.ndarray) -> None:
        """:meth:`update` without the frames' batch: every frame is computed on first use.

        (The fast tick's plan places its frames itself, from ``data``.)
        """
        model, data = self.model, self.data
        self.q = np.array(q, dtype=float)
        self.v = np.array(v, dtype=float)
        # One pass for H (full symmetric in Pinocchio 4), C qd + tau_g, joint and CoM Jacobians.
        pin.computeAllTerms(model, data, self.q, self.v)
        self.H = data.M
        self.nle = data.nle
        # The joint Jacobian and its time derivative at the world origin, for the frames.
        pin.computeJointJacobiansTimeVariation(model, data, self.q, self.v)
        # computeAllTerms leaves the joints' accelerations at qdd = 0 (the drifts of
        # eq. 28) in data.a: the CoM's position, velocity and drift from the stored
        # kinematics, without another pass.
        pin.centerOfMass(model, data, pin.ACCELERATION, False)
        self._com = None
        self._frames = {}

    def _compute(self, frame_ids: tuple[int, ...], masks: np.ndarray) -> list[FrameKinematics]:
        model, data = self.model, self.data
        # Each frame placed from its parent joint's placement.
        place = pin.updateFramePlacement
        # Stacked (k x 4 x 4), as the plan's (cocarry.wbc.plan): one compilation.
        Ts = np.empty((len(frame_ids), 4, 4))
        for i, fid in enumerate(frame_ids):
            Ts[i] = place(model, data, fid).homogeneous
        J, vel, drift, P, R = _frames_world(data.J, data.dJ, self.v, Ts, masks)
        return [FrameKinematics(P[i], R[i], vel[i], J[i], drift[i]) for i in range(len(Ts))]

    def frame(self, name: str) -> FrameKinematics:
        """Kinematics of a frame at the current tick (computed on first use, then cached)."""
        cached = self._frames.get(name)
        if cached is not None:
            return cached
        (kin,) = self._compute((self.frame_id(name),), self.support_mask(name)[None, :])
        self._frames[name] = kin
        return kin

    def frames(self, names: Sequence[str]) -> list[FrameKinematics]:
        """Kinematics of several frames (:meth:`frame`); those not cached yet in one batch."""
        missing = tuple(dict.fromkeys(n for n in names if n not in self._frames))
        if missing:
            ids = tuple([self.frame_id(n) for n in missing])
            computed = self._compute(ids, self.support_masks(missing))
            self._frames.update(zip(missing, computed, strict=True))
        return [self._frames[n] for n in names]

    def com(self) -> ComKinematics:
        """CoM position, velocity, Jacobian and drift at the current tick."""
        if self._com is None:
            data = self.data  # computed by update()
            self._com = ComKinematics(
                data.com[0].copy(), data.vcom[0].copy(), data.Jcom.copy(), data.acom[0].copy()
            )
        return self._com
