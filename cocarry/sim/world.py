"""The MuJoCo world: floor, robot, carried object, simulated human partner.

The world knows no controller. A controller reads :class:`RobotSensors` with
:meth:`World.read` and sends a :class:`JointCommand` with :meth:`World.send`;
:meth:`World.step` advances the physics by one control period (several physics
steps, the human updated at every one of them).

Grasps: :meth:`World.grasp` establishes a hold between a robot link and the
object when the squeeze has brought them into contact (detected from the
contact forces between the robot link's geoms and the object's geoms). The
hold itself is a MuJoCo weld equality constraint, created inactive at build
time and activated with the relative pose of the moment (so nothing jumps);
:meth:`World.release` deactivates it. This stands for a firm grasp: the weld
transmits any wrench, so slipping out of a weak grasp is not modelled.
"""

from __future__ import annotations

import logging
import math
from collections.abc import Set
from dataclasses import dataclass, field

import mujoco
import numpy as np
import pinocchio as pin

from cocarry.errors import InvalidValueError, UnknownNameError, require_choice
from cocarry.interface import FootReading, JointCommand, RobotSensors, WristReading
from cocarry.robot.description import SIDES, Side
from cocarry.robot.model import RobotModel, load_robot
from cocarry.sim import robot_spec as rs
from cocarry.sim.conventions import StateMap, quat_xyzw_to_wxyz
from cocarry.sim.disturbance import ObjectPush, push_force_n
from cocarry.sim.human import ForceRamp, HumanParams, HumanPartner, PathSegment
from cocarry.sim.objects import ObjectSpec
from cocarry.spatial import quat_yaw_rad

log = logging.getLogger(__name__)

OBJECT_BODY = "object"
HUMAN_HAND_BODY = "human_hand"
"""The mocap body drawn at the human partner's hand."""
CONTACT_FORCE_FOR_GRASP_N = 2.0


_CONES = {"elliptic": mujoco.mjtCone.mjCONE_ELLIPTIC, "pyramidal": mujoco.mjtCone.mjCONE_PYRAMIDAL}


@dataclass(frozen=True)
class WorldConfig:
    """How to build a world.

    Attributes:
        robot: Robot registry name.
        actuators: ``"position"`` (servo set-points, the default) or ``"torque"``.
        timestep_s: Physics time step [s]. At 2.5 ms (two steps a control tick
            instead of five) the physics costs half, every shipped scenario completes
            with its figures (full runs: steps and distances within one step and 5 cm,
            partner speed ratios within 0.01, the largest interaction force within
            1 N), and MuJoCo's implicit-fast integrator keeps Talos's servos and
            contacts stable; the first 200 envelope variants completed 166 against 167
            at 1 ms (7 gained, 8 lost; 2026-12-22). It stays at 1 ms until the full
            500 are run at 2.5 ms (README, Campaigns).
        control_period_s: Control period [s]; a multiple of ``timestep_s``.
        floor_friction: Sliding friction coefficient between floor and feet [-].
        object_anchor_damping_n_s_per_m: If set, the object is not free: it
            slides along world x on a viscous anchor of this damping [N s/m]
            (used to test the human partner against a known resistance).
        friction_cone: MuJoCo's friction cone, ``"elliptic"`` or ``"pyramidal"``.
        friction_impratio: MuJoCo's ratio of frictional to normal constraint impedance
            [-] (elliptic cones). MuJoCo's friction is soft: at its default of 1 with
            pyramidal cones, a stance foot under the 30 N m of yaw that a 20 N sideways
            push on a stretcher's far end makes turned on the floor at 5 deg/s, well
            inside the friction limit, which rubber soles do not. Standing Talos under
            30 N m of yaw on its pelvis for 3 s: its soles turn by 7.7 deg (pyramidal,
            1), 1.3 deg (pyramidal, 10), 0.47 deg (elliptic, 10: the default;
            ``tests/sim/test_friction.py``), 0.05 deg (elliptic, 100). At 100, two of
            the follower variants of a campaign that complete at 10 fell (a stretcher
            and a table under 29 N sideways; the same seeds, both rerun).
    """

    robot: str = "talos"
    actuators: rs.ActuatorMode = "position"
    timestep_s: float = 0.001
    control_period_s: float = 0.005
    floor_friction: float = 1.0
    object_anchor_damping_n_s_per_m: float | None = None
    friction_cone: str = "elliptic"
    friction_impratio: float = 10.0

    def __post_init__(self) -> None:
        require_choice("actuator mode", self.actuators, rs.ACTUATOR_MODES)
        require_choice("friction cone", self.friction_cone, tuple(_CONES))
        if not (math.isfinite(self.friction_impratio) and self.friction_impratio >= 1.0):
            raise InvalidValueError(
                "WorldConfig.friction_impratio", self.friction_impratio, ">= 1 (finite)"
            )
        if not self.timestep_s > 0:
            raise InvalidValueError("WorldConfig.timestep_s", self.timestep_s, "> 0 [s]")
        ratio = self.control_period_s / self.timestep_s
        if ratio < 1 or abs(ratio - round(ratio)) > 1e-9:
            raise InvalidValueError(
                "WorldConfig.control_period_s",
                self.control_period_s,
                f"a positive multiple of timestep_s = {self.timestep_s} s",
            )

    @property
    def substeps(self) -> int:
        """Physics steps per control period."""
        return round(self.control_period_s / self.timestep_s)


@dataclass(frozen=True)
class HumanSetup:
    """The human partner of a world.

    Attributes:
        params: Compliance.
        path: Intention.
        handle: Object handle the human holds.
        force_profile: Force to apply instead of walking (force mode), or empty.
    """

    params: HumanParams = field(default_factory=HumanParams)
    path: tuple[PathSegment, ...] = ()
    handle: str = "human"
    force_profile: tuple[ForceRamp, ...] = ()


SUPPORT_DEPTH_M = 0.5
"""How far a pedestal standing on the floor reaches below it (so that it can be raised) [m]."""


_INSTABILITY_WARNINGS = (
    mujoco.mjtWarning.mjWARN_BADQPOS,
    mujoco.mjtWarning.mjWARN_BADQVEL,
    mujoco.mjtWarning.mjWARN_BADQACC,
)


@dataclass(frozen=True)
class PhysicsState:
    """What is needed to draw the world again: MuJoCo's positions and the moved bodies.

    Attributes:
        qpos: ``mjData.qpos`` (robot, object) [m, rad, quaternions w-first].
        mocap_pos: Every mocap body's position (human, its hand, supports), flattened [m].
        mocap_quat: Their orientations, flattened (w, x, y, z each) [-].
        supports_on: Whether the supports are in place (not taken away).
    """

    qpos: np.ndarray
    mocap_pos: np.ndarray
    mocap_quat: np.ndarray
    supports_on: bool


@dataclass(frozen=True)
class Support:
    """A fixed box in the world (a table or pedestal objects rest on).

    Attributes:
        size_m: Full lengths (x, y, z) [m].
        p_world_m: Centre position [m].
    """

    size_m: tuple[float, float, float]
    p_world_m: tuple[float, float, float]


@dataclass(frozen=True)
class GraspPoint:
    """A place where the robot may hold the object.

    Attributes:
        name: Robot operational frame name (``left_grasp``, ``chest``...).
        link: MuJoCo body of the robot that holds (its geoms detect the contact).
    """

    name: str
    link: str


class World:
    """A compiled MuJoCo world with one robot, optionally an object and a human."""

    def __init__(
        self,
        config: WorldConfig,
        obj: ObjectSpec | None = None,
        T_world_object: pin.SE3 | None = None,
        human: HumanSetup | None = None,
        q_initial: np.ndarray | None = None,
        supports: tuple[Support, ...] = (),
        pushes: tuple[ObjectPush, ...] = (),
    ) -> None:
        """Build and compile the world, robot at ``q_initial`` (default: reference posture).

        Args:
            config: World configuration.
            obj: The carried object, or None.
            T_world_object: Initial object pose (required with ``obj``).
            human: The human partner (requires ``obj``), or None.
            q_initial: Initial robot configuration (Pinocchio convention).
            supports: Fixed boxes (tables, pedestals).
            pushes: Forces on the object, by the environment or the partner (requires
                ``obj``, and ``human`` for the partner's), timed from :meth:`start_carry`.
        """
        if human is not None and obj is None:
            raise InvalidValueError("World human", human, "a world with an object to hold")
        if obj is not None and T_world_object is None:
            raise InvalidValueError("World T_world_object", None, "an initial pose for the object")
        if pushes and obj is None:
            raise InvalidValueError("World pushes", pushes, "a world with an object to push")
        if any(p.by == "partner" for p in pushes) and human is None:
            raise InvalidValueError("World pushes", pushes, "a partner for a partner's push")
        self.config = config
        self.pushes = pushes
        self._carry_start_s: float | None = None
        self.push_n = np.zeros(3)
        """The environment's pushes on the object now, world frame [N] (the partner's are
        in its own force, ``human.push_n``)."""
        self.drag_wrench = np.zeros(6)
        """An outside drag on the object, force and torque about its centre of mass, world
        frame [N, N m]: a mouse pulling it in the live viewer (:mod:`cocarry.live`). Added to
        the partner's force and the pushes at every physics step while it is set."""
        self.robot: RobotModel = load_robot(config.robot)
        self.object_spec = obj
        spec, self.elements = rs.robot_spec(self.robot, config.actuators)
        self._add_environment(spec)
        for i, support in enumerate(supports):
            # a mocap body, so that it can be moved (taken away, brought back) at run time;
            # a pedestal standing on the floor reaches SUPPORT_DEPTH_M below it, so that it
            # can be raised that much and still stand on the floor
            size = np.array(support.size_m, dtype=float)
            centre = np.array(support.p_world_m, dtype=float)
            on_floor = centre[2] - size[2] / 2 <= 1e-6
            body = spec.worldbody.add_body(name=f"support{i}", mocap=True, pos=centre)
            geom = body.add_geom(name=f"support{i}", type=mujoco.mjtGeom.mjGEOM_BOX)
            geom.size = size / 2 + (np.array([0.0, 0.0, SUPPORT_DEPTH_M / 2]) if on_floor else 0.0)
            geom.pos = np.array([0.0, 0.0, -SUPPORT_DEPTH_M / 2 if on_floor else 0.0])
            geom.contype = rs.FLOOR_BIT
            geom.conaffinity = rs.FEET_BIT | rs.BODY_BIT | rs.OBJECT_BIT
            geom.rgba = np.array([0.5, 0.5, 0.55, 1.0])
        self._weld_names: dict[str, str] = {}
        if obj is not None and T_world_object is not None:
            self._add_object(spec, obj, T_world_object)
        if human is not None and obj is not None and T_world_object is not None:
            self._add_human_avatar(spec, float(T_world_object.act(obj.handle(human.handle))[2]))
        self.model: mujoco.MjModel = spec.compile()
        self.data = mujoco.MjData(self.model)
        self.state_map = StateMap.build(self.robot, self.model, self.elements.free_joint)
        self._resolve_ids()
        q0 = self.robot.q_reference if q_initial is None else np.asarray(q_initial)
        self.state_map.write_q(q0, self.data.qpos)
        if (
            obj is not None
            and T_world_object is not None
            and config.object_anchor_damping_n_s_per_m is None
        ):
            adr = self.model.jnt_qposadr[self.model.body_jntadr[self._object_body]]
            self.data.qpos[adr : adr + 3] = T_world_object.translation
            self.data.qpos[adr + 3 : adr + 7] = quat_xyzw_to_wxyz(
                pin.Quaternion(T_world_object.rotation).coeffs()
            )
        mujoco.mj_forward(self.model, self.data)
        gains = [self.robot.description.gains_for(j) for j in self.robot.joint_names]
        self._gain_kp = np.array([g.kp for g in gains])
        self._gain_kv = np.array([g.kd for g in gains])
        self.send(JointCommand(q_set_rad=q0[7:].copy()))
        self.human: HumanPartner | None = None
        if human is not None and obj is not None:
            p_grip = self.site_position(f"handle_{human.handle}")
            base = self.data.xpos[self.model.body(self.elements.base_body).id]
            to_robot = base[:2] - p_grip[:2]
            self.human = HumanPartner(
                human.params,
                human.path,
                p_grip,
                heading_rad=float(np.arctan2(to_robot[1], to_robot[0])),
                object_mass_kg=obj.mass_kg,
                force_profile=human.force_profile,
            )
            self._human_site = self._site_id(f"handle_{human.handle}")
            self._avatar_mocap = (
                int(self.model.body("human").mocapid[0]),
                int(self.model.body(HUMAN_HAND_BODY).mocapid[0]),
            )
            self._grip_velocity = np.zeros(6)
            """The partner's grip's velocity (angular, linear), world frame, rewritten at
            every physics step [rad/s, m/s]."""
            self._update_avatar()

    # ------------------------------------------------------------ building
    def _add_environment(self, spec: mujoco.MjSpec) -> None:
        spec.option.timestep = self.config.timestep_s
        spec.option.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
        spec.option.cone = _CONES[self.config.friction_cone]
        spec.option.impratio = self.config.friction_impratio
        spec.visual.global_.offwidth = 1280
        spec.visual.global_.offheight = 720
        floor = spec.worldbody.add_geom(
            name="floor", type=mujoco.mjtGeom.mjGEOM_PLANE, size=[20, 20, 0.1]
        )
        floor.contype = rs.FLOOR_BIT
        floor.conaffinity = rs.FEET_BIT | rs.BODY_BIT | rs.OBJECT_BIT
        floor.friction = np.array([self.config.floor_friction, 0.005, 0.0001])
        floor.rgba = np.array([0.82, 0.84, 0.86, 1.0])
        spec.visual.headlight.ambient = np.array([0.35, 0.35, 0.35])
        spec.visual.headlight.diffuse = np.array([0.6, 0.6, 0.6])
        light = spec.worldbody.add_light(name="sun", pos=[0, 0, 4], dir=[0, 0.2, -1])
        light.castshadow = False

    def _add_object(self, spec: mujoco.MjSpec, obj: ObjectSpec, T_world_object: pin.SE3) -> None:
        body = spec.worldbody.add_body(name=OBJECT_BODY)
        anchor = self.config.object_anchor_damping_n_s_per_m
        if anchor is None:
            body.add_freejoint(name="object_root")
        else:
            body.pos = T_world_object.translation.copy()
            body.quat = quat_xyzw_to_wxyz(pin.Quaternion(T_world_object.rotation).coeffs())
            slide = body.add_joint(
                name="object_anchor", type=mujoco.mjtJoint.mjJNT_SLIDE, axis=[1, 0, 0]
            )
            slide.damping = np.array([anchor, 0.0, 0.0])  # linear viscous term only
        body.explicitinertial = True
        body.mass = obj.mass_kg
        body.ipos = obj.com_m()
        inertia = obj.inertia_kg_m2()
        body.fullinertia = np.array(
            [
                inertia[0, 0],
                inertia[1, 1],
                inertia[2, 2],
                inertia[0, 1],
                inertia[0, 2],
                inertia[1, 2],
            ]
        )
        for i, part in enumerate(obj.parts):
            geom = body.add_geom(name=f"object_part{i}")
            geom.pos = np.array(part.xyz_m)
            if part.shape == "box":
                geom.type = mujoco.mjtGeom.mjGEOM_BOX
                geom.size = np.array(part.size_m) / 2
            else:
                geom.type = mujoco.mjtGeom.mjGEOM_CYLINDER
                geom.size = np.array([part.size_m[0], part.size_m[2] / 2, 0.0])
                geom.quat = quat_xyzw_to_wxyz(pin.Quaternion(part.R_object_part).coeffs())
            geom.contype = rs.OBJECT_BIT
            geom.conaffinity = rs.FLOOR_BIT | rs.FEET_BIT | rs.BODY_BIT
            geom.rgba = np.array(obj.rgba)
            geom.mass = 0.0
            geom.density = 0.0
        for handle, xyz in obj.handles.items():
            site = body.add_site(name=f"handle_{handle}", pos=np.array(xyz), size=[0.012, 0, 0])
            site.rgba = np.array([0.9, 0.2, 0.2, 0.6])
        for grasp in self.grasp_points():
            weld = spec.add_equality(
                name=f"hold_{grasp.name}",
                type=mujoco.mjtEq.mjEQ_WELD,
                objtype=mujoco.mjtObj.mjOBJ_BODY,
                name1=grasp.link,
                name2=OBJECT_BODY,
            )
            weld.active = False
            weld.solref = np.array([0.005, 1.0])
            self._weld_names[grasp.name] = weld.name

    def _add_human_avatar(self, spec: mujoco.MjSpec, grip_height_m: float) -> None:
        """Capsules for torso, head, legs and arms (visual only), hands at the grip height."""
        body = spec.worldbody.add_body(name="human", mocap=True)
        parts = [
            (
                "torso",
                mujoco.mjtGeom.mjGEOM_CAPSULE,
                [0.15, 0.25, 0],
                [0, 0, 1.15],
                [0.2, 0.4, 0.7, 1],
            ),
            ("head", mujoco.mjtGeom.mjGEOM_SPHERE, [0.11, 0, 0], [0, 0, 1.62], [0.9, 0.75, 0.6, 1]),
            (
                "legs",
                mujoco.mjtGeom.mjGEOM_CAPSULE,
                [0.12, 0.4, 0],
                [0, 0, 0.5],
                [0.25, 0.25, 0.3, 1],
            ),
        ]
        for name, kind, size, pos, rgba in parts:
            geom = body.add_geom(name=f"human_{name}", type=kind, size=size, pos=pos, rgba=rgba)
            geom.contype = 0
            geom.conaffinity = 0
        for y in (0.2, -0.2):
            arm = body.add_geom(
                name=f"human_arm{'l' if y > 0 else 'r'}", type=mujoco.mjtGeom.mjGEOM_CAPSULE
            )
            arm.fromto = np.array([0.0, y, 1.38, 0.33, 0.6 * y, grip_height_m])
            arm.size = np.array([0.045, 0.0, 0.0])
            arm.rgba = np.array([0.2, 0.4, 0.7, 1.0])
            arm.contype = 0
            arm.conaffinity = 0
        hand = spec.worldbody.add_body(name=HUMAN_HAND_BODY, mocap=True)
        geom = hand.add_geom(
            name=HUMAN_HAND_BODY,
            type=mujoco.mjtGeom.mjGEOM_SPHERE,
            size=[0.04, 0, 0],
            rgba=[0.9, 0.75, 0.6, 1],
        )
        geom.contype = 0
        geom.conaffinity = 0

    def _resolve_ids(self) -> None:
        m = self.model
        self._sensor_adr = {
            side: (
                m.sensor_adr[m.sensor(self.elements.ft_force_sensors[side]).id],
                m.sensor_adr[m.sensor(self.elements.ft_torque_sensors[side]).id],
            )
            for side in SIDES
        }
        self._foot_geom = {side: m.geom(self.elements.foot_geoms[side]).id for side in SIDES}
        self._object_body = m.body(OBJECT_BODY).id if self.object_spec is not None else -1
        self._weld_ids = {name: m.equality(eq).id for name, eq in self._weld_names.items()}
        self._robot_bodies = self._subtree(m.body(self.elements.base_body).id)
        self._hand_body_ids = {m.body(b).id for b in self.elements.hand_bodies.values()}
        self._support_geoms = [
            g for g in range(m.ngeom) if (m.geom(g).name or "").startswith("support")
        ]
        self._support_mocap = [int(m.body_mocapid[m.geom_bodyid[g]]) for g in self._support_geoms]
        # sets of geoms, to pick contacts out of MuJoCo's list (the model's geoms and bodies
        # do not change after compilation)
        self._floor_geom = m.geom("floor").id
        self._floor_geoms = frozenset({self._floor_geom})
        self._foot_side = {g: i for i, g in enumerate(self._foot_geom[side] for side in SIDES)}
        """The feet's soles: geom -> index of the side in SIDES."""
        self._robot_non_foot_geoms = frozenset(
            g
            for g in range(m.ngeom)
            if m.geom_bodyid[g] in self._robot_bodies and g not in self._foot_side
        )
        self._object_geoms = frozenset(np.flatnonzero(m.geom_bodyid == self._object_body).tolist())
        self._support_geom_set = frozenset(self._support_geoms)
        self._link_geoms: dict[str, frozenset[int]] = {}
        """Per robot link, the geoms with which it holds (:meth:`contact_force_with_object`)."""
        self._geom_holds: dict[int, int] = {}
        self._geom_saved: dict[int, tuple[int, int]] = {}

    def _site_id(self, name: str) -> int:
        sid = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_SITE, name)
        if sid < 0:
            valid = [self.model.site(i).name for i in range(self.model.nsite)]
            raise UnknownNameError("site", name, valid)
        return int(sid)

    # ------------------------------------------------------------- queries
    def bring_supports(self, p_world_xy_m: np.ndarray, top_m: float | None = None) -> None:
        """Put the supports back, centred under ``p_world_xy_m`` [m] (the trestle brought
        back where the carriers stopped, to put the object down on); with ``top_m``, their
        highest top at that height [m] (a trestle set to the height the object is carried
        at; a pedestal on the floor can rise by ``SUPPORT_DEPTH_M``)."""
        if not self._support_geoms:
            return
        m, d = self.model, self.data
        mocap = self._support_mocap
        centre = np.mean([d.mocap_pos[k][:2] for k in mocap], axis=0)
        top = max(
            d.mocap_pos[k][2] + m.geom_pos[g][2] + m.geom_size[g][2]
            for k, g in zip(mocap, self._support_geoms, strict=True)
        )
        for k in mocap:
            d.mocap_pos[k][:2] += np.asarray(p_world_xy_m) - centre
            if top_m is not None:
                d.mocap_pos[k][2] += top_m - top
        self._set_supports(True)

    @property
    def supports_on(self) -> bool:
        """Whether the supports are in place (False once taken away)."""
        return bool(self._support_geoms) and bool(self.model.geom_contype[self._support_geoms[0]])

    def remove_supports(self) -> None:
        """Take the supports away (a helper removes the trestles once the object is lifted):
        they stop colliding and turn transparent."""
        self._set_supports(False)

    def _set_supports(self, on: bool) -> None:
        """Supports in place (colliding, opaque) or taken away (no contact, transparent)."""
        m = self.model
        for g in self._support_geoms:
            m.geom_contype[g] = rs.FLOOR_BIT if on else 0
            m.geom_conaffinity[g] = rs.FEET_BIT | rs.BODY_BIT | rs.OBJECT_BIT if on else 0
            m.geom_rgba[g, 3] = 1.0 if on else 0.15

    def grasp_points(self) -> list[GraspPoint]:
        """Every robot frame that may hold the object, with the MuJoCo body that holds."""
        points = [GraspPoint(f"{side}_grasp", self.elements.hand_bodies[side]) for side in SIDES]
        for surface in self.robot.description.surfaces:
            points.append(GraspPoint(surface, rs.joint_link(self.robot, surface)[0]))
        return points

    def site_position(self, name: str) -> np.ndarray:
        """World position of a site [m]."""
        return self.data.site_xpos[self._site_id(name)].copy()

    def site_velocity(self, name: str) -> np.ndarray:
        """World linear velocity of a site [m/s]."""
        return self._site_velocity(self._site_id(name))

    def _site_velocity(self, sid: int) -> np.ndarray:
        res = np.zeros(6)
        mujoco.mj_objectVelocity(self.model, self.data, mujoco.mjtObj.mjOBJ_SITE, sid, res, 0)
        return res[3:]

    @property
    def time_s(self) -> float:
        """Simulation time [s]."""
        return float(self.data.time)

    def object_pose(self) -> pin.SE3:
        """World pose of the object frame."""
        b = self._object_body
        return pin.SE3(self.data.xmat[b].reshape(3, 3), self.data.xpos[b])  # SE3 copies

    def contact_force_with_object(self, link: str) -> float:
        """Sum of normal contact forces between the object and a robot link [N]: a hand
        with the bodies it carries (its fingers), a body surface (chest, forearm) alone."""
        if self._object_body < 0:
            return 0.0
        touching = self._link_geoms.get(link)
        if touching is None:
            root = self.model.body(link).id
            bodies = self._subtree(root) if self._is_hand(root) else {root}
            geom_body = self.model.geom_bodyid
            touching = frozenset(g for g in range(self.model.ngeom) if geom_body[g] in bodies)
            self._link_geoms[link] = touching
        return self._object_contact_force(touching)

    def object_lowest_m(self, within_m: float | None = None) -> float:
        """Height of the object's lowest point, in its present (possibly tilted) pose [m];
        with ``within_m``, of its parts whose centres lie within that horizontal distance
        (max norm) of the object frame's origin (what a pedestal under it touches)."""
        m, d = self.model, self.data
        origin = self.object_pose().translation[:2]
        lowest = np.inf
        for g in range(m.ngeom):
            if m.geom_bodyid[g] != self._object_body:
                continue
            if within_m is not None and np.max(np.abs(d.geom_xpos[g][:2] - origin)) > within_m:
                continue
            R, size = d.geom_xmat[g].reshape(3, 3), m.geom_size[g]
            if m.geom_type[g] == mujoco.mjtGeom.mjGEOM_BOX:
                reach = float(np.abs(R[2]) @ size)
            else:  # cylinder along its z: half length along it, radius across
                reach = float(
                    size[1] * abs(R[2, 2]) + size[0] * np.sqrt(max(0.0, 1 - R[2, 2] ** 2))
                )
            lowest = min(lowest, float(d.geom_xpos[g][2]) - reach)
        return lowest

    def support_force_n(self) -> float:
        """Sum of normal contact forces between the object and the supports (trestles) [N]."""
        if self._object_body < 0 or not self._support_geoms:
            return 0.0
        return self._object_contact_force(self._support_geom_set)

    def _is_hand(self, body: int) -> bool:
        return body in self._hand_body_ids

    def _object_contact_force(self, touching: Set[int]) -> float:
        """Sum of normal contact forces between the object and the geoms ``touching`` [N],
        in MuJoCo's contact order."""
        total = 0.0
        found = self._contacts(self._object_geoms, touching)
        for normal in self._contact_forces(found)[:, 0].tolist():
            total += abs(normal)
        return total

    def _contacts(self, geoms_a: Set[int], geoms_b: Set[int]) -> list[tuple[int, int, int]]:
        """The contacts between a geom of ``geoms_a`` and one of ``geoms_b`` (either way
        round), in MuJoCo's order: (index, geom1, geom2) each."""
        return [
            (i, g1, g2)
            for i, (g1, g2) in enumerate(self.data.contact.geom.tolist())
            if (g1 in geoms_a and g2 in geoms_b) or (g2 in geoms_a and g1 in geoms_b)
        ]

    def _contact_forces(self, contacts: list[tuple[int, int, int]]) -> np.ndarray:
        """(n, 6) MuJoCo's contact force of each of these contacts (:meth:`_contacts`), in
        its contact frame (normal first), force on geom2 from geom1 [N, N m]."""
        out = np.zeros((len(contacts), 6))
        for row, (i, _, _) in zip(out, contacts, strict=True):
            mujoco.mj_contactForce(self.model, self.data, i, row)
        return out

    def _subtree(self, root: int) -> set[int]:
        """Body ids of ``root`` and its descendants."""
        out = {root}
        for b in range(root + 1, self.model.nbody):
            if self.model.body_parentid[b] in out:
                out.add(b)
        return out

    def is_held(self, grasp: str) -> bool:
        """Whether the hold of ``grasp`` (a grasp point name) is active."""
        return bool(self.data.eq_active[self._weld(grasp)])

    def robot_floor_contacts(self) -> list[str]:
        """Names of robot bodies other than the feet touching the floor (a fall)."""
        m, floor = self.model, self._floor_geom
        return [
            m.body(m.geom_bodyid[g2 if g1 == floor else g1]).name
            for _, g1, g2 in self._contacts(self._floor_geoms, self._robot_non_foot_geoms)
        ]

    def physics_state(self) -> PhysicsState:
        """A copy of what :meth:`show` needs to draw the world as it is now."""
        d = self.data
        return PhysicsState(
            qpos=d.qpos.copy(),
            mocap_pos=d.mocap_pos.ravel().copy(),
            mocap_quat=d.mocap_quat.ravel().copy(),
            supports_on=self.supports_on,
        )

    def show(self, state: PhysicsState, time_s: float) -> None:
        """Put the world in a logged state, for drawing only (a replay): positions and
        mocap bodies set, kinematics recomputed, nothing simulated."""
        m, d = self.model, self.data
        d.qpos[:] = state.qpos
        d.qvel[:] = 0.0
        d.mocap_pos[:] = np.reshape(state.mocap_pos, d.mocap_pos.shape)
        d.mocap_quat[:] = np.reshape(state.mocap_quat, d.mocap_quat.shape)
        d.time = time_s
        if self._support_geoms and state.supports_on != self.supports_on:
            self._set_supports(state.supports_on)
        mujoco.mj_kinematics(m, d)

    def actuator_torques_nm(self) -> np.ndarray:
        """Each actuated joint's torque now, Pinocchio joint order [N m]."""
        return self.data.actuator_force[self.state_map.actuators]  # a copy (an index array)

    def instability(self) -> str | None:
        """What went wrong if the physics diverged (a non-finite state, or one of MuJoCo's
        instability warnings: positions, speeds or accelerations out of bounds, after
        which it resets the state), else None."""
        d = self.data
        numbers = d.warning.number
        for warning in _INSTABILITY_WARNINGS:
            count = int(numbers[warning])
            if count > 0:
                return f"MuJoCo reset the state {count} time(s) ({warning.name})"
        if not (np.isfinite(d.qpos).all() and np.isfinite(d.qvel).all()):
            return "non-finite positions or velocities"
        return None

    # ------------------------------------------------------- the interface
    def read(self) -> RobotSensors:
        """One sensor sample: state, wrist F/T, foot ground reactions."""
        d = self.data
        qpos, sensors = d.qpos, d.sensordata
        q = self.state_map.q_from_mujoco(qpos)
        v = self.state_map.v_from_mujoco(qpos, d.qvel)
        wrists = {}
        for side in SIDES:
            fa, ta = self._sensor_adr[side]
            wrists[side] = WristReading(
                force_n=sensors[fa : fa + 3].copy(), torque_nm=sensors[ta : ta + 3].copy()
            )
        return RobotSensors(
            time_s=float(d.time), q=q, v=v, wrists=wrists, feet=self._foot_readings()
        )

    def _foot_readings(self) -> dict[Side, FootReading]:
        """Each foot's ground reaction: the sum of its sole's contact forces with the floor,
        world frame [N], and their centre of pressure [m] (NaN unless it carries 1 N)."""
        con, floor = self.data.contact, self._floor_geom
        found = self._contacts(self._floor_geoms, self._foot_side.keys())
        rows = np.array([i for i, _, _ in found], dtype=int)
        frames = con.frame[rows].reshape(-1, 3, 3)
        # frame^T f, the contact frame's rows being its axes in the world frame
        f_world = np.matmul(frames.transpose(0, 2, 1), self._contact_forces(found)[:, :3, None])
        sums = [[0.0] * 5 for _ in SIDES]  # force x, y, z; f_z times the contact's x, y
        for (_, g1, g2), (fx, fy, fz), (px, py, _) in zip(
            found, f_world[..., 0].tolist(), con.pos[rows].tolist(), strict=True
        ):
            if g1 != floor:  # force on geom2 from geom1: flip to get the floor's push on the foot
                fx, fy, fz = -fx, -fy, -fz
            s = sums[self._foot_side[g2 if g1 == floor else g1]]
            s[0] += fx
            s[1] += fy
            s[2] += fz
            s[3] += fz * px
            s[4] += fz * py
        readings = {}
        for side, (fx, fy, fz, mx, my) in zip(SIDES, sums, strict=True):
            cop = np.array([mx / fz, my / fz, 0.0]) if fz > 1.0 else np.full(3, np.nan)
            readings[side] = FootReading(force_world_n=np.array([fx, fy, fz]), cop_world_m=cop)
        return readings

    def send(self, command: JointCommand) -> None:
        """Apply joint set-points (position mode) or torques (torque mode)."""
        acts = self.state_map.actuators
        if self.config.actuators == "position":
            ctrl = (
                command.q_set_rad
                + (self._gain_kv * command.v_set_rad_s + command.tau_ff_nm) / self._gain_kp
            )
        else:
            ctrl = command.tau_ff_nm
        self.data.ctrl[acts] = ctrl

    def start_carry(self, t_s: float) -> None:
        """The carry starts at ``t_s`` [s]: the partner's intention and the pushes' clock."""
        self._carry_start_s = t_s
        if self.human is not None:
            self.human.start(t_s)

    def step(self) -> None:
        """Advance one control period (the human, its force, the pushes and the drag applied
        at every physics step)."""
        dt = self.config.timestep_s
        for _ in range(self.config.substeps):
            if self.pushes and self._carry_start_s is not None:
                t = float(self.data.time) - self._carry_start_s
                self.push_n = push_force_n(self.pushes, t, "environment")
                if self.human is not None:
                    self.human.push_n = push_force_n(self.pushes, t, "partner")
            if self.human is not None:
                self._apply_human_force(self.human, dt)
            elif self._object_body >= 0:
                # no partner: the pushes and the drag are the only forces on the object
                self.data.xfrc_applied[self._object_body, :3] = self.push_n
                self.data.xfrc_applied[self._object_body, 3:] = 0.0
                self.data.xfrc_applied[self._object_body] += self.drag_wrench
            mujoco.mj_step(self.model, self.data)
        if self.human is not None:
            self._update_avatar()

    # -------------------------------------------------------------- grasps
    def _weld(self, grasp: str) -> int:
        if grasp not in self._weld_ids:
            raise UnknownNameError("grasp point", grasp, self._weld_ids)
        return self._weld_ids[grasp]

    def grasp(self, grasp: str, require_contact: bool = True) -> bool:
        """Establish the hold of a grasp point on the object.

        With ``require_contact`` the hold is made only if the holding link
        touches the object with at least ``CONTACT_FORCE_FOR_GRASP_N``; returns
        whether the hold is active afterwards.
        """
        eq = self._weld(grasp)
        if self.data.eq_active[eq]:
            return True
        link = next(p.link for p in self.grasp_points() if p.name == grasp)
        if require_contact and self.contact_force_with_object(link) < CONTACT_FORCE_FOR_GRASP_N:
            return False
        m, d = self.model, self.data
        b1, b2 = m.eq_obj1id[eq], m.eq_obj2id[eq]
        T1 = pin.SE3(d.xmat[b1].reshape(3, 3), d.xpos[b1])
        T2 = pin.SE3(d.xmat[b2].reshape(3, 3), d.xpos[b2])
        T12 = T1.actInv(T2)
        # weld data: anchor (3), pose of body 2 in body 1 (pos 3, quat wxyz 4), torque scale
        m.eq_data[eq, 0:3] = 0.0
        m.eq_data[eq, 3:6] = T12.translation
        m.eq_data[eq, 6:10] = quat_xyzw_to_wxyz(pin.Quaternion(T12.rotation).coeffs())
        m.eq_data[eq, 10] = 1.0
        d.eq_active[eq] = 1
        self._set_object_contacts(link, enabled=False)
        log.info("t=%.3f s: hold of %s established", d.time, grasp)
        return True

    def release(self, grasp: str) -> None:
        """Deactivate the hold of a grasp point."""
        eq = self._weld(grasp)
        if not self.data.eq_active[eq]:
            return
        self.data.eq_active[eq] = 0
        link = next(p.link for p in self.grasp_points() if p.name == grasp)
        self._set_object_contacts(link, enabled=True)
        log.info("t=%.3f s: hold of %s released", self.data.time, grasp)

    def _holding_geoms(self, link: str) -> list[int]:
        """Geoms that hold with a link: a hand's whole subtree (fingers) and its parent
        (the wrist); a body surface's own link only (the chest's subtree holds the arms,
        whose forearms must still press on the object)."""
        m = self.model
        root = m.body(link).id
        bodies = (
            self._subtree(root) | {int(m.body_parentid[root])} if self._is_hand(root) else {root}
        )
        return [
            g
            for g in range(m.ngeom)
            if m.geom_bodyid[g] in bodies
            and (m.geom_contype[g] or m.geom_conaffinity[g] or g in self._geom_saved)
        ]

    def _set_object_contacts(self, link: str, enabled: bool) -> None:
        """Switch contacts between the object and a holding link (off while it holds: the
        weld holds, and geoms that interpenetrate at the grasp would fight it). A held
        geom moves to its own collision bit, which the object ignores."""
        m = self.model
        for g in self._holding_geoms(link):
            count = self._geom_holds.get(g, 0) + (-1 if enabled else 1)
            self._geom_holds[g] = max(count, 0)
            if count > 0 and g not in self._geom_saved:
                self._geom_saved[g] = (int(m.geom_contype[g]), int(m.geom_conaffinity[g]))
                m.geom_contype[g] = rs.HELD_BIT
                m.geom_conaffinity[g] &= ~rs.OBJECT_BIT
            elif count <= 0 and g in self._geom_saved:
                m.geom_contype[g], m.geom_conaffinity[g] = self._geom_saved.pop(g)

    # --------------------------------------------------------------- human
    def _apply_human_force(self, human: HumanPartner, dt: float) -> None:
        """The object's applied wrench about its CoM, world frame [N, N m]: the partner's
        force at its grip (with its torque r x f), the pushes at the CoM, and the drag.

        Plain float arithmetic, component by component (this runs at every physics step;
        np.cross alone costs 40 us here)."""
        d, sid, b = self.data, self._human_site, self._object_body
        grip = d.site_xpos[sid].tolist()
        mujoco.mj_objectVelocity(
            self.model, d, mujoco.mjtObj.mjOBJ_SITE, sid, self._grip_velocity, 0
        )
        w, x, y, z = d.xquat[b].tolist()
        yaw = float(quat_yaw_rad(x, y, z, w))
        fx, fy, fz = human.advance(
            float(d.time), dt, grip, self._grip_velocity[3:].tolist(), object_yaw_rad=yaw
        )
        com = d.xipos[b].tolist()
        rx, ry, rz = grip[0] - com[0], grip[1] - com[1], grip[2] - com[2]
        px, py, pz = self.push_n.tolist()  # pushes act at the CoM
        w = self.drag_wrench.tolist()
        d.xfrc_applied[b] = (
            fx + px + w[0],
            fy + py + w[1],
            fz + pz + w[2],
            ry * fz - rz * fy + w[3],
            rz * fx - rx * fz + w[4],
            rx * fy - ry * fx + w[5],
        )

    def _update_avatar(self) -> None:
        if self.human is None:
            return
        d = self.data
        body, hand = self._avatar_mocap
        bx, by = self.human.p_world_body_m.tolist()
        d.mocap_pos[body] = (bx, by, 0.0)
        yaw = self.human.heading_rad
        d.mocap_quat[body] = (np.cos(yaw / 2), 0.0, 0.0, np.sin(yaw / 2))
        d.mocap_pos[hand] = self.human.p_world_hand_m
