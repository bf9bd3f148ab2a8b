"""What the grasp frames, the object and the body's height do in each state of a carry.

The FSM (:mod:`cocarry.carry.fsm`) picks a whole-body problem per state (eq. 41-46);
this module shapes that problem's set-point objectives (30) over time, beside the
states it serves:

- **approach** (pregrasp, squeeze of a body grasp): a minimum-jerk path in
  configuration space from the commanded configuration to the grasp plan's stance;
  the grasp frames' set-points are their poses along it, and its CoM is where the
  body balances while it reaches;
- **hands to the object** (pregrasp, squeeze, release): minimum-jerk moves of each
  grasp frame to its target on the object, rising first when below it (hands come
  over an object, not through it);
- **lift** (hold_lift): the robot's end of the object raised, pivoting about the
  partner's grip;
- **hold and walk**: the object moves rigidly with the walk (about the vertical, from
  the CoM and heading at the carry's start);
- **place** (hold_place): down to where it was picked up, then slowly further until the
  support takes it;
- **body-grasp stances**: the CoM height of the planned stances, changed along
  minimum-jerk paths (a shoulder grasp lifts by standing up).

:class:`CarryTargets` keeps the state these need (the paths under way, where the
object was held and put down) and gives one tick's :class:`ShapedTargets`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from cocarry.carry.fsm import CarryState, FsmOutput
from cocarry.carry.grasp_plan import GraspPlan
from cocarry.carry.scenario import Scenario
from cocarry.control.trajectory import ConfigurationTrajectory, PoseTrajectory, min_jerk
from cocarry.robot.model import RobotModel
from cocarry.sim.objects import ObjectSpec
from cocarry.spatial import cross
from cocarry.wbc.tasks import PoseReference

PLACE_LOWER_S = 1.0
PLACE_SPEED_MPS = 0.02
PLACE_DESCENT_MAX_M = 0.06
"""Placing: after ``PLACE_LOWER_S`` [s] the object keeps going down at ``PLACE_SPEED_MPS``
[m/s], at most ``PLACE_DESCENT_MAX_M`` [m] below its start height, until the support takes it."""
STANCE_HEIGHT_TIME_S = 1.0
"""Duration of a change of the CoM height between a body grasp's planned stances [s]."""


@dataclass(frozen=True)
class ShapedTargets:
    """One tick's set-points of a carry state (world frame).

    Attributes:
        frames: The grasp frames' references, by frame name (empty while no frame task
            has a set-point of its own).
        object: The object's reference while it is held, else None.
        object_in_grasp: The planned object frame in the first grasp frame while it is
            held, else None.
        posture: The posture task's reference (33) [m, -, rad].
        com_height_m: The CoM height of a body grasp's stance [m], or None (the walking
            controller's).
        standing_com: While a body grasp approaches, the approach path's CoM and its
            velocity, horizontal [m, m/s]: where the walking controller's standing CoM
            goes; else None.
    """

    frames: dict[str, PoseReference]
    object: PoseReference | None
    object_in_grasp: pin.SE3 | None
    posture: np.ndarray
    com_height_m: float | None
    standing_com: tuple[np.ndarray, np.ndarray] | None


@dataclass(frozen=True)
class _Approach:
    """The approach path's sample: configuration [m, -, rad], CoM [m] and its velocity [m/s]."""

    q: np.ndarray
    p_world_com: np.ndarray
    v_world_com: np.ndarray


class CarryTargets:
    """The per-state target shaping of one carry.

    Args:
        scenario: The scenario (its grasp and object).
        robot: The robot model (forward kinematics of the commanded configuration).
        grasp_plan: The planned grasp (targets on the object, stances, postures).
        obj: The carried object (the partner's handle).
    """

    def __init__(
        self, scenario: Scenario, robot: RobotModel, grasp_plan: GraspPlan, obj: ObjectSpec
    ) -> None:
        self.scenario = scenario
        self.robot = robot
        self.grasp_plan = grasp_plan
        self.frames = scenario.grasp.frames
        self.T_world_object_plan = scenario.object.T_world_object()
        self._body = scenario.grasp.type == "body"
        self._p_object_human = obj.handle("human")
        self.p_object_robot_end = np.mean(
            np.array([pose.position_m for pose in scenario.grasp.squeeze.values()], dtype=float),
            axis=0,
        )
        """Where the robot holds the object: the mean of its squeeze points, object frame [m]."""
        self.T_frame_object = grasp_plan.T_object_frames["squeeze"][self.frames[0]].inverse()
        """The planned object frame in the first grasp frame (the controller's grasp model)."""
        self.object_target_xy = self.T_world_object_plan.translation[:2].copy()
        """Where the object is to be put down: where it was held when the hold started,
        moved by the walk [m]."""
        self._data = robot.model.createData()  # the approach path's CoM
        self._carry_origin: tuple[np.ndarray, float] | None = None
        self._trajectories: dict[str, list[PoseTrajectory]] = {}
        self._approach_path: tuple[str, ConfigurationTrajectory] | None = None
        self._com_height_path: tuple[float, float, float] | None = None
        self._last_com_height: float | None = None
        self._place_start_s: float | None = None
        self._held_object: pin.SE3 | None = None
        self._placed_object: pin.SE3 | None = None

    # ------------------------------------------------------------ events
    def start_carry(self, p_world_com: np.ndarray, heading_rad: float) -> None:
        """The carry starts with the walking model's CoM [m] and feet heading [rad] there:
        the origin of the walk's motion that what the robot holds follows."""
        self._carry_origin = (np.array(p_world_com, dtype=float), float(heading_rad))

    def released(self, q_cmd: np.ndarray) -> None:
        """The release starts at the commanded configuration ``q_cmd``: the object is
        where the robot put it down, and the hands open around it there."""
        self._placed_object = self._commanded_pose(q_cmd, self.frames[0]) * self.T_frame_object

    def hold_ended(self) -> None:
        """The hold is over (released, or given up while squeezing)."""
        self._held_object = None

    # ------------------------------------------------------------ targets
    def grasp_targets(self, which: str | None) -> dict[str, pin.SE3]:
        """World poses of the grasp frames for ``which`` (pregrasp, squeeze; None:
        pregrasp) on the object where the controller believes it is: as planned until it
        is held, then where the robot put it down."""
        T_object = self._placed_object or self.T_world_object_plan
        return self.grasp_plan.frame_targets(which or "pregrasp", T_object)

    def posture(self, out: FsmOutput) -> np.ndarray:
        """The posture task's reference (33): the grasp plan's stance while grasping and
        holding, the reference posture otherwise [rad]."""
        if out.grasp_targets is not None:
            return self.grasp_plan.posture(out.grasp_targets)
        if out.holding:
            return self.grasp_plan.posture("lifted")
        return self.robot.q_reference

    def shape(
        self,
        out: FsmOutput,
        p_world_com_ref: np.ndarray,
        heading_rad: float,
        t_s: float,
        q_cmd: np.ndarray,
    ) -> ShapedTargets:
        """This tick's set-points for the FSM's output ``out``, with the walking
        reference's CoM [m] and heading [rad], at time ``t_s`` [s], from the controller's
        commanded configuration ``q_cmd``."""
        frames: dict[str, PoseReference] = {}
        posture = self.posture(out)
        approach = self._approach(out, t_s, q_cmd)
        height = self._stance_com_height(
            out, None if approach is None else approach.p_world_com, t_s
        )
        if approach is not None:
            frames = {f: PoseReference(self.robot.frame_pose(approach.q, f)) for f in self.frames}
            posture = approach.q
        elif out.grasp_targets is not None:
            for f, T in self.grasp_targets(out.grasp_targets).items():
                frames[f] = self._smooth(f, T, t_s, self._commanded_pose(q_cmd, f), rise_first=True)
        obj_target = None
        if out.holding:
            walk = self._walk_motion(p_world_com_ref, heading_rad)
            held = self._object_at_hold(q_cmd)
            lifted = self.lifted(held, out.object_lift_m - self.place_descent_m(out, t_s))
            # where the object is now in the controller's model, without the walk's motion
            now = walk.inverse() * self._commanded_pose(q_cmd, self.frames[0]) * self.T_frame_object
            obj_target = _moved(self._smooth("object", lifted, t_s, now), walk)
            # where it will be put down: the pose it was held at, moved by the walk
            self.object_target_xy = walk.act(held.translation)[:2]
            if len(self.frames) == 1:
                frame = self.frames[0]
                in_grasp = self.T_frame_object.inverse()
                # its own path key: this path is in the walk-unshifted frame, and a
                # release that started from it (under the frame's own key) began as far
                # behind the hand as the walk had gone (0.9 m: the hand was yanked back at
                # 1.7 m/s and the robot fell)
                held_path = self._smooth(f"{frame}:held", lifted * in_grasp, t_s, now * in_grasp)
                frames = {frame: _moved(held_path, walk)}
        return ShapedTargets(
            frames=frames,
            object=obj_target,
            object_in_grasp=self.T_frame_object if out.holding else None,
            posture=posture,
            com_height_m=height,
            standing_com=None
            if approach is None
            else (approach.p_world_com[:2], approach.v_world_com[:2]),
        )

    def lifted(self, T_world_object: pin.SE3, lift_m: float) -> pin.SE3:
        """The object with the robot's end raised by ``lift_m`` [m], pivoting about the
        partner's grip (the partner holds its end: raising the whole object would fight it)."""
        if lift_m == 0.0:
            return T_world_object
        p_human = T_world_object.act(self._p_object_human)
        p_robot = T_world_object.act(self.p_object_robot_end)
        arm = p_robot - p_human
        length = float(np.linalg.norm(arm[:2]))
        if length < 0.05:
            lifted = T_world_object.copy()
            lifted.translation = lifted.translation + np.array([0.0, 0.0, lift_m])
            return lifted
        axis = cross(np.array([0.0, 0.0, 1.0]), np.append(arm[:2] / length, 0.0))
        angle = float(np.arcsin(np.clip(lift_m / length, -1.0, 1.0)))
        R = pin.exp3(-angle * axis)
        rotation = pin.SE3(R, p_human - R @ p_human)
        return rotation * T_world_object

    def place_descent_m(self, out: FsmOutput, t_s: float) -> float:
        """How far below its start height the object is taken while placing [m].

        Placing lowers the object to where it was picked up, then keeps going down
        slowly (``PLACE_SPEED_MPS``, at most ``PLACE_DESCENT_MAX_M``) until the support
        takes it (the FSM's ``placed`` transition on the support's load): the robot's
        model of where the object is drifts by a centimetre or two over a carry, and a
        person puts a box down the same way, until they feel the table."""
        if out.state != CarryState.HOLD_PLACE:
            self._place_start_s = None
            return 0.0
        if self._place_start_s is None:
            self._place_start_s = t_s
        lowered = PLACE_SPEED_MPS * max(0.0, t_s - self._place_start_s - PLACE_LOWER_S)
        return min(lowered, PLACE_DESCENT_MAX_M)

    # --------------------------------------------------------- internals
    def _commanded_pose(self, q_cmd: np.ndarray, frame: str) -> pin.SE3:
        """World pose of a frame in the controller's own (integrated) configuration."""
        return self.robot.frame_pose(q_cmd, frame)

    def _walk_motion(self, p_world_com_ref: np.ndarray, heading_rad: float) -> pin.SE3:
        """How the walk has moved the robot since the carry started: the rigid motion about
        the vertical taking the CoM and heading it had then to the reference's now [m, rad].
        What the robot holds moves with it (a turn turns the object about the CoM)."""
        if self._carry_origin is None:
            return pin.SE3.Identity()
        com_at_carry, heading_at_carry = self._carry_origin
        turn = pin.rpy.rpyToMatrix(0.0, 0.0, heading_rad - heading_at_carry)
        c0 = np.r_[com_at_carry[:2], 0.0]
        c1 = np.r_[p_world_com_ref[:2], 0.0]
        return pin.SE3(turn, c1 - turn @ c0)

    def _approach(self, out: FsmOutput, t_s: float, q_cmd: np.ndarray) -> _Approach | None:
        """The reference configuration of the approach to the planned grasp and its
        centre of mass, or None.

        Reaching the pregrasp stance (and from it the squeeze stance) moves the arms
        far, around the object: straight lines of the grasp frames would run the arms
        into it or through unreachable regions. The approach follows a minimum-jerk
        path in configuration space from the commanded configuration to the plan's
        stance; the grasp frames' set-points are their poses along that path, so the
        frame tasks and the posture task agree all the way (the paper's set-point
        objectives (30) of eq. 43, with the planned stance as the path). Only for body
        grasps, toward the object where it was planned, when the plan comes from the IK.
        Hands come over the object along straight moves instead (they rise first, then
        cross), which keeps them clear of an object below them; so does the release.
        The stance's CoM, not the feet's centre, is where the body balances while it
        reaches: the walking controller's standing CoM follows the path's.
        """
        which = out.grasp_targets
        if (
            which is None
            or not self._body
            or self._placed_object is not None
            or not self.grasp_plan.from_ik
        ):
            self._approach_path = None
            return None
        path = self._approach_path
        if path is None or path[0] != which:
            q_goal = self.grasp_plan.stances[which]
            path = (
                which,
                ConfigurationTrajectory.between(self.robot.model, q_cmd, q_goal, t_s),
            )
            self._approach_path = path
        q, v = path[1].sample(t_s)
        data = self._data
        pin.centerOfMass(self.robot.model, data, q, v)
        return _Approach(q, data.com[0].copy(), data.vcom[0].copy())

    def _stance_com_height(
        self, out: FsmOutput, p_approach_com: np.ndarray | None, t_s: float
    ) -> float | None:
        """The CoM height of a body grasp's planned stances [m], or None (the walking
        controller's). A box on the shoulder is lifted by standing up: the body rises
        to the lifted stance and walks at that height (1 to 2 cm above the walking
        controller's pendulum height, a 1 % change of its time constant), and comes
        back down to the squeeze stance to put it down. Changes of
        height follow minimum-jerk paths of ``STANCE_HEIGHT_TIME_S``."""
        if not self._body or not self.grasp_plan.from_ik:
            goal = None
        elif p_approach_com is not None:
            goal = float(p_approach_com[2])
        elif out.grasp_targets is not None:  # the release: back to the pregrasp stance
            goal = float(self.grasp_plan.stance_com_m[out.grasp_targets][2])
        elif out.holding:
            # lifted while it is up; the squeeze stance's height to put it down
            stance = "lifted" if out.object_lift_m > 0.0 else "squeeze"
            goal = float(self.grasp_plan.stance_com_m[stance][2])
        else:
            goal = None
        if goal is None:
            self._com_height_path = None
            return None
        if p_approach_com is not None:
            self._com_height_path = None  # the approach path is smooth already
            self._last_com_height = goal
            return goal
        path = self._com_height_path
        if path is None or path[2] != goal:
            start = self._last_com_height if self._last_com_height is not None else goal
            path = (t_s, start, goal)
            self._com_height_path = path
        s, _, _ = min_jerk((t_s - path[0]) / STANCE_HEIGHT_TIME_S)
        self._last_com_height = path[1] + s * (path[2] - path[1])
        # placing's slow descent (a ramp already) on top of the smoothed stance height: as
        # part of the goal, it would restart the smoothing every tick and never apply
        return self._last_com_height - self.place_descent_m(out, t_s)

    def _object_at_hold(self, q_cmd: np.ndarray) -> pin.SE3:
        """The object frame as the controller models it from the moment the hold starts:
        the planned grasp offset applied to where the first grasp frame then is."""
        if self._held_object is None:
            self._held_object = self._commanded_pose(q_cmd, self.frames[0]) * self.T_frame_object
        return self._held_object

    def _smooth(
        self, key: str, T_goal: pin.SE3, t_s: float, T_from: pin.SE3, rise_first: bool = False
    ) -> PoseReference:
        """Reach a set-point along minimum-jerk paths.

        A new goal starts a new path from where the previous one is now, or from
        ``T_from`` once the previous one is over. With ``rise_first`` a frame below its
        goal first rises to the goal's height, then moves across (hands come over an
        object, not through it)."""
        legs = self._trajectories.get(key)
        if legs is None or not legs[-1].T_end.isApprox(T_goal, 1e-6):
            # from where the previous path is now if it is still under way; from the
            # frame's present commanded pose otherwise (a path that ended long ago, before
            # a walk, is stale)
            ongoing = legs is not None and not legs[-1].done(t_s)
            start = _sample_legs(legs, t_s)[0] if ongoing and legs is not None else T_from
            if rise_first and start.translation[2] < T_goal.translation[2] - 0.02:
                via = pin.SE3(T_goal.rotation, np.r_[start.translation[:2], T_goal.translation[2]])
                first = PoseTrajectory.between(start, via, t_s)
                legs = [first, PoseTrajectory.between(via, T_goal, t_s + first.duration_s)]
            else:
                legs = [PoseTrajectory.between(start, T_goal, t_s)]
            self._trajectories[key] = legs
        pose, velocity, acceleration = _sample_legs(legs, t_s)
        return PoseReference(pose, velocity, acceleration)


def _sample_legs(legs: list[PoseTrajectory], t_s: float) -> tuple[pin.SE3, np.ndarray, np.ndarray]:
    """Sample a chain of trajectories: the first one not finished at ``t_s`` (or the last)."""
    for leg in legs:
        if not leg.done(t_s):
            return leg.sample(t_s)
    return legs[-1].sample(t_s)


def _moved(ref: PoseReference, motion: pin.SE3) -> PoseReference:
    """A pose reference carried by the rigid ``motion`` (world frame): the pose moved, its
    velocity and acceleration turned with it."""
    R = motion.rotation
    turn = np.kron(np.eye(2), R)
    return PoseReference(motion * ref.T_world_target, turn @ ref.velocity, turn @ ref.acceleration)
