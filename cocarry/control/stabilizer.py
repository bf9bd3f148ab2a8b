"""DCM feedback on the whole-body CoM target, for position-controlled walking.

The walking MPC keeps its own state (feeding the measured CoM back into it
makes plan and robot run away together, ``notes/walking-facts.md``). The
feedback goes to the whole-body side instead: the CoM target handed to the QP
is shifted by ``gain x (planned DCM - measured DCM)``, with the divergent
component of motion ``xi = c + c_dot / omega``, ``omega = sqrt(g / c_z)``.
If the robot lags behind its plan, the target moves ahead of the plan and the
robot leans into it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from cocarry.errors import InvalidValueError, require_positive

GRAVITY_M_S2 = 9.81


@dataclass(frozen=True)
class DcmStabilizer:
    """Shift of the CoM target from the DCM error.

    Attributes:
        com_height_m: CoM height of the pendulum [m].
        gain: Feedback gain on the DCM error [-] (walking-facts: 0.5 to 2 worked).
        max_shift_m: Largest horizontal shift of the target [m].
    """

    com_height_m: float
    gain: float = 1.0
    max_shift_m: float = 0.05

    def __post_init__(self) -> None:
        require_positive("com_height_m", self.com_height_m)
        require_positive("max_shift_m", self.max_shift_m)
        if not self.gain >= 0:
            raise InvalidValueError("gain", self.gain, ">= 0")

    @property
    def omega_1_s(self) -> float:
        """Natural frequency of the pendulum [1/s]."""
        return math.sqrt(GRAVITY_M_S2 / self.com_height_m)

    def dcm(self, p_world_com_m: np.ndarray, v_world_com_mps: np.ndarray) -> np.ndarray:
        """Horizontal divergent component of motion [m]."""
        return np.asarray(p_world_com_m)[:2] + np.asarray(v_world_com_mps)[:2] / self.omega_1_s

    def target(
        self,
        p_ref_m: np.ndarray,
        v_ref_mps: np.ndarray,
        p_measured_m: np.ndarray,
        v_measured_mps: np.ndarray,
    ) -> np.ndarray:
        """The CoM position target: the reference shifted by the DCM error [m] (3,)."""
        shift = self.gain * (self.dcm(p_ref_m, v_ref_mps) - self.dcm(p_measured_m, v_measured_mps))
        norm = float(np.linalg.norm(shift))
        if norm > self.max_shift_m:
            shift *= self.max_shift_m / norm
        out = np.array(p_ref_m, dtype=float)
        out[:2] += shift
        return out
