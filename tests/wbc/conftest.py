"""Fixtures of the whole-body controller tests (the Talos model is loaded once per session)."""

from __future__ import annotations

import os

# Small matrices: single-threaded BLAS is several times faster (set before numpy loads).
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import pytest

from cocarry.robot import RobotModel, load_robot


@pytest.fixture(scope="session")
def talos() -> RobotModel:
    return load_robot("talos")
