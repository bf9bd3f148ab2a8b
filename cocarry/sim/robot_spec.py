"""The robot inside MuJoCo, built from the same URDF as the Pinocchio model.

:func:`add_robot` turns a :class:`RobotModel` (its description and URDF) into
MuJoCo elements of a world spec:

* a free joint on the URDF root, armature from the description;
* one box per foot whose bottom face is the sole rectangle of the description
  (clean four-corner contacts, cheap), the foot meshes kept as visuals only;
* meshes in any format coal reads (:mod:`cocarry.sim.meshes`), invalid inertias balanced;
* self-collisions on, except the SRDF ``disable_collisions`` pairs and the pairs of bodies
  already in contact in the reference posture (hulls that overlap by construction, as on a
  robot without an SRDF: :func:`_touching_at_reference`);
* wrist force/torque sensors: a site on the link beyond each sensor, at the
  sensor frame, with MuJoCo ``force`` and ``torque`` sensors on it;
* each hand (the links beyond its sensor) touches the world through one sphere
  on its grasp frame (:data:`HAND_CONTACT_RADIUS_M`), its meshes kept as visuals;
* one position actuator per joint (``tau = kp (ctrl - q) - kv qdot``, force
  limited to the URDF effort), or, as an option, torque actuators.

Collision bits (``contype`` / ``conaffinity``) used by the whole world:
floor 1, robot feet 2, robot body 4, carried object 8, robot links holding the
object 16 (see :meth:`cocarry.sim.world.World.grasp`).
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from dataclasses import dataclass
from typing import Literal

import mujoco
import numpy as np
import pinocchio as pin

from cocarry.errors import CocarryError, require_choice
from cocarry.robot import assets
from cocarry.robot.description import SIDES
from cocarry.robot.model import RobotModel
from cocarry.sim.conventions import StateMap
from cocarry.sim.meshes import set_mesh_source

FLOOR_BIT = 1
FEET_BIT = 2
BODY_BIT = 4
OBJECT_BIT = 8
HELD_BIT = 16  # robot geoms of a link that holds the object (the object ignores them)

ActuatorMode = Literal["position", "torque"]
ACTUATOR_MODES = ("position", "torque")
FREE_JOINT = "robot_root"
TINY_INERTIA_KG_M2 = 1e-6
HAND_CONTACT_RADIUS_M = 0.03
"""Radius of the sphere that stands for a hand in contacts, centred on its grasp frame [m].
The convex hulls of a gripper's meshes are solid blobs much larger than the hand's
grip (about 9 cm around the Talos grasp frame): a squeeze would touch an object long
before the grasp frame reaches it."""


@dataclass(frozen=True)
class RobotElements:
    """Names of the MuJoCo elements :func:`add_robot` created.

    Attributes:
        free_joint: Name of the robot's free joint.
        base_body: Name of the body carrying the free joint.
        foot_geoms: Side -> name of the foot contact box.
        foot_bodies: Side -> name of the body holding the foot box.
        ft_sites: Side -> name of the wrist F/T site.
        ft_force_sensors: Side -> name of the MuJoCo force sensor.
        ft_torque_sensors: Side -> name of the MuJoCo torque sensor.
        hand_bodies: Side -> name of the body beyond the F/T sensor (what grasps).
        grasp_sites: Side -> name of a site at the hand grasp frame.
    """

    free_joint: str
    base_body: str
    foot_geoms: dict[str, str]
    foot_bodies: dict[str, str]
    ft_sites: dict[str, str]
    ft_force_sensors: dict[str, str]
    ft_torque_sensors: dict[str, str]
    hand_bodies: dict[str, str]
    grasp_sites: dict[str, str]


def joint_link(robot: RobotModel, frame_name: str) -> tuple[str, pin.SE3]:
    """The URDF link whose frame is the parent joint frame of ``frame_name``, and the
    placement of ``frame_name`` in it (Pinocchio frames are placed in joint frames,
    and a URDF link's frame is its parent joint's frame)."""
    model = robot.model
    frame = model.frames[robot.frame_id(frame_name)]
    for candidate in model.frames:
        if (
            candidate.type == pin.FrameType.BODY
            and candidate.parentJoint == frame.parentJoint
            and candidate.placement.isIdentity()
        ):
            return candidate.name, frame.placement
    raise CocarryError(f"no link carries the joint frame of {frame_name!r}")


def _placement_in_link(robot: RobotModel, frame_name: str, link: str) -> pin.SE3:
    """Placement of a frame relative to a link attached to the same joint."""
    model = robot.model
    frame = model.frames[robot.frame_id(frame_name)]
    link_frame = model.frames[robot.frame_id(link)]
    if frame.parentJoint != link_frame.parentJoint:
        raise CocarryError(
            f"frame {frame_name!r} and link {link!r} move with different joints; "
            "a wrist F/T sensor frame must be rigidly attached to the link beyond it"
        )
    return link_frame.placement.actInv(frame.placement)


def _subtree_names(body: mujoco.MjsBody) -> set[str]:
    """Names of a spec body and of every body below it."""
    names = {str(body.name)}
    for child in body.bodies:
        names |= _subtree_names(child)
    return names


def _srdf_pairs(robot: RobotModel) -> list[tuple[str, str]]:
    srdf = robot.description.srdf
    if srdf is None:
        return []
    root = ET.parse(assets.robot_file(srdf)).getroot()
    return [(e.attrib["link1"], e.attrib["link2"]) for e in root.iter("disable_collisions")]


def _set_pose(element: mujoco.MjsGeom | mujoco.MjsSite, placement: pin.SE3) -> None:
    element.pos = placement.translation.copy()
    quat_xyzw = pin.Quaternion(placement.rotation).coeffs()
    element.quat = np.array([quat_xyzw[3], quat_xyzw[0], quat_xyzw[1], quat_xyzw[2]])


def _surviving_body(spec: mujoco.MjSpec, link: str, kept: set[str]) -> str:
    """The body a URDF link ends up in after static-body fusion."""
    body = spec.body(link)
    if body is None:
        raise CocarryError(f"link {link!r} not found in the MuJoCo spec")
    while body.name not in kept and len(body.joints) == 0 and body.parent is not None:
        if body.parent.name == "world":
            break
        body = body.parent
    return str(body.name)


_TOUCHING: dict[str, tuple[tuple[str, str], ...]] = {}
"""The description's ``repr`` -> the body pairs :func:`_touching_at_reference` found (once
per process and description: an edited copy of a registered robot keeps its name)."""


def _touching_at_reference(robot: RobotModel, spec: mujoco.MjSpec) -> tuple[tuple[str, str], ...]:
    """The pairs of the robot's bodies whose geoms touch in its reference posture, in the
    air (no floor): ``spec`` (the robot alone, its exclusions so far) compiled and posed. A pair in
    contact at the reference would push the robot apart from its first step (Romeo's
    torso hull encloses its shoulders; it has no SRDF pairs); Talos and the G1 have none."""
    key = repr(robot.description)
    if key not in _TOUCHING:
        model = spec.copy().compile()
        data = mujoco.MjData(model)
        StateMap.build(robot, model, FREE_JOINT).write_q(robot.q_reference, data.qpos)
        mujoco.mj_forward(model, data)
        bodies = model.geom_bodyid
        pairs = set()
        for contact in range(data.ncon):
            first, second = data.contact.geom1[contact], data.contact.geom2[contact]
            names = sorted((model.body(bodies[first]).name, model.body(bodies[second]).name))
            pairs.add((names[0], names[1]))
        _TOUCHING[key] = tuple(sorted(pairs))
    return _TOUCHING[key]


def robot_spec(
    robot: RobotModel, actuators: ActuatorMode = "position"
) -> tuple[mujoco.MjSpec, RobotElements]:
    """A MuJoCo spec holding the robot alone (no floor), and the names of its elements."""
    require_choice("actuator mode", actuators, ACTUATOR_MODES)
    desc = robot.description
    spec = mujoco.MjSpec.from_file(str(assets.robot_file(desc.urdf)))
    spec.compiler.discardvisual = False
    spec.compiler.fusestatic = True
    # an inertia that breaks the triangle inequality (Romeo's RShoulderYawLink) is made
    # valid rather than refused; valid ones are left as they are
    spec.compiler.balanceinertia = True
    for mesh in spec.meshes:
        set_mesh_source(mesh, assets.resolve_package_uri(mesh.file))

    base = spec.worldbody.first_body()
    base.add_freejoint(name=FREE_JOINT)

    # Links that must survive static fusion (sensor and grasp links): give them
    # a tiny inertia where the URDF gives mass but no inertia.
    kept: set[str] = set()
    elements: dict[str, dict[str, str]] = {
        k: {} for k in ("foot_geoms", "foot_bodies", "ft_sites", "fts_f", "fts_t", "hand", "grasp")
    }
    for side in SIDES:
        hand = desc.hands[side]
        link = hand.ft_link
        body = spec.body(link)
        if body is None:
            raise CocarryError(f"F/T link {link!r} of {desc.name} not in the URDF")
        kept.add(link)
        if (
            body.mass > 0
            and not np.any(body.inertia)
            and not np.any(np.nan_to_num(body.fullinertia))
        ):
            body.fullinertia = np.full(6, np.nan)
            body.inertia = np.full(3, TINY_INERTIA_KG_M2)
        site = body.add_site(name=f"{side}_wrist_ft")
        _set_pose(site, _placement_in_link(robot, f"{side}_wrist_ft", link))
        force = spec.add_sensor(
            name=f"{side}_wrist_force",
            type=mujoco.mjtSensor.mjSENS_FORCE,
            objtype=mujoco.mjtObj.mjOBJ_SITE,
            objname=site.name,
        )
        torque = spec.add_sensor(
            name=f"{side}_wrist_torque",
            type=mujoco.mjtSensor.mjSENS_TORQUE,
            objtype=mujoco.mjtObj.mjOBJ_SITE,
            objname=site.name,
        )
        grasp_link, grasp_placement = joint_link(robot, f"{side}_grasp")
        grasp_site = spec.body(grasp_link).add_site(name=f"{side}_grasp")
        _set_pose(grasp_site, grasp_placement)
        hand_links = _subtree_names(body)
        for geom in spec.geoms:
            if geom.parent.name in hand_links:
                geom.contype = 0
                geom.conaffinity = 0
        # the sphere lives on the link beyond the sensor, so its contact forces load the sensor
        palm = body.add_geom(name=f"{side}_hand", type=mujoco.mjtGeom.mjGEOM_SPHERE)
        palm.size = np.array([HAND_CONTACT_RADIUS_M, 0.0, 0.0])
        _set_pose(palm, _placement_in_link(robot, f"{side}_grasp", link))
        palm.rgba = np.array([0.9, 0.5, 0.1, 0.5])
        palm.mass = 0.0
        palm.density = 0.0
        elements["ft_sites"][side] = site.name
        elements["fts_f"][side] = force.name
        elements["fts_t"][side] = torque.name
        elements["hand"][side] = link
        elements["grasp"][side] = f"{side}_grasp"

    # Feet: the foot links' meshes become visuals; a box is the contact.
    for side in SIDES:
        foot = desc.feet[side]
        link, sole = joint_link(robot, f"{side}_sole")
        body = spec.body(link)
        for geom in body.geoms:
            geom.contype = 0
            geom.conaffinity = 0
        box = body.add_geom(name=f"{side}_foot", type=mujoco.mjtGeom.mjGEOM_BOX)
        box.size = np.array([foot.length_m, foot.width_m, foot.contact_thickness_m]) / 2
        centre = sole * pin.SE3(np.eye(3), np.array([0.0, 0.0, foot.contact_thickness_m / 2]))
        _set_pose(box, centre)
        box.contype = FEET_BIT
        box.conaffinity = FLOOR_BIT | OBJECT_BIT
        box.rgba = np.array([0.3, 0.3, 0.35, 1.0])
        if foot.contact_time_constant_s is not None:
            # the foot's contact parameters win over the floor's (a higher priority)
            box.priority = 1
            box.solref = np.array([foot.contact_time_constant_s, 1.0])
        elements["foot_geoms"][side] = box.name
        elements["foot_bodies"][side] = link

    # Every other robot geom: collides with floor, objects and itself.
    foot_boxes = set(elements["foot_geoms"].values())
    for geom in spec.geoms:
        if geom.name in foot_boxes or (geom.contype == 0 and geom.conaffinity == 0):
            continue
        geom.contype = BODY_BIT
        geom.conaffinity = FLOOR_BIT | BODY_BIT | OBJECT_BIT

    for link1, link2 in _srdf_pairs(robot):
        if spec.body(link1) is None or spec.body(link2) is None:
            continue
        body1, body2 = _surviving_body(spec, link1, kept), _surviving_body(spec, link2, kept)
        if body1 != body2:
            spec.add_exclude(bodyname1=body1, bodyname2=body2)
    for body1, body2 in _touching_at_reference(robot, spec):
        spec.add_exclude(bodyname1=body1, bodyname2=body2)

    for joint in spec.joints:
        if joint.type != mujoco.mjtJoint.mjJNT_HINGE:
            continue
        joint.armature = desc.armature_kg_m2
        effort = float(robot.model.effortLimit[robot.idx_v(joint.name)])
        act = spec.add_actuator(
            name=joint.name, target=joint.name, trntype=mujoco.mjtTrn.mjTRN_JOINT
        )
        if actuators == "position":
            gains = desc.gains_for(joint.name)
            act.set_to_position(kp=gains.kp, kv=gains.kd)
            act.forcelimited = mujoco.mjtLimited.mjLIMITED_TRUE
            act.forcerange = np.array([-effort, effort])
            act.ctrllimited = mujoco.mjtLimited.mjLIMITED_FALSE
        else:
            act.set_to_motor()
            act.ctrllimited = mujoco.mjtLimited.mjLIMITED_TRUE
            act.ctrlrange = np.array([-effort, effort])

    return spec, RobotElements(
        free_joint=FREE_JOINT,
        base_body=str(base.name),
        foot_geoms=elements["foot_geoms"],
        foot_bodies=elements["foot_bodies"],
        ft_sites=elements["ft_sites"],
        ft_force_sensors=elements["fts_f"],
        ft_torque_sensors=elements["fts_t"],
        hand_bodies=elements["hand"],
        grasp_sites=elements["grasp"],
    )
