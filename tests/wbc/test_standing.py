"""Standing in double support: forces, friction cones, torques, floating base, carried load."""

from __future__ import annotations

import numpy as np
import pytest

from cocarry.robot import RobotModel
from cocarry.wbc import PointReference, WbcParams, WbcTargets, WholeBodyController
from cocarry.wbc.states import double_support

G = 9.81


def _com_acceleration_z(ctrl: WholeBodyController, qdd: np.ndarray) -> float:
    com = ctrl.kin.com()
    return float((com.J @ qdd + com.drift)[2])


@pytest.mark.parametrize("fast", [True, False])
def test_double_support_forces_balance_the_weight(talos: RobotModel, fast: bool) -> None:
    ctrl = WholeBodyController(talos, WbcParams(fast=fast))
    # A CoM target 2 cm lower makes cdd_z non-zero, so the m cdd_z term is exercised.
    p_com = talos.com(talos.q_reference) + np.array([0.0, 0.0, -0.02])
    res = ctrl.step(double_support(), WbcTargets(com=PointReference(p_com)))
    assert not res.fallback
    f_z = sum(w[2] for w in res.contact_wrenches.values())
    cdd_z = _com_acceleration_z(ctrl, res.qdd)
    assert abs(cdd_z) > 0.5  # the test would not see a missing m cdd_z term otherwise
    expected = talos.mass_kg * (G + cdd_z)
    assert abs(f_z - expected) / expected < 5e-3
    # Floating-base rows of eq. 38 produce no torque; actuated torques inside their bounds.
    assert np.max(np.abs(res.tau_floating_base)) < 1e-6
    assert np.all(np.abs(res.tau) <= talos.model.effortLimit[6:] + 1e-9)


def test_corner_forces_inside_friction_cones(talos: RobotModel) -> None:
    ctrl = WholeBodyController(talos)
    p_com = talos.com(talos.q_reference) + np.array([0.02, 0.03, 0.0])
    res = ctrl.step(double_support(), WbcTargets(com=PointReference(p_com)))
    assert not res.fallback
    mu = ctrl.params.friction.mu
    for name, contact in ctrl.contacts.items():
        R = ctrl.kin.frame(contact.frame).T_world_frame.rotation
        forces = res.contact_forces[name]
        assert forces.shape == (4, 3)
        for f_world in forces:
            f = R.T @ f_world
            assert f[2] >= -1e-9
            # The linearised cone is inscribed in the circular one.
            assert np.hypot(f[0], f[1]) <= mu * f[2] + 1e-9
        # The corner forces add up to the contact wrench at the sole centre.
        corners = contact.corners_local() @ R.T
        wrench = np.concatenate([forces.sum(axis=0), np.cross(corners, forces).sum(axis=0)])
        assert np.allclose(wrench, res.contact_wrenches[name], atol=1e-9)


def test_carried_load_enters_the_balance(talos: RobotModel) -> None:
    """The object's weight and the partner's pull at the grasp frames go to the feet."""
    ctrl = WholeBodyController(talos)
    load = {
        "left_grasp": np.array([10.0, 0.0, -40.0, 0.0, 0.0, 0.0]),
        "right_grasp": np.array([10.0, 0.0, -40.0, 0.0, 0.0, 0.0]),
    }
    res = ctrl.step(double_support(), WbcTargets(wrenches=load))
    assert not res.fallback
    total = sum(res.contact_wrenches.values())
    cdd = ctrl.kin.com().J @ res.qdd + ctrl.kin.com().drift
    m = talos.mass_kg
    # Newton: m cdd = f_feet + f_load + m g.
    assert total[2] == pytest.approx(m * (G + cdd[2]) + 80.0, rel=5e-3)
    assert total[0] == pytest.approx(m * cdd[0] - 20.0, abs=0.5)
    assert np.max(np.abs(res.tau_floating_base)) < 1e-6
