"""The grasp plan: postures and grasp-frame poses decided before a run (paper Sec. V-D2).

The paper assumes "a set of stable grasp point locations is given, along with
the corresponding pregrasp stance". cocarry derives both from the scenario with
the feasibility check's whole-body IK (:mod:`cocarry.carry.feasibility`): for
each posture (``pregrasp``, ``squeeze``, ``lifted``) a configuration with the
feet at their reference poses and the CoM over them, where every grasp frame
sits on its target.

The whole-body controller then servoes the grasp frames to the poses they have
in those configurations, and its posture task (33) pulls the joints toward them:

- a body-surface frame (chest, forearm, shoulder) is placed by the IK along its
  normal only; the rotation about the normal is whatever the arm allows. The
  scenario's full 6D pose may ask for a rotation the arm cannot make; the plan's
  pose is reachable by construction (within the feasibility tolerance);
- the posture reference gives the QP the redundancy resolution of a reachable
  stance, not the standing one, so the arms do not wander into a local minimum
  on their way to a far target.

Frame poses are stored in the object frame, so the runner can place them on the
object where it really is (e.g. where it was put down, for the release).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from cocarry.carry.feasibility import FeasibilityReport, upper_body_q_indices
from cocarry.carry.scenario import Scenario
from cocarry.errors import UnknownNameError
from cocarry.robot import RobotModel

GRASP_POSES: tuple[str, ...] = ("pregrasp", "squeeze")
"""Grasp poses the frames can be servoed to."""


@dataclass(frozen=True)
class GraspPlan:
    """Planned grasp postures and frame poses of one scenario on one robot.

    Attributes:
        postures: ``"pregrasp"``, ``"squeeze"``, ``"lifted"`` -> configuration
            (Pinocchio convention; legs and base at the reference) [m, -, rad].
        stances: The same postures as the IK found them, legs and base included
            (the configurations where the grasp frames sit on their targets) [m, -, rad].
        stance_com_m: Posture name -> the stance's centre of mass, world frame [m].
        T_object_frames: ``"pregrasp"`` or ``"squeeze"`` -> grasp frame -> its pose
            in the object frame [m, -].
        from_ik: True when the poses come from the IK; False when the IK missed
            (an infeasible scenario run anyway) and they are the scenario's own.
    """

    postures: Mapping[str, np.ndarray]
    stances: Mapping[str, np.ndarray]
    stance_com_m: Mapping[str, np.ndarray]
    T_object_frames: Mapping[str, Mapping[str, pin.SE3]]
    from_ik: bool

    def frame_targets(self, which: str, T_world_object: pin.SE3) -> dict[str, pin.SE3]:
        """World poses of the grasp frames for ``which`` with the object at ``T_world_object``."""
        if which not in self.T_object_frames:
            raise UnknownNameError("grasp pose", which, self.T_object_frames)
        return {f: T_world_object * T for f, T in self.T_object_frames[which].items()}

    def posture(self, which: str) -> np.ndarray:
        """The planned configuration ``which`` (``pregrasp``, ``squeeze``, ``lifted``)."""
        if which not in self.postures:
            raise UnknownNameError("grasp posture", which, self.postures)
        return self.postures[which]


def plan_grasp(scenario: Scenario, robot: RobotModel, report: FeasibilityReport) -> GraspPlan:
    """The grasp plan from a feasibility report of ``scenario`` on ``robot``.

    Only the upper body of each IK posture is kept (arms, torso, head): the legs
    and the base stay at the reference posture, which the walking controller owns.
    """
    T_world_object_inv = scenario.object.T_world_object().inverse()
    upper = upper_body_q_indices(robot)
    postures: dict[str, np.ndarray] = {}
    stances: dict[str, np.ndarray] = {}
    for check in report.postures:
        q = robot.q_reference.copy()
        if report.feasible:
            q[upper] = check.q[upper]
        postures[check.posture] = q
        stances[check.posture] = check.q.copy() if report.feasible else q
    poses: dict[str, dict[str, pin.SE3]] = {}
    for which in GRASP_POSES:
        if report.feasible:
            q_ik = next(c.q for c in report.postures if c.posture == which)
            poses[which] = {
                f: T_world_object_inv * robot.frame_pose(q_ik, f) for f in scenario.grasp.frames
            }
        else:
            own = {"pregrasp": scenario.grasp.pregrasp, "squeeze": scenario.grasp.squeeze}[which]
            poses[which] = {f: own[f].se3() for f in scenario.grasp.frames}
    coms = {which: robot.com(q) for which, q in stances.items()}
    return GraspPlan(postures, stances, coms, poses, report.feasible)
