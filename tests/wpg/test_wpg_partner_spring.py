"""The partner's spring in the ZMP model (PartnerStiffness, an extension of eq. 3).

The plant here is the model itself (perfect tracking) held by a partner whose grip is a
sideways spring about the line the CoM started on: the force on the robot is
``-K_true (c_y - y_0)``. The generator gets that force averaged over a gait cycle, as the
closed loop feeds it. The physical ZMP is eq. 3 with the force of the spring at the CoM
of each tick, and it must stay in the support the plan puts it in.
"""

import dataclasses
from collections import deque

import numpy as np
import pytest

from cocarry.errors import InvalidValueError
from cocarry.wpg import WalkingParams
from cocarry.wpg.model import zmp_from_wrench
from cocarry.wpg.params import GRAVITY_MPS2, PartnerStiffness, RobotParams
from cocarry.wpg.standalone import make_generator

K_TRUE_N_PER_M = 400.0
"""The partner's sideways stiffness in the plant [N/m]."""
PULL_N = 10.0
"""A forward pull that walks the follower [N]."""


def _physical_zmp_violation(k_model_n_per_m: float, seconds: float = 8.0) -> tuple[float, int]:
    """Largest distance of the physical ZMP outside the support box [m], and the steps."""
    params = dataclasses.replace(
        WalkingParams(), partner_stiffness=PartnerStiffness(lateral_n_per_m=k_model_n_per_m)
    )
    gen = make_generator("follower", params)
    gen.partner_coupled = True
    robot, timing = params.robot, params.timing
    dt = timing.control_period_s
    y0 = float(gen.state[0, 1])
    window: deque[np.ndarray] = deque(maxlen=round(2 * timing.step_period_s / dt))
    worst, steps = 0.0, 0
    for _ in range(round(seconds / dt)):
        h = np.zeros(6)
        h[0] = PULL_N
        h[1] = -K_TRUE_N_PER_M * (gen.state[0, 1] - y0)
        window.append(h)
        ref = gen.update(np.mean(window, axis=0))
        steps += ref.touchdown is not None
        h_now = np.zeros(6)
        h_now[0] = PULL_N
        h_now[1] = -K_TRUE_N_PER_M * (ref.p_world_com[1] - y0)
        z = zmp_from_wrench(
            ref.p_world_com, ref.a_world_com, h_now, robot.mass_kg, robot.com_height_m
        )
        worst = max(worst, ref.zmp_bounds.violation_m(z))
        if k_model_n_per_m == K_TRUE_N_PER_M:  # the model is the plant: its ZMP is the real one
            np.testing.assert_allclose(ref.p_world_zmp, z, atol=1e-9)
    return worst, steps


@pytest.fixture(scope="module")
def violations() -> dict[float, tuple[float, int]]:
    return {k: _physical_zmp_violation(k) for k in (0.0, K_TRUE_N_PER_M)}


def test_eq3_alone_misplaces_the_zmp_of_a_robot_held_by_a_spring(violations) -> None:
    worst, steps = violations[0.0]
    assert steps >= 6  # it walks
    # the spring pulls the swaying CoM back: the real ZMP leaves the planned support
    assert worst > 0.005


def test_the_spring_in_the_model_keeps_the_physical_zmp_in_the_support(violations) -> None:
    worst, steps = violations[K_TRUE_N_PER_M]
    assert steps >= 6
    assert worst < 0.25 * violations[0.0][0]
    assert worst < 0.003


@pytest.mark.parametrize("stiffness, coupled", [(K_TRUE_N_PER_M, False), (0.0, True)])
def test_without_a_partner_or_a_stiffness_the_plan_is_eq3s(stiffness: float, coupled: bool) -> None:
    params = dataclasses.replace(
        WalkingParams(), partner_stiffness=PartnerStiffness(lateral_n_per_m=stiffness)
    )
    plain, other = make_generator("follower", WalkingParams()), make_generator("follower", params)
    other.partner_coupled = coupled  # a hand grasp's carry: coupled, no stiffness
    h = np.array([PULL_N, 3.0, 0.0, 0.0, 0.0, 0.0])
    for _ in range(400):  # the same plan to the last digit
        a, b = plain.update(h), other.update(h)
    assert a.walking
    assert np.array_equal(a.p_world_com, b.p_world_com)
    assert np.array_equal(a.p_world_zmp, b.p_world_zmp)


def test_the_world_matrix_turns_with_the_feet() -> None:
    k = PartnerStiffness(forward_n_per_m=100.0, lateral_n_per_m=400.0)
    np.testing.assert_allclose(k.world_matrix(0.0), np.diag([100.0, 400.0]))
    np.testing.assert_allclose(k.world_matrix(np.pi / 2), np.diag([400.0, 100.0]), atol=1e-9)
    turned = k.world_matrix(0.3)
    np.testing.assert_allclose(turned, turned.T)
    np.testing.assert_allclose(np.linalg.eigvalsh(turned), [100.0, 400.0])


def test_a_spring_stiffer_than_half_the_pendulum_is_refused() -> None:
    robot = RobotParams()
    limit = 0.5 * robot.mass_kg * GRAVITY_MPS2 / robot.com_height_m
    with pytest.raises(InvalidValueError, match=r"partner_stiffness\.lateral_n_per_m"):
        dataclasses.replace(
            WalkingParams(), partner_stiffness=PartnerStiffness(lateral_n_per_m=1.01 * limit)
        )
    with pytest.raises(InvalidValueError, match="forward_n_per_m"):
        PartnerStiffness(forward_n_per_m=-1.0)
