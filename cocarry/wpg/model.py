"""The reduced model: a CoM at constant height under an external wrench (eq. 3-5).

State per horizontal axis: ``s = [c, cd, cdd]`` [m, m/s, m/s^2]; control: the CoM
jerk ``u`` [m/s^3], piecewise constant, so the CoM is an exact cubic inside each
interval. Intervals may have different lengths (the first one of a preview is what
is left of the current sample).

The wrench ``h = [f; n]`` (f [N], n [N m]) acts at the CoM and is expressed in a
world-aligned frame. Newton-Euler with a constant angular momentum gives the ZMP
(eq. 3)::

    z_x = c_x - c_z / (g - f_z/m) cdd_x + ( n_y + c_z f_x) / (m g - f_z)
    z_y = c_y - c_z / (g - f_z/m) cdd_y + (-n_x + c_z f_y) / (m g - f_z)

which is eq. 4, ``z = c - c_z/g cdd``, when h = 0. A carried weight (f_z < 0)
enlarges ``m g - f_z`` and so shrinks the ZMP shift a horizontal force causes.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass
from typing import overload

import numpy as np
from numpy.typing import NDArray

from cocarry.errors import InvalidValueError, require_positive
from cocarry.wpg.params import GRAVITY_MPS2

FloatArray = NDArray[np.float64]


def ground_reaction_n(
    mass_kg: float, f_z: FloatArray | float, g: float = GRAVITY_MPS2
) -> FloatArray:
    """Vertical ground reaction ``m g - f_z`` [N] (constant CoM height)."""
    return np.asarray(mass_kg * g - np.asarray(f_z, dtype=float))


@overload
def zmp_coefficients(
    mass_kg: float, com_height_m: float, f_z_n: float, g: float = GRAVITY_MPS2
) -> tuple[float, float, float]: ...


@overload
def zmp_coefficients(
    mass_kg: float, com_height_m: float, f_z_n: FloatArray, g: float = GRAVITY_MPS2
) -> tuple[FloatArray, FloatArray, FloatArray]: ...


def zmp_coefficients(
    mass_kg: float, com_height_m: float, f_z_n: FloatArray | float, g: float = GRAVITY_MPS2
) -> tuple[FloatArray, FloatArray, FloatArray] | tuple[float, float, float]:
    """The wrench-dependent coefficients of eq. 3 (floats for one f_z given as a float).

    Returns ``(alpha, psi_n, psi_f)`` with ``z = c - alpha cdd + psi_n [n_y, -n_x]
    + psi_f [f_x, f_y]``: alpha = c_z / (g - f_z/m) [s^2], psi_n = 1 / (m g - f_z)
    [1/N], psi_f = c_z / (m g - f_z) [m/N].

    Raises:
        InvalidValueError: if ``m g - f_z <= 0`` anywhere (the feet would not
            touch the ground: no ZMP exists), or c_z <= 0.
    """
    require_positive("com_height_m", com_height_m)
    if isinstance(f_z_n, (float, int)):  # one f_z, on floats: called several times a tick
        reaction_n = mass_kg * g - f_z_n
        if reaction_n <= 0.0:
            raise _no_ground_reaction(f_z_n, mass_kg, g)
        psi = 1.0 / reaction_n
        return mass_kg * com_height_m * psi, psi, com_height_m * psi
    reaction = ground_reaction_n(mass_kg, f_z_n, g)
    if np.any(reaction <= 0.0):
        raise _no_ground_reaction(
            float(np.asarray(f_z_n).flat[int(np.argmin(reaction))]), mass_kg, g
        )
    psi_n = 1.0 / reaction
    return mass_kg * com_height_m * psi_n, psi_n, com_height_m * psi_n


def _no_ground_reaction(f_z_n: float, mass_kg: float, g: float) -> InvalidValueError:
    """The error of an f_z [N] that lifts the robot off the ground (no ZMP exists)."""
    return InvalidValueError(
        "f_z", f_z_n, f"< m g = {mass_kg * g:.1f} N (no ground reaction, no ZMP can balance it)"
    )


def zmp_from_wrench(
    p_world_com: FloatArray | tuple[float, float],
    a_world_com: FloatArray | tuple[float, float],
    h_world_com: FloatArray,
    mass_kg: float,
    com_height_m: float,
    g: float = GRAVITY_MPS2,
) -> FloatArray:
    """ZMP of eq. 3 [m] (2,) from the CoM position (2+,) [m], acceleration (2+,)
    [m/s^2] and the wrench ``h = [f; n]`` (6,) [N, N m] at the CoM, world-aligned.

    Computed per axis on floats, ``c - alpha a + psi_n [n_y, -n_x] + psi_f f`` left
    to right (called several times per control tick)."""
    f_x, f_y, f_z, n_x, n_y = np.asarray(h_world_com, dtype=float)[:5].tolist()
    alpha, psi_n, psi_f = zmp_coefficients(mass_kg, com_height_m, f_z, g)
    c_x, c_y = np.asarray(p_world_com, dtype=float)[:2].tolist()
    a_x, a_y = np.asarray(a_world_com, dtype=float)[:2].tolist()
    return np.array(
        [
            c_x - alpha * a_x + psi_n * n_y + psi_f * f_x,
            c_y - alpha * a_y + psi_n * -n_x + psi_f * f_y,
        ]
    )


def zmp_offset_m(h_world_com: FloatArray, mass_kg: float, com_height_m: float) -> FloatArray:
    """Steady ZMP shift caused by the wrench, ``z - c`` at rest [m] (2,) (eq. 3)."""
    return zmp_from_wrench((0.0, 0.0), (0.0, 0.0), h_world_com, mass_kg, com_height_m)


def integrator(dt_s: float) -> tuple[FloatArray, FloatArray]:
    """Exact triple integrator over an interval of length dt [s] (eq. 5's Gamma, Upsilon).

    Returns ``(A, b)`` with ``s+ = A s + b u`` for one axis, s = [c, cd, cdd].
    """
    dt = float(dt_s)
    A = np.array([[1.0, dt, 0.5 * dt * dt], [0.0, 1.0, dt], [0.0, 0.0, 1.0]])
    b = np.array([dt**3 / 6.0, 0.5 * dt * dt, dt])
    return A, b


@functools.lru_cache(maxsize=8)
def _read_only_integrator(dt_s: float) -> tuple[FloatArray, FloatArray]:
    """:func:`integrator` for :func:`integrate`, kept per interval length (the control
    period, every tick); read-only, so that no caller can change the cached copy."""
    A, b = integrator(dt_s)
    A.setflags(write=False)
    b.setflags(write=False)
    return A, b


def integrate(state: FloatArray, jerk: FloatArray, dt_s: float) -> FloatArray:
    """Advance states ``(3,)`` or ``(3, axes)`` by dt [s] under constant jerk(s) [m/s^3]."""
    A, b = _read_only_integrator(float(dt_s))
    return A @ state + np.multiply.outer(b, jerk)


@dataclass(frozen=True)
class Condensed:
    """Jerk-to-state maps over a preview (eq. 6, per axis).

    With ``u`` the N jerks [m/s^3] and ``s0 = [c, cd, cdd]`` now, the states at the
    N sample ends are ``pos = P_u u + P_s s0`` and likewise for vel and acc.

    Attributes:
        pos_u, vel_u, acc_u: (N, N) jerk -> position [s^3], velocity [s^2],
            acceleration [s].
        pos_s, vel_s, acc_s: (N, 3) initial state -> position, velocity,
            acceleration at each sample end.
        dt_s: (N,) interval lengths [s].
    """

    pos_u: FloatArray
    vel_u: FloatArray
    acc_u: FloatArray
    pos_s: FloatArray
    vel_s: FloatArray
    acc_s: FloatArray
    dt_s: FloatArray


class Propagator:
    """Builds :class:`Condensed` fast for a first interval of any length in (0, T].

    The intervals after the first have the sample period T; their part of the
    maps is computed once, the first interval's part per call.
    """

    def __init__(self, sample_period_s: float, horizon: int) -> None:
        self.T = require_positive("sample_period_s", sample_period_s)
        if horizon < 1:
            raise InvalidValueError("horizon", horizon, "an integer >= 1")
        self.N = int(horizon)
        A, b = integrator(self.T)
        n = self.N
        # powers of A applied after s1: state at end of interval k (k = 1..N-1) from s1
        powers = np.empty((n, 3, 3))
        powers[0] = np.eye(3)
        for k in range(1, n):
            powers[k] = A @ powers[k - 1]
        self._powers = powers  # (N, 3, 3): s_{k+1} = powers[k] s1 + ...
        # jerk u_i (i >= 1) -> state at end of interval k (k >= i): powers[k-i] b
        tail = np.zeros((n, n, 3))
        for k in range(1, n):
            for i in range(1, k + 1):
                tail[k, i] = powers[k - i] @ b
        self._tail = tail  # tail[k, i, :] for sample k (0-based sample end index)

    def condense(self, first_dt_s: float) -> Condensed:
        """Maps for intervals ``[first_dt, T, ..., T]`` (N intervals)."""
        A0, b0 = integrator(first_dt_s)
        s_from_s0 = self._powers @ A0  # (N, 3, 3)
        col0 = self._powers @ b0  # (N, 3)
        maps = self._tail.copy()
        maps[:, 0, :] = col0
        dt = np.full(self.N, self.T)
        dt[0] = first_dt_s
        return Condensed(
            pos_u=maps[:, :, 0],
            vel_u=maps[:, :, 1],
            acc_u=maps[:, :, 2],
            pos_s=s_from_s0[:, 0, :],
            vel_s=s_from_s0[:, 1, :],
            acc_s=s_from_s0[:, 2, :],
            dt_s=dt,
        )
