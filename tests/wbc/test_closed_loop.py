"""Closed loop on Pinocchio forward dynamics: torques (38) applied, swing foot tracking a step."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from wbc_helpers import ContactSim, quintic

from cocarry.robot import RobotModel
from cocarry.wbc import (
    MeasuredState,
    PointReference,
    PoseReference,
    WbcParams,
    WbcTargets,
    WholeBodyController,
)
from cocarry.wbc.states import double_support, single_support

DT = 0.005  # [s] control period
SUBSTEPS = 5  # 1 ms physics
SHIFT_S, SETTLE_S, SWING_S = 1.0, 0.2, 0.7  # [s]
STEP_HEIGHT, STEP_LENGTH = 0.07, 0.10  # [m]


def _swing_reference(p0: np.ndarray, R0: np.ndarray, t: float) -> PoseReference:
    """Quintic forward motion and a 64 s^3 (1 - s)^3 bump of height STEP_HEIGHT."""
    s = min(max(t / SWING_S, 0.0), 1.0)
    x, dx, ddx = quintic(s)
    bump = 64.0 * s**3 * (1 - s) ** 3
    dbump = 64.0 * (3 * s**2 * (1 - s) ** 3 - 3 * s**3 * (1 - s) ** 2)
    ddbump = 64.0 * (6 * s * (1 - s) ** 3 - 18 * s**2 * (1 - s) ** 2 + 6 * s**3 * (1 - s))
    p = p0 + np.array([STEP_LENGTH * x, 0.0, STEP_HEIGHT * bump])
    v = np.array([STEP_LENGTH * dx, 0.0, STEP_HEIGHT * dbump]) / SWING_S
    a = np.array([STEP_LENGTH * ddx, 0.0, STEP_HEIGHT * ddbump]) / SWING_S**2
    return PoseReference(
        pin.SE3(R0, p), np.concatenate([v, np.zeros(3)]), np.concatenate([a, np.zeros(3)])
    )


@pytest.fixture(scope="module")
def swing_run(talos: RobotModel) -> dict[str, float]:
    ctrl = WholeBodyController(talos, WbcParams(feedback="measured"))
    sim = ContactSim(talos, talos.q_reference)
    sim.set_contacts(["left_sole", "right_sole"])
    com0 = talos.com(talos.q_reference)
    p_left = talos.frame_pose(talos.q_reference, "left_sole").translation
    com1 = np.array([p_left[0], p_left[1] - 0.01, com0[2]])
    T_right0 = talos.frame_pose(talos.q_reference, "right_sole")
    worst_swing, worst_fallback, peak_z = 0.0, 0, 0.0
    n_ds, n_ss = round((SHIFT_S + SETTLE_S) / DT), round(SWING_S / DT)
    for k in range(n_ds + n_ss):
        t = k * DT
        s, ds, dds = quintic(t / SHIFT_S)
        com = PointReference(
            com0 + s * (com1 - com0), ds / SHIFT_S * (com1 - com0), dds / SHIFT_S**2 * (com1 - com0)
        )
        measured = MeasuredState(sim.q, sim.v)
        if k < n_ds:
            res = ctrl.step(double_support(), WbcTargets(com=com), measured)
        else:
            if k == n_ds:
                sim.set_contacts(["left_sole"])
            ref = _swing_reference(T_right0.translation, T_right0.rotation, t - n_ds * DT)
            res = ctrl.step(single_support("left"), WbcTargets(com=com, swing_foot=ref), measured)
            err = np.linalg.norm(sim.frame_position("right_sole") - ref.T_world_target.translation)
            worst_swing = max(worst_swing, float(err))
            peak_z = max(peak_z, float(sim.frame_position("right_sole")[2]))
        worst_fallback += int(res.fallback)
        for _ in range(SUBSTEPS):
            sim.step(res.tau)
    final = sim.frame_position("right_sole") - (
        T_right0.translation + np.array([STEP_LENGTH, 0.0, 0.0])
    )
    return {
        "swing_error_m": worst_swing,
        "fallbacks": worst_fallback,
        "peak_z_m": peak_z,
        "final_error_m": float(np.linalg.norm(final)),
    }


def test_swing_foot_tracks_a_7cm_step_in_closed_loop(swing_run: dict[str, float]) -> None:
    assert swing_run["fallbacks"] == 0
    assert swing_run["swing_error_m"] < 5e-3
    assert swing_run["peak_z_m"] > STEP_HEIGHT - 5e-3  # the foot really went up
    assert swing_run["final_error_m"] < 5e-3
