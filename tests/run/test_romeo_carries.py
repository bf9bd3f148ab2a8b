"""Romeo, a robot added as data only (a description in cocarry.robot.robots), carries the
stretcher in the closed loop: its short version, placed as written for Talos."""

import pytest

from cocarry.carry.scenario import load_scenario
from cocarry.run.report import summarize
from cocarry.run.runner import CarryRun, RunOptions


@pytest.fixture(scope="module")
def summary() -> dict:
    run = CarryRun(load_scenario("stretcher", short=True), RunOptions(robot="romeo"))
    return summarize(run.run())


def test_romeo_follows_with_the_stretcher_and_puts_it_down(summary: dict) -> None:
    assert summary["robot"] == "romeo"
    assert summary["completed"] is True and summary["fell"] is False
    assert summary["object_dropped"] is False
    assert summary["zmp_in_support_fraction"] >= 0.99
    assert summary["fsm_states"][-3:] == ["hold_place", "release", "done"]
    # it walked after its partner, on its own 40 kg, taking about half of the load
    assert summary["steps"] >= 6 and summary["distance_walked_m"] > 0.3
    assert 0.3 <= summary["load_share_robot"] <= 0.7
    assert summary["fallbacks"] == 0
