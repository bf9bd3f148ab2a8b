"""Closed loop: a follower whose partner walks at an angle to the start heading.

The shipped stretcher scenario with another intention (made here, not a shipped file):
the partner walks at 0.1 m/s, 30 deg to the left of the robot's start heading, then
stops. The robot does not turn; it must walk diagonally after its partner.
"""

import dataclasses

from cocarry.carry.scenario import PathSegment, load_scenario
from cocarry.run.report import summarize
from cocarry.run.runner import CarryRun, RunOptions


def test_the_follower_walks_diagonally_after_its_partner() -> None:
    base = load_scenario("stretcher")
    path = (PathSegment(0.1, 30.0, 6.0), PathSegment(0.0, 0.0, 2.5))
    scenario = dataclasses.replace(
        base,
        human=dataclasses.replace(base.human, path=path),
        durations=dataclasses.replace(base.durations, carry_s=8.5),
    )
    result = CarryRun(scenario, RunOptions()).run()
    summary = summarize(result)
    assert summary["completed"] is True and summary["fell"] is False
    assert summary["zmp_in_support_fraction"] >= 0.99
    s = result.signals
    body, com = s.array("human_body"), s.array("com")
    human_dy = body[-1, 1] - body[0, 1]
    robot_dy = com[-1, 1] - com[0, 1]
    assert human_dy > 0.15  # the partner went sideways (0.3 m intended)
    # and so did the robot, by stepping sideways (the paper's 100 N s/m damper with eq. 17
    # at every sample kept its feet together: 0 m/s sideways under a 3 N lateral pull)
    assert robot_dy > 0.5 * human_dy
    assert summary["partner_effort_mean_n"] <= 5.0
