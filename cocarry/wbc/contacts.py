"""Surface contacts as points with linearised friction cones (eq. 24).

A contact is a rectangle on an operational frame (a sole, by default from
``robot.description.feet[side]``), touching the environment at its four
corners. The force at each corner is a non-negative combination of ``m``
generators of the linearised friction cone, ``f_con = K_fc lambda`` (eq. 24).
Because the corners are rigidly attached to the contact frame, the contact
torque term of eq. 38 is written through the frame Jacobian:
``J_con^T K_fc lambda = J_frame^T G lambda``, with ``G`` (6 x 4m) mapping the
generator weights to the wrench at the frame origin (world axes).
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np

from cocarry.errors import InvalidValueError, require_positive


@dataclass(frozen=True)
class FrictionParams:
    """Linearised friction cone.

    Attributes:
        mu: Friction coefficient [-] (0.7: rubber soles on a floor; the paper does not give one).
        n_generators: Generators per contact point, ``m`` of eq. 24 [-].
    """

    mu: float = 0.7
    n_generators: int = 4

    def __post_init__(self) -> None:
        require_positive("mu", self.mu)
        if not (isinstance(self.n_generators, int) and self.n_generators >= 3):
            raise InvalidValueError("n_generators", self.n_generators, "an integer >= 3")


@dataclass(frozen=True)
class SurfaceContact:
    """A rectangular contact on an operational frame (its z axis is the contact normal).

    Attributes:
        name: Name of the contact, used to switch it on and off and in diagnostics.
        frame: Operational frame at the centre of the rectangle (cocarry name).
        length_m: Rectangle size along the frame's x axis [m].
        width_m: Rectangle size along the frame's y axis [m].
        friction: Friction cone of every corner.
    """

    name: str
    frame: str
    length_m: float
    width_m: float
    friction: FrictionParams = FrictionParams()

    def __post_init__(self) -> None:
        require_positive(f"{self.name}.length_m", self.length_m)
        require_positive(f"{self.name}.width_m", self.width_m)

    @property
    def n_lambda(self) -> int:
        """Number of generator weights of this contact (4 corners x m)."""
        return 4 * self.friction.n_generators

    def corners_local(self) -> np.ndarray:
        """Corner positions in the contact frame (4 x 3) [m]."""
        hx, hy = 0.5 * self.length_m, 0.5 * self.width_m
        return np.array([[hx, hy, 0.0], [hx, -hy, 0.0], [-hx, -hy, 0.0], [-hx, hy, 0.0]])

    def generators_local(self) -> np.ndarray:
        """Unit generators of the linearised friction cone in the contact frame (3 x m)."""
        m, mu = self.friction.n_generators, self.friction.mu
        angles = 2.0 * math.pi * np.arange(m) / m + math.pi / m
        gens = np.vstack([mu * np.cos(angles), mu * np.sin(angles), np.ones(m)])
        return gens / np.linalg.norm(gens, axis=0)

    def point_force_matrix(self, R_world_frame: np.ndarray) -> np.ndarray:
        """``K_fc`` of eq. 24 for this contact (12 x 4m): corner forces, world axes [N per unit]."""
        return np.kron(np.eye(4), R_world_frame) @ self._local_point_forces

    def corner_forces(self, R_world_frame: np.ndarray, lam: np.ndarray) -> np.ndarray:
        """Corner forces ``K_fc lambda`` (eq. 24), one row per corner (4 x 3), world axes [N]."""
        return (self._local_point_forces @ lam).reshape(4, 3) @ R_world_frame.T

    def wrench_matrix(self, R_world_frame: np.ndarray) -> np.ndarray:
        """``G`` (6 x 4m): wrench ``[f; n]`` at the frame origin, world axes, per unit weight.

        ``G = diag(R, R) G_local``: force and moment about the origin of each
        corner's generators, computed once in the contact frame.
        """
        # (2, 3, 4m): force and moment rows rotated by one broadcast product.
        return (R_world_frame @ self._local_wrenches_stacked).reshape(6, -1)

    @property
    def local_point_forces(self) -> np.ndarray:
        """``K_fc`` of eq. 24 in the contact frame (12 x 4m) [N per unit weight]."""
        return self._local_point_forces

    @property
    def local_wrenches(self) -> np.ndarray:
        """``G`` in the contact frame (6 x 4m): wrench at the frame origin per unit weight."""
        return self._local_wrenches

    @functools.cached_property
    def _local_point_forces(self) -> np.ndarray:
        m = self.friction.n_generators
        K = np.zeros((12, 4 * m))
        gens = self.generators_local()
        for i in range(4):
            K[3 * i : 3 * i + 3, m * i : m * (i + 1)] = gens
        return K

    @functools.cached_property
    def _local_wrenches_stacked(self) -> np.ndarray:
        return self._local_wrenches.reshape(2, 3, -1)

    @functools.cached_property
    def _local_wrenches(self) -> np.ndarray:
        m = self.friction.n_generators
        gens = self.generators_local()
        G = np.zeros((6, 4 * m))
        for i, corner in enumerate(self.corners_local()):
            cols = slice(m * i, m * (i + 1))
            G[:3, cols] = gens
            G[3:, cols] = np.cross(corner, gens.T).T
        return G
