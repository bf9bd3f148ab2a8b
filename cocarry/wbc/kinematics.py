"""One tick of Pinocchio work: the kinematic and dynamic terms every task and constraint reads.

:class:`KinematicState` runs Pinocchio once per control tick at ``(q, v)`` and
caches what the whole-body QP needs: the joint-space inertia ``H`` and the
nonlinear effects ``C qd + tau_g`` of eq. 38, the frame Jacobians ``J_e`` of
eq. 27 and the drift terms ``Jd_e qd`` of eq. 28 (the acceleration a frame has
when ``qdd = 0``). Tasks and constraints never call Pinocchio themselves.

Conventions: every frame Jacobian is expressed at the frame origin with world
axes (``LOCAL_WORLD_ALIGNED``): rows 0-2 give the linear velocity of the origin
in the world frame [m/s], rows 3-5 the angular velocity in the world frame
[rad/s]. Drift terms are *classical* accelerations (the second derivative of
the origin's world position [m/s^2] and the angular acceleration [rad/s^2]).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from cocarry.robot import RobotModel

_LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED


def cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Cross product of two 3-vectors (``np.cross`` is slow on small arrays)."""
    ax, ay, az = a.tolist()
    bx, by, bz = b.tolist()
    return np.array([ay * bz - az * by, az * bx - ax * bz, ax * by - ay * bx])


def skew(p: np.ndarray) -> np.ndarray:
    """Cross-product matrix: ``skew(p) @ u == np.cross(p, u)``."""
    x, y, z = p.tolist()
    return np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])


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


@dataclass(frozen=True)
class ComKinematics:
    """Centre of mass at the current tick.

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
        self._zero = np.zeros(nv)
        self._frame_ids: dict[str, int] = {}
        self._frames: dict[str, FrameKinematics] = {}
        self._com: ComKinematics | None = None

    def frame_id(self, name: str) -> int:
        """Pinocchio id of a frame, resolved once (unknown names list the valid ones)."""
        fid = self._frame_ids.get(name)
        if fid is None:
            fid = self._frame_ids[name] = self.robot.frame_id(name)
        return fid

    def update(self, q: np.ndarray, v: np.ndarray) -> None:
        """Run Pinocchio at ``(q, v)``: inertia, nonlinear effects, Jacobians, drifts."""
        model, data = self.model, self.data
        self.q = np.array(q, dtype=float)
        self.v = np.array(v, dtype=float)
        # One pass for H (full symmetric in Pinocchio 4), C qd + tau_g, joint and CoM Jacobians.
        pin.computeAllTerms(model, data, self.q, self.v)
        self.H = data.M
        self.nle = data.nle
        # Kinematics with qdd = 0: data.a then holds the drift accelerations of eq. 28.
        pin.forwardKinematics(model, data, self.q, self.v, self._zero)
        pin.updateFramePlacements(model, data)
        self._frames.clear()
        self._com = None

    def frame(self, name: str) -> FrameKinematics:
        """Kinematics of a frame at the current tick (computed on first use, then cached)."""
        cached = self._frames.get(name)
        if cached is not None:
            return cached
        model, data = self.model, self.data
        fid = self.frame_id(name)
        # J and the homogeneous matrix are fresh arrays; the 6-vectors are views of
        # temporaries and are copied.
        T = data.oMf[fid].homogeneous
        kin = FrameKinematics(
            T[:3, 3],
            T[:3, :3],
            pin.getFrameVelocity(model, data, fid, _LWA).vector.copy(),
            pin.getFrameJacobian(model, data, fid, _LWA),
            pin.getFrameClassicalAcceleration(model, data, fid, _LWA).vector.copy(),
        )
        self._frames[name] = kin
        return kin

    def com(self) -> ComKinematics:
        """CoM position, velocity, Jacobian and drift at the current tick."""
        if self._com is None:
            data = self.data
            pin.centerOfMass(self.model, data, pin.KinematicLevel.ACCELERATION, False)
            self._com = ComKinematics(
                data.com[0].copy(), data.vcom[0].copy(), data.Jcom.copy(), data.acom[0].copy()
            )
        return self._com
