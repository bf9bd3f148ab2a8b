"""Force profiles: piecewise-linear wrenches at the CoM read from CSV files.

Columns ``t,fx,fy,fz,nx,ny`` (time [s], force [N], torque [N m]), a header line,
times strictly increasing. Before the first row the first value holds, after the
last row the last. Shipped profiles live in ``cocarry/wpg/profiles/*.csv`` and
can be named without path or extension (see :func:`profile_names`).
"""

from __future__ import annotations

import csv
from dataclasses import dataclass
from importlib import resources
from pathlib import Path

import numpy as np

from cocarry.errors import InvalidValueError, UnknownNameError
from cocarry.wpg.model import FloatArray, zmp_offset_m
from cocarry.wpg.params import GRAVITY_MPS2, RobotParams

COLUMNS = ("t", "fx", "fy", "fz", "nx", "ny")


@dataclass(frozen=True)
class ForceProfile:
    """A piecewise-linear wrench profile at the CoM, world-aligned.

    Attributes:
        name: Where it came from (file stem).
        t_s: (K,) knot times [s], strictly increasing.
        h: (K, 6) wrench ``[fx, fy, fz, nx, ny, nz]`` at the knots [N, N m]
            (nz is always 0: the reduced model ignores it).
    """

    name: str
    t_s: FloatArray
    h: FloatArray

    def __post_init__(self) -> None:
        if self.t_s.ndim != 1 or len(self.t_s) < 1 or self.h.shape != (len(self.t_s), 6):
            raise InvalidValueError(
                "profile shape", (self.t_s.shape, self.h.shape), "(K,) and (K, 6)"
            )
        if np.any(np.diff(self.t_s) <= 0):
            raise InvalidValueError("profile times", self.t_s.tolist(), "strictly increasing")
        if not np.all(np.isfinite(self.h)):
            raise InvalidValueError("profile values", "non-finite", "finite numbers")

    def at(self, t_s: float) -> FloatArray:
        """The wrench (6,) at time t [s]."""
        return np.array([np.interp(t_s, self.t_s, self.h[:, i]) for i in range(6)])

    def check_balanceable(self, robot: RobotParams) -> None:
        """Raise if a knot's wrench cannot be balanced by any ZMP in the support.

        Checks that the ground still carries the robot (``f_z < m g``) and that
        the steady CoM-ZMP offset of eq. 3 stays under ``robot.max_lean_m``
        (linear interpolation keeps the extremes at the knots).

        Raises:
            InvalidValueError: naming the knot's time and wrench.
        """
        for t, h in zip(self.t_s, self.h, strict=True):
            if h[2] >= robot.mass_kg * GRAVITY_MPS2:
                raise InvalidValueError(
                    f"{self.name} fz at t = {t} s",
                    h[2],
                    f"< m g = {robot.mass_kg * GRAVITY_MPS2:.1f} N",
                )
            lean = float(np.linalg.norm(zmp_offset_m(h, robot.mass_kg, robot.com_height_m)))
            if lean > robot.max_lean_m:
                raise InvalidValueError(
                    f"{self.name} wrench at t = {t} s",
                    h[:5].tolist(),
                    f"a wrench whose steady ZMP shift ({lean:.3f} m) is <= max_lean_m = "
                    f"{robot.max_lean_m} m: no ZMP in the support can balance it",
                )


def profile_names() -> list[str]:
    """Names of the shipped profiles."""
    folder = resources.files("cocarry.wpg") / "profiles"
    return sorted(p.name[:-4] for p in folder.iterdir() if p.name.endswith(".csv"))


PROFILE_MAX_BYTES = 10_000_000
"""Largest profile file [bytes]."""


def _rows(path: Path | str, name: str) -> list[list[str]]:
    """The CSV rows of a profile file: at most :data:`PROFILE_MAX_BYTES` of UTF-8 text."""
    try:
        with open(path, "rb") as stream:
            raw = stream.read(PROFILE_MAX_BYTES + 1)
    except OSError as err:
        raise InvalidValueError(
            f"{name} file", str(path), f"a readable file ({err.strerror})"
        ) from None
    if len(raw) > PROFILE_MAX_BYTES:
        raise InvalidValueError(f"{name} file size", len(raw), f"<= {PROFILE_MAX_BYTES} bytes")
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as err:
        raise InvalidValueError(
            f"{name} file", f"byte {err.start} is not UTF-8", "UTF-8 CSV text"
        ) from None
    try:
        return list(csv.reader(text.splitlines()))
    except csv.Error as err:
        raise InvalidValueError(f"{name} file", str(err), "CSV text") from None


def _read(path: Path | str, name: str) -> ForceProfile:
    rows = _rows(path, name)
    if not rows or [c.strip() for c in rows[0]] != list(COLUMNS):
        raise InvalidValueError(f"{name} header", rows[0] if rows else None, ",".join(COLUMNS))
    values = []
    for number, row in enumerate(rows[1:], start=2):
        if not row:
            continue
        try:
            values.append([float(v) for v in row])
        except ValueError:
            raise InvalidValueError(f"{name} line {number}", row, "six numbers") from None
        if len(row) != len(COLUMNS):
            raise InvalidValueError(f"{name} line {number}", row, "six numbers")
    if not values:
        raise InvalidValueError(f"{name} rows", 0, "at least one data row")
    data = np.array(values)
    h = np.zeros((len(data), 6))
    h[:, :5] = data[:, 1:]
    return ForceProfile(name=name, t_s=data[:, 0].copy(), h=h)


def load_profile(name_or_path: str | Path) -> ForceProfile:
    """Load a profile from a CSV path or a shipped profile's name.

    Raises:
        UnknownNameError: neither a file nor a shipped profile (lists those).
        InvalidValueError: malformed file.
    """
    path = Path(name_or_path)
    try:
        is_file = path.is_file()
    except (OSError, ValueError):  # a name the system refuses: too long, a NUL byte
        is_file = False
    if is_file:
        return _read(path, path.stem)
    stem = path.name[:-4] if path.name.endswith(".csv") else path.name
    if stem in profile_names():
        with resources.as_file(resources.files("cocarry.wpg") / "profiles" / f"{stem}.csv") as f:
            return _read(f, stem)
    raise UnknownNameError("force profile", str(name_or_path), profile_names())


def constant_profile(h_world_com: FloatArray, name: str = "constant") -> ForceProfile:
    """A profile that holds one wrench (6,) [N, N m] forever."""
    h = np.zeros((1, 6))
    h[0, : len(h_world_com)] = h_world_com
    return ForceProfile(name=name, t_s=np.zeros(1), h=h)
