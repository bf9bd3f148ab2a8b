"""Carried objects: explicit mass and inertia, shapes, and named handles.

An object is a free rigid body built from boxes and cylinders. Its frame has
its origin at the geometric centre, x pointing from the robot's end to the
human's end, z up. Handles are named points in the object frame where a
robot grasp frame (``robot_left``, ``robot_right``, ``robot``), a robot body
surface (``robot_chest``, ``robot_shoulder``...) or the human (``human``)
holds it.

Masses follow the paper: carton box 15 N, stretcher 13 N, bucket 8 N.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from types import MappingProxyType
from typing import Literal

import numpy as np
import pinocchio as pin

from cocarry.errors import InvalidValueError, UnknownNameError

GRAVITY_M_S2 = 9.81

PartShape = Literal["box", "cylinder"]
_AXES = ("x", "y", "z")


@dataclass(frozen=True)
class Part:
    """One solid piece of an object (uniform density).

    Attributes:
        shape: ``"box"`` or ``"cylinder"`` (cylinder axis along the part's z).
        size_m: Box: full lengths (x, y, z) [m]. Cylinder: (radius, radius, length) [m].
        xyz_m: Centre of the part in the object frame [m].
        axis: For a cylinder, the object-frame axis it lies along (``"x"``, ``"y"``, ``"z"``).
    """

    shape: PartShape
    size_m: tuple[float, float, float]
    xyz_m: tuple[float, float, float] = (0.0, 0.0, 0.0)
    axis: Literal["x", "y", "z"] = "z"

    @property
    def volume_m3(self) -> float:
        """Volume of the part [m^3]."""
        if self.shape == "box":
            return float(np.prod(self.size_m))
        return float(np.pi * self.size_m[0] ** 2 * self.size_m[2])

    def half_extent_m(self, axis: Literal["x", "y", "z"]) -> float:
        """Half the part's extent along an object axis, from its centre [m]."""
        i = _AXES.index(axis)
        if self.shape == "box":
            return self.size_m[i] / 2
        return self.size_m[2] / 2 if axis == self.axis else self.size_m[0]

    @property
    def R_object_part(self) -> np.ndarray:
        """Rotation of the part's own frame in the object frame (a cylinder's own z axis
        onto the object axis it lies along; identity for a box) [-]."""
        if self.shape == "box" or self.axis == "z":
            return np.eye(3)
        if self.axis == "x":
            return pin.rpy.rpyToMatrix(0.0, np.pi / 2, 0.0)
        return pin.rpy.rpyToMatrix(-np.pi / 2, 0.0, 0.0)

    def inertia_about_own_centre(self, mass_kg: float) -> np.ndarray:
        """3x3 inertia of the part about its centre, object axes [kg m^2]."""
        if self.shape == "box":
            a, b, c = self.size_m
            diag = mass_kg / 12.0 * np.array([b * b + c * c, a * a + c * c, a * a + b * b])
        else:
            r, _, h = self.size_m
            axial = 0.5 * mass_kg * r * r
            radial = mass_kg * (3 * r * r + h * h) / 12.0
            diag = np.full(3, radial)
            diag[_AXES.index(self.axis)] = axial
        return np.diag(diag)


@dataclass(frozen=True)
class ObjectSpec:
    """A carried object.

    Attributes:
        name: Catalogue name.
        mass_kg: Total mass [kg] (> 0).
        parts: The solids the object is made of; mass is spread by volume.
        handles: Handle name -> position in the object frame [m].
        rgba: Colour for rendering.
    """

    name: str
    mass_kg: float
    parts: tuple[Part, ...]
    handles: Mapping[str, tuple[float, float, float]]
    rgba: tuple[float, float, float, float] = (0.72, 0.55, 0.35, 1.0)

    def __post_init__(self) -> None:
        if not (self.mass_kg > 0 and np.isfinite(self.mass_kg)):
            raise InvalidValueError(
                f"object {self.name!r} mass_kg", self.mass_kg, "a finite mass > 0 [kg]"
            )
        if not self.parts:
            raise InvalidValueError(f"object {self.name!r} parts", self.parts, "at least one part")
        object.__setattr__(self, "handles", MappingProxyType(dict(self.handles)))

    @property
    def weight_n(self) -> float:
        """Weight [N]."""
        return self.mass_kg * GRAVITY_M_S2

    def part_masses_kg(self) -> np.ndarray:
        """Mass of each part [kg], proportional to its volume."""
        volumes = np.array([p.volume_m3 for p in self.parts])
        return self.mass_kg * volumes / volumes.sum()

    def com_m(self) -> np.ndarray:
        """Centre of mass in the object frame [m]."""
        masses = self.part_masses_kg()
        return (masses[:, None] * np.array([p.xyz_m for p in self.parts])).sum(0) / self.mass_kg

    def inertia_kg_m2(self) -> np.ndarray:
        """3x3 inertia about the centre of mass, object axes [kg m^2] (parallel-axis theorem)."""
        com = self.com_m()
        total = np.zeros((3, 3))
        for part, mass in zip(self.parts, self.part_masses_kg(), strict=True):
            r = np.array(part.xyz_m) - com
            total += part.inertia_about_own_centre(mass) + mass * (
                r @ r * np.eye(3) - np.outer(r, r)
            )
        return total

    def handle(self, name: str) -> np.ndarray:
        """Position of a handle in the object frame [m]."""
        if name not in self.handles:
            raise UnknownNameError("handle", name, self.handles, where=f"object {self.name!r}")
        return np.array(self.handles[name])

    def with_mass(self, mass_kg: float) -> ObjectSpec:
        """The same object with another mass [kg]."""
        return dataclasses.replace(self, mass_kg=mass_kg)


def box() -> ObjectSpec:
    """The paper's 15 N carton box: handle bars on its sides for the robot's hands (they stand
    out of the walls by a gripper's half-width), the human holding the far end."""
    length, width, height = 0.60, 0.34, 0.22
    bar_y = width / 2 + 0.09
    bars = tuple(
        part
        for sign in (1.0, -1.0)
        for part in (
            Part("cylinder", (0.015, 0.015, 0.14), (-0.15, sign * bar_y, 0.0), axis="x"),
            Part(
                "box", (0.02, bar_y - width / 2, 0.02), (-0.21, sign * (width / 2 + bar_y) / 2, 0.0)
            ),
            Part(
                "box", (0.02, bar_y - width / 2, 0.02), (-0.09, sign * (width / 2 + bar_y) / 2, 0.0)
            ),
        )
    )
    return ObjectSpec(
        name="box",
        mass_kg=15.0 / GRAVITY_M_S2,
        parts=(Part("box", (length, width, height)), *bars),
        handles={
            "robot_left": (-0.15, bar_y, 0.0),
            "robot_right": (-0.15, -bar_y, 0.0),
            "robot_chest": (-length / 2, 0.0, 0.0),
            "robot_shoulder": (0.0, 0.0, -height / 2),
            "human": (length / 2, 0.0, 0.0),
        },
    )


def carton() -> ObjectSpec:
    """The paper's 15 N carton box without handle bars (0.60 x 0.34 x 0.22 m), for a body
    grasp on the shoulder: the bars of :func:`box` would hit the robot's head."""
    return _plain_box("carton", 0.60, 0.34, 0.22)


def tall_carton() -> ObjectSpec:
    """A 15 N carton box without handle bars (0.40 x 0.54 x 0.30 m), for the front-wrap body
    grasp: tall enough to span from the chest down to the forearms of arms whose upper arms
    hang (the shoulder roll joints are weak), as wide as the forearms of hanging upper arms
    are apart (those joints cannot bring the elbows closer to the body)."""
    return _plain_box("tall_carton", 0.40, 0.54, 0.30)


def rounded_carton() -> ObjectSpec:
    """A 15 N carton with a rounded near end (0.44 x 0.44 x 0.30 m), for the front-wrap
    body grasp: a half cylinder (radius 0.22 m, axis z) on the robot's side and a box on the
    human's. Hugged against the chest, its round end stays clear of the upper arms and
    elbows, which a square box as wide as the hanging forearms are apart runs into on
    Talos (:mod:`cocarry.carry.object_clearance`); the forearms press its sides where
    they round off. The far half of the cylinder lies inside the box and counts twice in
    the mass distribution: the centre of mass sits 2 cm further from the robot than a
    uniform carton's would."""
    radius, height = 0.22, 0.30
    return ObjectSpec(
        name="rounded_carton",
        mass_kg=15.0 / GRAVITY_M_S2,
        parts=(
            Part("cylinder", (radius, radius, height)),
            Part("box", (radius, 2 * radius, height), (radius / 2, 0.0, 0.0)),
        ),
        handles=_end_handles(radius, height),
    )


def _plain_box(name: str, length_m: float, width_m: float, height_m: float) -> ObjectSpec:
    """A 15 N box of the given size [m]; the human holds the far end (object +x)."""
    return ObjectSpec(
        name=name,
        mass_kg=15.0 / GRAVITY_M_S2,
        parts=(Part("box", (length_m, width_m, height_m)),),
        handles=_end_handles(length_m / 2, height_m),
    )


def _end_handles(half_length_m: float, height_m: float) -> dict[str, tuple[float, float, float]]:
    """Handles of a box-like object held at its ends [m]: the robot's chest on the near
    end (object -x), its shoulder under the centre, the human on the far end (+x)."""
    return {
        "robot_chest": (-half_length_m, 0.0, 0.0),
        "robot_shoulder": (0.0, 0.0, -height_m / 2),
        "human": (half_length_m, 0.0, 0.0),
    }


def stretcher() -> ObjectSpec:
    """The paper's 13 N stretcher: two poles and a canvas, one agent at each end."""
    length, gap, pole_r = 1.60, 0.50, 0.016
    poles = tuple(
        Part("cylinder", (pole_r, pole_r, length), (0.0, y, 0.0), axis="x")
        for y in (gap / 2, -gap / 2)
    )
    canvas = Part("box", (1.0, gap, 0.004))
    return ObjectSpec(
        name="stretcher",
        mass_kg=13.0 / GRAVITY_M_S2,
        parts=(*poles, canvas),
        handles={
            "robot_left": (-length / 2 + 0.06, gap / 2, 0.0),
            "robot_right": (-length / 2 + 0.06, -gap / 2, 0.0),
            "human": (length / 2 - 0.06, 0.0, 0.0),
        },
        rgba=(0.25, 0.45, 0.30, 1.0),
    )


def bucket() -> ObjectSpec:
    """The paper's 8 N bucket, held by one robot hand and one human hand on its handle bar."""
    radius, height = 0.14, 0.28
    return ObjectSpec(
        name="bucket",
        mass_kg=8.0 / GRAVITY_M_S2,
        parts=(
            Part("cylinder", (radius, radius, height)),
            Part("cylinder", (0.01, 0.01, 2 * radius), (0.0, 0.0, height / 2 + 0.08), axis="x"),
        ),
        handles={"robot": (-0.05, 0.0, height / 2 + 0.08), "human": (0.05, 0.0, height / 2 + 0.08)},
        rgba=(0.20, 0.35, 0.75, 1.0),
    )


def table() -> ObjectSpec:
    """A light table carried by its short edges (2.5 kg: with half of 4 kg, Talos's arms
    stretched forward saturate its 17.9 N m elbows)."""
    length, width, top, leg = 1.20, 0.70, 0.03, 0.55
    legs = tuple(
        Part(
            "box", (0.04, 0.04, leg), (sx * (length / 2 - 0.05), sy * (width / 2 - 0.05), -leg / 2)
        )
        for sx in (-1, 1)
        for sy in (-1, 1)
    )
    return ObjectSpec(
        name="table",
        mass_kg=2.5,
        parts=(Part("box", (length, width, top)), *legs),
        handles={
            "robot_left": (-length / 2, 0.20, 0.0),
            "robot_right": (-length / 2, -0.20, 0.0),
            "human": (length / 2, 0.0, 0.0),
        },
        rgba=(0.55, 0.40, 0.25, 1.0),
    )


def pipe() -> ObjectSpec:
    """A 2 m pipe (2 kg), for shoulder and front-wrap body grasps."""
    length, radius = 2.0, 0.04
    return ObjectSpec(
        name="pipe",
        mass_kg=2.0,
        parts=(Part("cylinder", (radius, radius, length), axis="x"),),
        handles={
            "robot_shoulder": (-length / 2 + 0.4, 0.0, -radius),
            "robot": (-length / 2 + 0.2, 0.0, 0.0),
            "human": (length / 2 - 0.1, 0.0, 0.0),
        },
        rgba=(0.6, 0.6, 0.62, 1.0),
    )


_CATALOGUE: dict[str, Callable[[], ObjectSpec]] = {
    "box": box,
    "carton": carton,
    "tall_carton": tall_carton,
    "rounded_carton": rounded_carton,
    "stretcher": stretcher,
    "bucket": bucket,
    "table": table,
    "pipe": pipe,
}


def object_names() -> list[str]:
    """Names of the catalogue's objects."""
    return sorted(_CATALOGUE)


def get_object(name: str, mass_kg: float | None = None) -> ObjectSpec:
    """A catalogue object, optionally with another mass [kg]."""
    if name not in _CATALOGUE:
        raise UnknownNameError("object", name, _CATALOGUE)
    spec = _CATALOGUE[name]()
    return spec if mass_kg is None else spec.with_mass(mass_kg)
