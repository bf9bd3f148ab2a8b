"""The reduced model: eq. 3 against Newton-Euler, eq. 4, exact integration, condensing."""

import numpy as np
import pytest
from scipy.linalg import expm

from cocarry.errors import InvalidValueError
from cocarry.wpg.model import (
    Propagator,
    integrate,
    integrator,
    zmp_coefficients,
    zmp_from_wrench,
    zmp_offset_m,
)
from cocarry.wpg.params import GRAVITY_MPS2

MASS, HEIGHT = 90.27, 0.87


def newton_euler_zmp(c: np.ndarray, a: np.ndarray, h: np.ndarray) -> np.ndarray:
    """Point on the ground where the ground reaction has no horizontal moment.

    Newton: F_ground = m a - m g - f. Euler about the CoM with zero angular
    momentum rate: (p - c) x F_ground + tau_ground + n = 0, tau_ground vertical.
    """
    com = np.array([c[0], c[1], HEIGHT])
    F = MASS * np.array([a[0], a[1], 0.0]) - MASS * np.array([0, 0, -GRAVITY_MPS2]) - h[:3]

    def moment(px: float, py: float) -> np.ndarray:
        return (np.cross(np.array([px, py, 0.0]) - com, F) + h[3:])[:2]

    m0 = moment(0.0, 0.0)
    J = np.column_stack((moment(1.0, 0.0) - m0, moment(0.0, 1.0) - m0))
    return np.linalg.solve(J, -m0)


def test_eq3_matches_newton_euler_at_random_states_and_wrenches() -> None:
    rng = np.random.default_rng(3)
    for _ in range(200):
        c = rng.uniform(-1, 1, 2)
        a = rng.uniform(-3, 3, 2)
        h = np.concatenate(
            (rng.uniform(-150, 150, 2), rng.uniform(-400, 300, 1), rng.uniform(-30, 30, 3))
        )
        np.testing.assert_allclose(
            zmp_from_wrench(c, a, h, MASS, HEIGHT), newton_euler_zmp(c, a, h), atol=1e-10
        )


def test_eq4_without_wrench() -> None:
    c, a = np.array([0.3, -0.2]), np.array([1.5, -0.7])
    expected = c - HEIGHT / GRAVITY_MPS2 * a
    np.testing.assert_allclose(
        zmp_from_wrench(c, a, np.zeros(6), MASS, HEIGHT), expected, atol=1e-14
    )
    alpha, psi_n, psi_f = zmp_coefficients(MASS, HEIGHT, 0.0)
    assert alpha == pytest.approx(HEIGHT / GRAVITY_MPS2)
    assert psi_f == pytest.approx(HEIGHT * psi_n)


def test_carried_weight_reduces_the_zmp_shift_of_a_horizontal_force() -> None:
    pull = np.array([30.0, 0, 0, 0, 0, 0])
    loaded = pull.copy()
    loaded[2] = -150.0  # 15 kg carried
    shift_free = zmp_offset_m(pull, MASS, HEIGHT)[0]
    shift_loaded = zmp_offset_m(loaded, MASS, HEIGHT)[0]
    assert shift_free == pytest.approx(HEIGHT * 30.0 / (MASS * GRAVITY_MPS2))
    assert shift_loaded < 0.9 * shift_free
    assert shift_loaded == pytest.approx(HEIGHT * 30.0 / (MASS * GRAVITY_MPS2 + 150.0))


def test_a_force_that_lifts_the_robot_is_rejected() -> None:
    with pytest.raises(InvalidValueError, match="f_z"):
        zmp_from_wrench(
            np.zeros(2), np.zeros(2), np.array([0, 0, MASS * 9.81 + 1, 0, 0, 0]), MASS, HEIGHT
        )
    with pytest.raises(InvalidValueError, match="com_height_m"):
        zmp_coefficients(MASS, 0.0, 0.0)
    with pytest.raises(InvalidValueError, match="com_height_m"):
        zmp_coefficients(MASS, -0.8, 0.0)


def test_integrator_is_the_exact_triple_integrator() -> None:
    dt = 0.037
    Ac = np.zeros((4, 4))
    Ac[0, 1] = Ac[1, 2] = Ac[2, 3] = 1.0  # [c, cd, cdd, u] with u constant
    E = expm(Ac * dt)
    A, b = integrator(dt)
    np.testing.assert_allclose(A, E[:3, :3], atol=1e-14)
    np.testing.assert_allclose(b, E[:3, 3], atol=1e-14)


def test_condensed_maps_equal_step_by_step_integration_with_a_short_first_interval() -> None:
    rng = np.random.default_rng(0)
    T, N = 0.1, 16
    prop = Propagator(T, N)
    for first in (0.005, 0.042, 0.1):
        cond = prop.condense(first)
        s0 = rng.normal(size=3)
        u = rng.normal(size=N)
        s = s0.copy()
        for k in range(N):
            s = integrate(s, u[k], first if k == 0 else T)
            np.testing.assert_allclose(cond.pos_u[k] @ u + cond.pos_s[k] @ s0, s[0], atol=1e-12)
            np.testing.assert_allclose(cond.vel_u[k] @ u + cond.vel_s[k] @ s0, s[1], atol=1e-12)
            np.testing.assert_allclose(cond.acc_u[k] @ u + cond.acc_s[k] @ s0, s[2], atol=1e-12)
        assert cond.dt_s[0] == first and np.all(cond.dt_s[1:] == T)
