"""The hand wrenches the whole-body dynamics get (cocarry.estimation.hold_wrench)."""

import numpy as np
import pytest

from cocarry.estimation.hold_wrench import hand_wrenches_for_dynamics
from cocarry.estimation.wrist_ft import ExternalWrench, shift_wrench
from cocarry.spatial import cross

P_LEFT = np.array([0.3, 0.25, 1.0])
P_RIGHT = np.array([0.3, -0.25, 1.0])


def _measured(left: np.ndarray, right: np.ndarray) -> ExternalWrench:
    return ExternalWrench(
        hands_world={"left": left, "right": right},
        p_world_sensor_m={"left": P_LEFT, "right": P_RIGHT},
        at_com=np.zeros(6),
        p_world_com_m=np.zeros(3),
        filtered={},
    )


def _identity(_key: str, w: np.ndarray) -> np.ndarray:
    return w


def _net_about(wrenches: dict, point: np.ndarray) -> np.ndarray:
    return shift_wrench(wrenches["left_wrist_ft"], P_LEFT, point) + shift_wrench(
        wrenches["right_wrist_ft"], P_RIGHT, point
    )


def test_a_yaw_moment_on_two_hands_becomes_a_couple_of_forces_not_wrist_torques() -> None:
    # 20 N sideways at the far end of a 1.5 m pole ahead of the hands: 30 N m of yaw
    far = np.array([1.8, 0.0, 1.0])
    mid = 0.5 * (P_LEFT + P_RIGHT)
    f = np.array([0.0, -20.0, 0.0])
    net = np.r_[f, cross(far - mid, f)]
    # measured with a squeeze of 15 N between the hands and the moment as wrist torques
    squeeze = np.array([0.0, 15.0, 0.0])
    left = np.r_[0.5 * f - squeeze, 0.5 * net[3:]]
    right = np.r_[0.5 * f + squeeze, 0.5 * net[3:]]
    out = hand_wrenches_for_dynamics(_measured(left, right), ("left", "right"), _identity)
    np.testing.assert_allclose(_net_about(out, mid), net, atol=1e-9)  # the net is kept
    for key in ("left_wrist_ft", "right_wrist_ft"):
        np.testing.assert_allclose(out[key][3:], 0.0, atol=1e-9)  # no wrist torque
    # -30 N m (clockwise) over 0.5 m between the hands: 60 N along the poles, the left
    # hand pushed forward, the right one back
    assert net[5] == pytest.approx(-30.0)
    assert out["left_wrist_ft"][0] == pytest.approx(60.0)
    assert out["right_wrist_ft"][0] == pytest.approx(-60.0)
    np.testing.assert_allclose(out["left_wrist_ft"][1:3], 0.5 * f[1:], atol=1e-9)


def test_the_moment_about_the_line_between_the_hands_stays_a_shared_torque() -> None:
    roll = np.array([0.0, 0.0, 0.0, 0.0, 8.0, 0.0])  # about y, the hands' line
    out = hand_wrenches_for_dynamics(_measured(roll, roll), ("left", "right"), _identity)
    for key in ("left_wrist_ft", "right_wrist_ft"):
        np.testing.assert_allclose(out[key], [0, 0, 0, 0, 8.0, 0], atol=1e-9)


def test_one_holding_hand_keeps_its_wrench_and_a_free_hand_its_own() -> None:
    left = np.array([1.0, 2.0, -30.0, 0.5, -0.2, 0.1])
    right = np.array([0.0, 0.0, -1.0, 0.0, 0.0, 0.0])
    seen = []

    def smooth(key: str, w: np.ndarray) -> np.ndarray:
        seen.append(key)
        return 2.0 * w

    out = hand_wrenches_for_dynamics(_measured(left, right), ("left",), smooth)
    np.testing.assert_allclose(out["left_wrist_ft"], 2.0 * left)
    np.testing.assert_allclose(out["right_wrist_ft"], 2.0 * right)
    assert sorted(seen) == ["held", "right_wrist_ft"]
