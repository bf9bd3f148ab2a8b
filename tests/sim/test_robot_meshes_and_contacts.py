"""Meshes MuJoCo cannot decode (COLLADA) reach the spec through coal."""

from __future__ import annotations

from pathlib import Path

import coal
import mujoco
import numpy as np
import pytest

from cocarry.errors import CocarryError
from cocarry.robot import assets, load_robot
from cocarry.sim.conventions import StateMap
from cocarry.sim.meshes import set_mesh_source
from cocarry.sim.robot_spec import FREE_JOINT, _touching_at_reference, robot_spec

ROMEO_TORSO = "romeo_description/meshes/V1/collision/Torso.dae"


def _compiled_mesh(path: Path) -> tuple[mujoco.MjModel, int]:
    spec = mujoco.MjSpec()
    mesh = spec.add_mesh(name="m")
    set_mesh_source(mesh, path)
    body = spec.worldbody.add_body(name="b")
    body.add_geom(type=mujoco.mjtGeom.mjGEOM_MESH, meshname="m")
    body.add_freejoint()
    model = spec.compile()
    return model, model.mesh("m").id


def test_a_collada_mesh_compiles_with_the_extent_coal_reads() -> None:
    path = assets.robots_dir() / ROMEO_TORSO
    model, mesh = _compiled_mesh(path)
    bvh = coal.MeshLoader().load(str(path), np.ones(3))
    vertices = np.asarray(bvh.vertices())
    extent = vertices.max(axis=0) - vertices.min(axis=0)
    first, count = model.mesh_vertadr[mesh], model.mesh_vertnum[mesh]
    compiled = model.mesh_vert[first : first + count]  # in the mesh's own (inertial) frame
    # a rigid motion keeps the vertex cloud's size: compare the spread along principal axes
    spread = np.sort(np.linalg.svd(compiled - compiled.mean(axis=0), compute_uv=False))
    expected = np.sort(np.linalg.svd(vertices - vertices.mean(axis=0), compute_uv=False))
    np.testing.assert_allclose(spread, expected, rtol=1e-6)
    assert count == len(vertices) and np.all(extent > 0.1)  # a torso, tens of cm across
    assert model.body_mass[1] > 1.0  # a solid of the default density, not an empty shell


def test_a_file_mujoco_reads_is_left_to_mujoco() -> None:
    stl = next((assets.robots_dir() / "talos_data").rglob("*.stl"))
    spec = mujoco.MjSpec()
    mesh = spec.add_mesh(name="m")
    set_mesh_source(mesh, stl)
    assert mesh.file == str(stl) and len(mesh.uservert) == 0


def test_a_missing_mesh_file_is_named() -> None:
    spec = mujoco.MjSpec()
    with pytest.raises(CocarryError, match=r"nowhere\.dae"):
        set_mesh_source(spec.add_mesh(name="m"), Path("/nowhere.dae"))


@pytest.mark.parametrize(("name", "touching"), [("talos", False), ("g1", False), ("romeo", True)])
def test_only_the_pairs_touching_in_the_reference_posture_are_excluded(
    name: str, touching: bool
) -> None:
    robot = load_robot(name)
    spec, _ = robot_spec(robot)
    pairs = _touching_at_reference(robot, spec)
    assert bool(pairs) is touching
    if touching:  # Romeo's torso hull encloses its shoulders (no SRDF pairs)
        assert ("LShoulderYawLink", "torso") in pairs and ("RShoulderYawLink", "torso") in pairs
    # with them excluded, nothing touches any more in the reference posture
    model = spec.compile()
    data = mujoco.MjData(model)
    StateMap.build(robot, model, FREE_JOINT).write_q(robot.q_reference, data.qpos)
    mujoco.mj_forward(model, data)
    assert data.ncon == 0
    assert load_robot(name) is robot  # the model is built once per process
