"""The share of an external wrench the arm carries (cocarry.wbc.arm_load)."""

from __future__ import annotations

import numpy as np
import pytest

from cocarry.errors import InvalidValueError
from cocarry.robot import RobotModel
from cocarry.robot.model import BASE_FRAME
from cocarry.wbc.arm_load import _share, carried_shares
from cocarry.wbc.controller import WbcParams, WbcTargets, WholeBodyController
from cocarry.wbc.kinematics import KinematicState
from cocarry.wbc.states import double_support


def _static_torques(kin: KinematicState, wrenches: dict[str, np.ndarray]) -> np.ndarray:
    """Eq. 38 at qdd = 0 without contacts: the arm and torso rows are exact there [N m]."""
    tau = kin.nle.copy()
    for name, wrench in wrenches.items():
        tau -= kin.frame(name).J.T @ wrench
    return tau[6:]


def test_largest_share_is_the_boundary_crossing() -> None:
    bound = [10.0, 10.0]
    # joint 0: 4 + a 12 <= 10 -> a = 0.5; joint 1 within for any a in [0, 1]
    assert _share([4.0, 0.0], [12.0, 5.0], bound) == pytest.approx(0.5)
    # downward: -4 + a (-12) >= -10 -> a = 0.5
    assert _share([-4.0], [-12.0], bound[:1]) == pytest.approx(0.5)
    assert _share([4.0], [5.0], bound[:1]) == 1.0
    # already beyond: a wrench that unloads it is whole, one that loads it more is cut to 0
    assert _share([12.0], [-5.0], bound[:1]) == 1.0
    assert _share([12.0], [1.0], bound[:1]) == 0.0


def test_a_light_load_is_carried_whole(talos: RobotModel) -> None:
    kin = KinematicState(talos)
    kin.update(talos.q_reference, np.zeros(talos.model.nv))
    load = {"right_grasp": np.array([0.0, 0.0, -5.0, 0.0, 0.0, 0.0])}
    tau_max = talos.model.effortLimit[6:]
    assert carried_shares(kin, load, tau_max, 0.9) == {"right_grasp": 1.0}


def test_a_push_the_arm_cannot_hold_is_cut_to_its_limits(talos: RobotModel) -> None:
    kin = KinematicState(talos)
    kin.update(talos.q_reference, np.zeros(talos.model.nv))
    tau_max = talos.model.effortLimit[6:]
    push = np.array([60.0, 50.0, -60.0, 0.0, 0.0, 0.0])  # a 40 N push and the bucket, as logged
    wrenches = {"right_grasp": push, "left_grasp": np.zeros(6)}
    before = np.abs(_static_torques(kin, wrenches)) / tau_max
    assert before.max() > 1.0  # the arm could not hold it
    shares = carried_shares(kin, wrenches, tau_max, 0.9)
    assert 0.0 < shares["right_grasp"] < 1.0
    cut = {n: shares[n] * w for n, w in wrenches.items()}
    ratio = np.abs(_static_torques(kin, cut)) / tau_max
    chain = kin.support_mask("right_grasp")[6:]
    assert ratio[chain].max() == pytest.approx(0.9, abs=1e-9)  # at the bound, not below it
    # the legs are not the arm's business: they carry the load through the contacts
    assert not chain[[talos.idx_v(j) - 6 for j in talos.joint_names if j.startswith("leg")]].any()


def test_two_hands_share_the_torso(talos: RobotModel) -> None:
    kin = KinematicState(talos)
    kin.update(talos.q_reference, np.zeros(talos.model.nv))
    tau_max = talos.model.effortLimit[6:].copy()
    torso = [talos.idx_v(j) - 6 for j in talos.joint_names if j.startswith("torso")]
    tau_max[:] = 1e4  # only the torso binds
    pull = np.array([40.0, 0.0, 0.0, 0.0, 0.0, 0.0])  # both hands pulled forward: torso pitch
    wrenches = {"left_grasp": pull, "right_grasp": pull}
    one = np.abs(_static_torques(kin, {"left_grasp": pull}))[torso].max()
    tau_max[torso] = 1.2 * one  # one hand's pull fits, two do not
    alone = carried_shares(kin, {"left_grasp": pull}, tau_max, 1.0)["left_grasp"]
    both = carried_shares(kin, wrenches, tau_max, 1.0)
    assert alone == 1.0
    assert both["left_grasp"] == pytest.approx(both["right_grasp"])
    assert both["left_grasp"] < 1.0  # two hands load the torso twice
    cut = {n: both[n] * w for n, w in wrenches.items()}
    assert np.abs(_static_torques(kin, cut))[torso].max() == pytest.approx(1.2 * one, rel=1e-9)
    # a wrench on the pelvis loads no joint: the torso's factor leaves it whole
    with_pelvis = {**wrenches, BASE_FRAME: pull}
    assert carried_shares(kin, with_pelvis, tau_max, 1.0)[BASE_FRAME] == 1.0


def test_the_controller_stays_feasible_under_a_push_the_arm_cannot_hold(
    talos: RobotModel,
) -> None:
    push = {
        "right_grasp": np.array([60.0, 50.0, -60.0, 0.0, 0.0, 0.0]),
        "left_grasp": np.zeros(6),
    }
    cut = WholeBodyController(talos)
    res = cut.step(double_support(), WbcTargets(wrenches=push))
    assert not res.fallback
    cut_qdd = res.qdd
    assert 0.0 < cut.wrench_shares["right_grasp"] < 1.0
    limits = talos.model.effortLimit[6:]
    assert np.all(np.abs(res.tau) <= limits + 1e-6)
    # the feet carry the share the model took: Newton on the whole body
    total = sum(res.contact_wrenches.values())
    cdd = cut.kin.com().J @ res.qdd + cut.kin.com().drift
    share = cut.wrench_shares["right_grasp"]
    f_ext = share * push["right_grasp"][:3]
    np.testing.assert_allclose(
        total[:3] + f_ext, talos.mass_kg * (cdd + np.array([0.0, 0.0, 9.81])), atol=0.5
    )
    # without the cut the model takes the whole push, which the arm cannot hold: the arm
    # accelerates away, the torques at the limits
    whole = WholeBodyController(talos, WbcParams(arm_load_margin=None))
    res = whole.step(double_support(), WbcTargets(wrenches=push))
    assert whole.wrench_shares == {}
    assert not res.fallback
    arm = [talos.idx_v(j) - 6 for j in talos.joint_names if j.startswith("arm_right")]
    assert np.max(np.abs(res.tau[arm]) / limits[arm]) == pytest.approx(1.0, abs=1e-6)
    assert np.max(np.abs(res.qdd[[a + 6 for a in arm]])) > 10.0  # [rad/s^2]
    assert np.max(np.abs(cut_qdd)) < 2.0  # with the cut, the body stays near rest


@pytest.mark.parametrize("margin", [0.0, 1.5, "high", True])
def test_bad_margin_is_refused(margin: object) -> None:
    with pytest.raises(InvalidValueError, match="arm_load_margin"):
        WbcParams(arm_load_margin=margin)  # type: ignore[arg-type]
