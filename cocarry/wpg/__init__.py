"""Walking pattern generator for physical collaboration (paper Sec. IV).

A linear inverted pendulum at constant height under an external wrench at the
CoM (eq. 3-5), a condensed walking MPC that chooses its own footsteps (eq. 6-15),
follower / leader / blended roles (eq. 16-22, 47), wrench prediction, the walking
state machine, CoM and swing-foot trajectories at the control rate, and a
standalone closed-loop mode. Knows numpy, scipy and daqp only.

Online use (one call per control period)::

    from cocarry.wpg import WalkingPatternGenerator, WalkingParams
    wpg = WalkingPatternGenerator(WalkingParams(), role="follower")
    ref = wpg.update(h_world_com)   # (6,) [f; n] at the CoM, world-aligned [N, N m]
    ref.p_world_com, ref.swing, ref.support, ref.footsteps, ref.qp.ok
"""

from cocarry.wpg.generator import (
    QpReport,
    WalkingPatternGenerator,
    WalkingReference,
    feet_side_by_side,
)
from cocarry.wpg.mpc import PlannedStep
from cocarry.wpg.params import (
    Impedance,
    MpcWeights,
    RobotParams,
    TimingParams,
    TrackingGains,
    WalkingParams,
    WrenchBounds,
    YawImpedance,
)
from cocarry.wpg.roles import LeaderPath, Role, VelocitySegment
from cocarry.wpg.timing import FootPose, SupportBox
from cocarry.wpg.trajectories import SwingReference

__all__ = [
    "FootPose",
    "Impedance",
    "LeaderPath",
    "MpcWeights",
    "PlannedStep",
    "QpReport",
    "RobotParams",
    "Role",
    "SupportBox",
    "SwingReference",
    "TimingParams",
    "TrackingGains",
    "VelocitySegment",
    "WalkingParams",
    "WalkingPatternGenerator",
    "WalkingReference",
    "WrenchBounds",
    "YawImpedance",
    "feet_side_by_side",
]
