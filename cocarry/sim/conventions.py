"""Pinocchio <-> MuJoCo state conventions, handled in this one place.

* Joint order: Pinocchio orders joints depth-first from its URDF parser,
  MuJoCo in file order; the map goes by joint name.
* Base orientation: MuJoCo ``qpos[3:7]`` is (w, x, y, z), Pinocchio ``q[3:7]``
  is (x, y, z, w).
* Base velocity: MuJoCo ``qvel[0:3]`` is the base origin's linear velocity in
  the world frame and ``qvel[3:6]`` the angular velocity in the base frame;
  Pinocchio's ``v[0:6]`` has both in the base frame:
  ``v[:3] = R_world_base^T qvel[:3]``, ``v[3:6] = qvel[3:6]``.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import mujoco
import numpy as np

from cocarry.errors import CocarryError
from cocarry.robot.model import RobotModel


def quat_wxyz_to_xyzw(quat_wxyz: np.ndarray) -> np.ndarray:
    """MuJoCo quaternion (w, x, y, z) -> Pinocchio / Eigen coefficients (x, y, z, w)."""
    return np.array([quat_wxyz[1], quat_wxyz[2], quat_wxyz[3], quat_wxyz[0]])


def quat_xyzw_to_wxyz(quat_xyzw: np.ndarray) -> np.ndarray:
    """Pinocchio / Eigen coefficients (x, y, z, w) -> MuJoCo quaternion (w, x, y, z)."""
    return np.array([quat_xyzw[3], quat_xyzw[0], quat_xyzw[1], quat_xyzw[2]])


def rotation_from_wxyz(quat_wxyz: np.ndarray) -> np.ndarray:
    """Rotation matrix of a MuJoCo quaternion."""
    out = np.empty(9)
    mujoco.mju_quat2Mat(out, np.asarray(quat_wxyz, dtype=float))
    return out.reshape(3, 3)


@dataclass(frozen=True)
class StateMap:
    """Index maps between a Pinocchio robot model and the robot inside a MuJoCo model.

    Attributes:
        qpos_base: First ``qpos`` index of the robot's free joint in MuJoCo.
        qvel_base: First ``qvel`` index of the robot's free joint in MuJoCo.
        qpos_joints: For each actuated joint in Pinocchio order, its MuJoCo ``qpos`` index.
        qvel_joints: For each actuated joint in Pinocchio order, its MuJoCo ``qvel`` index.
        actuators: For each actuated joint in Pinocchio order, its MuJoCo actuator id.
    """

    qpos_base: int
    qvel_base: int
    qpos_joints: np.ndarray
    qvel_joints: np.ndarray
    actuators: np.ndarray
    _q_from_qpos: np.ndarray = field(init=False, repr=False, compare=False)
    """The ``qpos`` index of each entry of ``q`` (the quaternion reordered)."""
    _v_from_qvel: np.ndarray = field(init=False, repr=False, compare=False)
    """The ``qvel`` index of each entry of ``v`` after the base's linear velocity."""

    def __post_init__(self) -> None:
        b, d = self.qpos_base, self.qvel_base
        quat_xyzw = [b + 4, b + 5, b + 6, b + 3]
        q_index = np.concatenate([np.arange(b, b + 3), quat_xyzw, self.qpos_joints])
        v_index = np.concatenate([np.arange(d + 3, d + 6), self.qvel_joints])
        object.__setattr__(self, "_q_from_qpos", q_index.astype(int))
        object.__setattr__(self, "_v_from_qvel", v_index.astype(int))

    @classmethod
    def build(cls, robot: RobotModel, mj_model: mujoco.MjModel, free_joint: str) -> StateMap:
        """Match joints and actuators by name; every Pinocchio joint must exist in MuJoCo."""
        base = mj_model.joint(free_joint)
        qpos, qvel, acts = [], [], []
        actuator_of_joint = {int(mj_model.actuator_trnid[a, 0]): a for a in range(mj_model.nu)}
        for name in robot.joint_names:
            jid = mujoco.mj_name2id(mj_model, mujoco.mjtObj.mjOBJ_JOINT, name)
            if jid < 0:
                raise CocarryError(f"joint {name!r} of {robot.description.name} missing in MuJoCo")
            qpos.append(mj_model.jnt_qposadr[jid])
            qvel.append(mj_model.jnt_dofadr[jid])
            acts.append(actuator_of_joint.get(jid, -1))
        return cls(
            qpos_base=int(base.qposadr[0]),
            qvel_base=int(base.dofadr[0]),
            qpos_joints=np.array(qpos, dtype=int),
            qvel_joints=np.array(qvel, dtype=int),
            actuators=np.array(acts, dtype=int),
        )

    # ----------------------------------------------------------- state maps
    def q_from_mujoco(self, qpos: np.ndarray) -> np.ndarray:
        """Pinocchio configuration from MuJoCo ``qpos``."""
        return qpos[self._q_from_qpos]

    def v_from_mujoco(self, qpos: np.ndarray, qvel: np.ndarray) -> np.ndarray:
        """Pinocchio velocity from MuJoCo ``qpos``, ``qvel``."""
        b, d = self.qpos_base, self.qvel_base
        R_world_base = rotation_from_wxyz(qpos[b + 3 : b + 7])
        v = np.empty(6 + len(self.qvel_joints))
        v[:3] = R_world_base.T @ qvel[d : d + 3]
        v[3:] = qvel[self._v_from_qvel]
        return v

    def write_q(self, q: np.ndarray, qpos: np.ndarray) -> None:
        """Write a Pinocchio configuration into MuJoCo ``qpos`` (in place)."""
        b = self.qpos_base
        qpos[b : b + 3] = q[:3]
        qpos[b + 3 : b + 7] = quat_xyzw_to_wxyz(q[3:7])
        qpos[self.qpos_joints] = q[7:]

    def write_v(self, q: np.ndarray, v: np.ndarray, qvel: np.ndarray) -> None:
        """Write a Pinocchio velocity into MuJoCo ``qvel`` in place (``q`` gives base rotation)."""
        d = self.qvel_base
        R_world_base = rotation_from_wxyz(quat_xyzw_to_wxyz(q[3:7]))
        qvel[d : d + 3] = R_world_base @ v[:3]
        qvel[d + 3 : d + 6] = v[3:6]
        qvel[self.qvel_joints] = v[6:]

    def velocity_jacobian(self, q: np.ndarray, nv_mujoco: int) -> np.ndarray:
        """Matrix T with ``qvel = T v`` (MuJoCo velocity from Pinocchio velocity)."""
        T = np.zeros((nv_mujoco, 6 + len(self.qvel_joints)))
        d = self.qvel_base
        T[d : d + 3, :3] = rotation_from_wxyz(quat_xyzw_to_wxyz(q[3:7]))
        T[d + 3 : d + 6, 3:6] = np.eye(3)
        T[self.qvel_joints, 6 + np.arange(len(self.qvel_joints))] = 1.0
        return T
