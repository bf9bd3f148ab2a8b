"""A URDF's meshes in MuJoCo, whatever their file format.

MuJoCo reads STL, OBJ and MSH mesh files. Some robots of example-robot-data ship others:
Romeo's are COLLADA (``.dae``), which MuJoCo refuses ("no decoder found"). Pinocchio's
collision library, coal, reads them through assimp, so a mesh in any other format is
loaded with coal and handed to the spec as vertex and face data
(``MjsMesh.uservert`` / ``userface``) instead of a file. The mesh's own ``scale`` still
applies (MuJoCo scales user vertices as it scales a file's).
"""

from __future__ import annotations

import functools
from pathlib import Path

import coal
import mujoco
import numpy as np

from cocarry.errors import CocarryError

MUJOCO_MESH_SUFFIXES = (".stl", ".obj", ".msh")
"""Mesh file formats MuJoCo decodes itself (compared lower-case)."""


@functools.cache
def _triangles(path: str) -> tuple[np.ndarray, np.ndarray]:
    """The vertices [file units] (n x 3) and triangle indices (m x 3) of a mesh file
    read through coal (assimp), once per file."""
    try:
        bvh = coal.MeshLoader().load(path, np.ones(3))
    except Exception as error:  # coal raises its own C++ exception types
        raise CocarryError(f"mesh file {path!r} could not be read by coal: {error}") from None
    vertices = np.array(bvh.vertices(), dtype=float).reshape(-1, 3)
    faces = np.array(
        [[tri[0], tri[1], tri[2]] for tri in (bvh.tri_indices(i) for i in range(bvh.num_tris))],
        dtype=np.int32,
    ).reshape(-1, 3)
    if vertices.size == 0 or faces.size == 0:
        raise CocarryError(f"mesh file {path!r} holds no triangles")
    vertices.setflags(write=False)
    faces.setflags(write=False)
    return vertices, faces


def set_mesh_source(mesh: mujoco.MjsMesh, path: Path) -> None:
    """Point ``mesh`` at the file ``path``: as the file itself if MuJoCo reads its format,
    else as the file's vertices and triangles read through coal."""
    if path.suffix.lower() in MUJOCO_MESH_SUFFIXES:
        mesh.file = str(path)
        return
    if not path.is_file():
        raise CocarryError(f"mesh file {str(path)!r} not found")
    vertices, faces = _triangles(str(path))
    mesh.file = ""
    mesh.uservert = vertices.ravel()
    mesh.userface = faces.ravel()
