"""Small 3-vector algebra for the control loop's hot paths.

``np.cross`` validates and moves axes on every call, about 20 us on a 3-vector; these
take 1-2 us. Plain numpy arrays in and out.
"""

from __future__ import annotations

import numpy as np


def cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Cross product ``a x b`` of two 3-vectors."""
    ax, ay, az = a.tolist()
    bx, by, bz = b.tolist()
    return np.array([ay * bz - az * by, az * bx - ax * bz, ax * by - ay * bx])


def skew(p: np.ndarray) -> np.ndarray:
    """Cross-product matrix: ``skew(p) @ u == cross(p, u)``."""
    x, y, z = p.tolist()
    return np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])
