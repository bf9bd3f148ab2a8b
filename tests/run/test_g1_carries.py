"""The Unitree G1 carries in the closed loop: the hand-grasp scenarios' short versions,
placed as written for Talos, with the G1's own servo gains, foot contact and walking
start from its description."""

import pytest

from cocarry.carry.scenario import load_scenario
from cocarry.run.report import summarize
from cocarry.run.runner import CarryRun, RunOptions

FOLLOWERS = ("table", "stretcher", "blend", "role-switch")


@pytest.fixture(scope="module", params=FOLLOWERS)
def summary(request: pytest.FixtureRequest) -> dict:
    run = CarryRun(load_scenario(request.param, short=True), RunOptions(robot="g1"))
    return summarize(run.run())


def test_the_g1_follows_its_partner_and_puts_the_object_down(summary: dict) -> None:
    assert summary["robot"] == "g1"
    assert summary["completed"] is True and summary["fell"] is False
    assert summary["object_dropped"] is False
    assert summary["zmp_in_support_fraction"] >= 0.99
    assert summary["fsm_states"][-3:] == ["hold_place", "release", "done"]
    # it walked with its partner on its own 33 kg, taking about half of the load
    assert summary["steps"] >= 4 and summary["distance_walked_m"] > 0.15
    assert 0.3 <= summary["load_share_robot"] <= 0.7
    assert summary["partner_speed_ratio"] >= 0.6
    assert summary["fallbacks"] == 0
