"""Shared test helpers: a rigid-contact forward-dynamics simulator on Pinocchio, tolerances."""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from cocarry.control.trajectory import min_jerk
from cocarry.robot import RobotModel
from cocarry.wbc.states import (
    StateProblem,
    double_support,
    grasp,
    hold_lift_place,
    hold_walk,
    single_support,
)

_LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED


class ContactSim:
    """Forward dynamics with bilateral 6D frame contacts, semi-implicit Euler.

    Uses Pinocchio's ``crba``, ``nle`` and frame Jacobians/accelerations and
    solves the contact KKT system; contacts are stabilised on the pose they had
    when switched on (Baumgarte, ``kp``, ``kd``).
    """

    def __init__(self, robot: RobotModel, q: np.ndarray, dt_s: float = 0.001) -> None:
        self.robot, self.model = robot, robot.model
        self.data = robot.model.createData()
        self.q, self.v = q.copy(), np.zeros(robot.model.nv)
        self.dt = dt_s
        self.contacts: dict[str, pin.SE3] = {}
        self.kp, self.kd = 1e4, 200.0

    def set_contacts(self, frames: list[str]) -> None:
        pin.framesForwardKinematics(self.model, self.data, self.q)
        kept = {f: T for f, T in self.contacts.items() if f in frames}
        for f in frames:
            if f not in kept:
                kept[f] = self.data.oMf[self.robot.frame_id(f)].copy()
        self.contacts = kept

    def step(self, tau: np.ndarray) -> None:
        model, data, q, v = self.model, self.data, self.q, self.v
        tau_full = np.concatenate([np.zeros(6), tau])
        pin.computeJointJacobians(model, data, q)
        M = pin.crba(model, data, q)
        M = np.triu(M) + np.triu(M, 1).T
        h = pin.nonLinearEffects(model, data, q, v)
        pin.forwardKinematics(model, data, q, v, np.zeros(model.nv))
        pin.updateFramePlacements(model, data)
        Js, rhs = [], []
        for frame, T_ref in self.contacts.items():
            fid = self.robot.frame_id(frame)
            J = pin.getFrameJacobian(model, data, fid, _LWA)
            drift = pin.getFrameClassicalAcceleration(model, data, fid, _LWA).vector
            vel = pin.getFrameVelocity(model, data, fid, _LWA).vector
            T = data.oMf[fid]
            err = np.concatenate(
                [T.translation - T_ref.translation, pin.log3(T.rotation @ T_ref.rotation.T)]
            )
            Js.append(J)
            rhs.append(-drift - self.kp * err - self.kd * vel)
        nc = 6 * len(Js)
        K = np.zeros((model.nv + nc, model.nv + nc))
        K[: model.nv, : model.nv] = M
        if nc:
            Jc = np.vstack(Js)
            K[: model.nv, model.nv :] = -Jc.T
            K[model.nv :, : model.nv] = Jc
        b = np.concatenate([tau_full - h, *rhs])
        a = np.linalg.solve(K, b)[: model.nv]
        self.v = v + a * self.dt
        self.q = pin.integrate(model, q, self.v * self.dt)

    def frame_position(self, frame: str) -> np.ndarray:
        pin.framesForwardKinematics(self.model, self.data, self.q)
        return self.data.oMf[self.robot.frame_id(frame)].translation.copy()


quintic = min_jerk  # minimum-jerk profile on [0, 1]: value and two derivatives in s


GRASPS = ("left_grasp", "right_grasp")


def state_problems() -> list[StateProblem]:
    """The walking and two-hand states of the FSM (eq. 41-46), for per-state checks."""
    return [
        double_support(),
        single_support("left"),
        single_support("right"),
        grasp(GRASPS, "squeeze"),
        hold_lift_place(GRASPS),
        hold_walk(GRASPS, "double"),
        hold_walk(GRASPS, "right"),
    ]


def random_state(
    robot: RobotModel, rng: np.random.Generator, q_spread: float, v_spread: float
) -> tuple[np.ndarray, np.ndarray]:
    """A configuration near the reference, joints kept 5 % inside their ranges, and a
    velocity; normal spreads [rad or m, rad/s or m/s]."""
    model = robot.model
    q = pin.integrate(model, robot.q_reference, q_spread * rng.standard_normal(model.nv))
    lo, hi = model.lowerPositionLimit[7:], model.upperPositionLimit[7:]
    q[7:] = np.clip(q[7:], lo + 0.05 * (hi - lo), hi - 0.05 * (hi - lo))
    return q, v_spread * rng.standard_normal(model.nv)
