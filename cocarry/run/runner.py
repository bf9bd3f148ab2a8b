"""One closed-loop carrying run: the paper's Fig. 4 pipeline in MuJoCo.

A control tick reads top to bottom (every 5 ms):

1. read the robot's sensors (:class:`cocarry.interface.RobotSensors`);
2. estimate: wrist wrenches filtered, compensated and moved to the CoM (the
   ``h`` of eq. 3; under a body grasp, which no wrist feels, ``h`` comes from the
   centroidal observer on the feet, :mod:`cocarry.estimation.centroidal_wrench`),
   measured CoM, measured ZMP from the foot contacts;
3. walking pattern generator (Sec. IV): one MPC iteration with the measured
   wrench, in the role the FSM asks for;
4. carrying FSM (Sec. II-B, Fig. 2): one step with the sensed values (the fall
   risk from :mod:`cocarry.control.balance_monitor`); it selects the whole-body
   problem (41-46);
5. whole-body QP (Sec. V) on that problem, the CoM target shifted by the DCM
   stabiliser (:mod:`cocarry.control.stabilizer`);
6. joint set-points to the simulator; log.

The robot moves only through its actuators and the object only through
contacts and the grasp welds; the human partner is the environment. The only
interventions on the world are the ones a person would make: the trestle the
object starts on is taken away once the object is lifted, and brought back
under it where the carriers stop to put it down.
"""

from __future__ import annotations

import dataclasses
import logging
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import TypeVar

import numpy as np
import pinocchio as pin

from cocarry.carry.feasibility import FeasibilityReport, check_feasibility
from cocarry.carry.fsm import CarryFsm, CarryState, FsmOutput, SensedState, WpgMode
from cocarry.carry.grasp_plan import GraspPlan, plan_grasp
from cocarry.carry.scenario import Role, Scenario
from cocarry.carry.targets import CarryTargets
from cocarry.control.balance_monitor import BalanceMonitor
from cocarry.control.force_monitor import ForceAssessment, ForceMonitor, ForceMonitorParams
from cocarry.control.stabilizer import DcmStabilizer
from cocarry.estimation.centroidal_wrench import CentroidalWrenchObserver
from cocarry.estimation.hold_wrench import hand_wrenches_for_dynamics
from cocarry.estimation.wrist_ft import (
    ExternalWrench,
    SidewaysLowPass,
    WristWrenchEstimator,
)
from cocarry.interface import JointCommand, RobotSensors
from cocarry.robot.description import SIDES, Side
from cocarry.robot.model import RobotModel, base_tilt_deg, load_robot
from cocarry.run.record import RunRecord, RunResult, RunTiming, result_from_log, run_metadata
from cocarry.run.settings import apply_settings, with_robot_settings
from cocarry.run.signals import Signals
from cocarry.run.stages import StageClock
from cocarry.sim.disturbance import ObjectPush
from cocarry.sim.human import ForceRamp, HumanParams
from cocarry.sim.human import PathSegment as HumanSegment
from cocarry.sim.objects import get_object
from cocarry.sim.render import VideoRecorder
from cocarry.sim.supports import bring_supports_back, initial_supports, object_bottom_m
from cocarry.sim.world import HumanSetup, World, WorldConfig
from cocarry.spatial import xyz
from cocarry.wbc import states
from cocarry.wbc.controller import (
    MeasuredState,
    WbcParams,
    WbcResult,
    WbcTargets,
    WholeBodyController,
)
from cocarry.wbc.states import FrameServo, Phase, ServoMode, StateProblem
from cocarry.wbc.tasks import PointReference, PoseReference, TaskGains
from cocarry.wpg.generator import WalkingPatternGenerator, WalkingReference
from cocarry.wpg.params import GRAVITY_MPS2, Impedance, RobotParams, WalkingParams
from cocarry.wpg.roles import LeaderPath, VelocitySegment
from cocarry.wpg.timing import FootPose

log = logging.getLogger(__name__)
P = TypeVar("P")

FALL_DROP_M = 0.25
WBC_WRENCH_CUTOFF_HZ: float | None = 0.3
"""Cut-off of the low-pass on the sideways force and yaw torque of the hand wrenches the
whole-body dynamics get [Hz] (:class:`~cocarry.estimation.wrist_ft.SidewaysLowPass`;
None: the estimator's own 10 Hz filter only). On 50 drawn follower variants (seed 11,
short) 12 complete against 6 without; the whole wrench at 0.3 Hz gave 14 but the full
``sustained-force`` (40 N along the heading) fell; at 1.5 Hz the lag made the 4.6 Hz loop
worse (23 N standard deviation)."""
DROP_HEIGHT_M = 0.05
"""The object is on the floor when its lowest point is below this height [m]."""
CONTAINMENT_TOLERANCE_M = 1e-3
"""A measured CoP this far outside the support polygon still counts as inside it [m]."""
QP_FAILURE_S = 0.1
"""A QP failure for the FSM (its safe state): the whole-body QP has returned its fallback
command this long in a row [s]. Shorter failures are bridged by the fallback command,
logged and counted (the 40 N pushes of sustained-force saturate the left shoulder roll
and wrist for up to 60 ms)."""
CALIBRATION_S = 0.4
POSTURE_WEIGHT = 0.3
"""Posture-task weight of the carrying runs [-]: at the controller's default (0.1) the
integrated posture drifts into a crouch over a carry; at 1.0 the grasp tasks lose."""
IDLE_POSTURE_WEIGHT = 10.0
"""Posture-task weight of the joints that move neither a grasp frame nor a foot (a free
arm, the head) [-]: at POSTURE_WEIGHT the QP swung shoulder-box's free arm at up to
2.4 rad/s to help the CoM task while walking, into its shoulder roll limit."""
BODY_OBJECT_WEIGHT = (1.0, 1.0, 100.0, 100.0, 100.0, 100.0)
"""Object-task weights of a body grasp, per world axis (x, y, z, roll, pitch, yaw) [-].

A body grasp's object frame rides on a body link (the chest, a shoulder pad), and
the hold constraints lock the other grasp frames to it: the object task is then a
pose task on the upper body itself. At the hand grasps' weight (100 on every axis)
its horizontal target, which moves with the CoM reference, pins the upper body to
that reference, and only the pelvis is left to absorb the swing leg's mass:
front-wrap-box's first steps pitched the pelvis 16 deg back and yawed it 15 deg
under an upright chest, and the robot fell after 7 steps (with the base orientation
task on, after 5). Weak horizontally, the object follows the body that the CoM task
places; its height and orientation stay held."""
FOLLOWER_IMPEDANCE = Impedance(mass_kg=30.0, damping_ns_per_m=4.0)
"""The follower's impedance in the closed loop (eq. 16): M = 30 kg, B = 4 N s/m, K = 0.

A partner whose body admittance has damping B_h walks at ``B_h / (B_h + B)`` of its
intended speed against a pure damper B: with the paper's 100 N s/m against a 60 N s/m
partner, 0.375 (measured 0.39 on the full stretcher run). B = 4 gives 0.94 at 60 N s/m
and 0.88 at 30 N s/m. A light damper alone would make the loop through the partner's
admittance mass M_h unstable (its loop gain M_h / (M tau) for a filter of time constant
tau); the virtual mass M, heavier than the partners' 2-20 kg, keeps the coupled pair
passive: the partner then pulls a 30 kg mass with a light damper, which reaches its pace
in ``(M + M_h) / (B + B_h)`` (0.5 s with the stretcher's partner). Its acceleration and
speed are bounded in the generator (``follower_accel_max_mps2``), so the robot's sway
(about 1.5 N at the stepping rate) moves it by millimetres and the wrench needs no
gait-cycle averaging: the generator gets the wrist sensors' filtered wrench, the
gait-averaged pull only decides when to start and stop."""
FOLLOWER_TRACK_WEIGHT = 50.0
"""The follower's MPC tracks its impedance's own trajectory (eq. 16 integrated in the
generator, tracked with the leader's law, eq. 19-20, at the leader's weight) instead of
weighing eq. 17 at every sample: eq. 17's ``M cdd`` term at M = 30 kg priced the sway a
step needs so high that the MPC kept the feet together under a lateral pull (0 m/s
sideways at 3 N; 0.041 m/s tracked, the MPC alone), and the robot could not follow a
partner walking at an angle. Same partner speed ratio straight ahead (0.87 stretcher)."""
MPC_SOLVE_PERIOD_S = 0.005
"""The closed loop solves the walking MPC every control tick (``TimingParams.solve_period_s``).

At 40 Hz (0.025 s, the plan sampled in between) the walking stage's time halves, the
follower reacts as when solved every tick (the short runs' follower lags within 0.03 s,
the full runs' partner speed ratios within 0.01) and every shipped scenario completes
with its figures, also with a 2.5 ms physics step; but of the first 107 envelope
variants, with both, 78 completed against 85 (3 gained, 10 lost; 7 timed out walking on:
a stopped follower's own sway pulls on the partner's hand past the restart threshold,
and it starts again, stop after stop). With the 2.5 ms step alone and the MPC every
tick, the first 200 completed 166 against 167 (7 gained, 8 lost, none timed out): see
``WorldConfig.timestep_s``."""
FOLLOWER_DEADZONE_N = 0.25
"""Force norm the follower's impedance ignores [N]: against B = 4 N s/m, a bias of the
hand calibration of a few tenths of a newton would otherwise walk the robot at several
cm/s away from a partner standing still."""


@dataclass(frozen=True)
class RunOptions:
    """How to run a scenario.

    Attributes:
        robot: Robot registry name (default: the scenario's).
        duration_s: Longest simulated time [s] (default: the scenario's own length).
        short: The scenario is its short (CI) version (recorded in ``run.json``, so that
            ``cocarry report`` and ``cocarry replay`` rebuild the same one).
        video: MP4 path, or None.
        record: Folder to stream the run's record into while it runs
            (:mod:`cocarry.run.record`), or None to keep it in memory only.
        seed: Seed of the sensor noise [-].
        wrist_noise_n: Standard deviation of the wrist force noise [N].
        dcm_gain: DCM stabiliser gain [-].
    """

    robot: str | None = None
    duration_s: float | None = None
    short: bool = False
    video: Path | None = None
    record: Path | None = None
    seed: int = 0
    wrist_noise_n: float = 0.2
    dcm_gain: float = 1.5


def _pushes(scenario: Scenario) -> tuple[ObjectPush, ...]:
    """The scenario's pushes as the world applies them (force vectors, end times)."""
    pushes = []
    for p in scenario.pushes:
        heading = np.radians(p.heading_deg)
        force = (p.force_n * float(np.cos(heading)), p.force_n * float(np.sin(heading)), 0.0)
        end = p.end_s(scenario.durations.carry_s)
        pushes.append(ObjectPush(p.time_s, end, force, p.ramp_s, by=p.by))
    return tuple(pushes)


def _robot_params(robot: RobotModel) -> RobotParams:
    """The walking MPC's reduced model, from the robot description and reference posture."""
    q = robot.q_reference
    soles = {side: robot.frame_pose(q, f"{side}_sole").translation for side in SIDES}
    distance = float(soles["left"][1] - soles["right"][1])
    foot = robot.description.feet["left"]
    return RobotParams(
        mass_kg=robot.mass_kg,
        com_height_m=float(robot.com(q)[2]),
        sole_length_m=foot.length_m,
        sole_width_m=foot.width_m,
        feet_distance_m=distance,
        feet_distance_min_m=min(distance, 0.9 * distance),
        feet_distance_max_m=max(distance + 0.1, 1.5 * distance),
    )


def walking_params(robot: RobotModel) -> WalkingParams:
    """The closed loop's walking parameters for ``robot``: its reduced model
    (:func:`_robot_params`), the follower's impedance and dead zone of this loop, the MPC
    solved every ``MPC_SOLVE_PERIOD_S``, then the robot's own settings (its description's
    ``controller_settings["wpg"]``). A scenario's ``[gains.wpg]`` go on top."""
    # the partner's spring in the ZMP model (WalkingParams.partner_stiffness) stays
    # off unless a scenario's [gains.wpg] or a campaign's --set turns it on: at 400
    # N/m sideways under body grasps (and an arm margin of 0.6), the 500 envelope
    # variants completed 35 that had fallen and lost 37 (README, Campaigns)
    params = dataclasses.replace(
        WalkingParams(),
        robot=_robot_params(robot),
        timing=dataclasses.replace(WalkingParams().timing, solve_period_s=MPC_SOLVE_PERIOD_S),
        impedance=FOLLOWER_IMPEDANCE,
        follower_deadzone_n=FOLLOWER_DEADZONE_N,
        weights=dataclasses.replace(
            WalkingParams().weights, follower=0.0, follower_track=FOLLOWER_TRACK_WEIGHT
        ),
    )
    return with_robot_settings(params, robot.description, "wpg")


def _posture_weights(robot: RobotModel, frames: tuple[str, ...]) -> tuple[float, ...]:
    """Posture weight per actuated joint: IDLE_POSTURE_WEIGHT where the joint moves
    neither a grasp frame nor a sole, POSTURE_WEIGHT elsewhere [-]."""
    model = robot.model
    used: set[int] = set()
    for frame in (*frames, *(f"{side}_sole" for side in SIDES)):
        used.update(model.supports[model.frames[robot.frame_id(frame)].parentJoint])
    weights: list[float] = []
    for j in range(2, model.njoints):  # after the universe and the floating base
        w = POSTURE_WEIGHT if j in used else IDLE_POSTURE_WEIGHT
        weights += [w] * model.joints[j].nv
    return tuple(weights)


def _object_gains(grasp_type: str) -> TaskGains:
    """The object task's gains for a grasp type: the controller's default for hands,
    with BODY_OBJECT_WEIGHT for a body grasp."""
    default = WbcParams().object
    if grasp_type != "body":
        return default
    return dataclasses.replace(default, weight=BODY_OBJECT_WEIGHT)


def _leader_path(segments: tuple, skip_s: float = 0.0) -> LeaderPath:
    """The scenario's leader path (headings in degrees) as the WPG's reference path,
    without its first ``skip_s`` seconds [s] (a segment cut short keeps its heading at
    the cut, its turn shortened in proportion)."""
    out = []
    for s in segments:
        duration = s.duration_s
        heading, turn = np.radians(s.heading_deg), np.radians(s.turn_deg)
        if skip_s >= duration:
            skip_s -= duration
            continue
        if skip_s > 0.0:
            heading += turn * skip_s / duration
            turn *= (duration - skip_s) / duration
            duration -= skip_s
            skip_s = 0.0
        out.append(VelocitySegment(s.speed_mps, heading, duration, turn))
    if segments and not out:  # the whole path is behind: stand
        out.append(VelocitySegment(0.0, np.radians(segments[-1].heading_deg), 1.0))
    return LeaderPath(tuple(out))


def build_world(scenario: Scenario, robot: str) -> World:
    """The scenario's MuJoCo world for ``robot``: the object where it starts, its supports,
    the human partner holding it (its intention not started) and the pushes."""
    sc = scenario
    obj = get_object(sc.object.kind, sc.object.mass_kg)
    T_obj = sc.object.T_world_object()
    supports = initial_supports(obj, T_obj, sc.object.supports)
    human = HumanSetup(
        params=HumanParams(
            admittance_mass_kg=sc.human.admittance_mass_kg,
            admittance_damping_n_s_per_m=sc.human.admittance_damping_n_s_per_m,
            weight_share=sc.human.weight_share,
            start_delay_s=1e9,  # the intention starts with the carry
        ),
        path=tuple(
            HumanSegment(
                abs(s.speed_mps),
                np.radians(s.heading_deg) + (np.pi if s.speed_mps < 0 else 0.0),
                s.duration_s,
                np.radians(s.turn_deg),
            )
            for s in sc.human.path
        ),
        force_profile=tuple(
            ForceRamp(f.force_n, np.radians(f.heading_deg), f.duration_s)
            for f in sc.human.force_profile
        ),
    )
    config = WorldConfig(robot=robot, floor_friction=sc.floor_friction)
    return World(config, obj, T_obj, human, supports=supports, pushes=_pushes(sc))


class CarryRun:
    """Builds the world and the controllers of a scenario and runs the closed loop.

    Args:
        scenario: The scenario.
        options: How to run it.
        feasibility: The scenario's feasibility report on the run's robot, if already
            computed (the grasp plan is made from it; computed here otherwise).
    """

    def __init__(
        self,
        scenario: Scenario,
        options: RunOptions | None = None,
        feasibility: FeasibilityReport | None = None,
    ) -> None:
        self.options = options or RunOptions()
        self.scenario = scenario
        self.robot_name = self.options.robot or scenario.robot
        self.robot = load_robot(self.robot_name)
        if feasibility is None:
            feasibility = check_feasibility(scenario, self.robot_name)
        self.grasp_plan: GraspPlan = plan_grasp(scenario, self.robot, feasibility)
        sc = scenario
        self.world = build_world(scenario, self.robot_name)
        self.config = self.world.config
        assert self.world.object_spec is not None
        self.object = self.world.object_spec
        self.dt = self.config.control_period_s
        self.estimator = WristWrenchEstimator(self.robot, self.dt)
        # a body grasp carries on the chest, forearms or a shoulder, where no sensor is:
        # the wrench at the CoM comes from the feet and the momentum instead
        self.observer = (
            CentroidalWrenchObserver(self.robot, self.dt) if sc.grasp.type == "body" else None
        )
        wbc_params = WbcParams(
            dt_s=self.dt,
            posture=TaskGains(
                stiffness=10.0, weight=_posture_weights(self.robot, scenario.grasp.frames)
            ),
            object=_object_gains(scenario.grasp.type),
        )
        wbc_params = with_robot_settings(wbc_params, self.robot.description, "wbc")
        self.wbc = WholeBodyController(self.robot, self._scenario_settings(wbc_params, "wbc"))
        self.wbc.reset(self.robot.q_reference)
        wpg_params = self._scenario_settings(walking_params(self.robot), "wpg")
        self.stabilizer = DcmStabilizer(wpg_params.robot.com_height_m, gain=self.options.dcm_gain)
        self.balance = BalanceMonitor()
        monitor_params = with_robot_settings(
            ForceMonitorParams(), self.robot.description, "monitor"
        )
        self.force_monitor = ForceMonitor(
            wpg_params.robot,
            self._scenario_settings(monitor_params, "monitor"),
            leader_bound_n=scenario.role.leader_max_force_n,
        )
        self._force = ForceAssessment(0.0, (0.0, 0.0), brace=False, cause=None)
        """This tick's judgement of the partner's force (the dangerous-force monitor)."""
        self._braced = False
        self._braced_at_carry_s = 0.0  # the carry time a brace started at [s]
        self._monitor_tare = np.zeros(6)
        """The carried load's static wrench (f_z, n_x, n_y at the carry's start), which the
        force monitor does not count as the partner's [N, N m]."""
        q = self.robot.q_reference
        feet: dict[Side, FootPose] = {}
        for side in SIDES:
            T = self.robot.frame_pose(q, f"{side}_sole")
            feet[side] = FootPose(float(T.translation[0]), float(T.translation[1]), 0.0)
        self.wpg = WalkingPatternGenerator(wpg_params, feet=feet)
        self.fsm = CarryFsm(scenario)
        self.frames = scenario.grasp.frames
        self._rng = np.random.default_rng(self.options.seed)
        self._data = self.robot.model.createData()
        """The measured state's kinematics, computed once a tick at its start (run)."""
        self.targets = CarryTargets(scenario, self.robot, self.grasp_plan, self.object)
        self._grasp_links = {p.name: p.link for p in self.world.grasp_points()}
        self._calibration: list[RobotSensors] = []
        self._carry_started = False
        self._role: Role | None = None
        self._supports_back = True
        self._latched: dict[str, float] = {}
        timing = self.wpg.params.timing
        self._pull_ticks = round(2 * (timing.single_support_s + timing.transition_s) / self.dt)
        self._pull_window: list[np.ndarray] = []
        self._pull_sum = np.zeros(6)
        self._pull_mean = np.zeros(6)
        self._fallback_s = 0.0  # how long the whole-body QP has been failing [s]
        self._measured_com = (np.zeros(3), np.zeros(3))
        """This tick's measured CoM position [m] and velocity [m/s], world frame."""
        self._state_index = {state: i for i, state in enumerate(CarryState)}
        self._wbc_wrench_filters: dict[str, SidewaysLowPass] = {}
        self._base_z0 = float(self.world.read().q[2])
        """The base's height at the start, for the fall test [m]."""
        self._object_bottom_m = object_bottom_m(self.object)
        self._hull_key = b""  # the loaded soles' corners [mm] of the hull below
        self._hull_equations = np.zeros((0, 3))

    def _scenario_settings(self, params: P, controller: str) -> P:
        """``params`` with the scenario's ``[gains.CONTROLLER]`` applied."""
        return apply_settings(params, self.scenario.gains.get(controller, {}), controller)

    # ----------------------------------------------------------------- run
    def run(
        self,
        progress: Callable[[float, float], None] | None = None,
        stop: Callable[[], bool] | None = None,
        before_tick: Callable[[float], None] | None = None,
    ) -> RunResult:
        """Run until the FSM is done, the robot fell, the physics diverged, the time is up,
        or ``stop()`` says to stop (checked before each tick: an interrupted run).

        ``before_tick(t_s)`` is called with the simulated time [s] before each tick, after
        ``stop``: the live mode (:mod:`cocarry.live`) applies a person's inputs there,
        draws the viewer and keeps the loop to real time."""
        duration = self.options.duration_s or self._natural_duration()
        recorder = VideoRecorder(self.world, self.options.video) if self.options.video else None
        record = RunRecord(self.options.record) if self.options.record is not None else None
        signals = Signals(block_rows=max(1, round(1.0 / self.dt)))
        if record is not None:
            record.begin(self._metadata(duration))
            signals.sink = lambda names, block: record.write_block(
                signals.layout, names, block, self.fsm.log_records()
            )
        wpg_ms: list[float] = []
        clock = StageClock(round(duration / self.dt))
        interrupted = False
        out: FsmOutput | None = None
        start = time.perf_counter()
        ticks = round(duration / self.dt)
        for tick in range(ticks):
            if stop is not None and stop():
                interrupted = True
                log.warning("t=%.2f s: the run was interrupted", self.world.time_s)
                break
            if before_tick is not None:
                before_tick(self.world.time_s)
            clock.start()
            sensors = self._noisy(self.world.read())
            # the measured state's kinematics, once a tick: its CoM, and the frames that
            # the FSM's distances and the log's support hull read
            pin.centerOfMass(self.robot.model, self._data, sensors.q, sensors.v)
            pin.updateFramePlacements(self.robot.model, self._data)
            self._measured_com = (self._data.com[0].copy(), self._data.vcom[0].copy())
            wrench = self._estimate(sensors)
            h = wrench.at_com.copy() if wrench is not None else np.zeros(6)
            f_follower = h[:2].copy()
            averaged = self._pull_average(h)
            h[:2] = averaged[:2]
            self._force = self.force_monitor.update(
                sensors.time_s,
                averaged - self._monitor_tare if self._carry_started else np.zeros(6),
                self.wpg.feet_heading_rad,
            )
            clock.lap("sensing")
            ref = self._walking_step(h, f_follower, float(h[5]), out)
            if ref.qp.solved:
                wpg_ms.append(ref.qp.solve_ms)
            clock.lap("walking")
            sensed = self._sensed(sensors, wrench, ref, out)
            out = self.fsm.step(sensed)
            clock.lap("fsm")
            self._world_events(out)
            self._bring_supports_back(out)
            clock.lap("other")
            problem, targets = self._whole_body_targets(sensors, wrench, ref, out)
            clock.lap("wbc_targets")
            result = self.wbc.step(problem, targets, MeasuredState(sensors.q, sensors.v))
            self._fallback_s = self._fallback_s + self.dt if result.fallback else 0.0
            clock.lap("wbc_qp")
            command = JointCommand(q_set_rad=result.joint_setpoints)
            self.world.send(command)
            self.world.step()
            if recorder is not None:
                recorder.capture()
            clock.lap("physics")
            ending = self._ending(sensors)
            self._log(signals, sensors, wrench, ref, out, result, command, ending)
            clock.lap("logging")
            if ending is not None:
                break
            if progress is not None and tick % 40 == 0:
                progress(sensors.time_s, duration)
            clock.lap("other")
            if self.fsm.done:
                break
        wall = time.perf_counter() - start
        signals.close()
        if recorder is not None:
            recorder.close()
        if record is not None:
            record.write_fsm_log(self.fsm.log_records())
        return result_from_log(
            self.scenario,
            self.robot_name,
            self.object.weight_n,
            signals,
            self.fsm.log_records(),
            self.dt,
            interrupted,
            RunTiming(wall_time_s=wall, wpg_solve_ms=wpg_ms, stages_ms=clock.per_tick_ms()),
        )

    def _metadata(self, duration_s: float) -> dict[str, object]:
        """``run.json`` (:func:`cocarry.run.record.run_metadata`)."""
        o = self.options
        return run_metadata(
            self.scenario,
            self.robot_name,
            o.short,
            duration_s=duration_s,
            seed=o.seed,
            wrist_noise_n=o.wrist_noise_n,
            dcm_gain=o.dcm_gain,
            control_period_s=self.dt,
        )

    def _ending(self, sensors: RobotSensors) -> str | None:
        """``"unstable"`` if the physics diverged this tick, ``"fell"`` if the robot fell,
        else None (the tick's ``sensors`` were read before the physics step)."""
        problem = self.world.instability()
        if problem is not None:
            log.error("t=%.2f s: the simulation became unstable: %s", sensors.time_s, problem)
            return "unstable"
        floor = self.world.robot_floor_contacts()
        drop = self._base_z0 - sensors.q[2]
        if drop > FALL_DROP_M or floor:
            log.warning(
                "t=%.2f s: the robot fell (base drop %.2f m, on the floor: %s)",
                sensors.time_s,
                drop,
                floor,
            )
            return "fell"
        return None

    def _natural_duration(self) -> float:
        """Time for grasping, the carry and placing, with margins [s]."""
        sc = self.scenario
        t = sc.timeouts
        human = sum(s.duration_s for s in sc.human.path) + sum(
            f.duration_s for f in sc.human.force_profile
        )
        leader = sum(s.duration_s for s in sc.leader_path)
        carry = max(sc.durations.carry_s, human, leader)
        return float(
            sc.durations.settle_s
            + t.pregrasp_s
            + t.squeeze_s
            + t.lift_s
            + carry
            + t.place_s
            + t.release_s
            + 4.0
        )

    # ------------------------------------------------------------ sensing
    def _noisy(self, sensors: RobotSensors) -> RobotSensors:
        sigma = self.options.wrist_noise_n
        if sigma <= 0:
            return sensors
        wrists = {
            side: dataclasses.replace(
                r,
                force_n=r.force_n + self._rng.normal(0.0, sigma, 3),
                torque_nm=r.torque_nm + self._rng.normal(0.0, 0.1 * sigma, 3),
            )
            for side, r in sensors.wrists.items()
        }
        return dataclasses.replace(sensors, wrists=wrists)

    def _estimate(self, sensors: RobotSensors) -> ExternalWrench | None:
        """Calibrate the hands during the first standing period, then process every tick.

        Under a body grasp the wrench at the CoM (eq. 3's) is the centroidal observer's
        (:mod:`cocarry.estimation.centroidal_wrench`); the hands' own readings stay the
        wrist sensors'."""
        at_com = self.observer.update(sensors) if self.observer is not None else None
        if self.estimator.loads is None:
            if sensors.time_s > 0.5 * CALIBRATION_S:
                self._calibration.append(sensors)
            self.estimator.filtered(sensors)
            if sensors.time_s >= CALIBRATION_S:
                self.estimator.calibrate(self._calibration)
            return None
        wrench = self.estimator.update(sensors)
        if at_com is not None:
            wrench = dataclasses.replace(wrench, at_com=at_com)
        return wrench

    def _sensed(
        self,
        sensors: RobotSensors,
        wrench: ExternalWrench | None,
        ref: WalkingReference,
        out: FsmOutput | None,
    ) -> SensedState:
        data = self._data  # the measured frames of this tick (run)
        distances = {}
        targets = self.targets.grasp_targets(out.grasp_targets if out is not None else None)
        # Targets are where the controller believes the object is, in its own model of
        # the robot (its integrated state drifts from the real one by a centimetre or two
        # and a degree of yaw over a carry). The distance that says a target is reached is
        # taken in the robot's base frame: the measured frame, from the joint encoders,
        # against the target relative to the base the controller believes in.
        T_base_world_measured = pin.XYZQUATToSE3(sensors.q[:7]).inverse()
        T_base_world_model = pin.XYZQUATToSE3(self.wbc.q_cmd[:7]).inverse()
        for frame in self.frames:
            p = T_base_world_measured.act(data.oMf[self.robot.frame_id(frame)].translation)
            p_target = T_base_world_model.act(targets[frame].translation)
            distances[frame] = float(np.linalg.norm(p - p_target))
        h = self._pull_mean
        contact = self._grasp_contacts(out)
        return SensedState(
            time_s=sensors.time_s,
            contact_force_n=contact,
            target_distance_m=distances,
            wrist_force_n={side: xyz(wrench.hands_world[side]) for side in SIDES}
            if wrench is not None
            else {},
            interaction_force_n=(float(h[0]), float(h[1])) if self._carry_started else (0.0, 0.0),
            support=_phase(ref.support),
            walking=ref.walking,
            object_height_m=self._robot_end_height(),
            support_force_n=self.world.support_force_n(),
            wbc_ok=self._fallback_s < QP_FAILURE_S - 1e-9,
            fall_risk=self.balance.fall_risk(sensors.q, self.wbc.q_cmd),
            follower_moving=bool(
                np.linalg.norm(self.wpg.v_world_follower) > self.wpg.params.follower_moving_mps
            ),
            force_brace=self._force.brace,
            force_cause=self._force.cause,
            force_over_bound=self._force.over_bound,
            force_over_bound_cause=self._force.over_bound_cause,
        )

    def _pull_average(self, h_world_com: np.ndarray) -> np.ndarray:
        """The partner's wrench at the CoM (6,) averaged over one gait cycle (two steps)
        [N, N m]: its horizontal pull decides walking, the whole wrench the force monitor.

        The robot's own sway makes the measured force oscillate at the stepping
        rate, forward at each step and sideways at every second one (about +-1.5 N
        with a stretcher); decisions on a 1 N threshold need that component gone. A
        moving average over exactly one gait cycle removes it, with one step of lag.
        """
        self._pull_window.append(np.array(h_world_com, dtype=float))  # a copy, never a view
        self._pull_sum += self._pull_window[-1]
        if len(self._pull_window) > self._pull_ticks:
            self._pull_sum -= self._pull_window.pop(0)
        self._pull_mean = self._pull_sum / len(self._pull_window)
        return self._pull_mean

    def _grasp_contacts(self, out: FsmOutput | None) -> dict[str, float]:
        """Contact force per grasp frame [N]. While squeezing, a frame that touches the object
        with the squeeze force closes its grip at once (its hold is made), as a gripper
        closing on contact would; its force is then latched at the largest value felt. A
        frame that only presses (``grasp.press_frames``) reports its live contact force."""
        forces = {
            f: self.world.contact_force_with_object(self._grasp_links[f]) for f in self.frames
        }
        squeezing = out is not None and out.state == CarryState.SQUEEZE
        need = self.scenario.grasp.squeeze_force_n
        press = self.scenario.grasp.press_frames
        for frame, force in forces.items():
            if frame in press:  # presses only: its live contact force
                continue
            if squeezing and force >= need and frame not in self._latched:
                self.world.grasp(frame, require_contact=False)
                self._latched[frame] = force
            if frame in self._latched:
                self._latched[frame] = max(self._latched[frame], force)
                forces[frame] = self._latched[frame]
        return forces

    # ------------------------------------------------------------ walking
    def _walking_step(
        self, h: np.ndarray, f_follower: np.ndarray, n_z_nm: float, out: FsmOutput | None
    ) -> WalkingReference:
        """One MPC iteration with the wrench ``h`` at the CoM (its model of the ZMP, eq. 3,
        and the follower's impedance, eq. 17), the gait-averaged ``pull`` (its
        decisions to start and stop, zero where the FSM does not let it walk) and the
        vertical torque ``n_z_nm`` [N m] as measured, for the follower's turning (its yaw
        impedance bounds its own acceleration, as the forward impedance does with
        ``f_follower``; a gait-cycle mean would lag it by half a cycle). Before the carry
        the horizontal force is not fed at all (the robot stands)."""
        if out is not None and out.wpg.carry_time_s is not None and not self._carry_started:
            self._start_carry(h)
        if out is not None and self._carry_started:
            self._update_role(out)
        # the partner's spring is in the ZMP model while the robot holds the object in a
        # carry with a simulated partner (who holds the other end from the carry's start)
        self.wpg.partner_coupled = (
            self._carry_started and out is not None and out.holding and self.world.human is not None
        )
        # the FSM decides when to walk (a pull above the trigger in hold_stand); while it
        # stands, the generator starts stepping on its own only for a recovery step
        walking_allowed = out is not None and out.wpg.mode == WpgMode.WALKING
        if out is not None and out.wpg.mode == WpgMode.HALT:
            self.wpg.halt()
        else:
            self.wpg.resume()
        # the ZMP model (eq. 3) gets the partner's wrench whenever the robot carries,
        # standing too (it leans against it); whether it may start walking on it is the
        # FSM's decision
        h_used = h.copy()
        if not self._carry_started:
            h_used[:2] = 0.0
        pull_used = h[:2] if self._carry_started and walking_allowed else np.zeros(2)
        # the measured DCM against the model's, for the capture adjustment of the landing
        dcm_error = None
        if self.wpg.params.step_adjustment_gain > 0.0:
            model = self.wpg.state
            c_meas, v_meas = self._measured_com
            omega = np.sqrt(GRAVITY_MPS2 / self.wpg.params.robot.com_height_m)
            dcm_error = (c_meas[:2] + v_meas[:2] / omega) - (model[0] + model[1] / omega)
        return self.wpg.update(
            h_used,
            f_world_pull=pull_used,
            f_world_follower=f_follower,
            dcm_error_m=dcm_error,
            n_follower_z_nm=n_z_nm if self._carry_started and walking_allowed else 0.0,
        )

    def _start_carry(self, h_world_com: np.ndarray) -> None:
        """The carry starts: the partner's intention starts, and the pull's gait-cycle
        average starts again from the carry's first tick. The pull is not tared: the code
        computed a tare here and then discarded it since it was written (e9fd07a), so no
        run has ever used one; the hand calibration leaves a bias of a few tenths of a
        newton, which ``FOLLOWER_DEADZONE_N`` absorbs. The force monitor's input is tared
        of the carried load's weight (``h_world_com``'s f_z, n_x, n_y now): it judges the
        partner's force, and a heavy object held far out would otherwise brace the robot
        at the carry's start for good (15 kg carried 0.35 m ahead: a load of 0.62)."""
        self._monitor_tare = np.zeros(6)
        self._monitor_tare[2:5] = np.asarray(h_world_com, dtype=float)[2:5]
        self._carry_started = True
        self._pull_window.clear()
        self._pull_sum = np.zeros(6)
        self._pull_mean = np.zeros(6)
        self.targets.start_carry(self.wpg.state[0], self.wpg.feet_heading_rad)
        self.wpg.set_equilibrium(self.wpg.state[0].copy())
        self.world.start_carry(self.world.time_s)
        log.info("t=%.2f s: carry starts", self.world.time_s)

    def _update_role(self, out: FsmOutput) -> None:
        role = out.wpg.role
        if role == self._role and out.wpg.brace == self._braced:
            return
        released = self._braced and not out.wpg.brace
        if out.wpg.brace and not self._braced:
            self._braced_at_carry_s = out.wpg.carry_time_s or 0.0
        self._role, self._braced = role, out.wpg.brace
        self.wpg.braced = out.wpg.brace
        if out.wpg.brace:
            # braced: a leader whose path stands still, leaning against the whole force
            # (eq. 3; a recovery step when the stance cannot hold it, as any standing
            # leader)
            self.wpg.set_role("leader", path=LeaderPath((VelocitySegment(0.0, 0.0, 1.0),)))
        elif role == Role.FOLLOWER:
            self.wpg.set_role("follower")
        else:
            # a leader's path, or after a brace what was left of it when the brace
            # began: the path waited, as the generator's halt makes it wait (its turns
            # are turns of the facing the robot has, which it did not make standing)
            skip = self._braced_at_carry_s if released else 0.0
            path = _leader_path(self.scenario.leader_path, skip)
            weight = out.wpg.leader_weight if role == Role.BLEND else None
            self.wpg.set_role(str(role), leader_weight=weight, path=path)

    # --------------------------------------------------------- whole body
    def _problem(self, out: FsmOutput, ref: WalkingReference) -> StateProblem:
        frames = self.frames
        name = out.wbc_problem
        phase = _phase(ref.support)
        walking = states.double_support() if phase == "double" else states.single_support(phase)
        if name in ("pregrasp", "squeeze", "release"):
            return states.grasp(frames, name)
        holding = out.holding
        if not holding:
            return walking
        if len(frames) >= 2:
            if name in ("hold_lift", "hold_place") or (name == "safe" and phase == "double"):
                held = states.hold_lift_place(frames)
            else:
                held = states.hold_walk(frames, phase)
            # a body grasp's frames sit on arm links with too few joints to the chest for a
            # 6D relative pose: hold their relative positions
            if self.scenario.grasp.type == "body":
                return dataclasses.replace(held, hold_axes="position")
            return held
        # one grasp frame: no hold pair; the frame itself carries the object target
        servo = FrameServo(frames[0], "set_point", "grasp")
        com: ServoMode = "set_point" if name in ("hold_lift", "hold_place") else "tracking"
        return dataclasses.replace(
            walking, name=f"{name}:one-hand", com=com, frames=(*walking.frames, servo)
        )

    def _whole_body_targets(
        self,
        sensors: RobotSensors,
        wrench: ExternalWrench | None,
        ref: WalkingReference,
        out: FsmOutput,
    ) -> tuple[StateProblem, WbcTargets]:
        """The whole-body problem of the FSM's state and this tick's targets."""
        problem = self._problem(out, ref)
        c_meas, v_meas = self._measured_com
        c_target = self.stabilizer.target(ref.p_world_com, ref.v_world_com, c_meas, v_meas)
        swing = None
        if ref.swing is not None:
            s = ref.swing
            swing = PoseReference(
                pin.SE3(pin.rpy.rpyToMatrix(0.0, 0.0, s.yaw_rad), np.asarray(s.p_world_foot)),
                np.r_[s.v_world_foot, 0.0, 0.0, s.yaw_rate_radps],
                np.r_[s.a_world_foot, 0.0, 0.0, 0.0],
            )
        shaped = self.targets.shape(
            out, ref.p_world_com, ref.heading_rad, sensors.time_s, self.wbc.q_cmd
        )
        if shaped.standing_com is not None:  # a body grasp's approach: balance over its CoM
            self.wpg.move_standing_com(*shaped.standing_com)
        if shaped.com_height_m is not None:
            c_target = c_target.copy()
            c_target[2] = shaped.com_height_m
        heading = ref.heading_rad
        wrenches = {}
        if wrench is not None:
            press = self.scenario.grasp.press_frames
            holding = tuple(
                h for h in SIDES if f"{h}_grasp" in self.frames and f"{h}_grasp" not in press
            )

            def smooth(key: str, w: np.ndarray) -> np.ndarray:
                if WBC_WRENCH_CUTOFF_HZ is None:
                    return w
                return self._wbc_wrench_filter(key)(w, heading)

            wrenches = hand_wrenches_for_dynamics(wrench, holding, smooth)
            # a hand that presses on an object another body part holds squeezes it against
            # that part: an internal force, left out like the squeeze between two hands
            for h in SIDES:
                if f"{h}_grasp" in press:
                    wrenches.pop(f"{h}_wrist_ft", None)
        targets = WbcTargets(
            com=PointReference(c_target, ref.v_world_com, ref.a_world_com),
            swing_foot=swing,
            frames=shaped.frames,
            object=shaped.object,
            object_in_grasp=shaped.object_in_grasp,
            posture=shaped.posture,
            wrenches=wrenches,
            heading_rad=heading,
        )
        return problem, targets

    def _wbc_wrench_filter(self, frame: str) -> SidewaysLowPass:
        """The filter of the wrench the whole-body dynamics get at ``frame``."""
        if frame not in self._wbc_wrench_filters:
            assert WBC_WRENCH_CUTOFF_HZ is not None
            self._wbc_wrench_filters[frame] = SidewaysLowPass(WBC_WRENCH_CUTOFF_HZ, self.dt)
        return self._wbc_wrench_filters[frame]

    def _robot_end_height(self) -> float:
        """Height of the robot's end of the object above its start [m] (the lift the FSM checks)."""
        T_now = self.world.object_pose()
        p = self.targets.p_object_robot_end
        return float(T_now.act(p)[2] - self.targets.T_world_object_plan.act(p)[2])

    # ----------------------------------------------------------- the world
    def _world_events(self, out: FsmOutput) -> None:
        """Holds made when the FSM enters a holding state, released when it releases."""
        for entry in out.entries:
            if entry.kind != "transition":
                continue
            if entry.target == CarryState.HOLD_LIFT:
                for frame in self.frames:
                    if frame not in self.scenario.grasp.press_frames:
                        self.world.grasp(frame, require_contact=False)
                self.world.remove_supports()
            if entry.target == CarryState.HOLD_PLACE:
                self._supports_back = False
            if entry.target == CarryState.RELEASE:
                self.targets.released(self.wbc.q_cmd)
            if entry.target == CarryState.RELEASE or (
                entry.target == CarryState.SAFE and entry.source == CarryState.SQUEEZE
            ):
                for frame in self.frames:
                    self.world.release(frame)
                self._latched.clear()
                self.targets.hold_ended()

    def _bring_supports_back(self, out: FsmOutput) -> None:
        """When placing starts, the trestle is put back under the object, clear of the
        robot's soles (:func:`cocarry.sim.supports.bring_supports_back`)."""
        if out.state != CarryState.HOLD_PLACE or self._supports_back:
            return
        q = self.world.read().q
        soles = [self.robot.frame_pose(q, f"{side}_sole").translation[:2] for side in SIDES]
        bring_supports_back(
            self.world,
            self.scenario.object.supports,
            self.targets.object_target_xy,
            soles,
            self.robot.description.feet["left"].length_m,
        )
        self._supports_back = True

    # ----------------------------------------------------------------- log
    def _log(
        self,
        signals: Signals,
        sensors: RobotSensors,
        wrench: ExternalWrench | None,
        ref: WalkingReference,
        out: FsmOutput,
        result: WbcResult,
        command: JointCommand,
        ending: str | None,
    ) -> None:
        """One row of the log (columns: :mod:`cocarry.run.report`). The world's values
        are read after this tick's physics step, the sensed ones before it."""
        fz = {side: sensors.feet[side].force_world_n[2] for side in SIDES}
        total = sum(fz.values())
        if total > 1.0:
            cop = sum(fz[s] * np.nan_to_num(sensors.feet[s].cop_world_m[:2]) for s in SIDES) / total
        else:
            cop = np.full(2, np.nan)
        world = self.world
        human = world.human
        margin = self._cop_margin_m(sensors, cop)
        T_object = world.object_pose()
        physics = world.physics_state()
        signals.add(
            t=sensors.time_s,
            state=self._state_index[out.state],
            support=_SUPPORT_INDEX[ref.support],
            walking=float(ref.walking),
            touchdown=float(ref.touchdown is not None),
            com_ref=ref.p_world_com,
            com_vel_ref=ref.v_world_com,
            heading_ref=ref.heading_rad,
            com=self._measured_com[0],
            zmp_ref=ref.p_world_zmp,
            zmp=cop,
            zmp_in_support=float(margin >= -CONTAINMENT_TOLERANCE_M),
            zmp_margin=margin,
            h=wrench.at_com if wrench is not None else _ZERO6,
            pull=self._pull_mean[:2],
            wrist_left=_reading(wrench, "left"),
            wrist_right=_reading(wrench, "right"),
            hand_left_world=wrench.hands_world["left"] if wrench is not None else _ZERO6,
            hand_right_world=wrench.hands_world["right"] if wrench is not None else _ZERO6,
            human_force=human.force_on_object_n if human is not None else _ZERO3,
            human_body=human.p_world_body_m if human is not None else _ZERO2,
            human_heading=human.heading_rad if human is not None else 0.0,
            human_vel=human.v_world_body_mps if human is not None else _ZERO2,
            human_intent=human.intent(sensors.time_s) if human is not None else _ZERO2,
            push=world.push_n[:2] + (human.push_n[:2] if human is not None else 0.0),
            object=T_object.translation,
            object_quat=pin.Quaternion(T_object.rotation).coeffs(),
            base=sensors.q[:3],
            tilt_deg=base_tilt_deg(sensors.q),
            fallback=float(result.fallback),
            wpg_ok=float(ref.qp.ok),
            leader=float(ref.role != "follower"),
            foot_fz_left=fz["left"],
            foot_fz_right=fz["right"],
            q=sensors.q,
            v=sensors.v,
            q_set=command.q_set_rad,
            tau=world.actuator_torques_nm(),
            sim_qpos=physics.qpos,
            sim_mocap_pos=physics.mocap_pos,
            sim_mocap_quat=physics.mocap_quat,
            supports_on=float(physics.supports_on),
            dropped=float(T_object.translation[2] + self._object_bottom_m < DROP_HEIGHT_M),
            fell=float(ending == "fell"),
            unstable=float(ending == "unstable"),
        )

    def _cop_margin_m(self, sensors: RobotSensors, cop: np.ndarray) -> float:
        """Signed distance of the measured CoP inside the convex hull of the loaded soles
        [m]: positive inside, negative outside, NaN without a CoP (no foot loaded)."""
        if not np.all(np.isfinite(cop)):
            return float("nan")
        data = self._data  # the measured frames of this tick (run)
        corners = []
        for side in SIDES:
            if sensors.feet[side].force_world_n[2] < 5.0:
                continue
            foot = self.robot.description.feet[side]
            T = data.oMf[self.robot.frame_id(f"{side}_sole")]
            for sx in (-0.5, 0.5):
                for sy in (-0.5, 0.5):
                    corners.append(
                        T.act(np.array([sx * foot.length_m, sy * foot.width_m, 0.0]))[:2]
                    )
        if not corners:
            return float("nan")
        # the loaded soles move only when a foot lands: their hull is made again only when
        # a corner moved by more than a millimetre
        points = np.array(corners)
        key = np.round(points * 1e3).astype(int).tobytes()
        if self._hull_key != key:
            self._hull_key = key
            self._hull_equations = _hull_equations(points)
        return float(-np.max(self._hull_equations[:, :2] @ cop + self._hull_equations[:, 2]))


_SUPPORT_INDEX = {"double": 0, "left": 1, "right": 2}
"""Log code of the walking support (column ``support``)."""
_ZERO2, _ZERO3, _ZERO6 = np.zeros(2), np.zeros(3), np.zeros(6)


def _phase(support: str) -> Phase:
    """The walking generator's support name as a whole-body phase."""
    if support == "left":
        return "left"
    if support == "right":
        return "right"
    return "double"


def _reading(wrench: ExternalWrench | None, side: str) -> np.ndarray:
    if wrench is None:
        return np.zeros(6)
    r = wrench.filtered[side]  # type: ignore[index]
    return np.concatenate([r.force_n, r.torque_nm])


def _hull_equations(points: np.ndarray) -> np.ndarray:
    """The facets of the convex hull of ``points`` (n, 2): rows ``[a, b, c]`` with a unit
    normal, ``a x + b y + c <= 0`` inside; ``-(a x + b y + c)`` is the distance inside
    the facet's line [m]."""
    from scipy.spatial import ConvexHull

    return np.asarray(ConvexHull(points).equations)
