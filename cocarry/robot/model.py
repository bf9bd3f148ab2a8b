"""The controllers' model of a robot: a Pinocchio model built from a description.

:class:`RobotModel` is the one place where URDF link names are resolved. It adds
cocarry's operational frames (soles, grasp frames, wrist F/T frames, body
surfaces, torso, and ``base`` on the floating base) to the Pinocchio model, so
controllers address frames by cocarry names, and it holds the reference
configuration with the soles on the ground.

Pinocchio conventions are kept as they are: ``q = [p_world_base (3),
quat_world_base (x, y, z, w), joint angles]``, ``v = [base linear velocity in the
base frame, base angular velocity in the base frame, joint velocities]``.
"""

from __future__ import annotations

import functools

import numpy as np
import pinocchio as pin

from cocarry.errors import UnknownNameError
from cocarry.robot import assets
from cocarry.robot.description import SIDES, FrameSpec, RobotDescription
from cocarry.robot.robots import get_description

BASE_FRAME = "base"
"""Operational frame on the floating base, at its joint (the pose ``q[:7]``): the
root link (the pelvis) of any robot, without a description entry."""


class RobotModel:
    """Pinocchio model, operational frames and reference posture of one robot.

    Attributes:
        description: The robot description the model was built from.
        model: The Pinocchio model (free-flyer root), with cocarry's frames added.
        data: A Pinocchio data for ``model``; controllers may keep their own.
        q_reference: Reference configuration: the description's posture, base
            placed so that both soles lie on the plane z = 0 [m, rad].
        mass_kg: Total mass [kg].
    """

    def __init__(self, description: RobotDescription) -> None:
        self.description = description
        urdf = assets.robot_file(description.urdf)
        self.model: pin.Model = pin.buildModelFromUrdf(str(urdf), pin.JointModelFreeFlyer())
        self.model.armature[6:] = description.armature_kg_m2
        _balance_inertias(self.model)
        self._frame_ids: dict[str, int] = {}
        for name, spec in description.operational_frames().items():
            self._add_frame(name, spec)
        root = pin.Frame(BASE_FRAME, 1, 0, pin.SE3.Identity(), pin.FrameType.OP_FRAME)
        self.model.addFrame(root, False)
        self.data: pin.Data = self.model.createData()
        self._pose_data: pin.Data = self.model.createData()
        """:meth:`frame_pose`'s own data: its frames are those of ``_pose_q``."""
        self._pose_q: np.ndarray | None = None
        self.mass_kg = float(pin.computeTotalMass(self.model))
        self.q_reference = self._reference_configuration()

    # ------------------------------------------------------------------ names
    @functools.cached_property
    def joint_names(self) -> tuple[str, ...]:
        """Actuated joint names in Pinocchio order (the free-flyer excluded)."""
        return tuple(self.model.names[i] for i in range(2, self.model.njoints))

    @functools.cached_property
    def effort_limits_nm(self) -> np.ndarray:
        """The URDF effort limit of each actuated joint, :attr:`joint_names` order [N m]."""
        limits = np.array([self.model.effortLimit[self.idx_v(j)] for j in self.joint_names])
        limits.flags.writeable = False  # shared by every caller of load_robot
        return limits

    def frame_id(self, name: str) -> int:
        """Id of a frame (a cocarry operational frame or any URDF frame)."""
        frame = self._frame_ids.get(name)
        if frame is None:
            if not self.model.existFrame(name):
                raise UnknownNameError(
                    "frame", name, [f.name for f in self.model.frames], where=self.description.name
                )
            frame = self._frame_ids[name] = int(self.model.getFrameId(name))
        return frame

    def joint_id(self, name: str) -> int:
        """Pinocchio joint id of an actuated joint."""
        if name not in self.joint_names:
            raise UnknownNameError("joint", name, self.joint_names, where=self.description.name)
        return int(self.model.getJointId(name))

    def idx_q(self, joint: str) -> int:
        """Index of a one-dof joint in ``q``."""
        return int(self.model.joints[self.joint_id(joint)].idx_q)

    def idx_v(self, joint: str) -> int:
        """Index of a one-dof joint in ``v``."""
        return int(self.model.joints[self.joint_id(joint)].idx_v)

    # ------------------------------------------------------------ kinematics
    def frame_pose(self, q: np.ndarray, name: str) -> pin.SE3:
        """World pose of a frame at configuration ``q``. The forward kinematics runs once per
        configuration: calls for other frames at an equal ``q`` reuse it (a data of its
        own, keyed on a copy of ``q``)."""
        if self._pose_q is None or not np.array_equal(q, self._pose_q):
            pin.framesForwardKinematics(self.model, self._pose_data, q)
            self._pose_q = np.array(q, dtype=float)
        return self._pose_data.oMf[self.frame_id(name)].copy()

    def com(self, q: np.ndarray) -> np.ndarray:
        """Centre of mass in the world frame [m]."""
        return np.array(pin.centerOfMass(self.model, self.data, q))

    def collision_geometry(self) -> pin.GeometryModel:
        """A new geometry model of the URDF's collision meshes, on this model's joints
        (callers may add or remove collision pairs: each call builds its own)."""
        return pin.buildGeomFromUrdf(
            self.model,
            str(assets.robot_file(self.description.urdf)),
            pin.GeometryType.COLLISION,
            package_dirs=[str(assets.share_dir())],
        )

    # ------------------------------------------------------------- internals
    def _add_frame(self, name: str, spec: FrameSpec) -> None:
        parent = self.frame_id(spec.parent)
        parent_frame = self.model.frames[parent]
        placement_in_parent = pin.SE3(pin.rpy.rpyToMatrix(*spec.rpy_rad), np.array(spec.xyz_m))
        frame = pin.Frame(
            name,
            parent_frame.parentJoint,
            parent,
            parent_frame.placement * placement_in_parent,
            pin.FrameType.OP_FRAME,
        )
        self.model.addFrame(frame, False)

    def _reference_configuration(self) -> np.ndarray:
        q = pin.neutral(self.model)
        desc = self.description
        if desc.srdf is not None and desc.srdf_reference_state is not None:
            pin.loadReferenceConfigurations(self.model, str(assets.robot_file(desc.srdf)), False)
            q = self.model.referenceConfigurations[desc.srdf_reference_state].copy()
        for joint, angle in desc.reference_posture_rad.items():
            q[self.idx_q(joint)] = angle
        q[:3] = 0.0
        q[3:7] = (0.0, 0.0, 0.0, 1.0)
        pin.framesForwardKinematics(self.model, self.data, q)
        sole_z = [self.data.oMf[self.frame_id(f"{side}_sole")].translation[2] for side in SIDES]
        q[2] = -float(np.mean(sole_z))
        return q


def base_tilt_deg(q: np.ndarray) -> float:
    """Angle between the floating base's z axis and the vertical at configuration ``q`` [deg]."""
    R_world_base = pin.Quaternion(q[3:7]).toRotationMatrix()
    return float(np.degrees(np.arccos(np.clip(R_world_base[2, 2], -1.0, 1.0))))


def _balance_inertias(model: pin.Model) -> None:
    """Make each body's rotational inertia physically valid, as MuJoCo's compiler does with
    ``balanceinertia`` (:mod:`cocarry.sim.robot_spec`), so the two models keep agreeing:
    principal moments that break the triangle inequality (``A + B < C``: Romeo's
    ``RShoulderYawLink``) all become their mean. Valid inertias are left untouched."""
    for joint in range(1, model.njoints):
        inertia = model.inertias[joint]
        rotational = inertia.inertia
        moments = np.linalg.eigvalsh(rotational)
        if moments[0] + moments[1] >= moments[2]:
            continue
        balanced = np.eye(3) * float(np.mean(moments))
        model.inertias[joint] = pin.Inertia(inertia.mass, inertia.lever, balanced)


@functools.cache
def load_robot(name: str) -> RobotModel:
    """The :class:`RobotModel` of a registered robot (built once per process).

    Treat the result as read-only: callers that need scratch space create their
    own ``pin.Data`` with ``robot.model.createData()``.
    """
    return RobotModel(get_description(name))
