"""The robots other than Talos carry in the closed loop, each scenario's short version
placed as written for Talos:

* Romeo, a robot added as data only (a description in :mod:`cocarry.robot.robots`),
  carries the stretcher;
* the Unitree G1 carries the hand-grasp followers (table, stretcher, blend,
  role-switch), with its own servo gains, foot contact and walking start from its
  description.
"""

from dataclasses import dataclass

import pytest

from cocarry.carry.scenario import load_scenario
from cocarry.run.report import summarize
from cocarry.run.runner import CarryRun, RunOptions


@dataclass(frozen=True)
class Case:
    """A robot and a scenario, and what its walk must at least achieve."""

    robot: str
    scenario: str
    steps_min: int
    distance_min_m: float
    speed_ratio_min: float | None  # the partner's speed ratio (None: not asserted)


CASES = (
    Case("romeo", "stretcher", 6, 0.3, None),
    *(Case("g1", name, 4, 0.15, 0.6) for name in ("table", "stretcher", "blend", "role-switch")),
)


@pytest.fixture(scope="module", params=CASES, ids=lambda c: f"{c.robot}-{c.scenario}")
def case_summary(request: pytest.FixtureRequest) -> tuple[Case, dict]:
    case = request.param
    run = CarryRun(load_scenario(case.scenario, short=True), RunOptions(robot=case.robot))
    return case, summarize(run.run())


def test_the_robot_follows_its_partner_and_puts_the_object_down(
    case_summary: tuple[Case, dict],
) -> None:
    case, summary = case_summary
    assert summary["robot"] == case.robot
    assert summary["completed"] is True and summary["fell"] is False
    assert summary["object_dropped"] is False
    assert summary["zmp_in_support_fraction"] >= 0.99
    assert summary["fsm_states"][-3:] == ["hold_place", "release", "done"]
    # it walked after its partner on its own mass (Romeo 40 kg, the G1 33 kg), taking
    # about half of the load
    assert summary["steps"] >= case.steps_min
    assert summary["distance_walked_m"] > case.distance_min_m
    assert 0.3 <= summary["load_share_robot"] <= 0.7
    if case.speed_ratio_min is not None:
        assert summary["partner_speed_ratio"] >= case.speed_ratio_min
    assert summary["fallbacks"] == 0
