"""The torque-margin figure (fig15) on a log whose answers are known: the joints it draws
over time are the ones nearest their limits, the summary's most saturated joint first."""

from pathlib import Path

import numpy as np
import pytest

from cocarry.robot import load_robot
from cocarry.robot.model import RobotModel
from cocarry.run.metrics import CARRY_STATES, WALKING_STATES, effort_metrics
from cocarry.run.signals import Signals
from cocarry.run.torque_plot import NEAREST_SHOWN, joint_chains, plot_torque_margins

DT_S = 0.005


@pytest.fixture(scope="module")
def talos() -> RobotModel:
    return load_robot("talos")


def _log(robot: RobotModel, ratios: dict[str, np.ndarray], n: int) -> Signals:
    """A log of ``n`` ticks: standing, then walking while holding from tick n/2, each
    named joint at ``ratios[name]`` of its limit (signs alternating), the others at 0.1."""
    names = robot.joint_names
    limits = robot.effort_limits_nm
    tau = np.tile(0.1 * limits, (n, 1))
    for name, ratio in ratios.items():
        i = names.index(name)
        tau[:, i] = ratio * limits[i] * np.where(np.arange(n) % 2, 1.0, -1.0)
    signals = Signals()
    for k in range(n):
        state = WALKING_STATES[0] if k >= n // 2 else CARRY_STATES[-1]
        signals.add(t=DT_S * k, state=float(state), tau=tau[k])
    return signals


def test_the_figure_draws_the_joints_nearest_their_limits(
    talos: RobotModel, tmp_path: Path
) -> None:
    n = 400
    tick = np.arange(n)
    ratios = {
        "arm_left_5_joint": np.where(tick < 160, 1.0, 0.5),  # saturated on 40 % of the ticks
        "arm_right_5_joint": np.where(tick >= 320, 1.0, 0.3),  # on 20 %
        "leg_left_4_joint": np.where(tick % 10 == 0, 1.0, 0.2),  # on 10 %
        "torso_2_joint": np.full(n, 0.9),  # near, never saturated
        "head_1_joint": np.full(n, 0.8),
    }
    signals = _log(talos, ratios, n)
    path = tmp_path / "fig15_torque_margins.png"
    drawn = plot_torque_margins(signals, talos, path, "synthetic (talos)")
    assert path.stat().st_size > 10_000
    assert len(drawn) == NEAREST_SHOWN
    assert drawn == ("arm_left_5_joint", "arm_right_5_joint", "leg_left_4_joint", "torso_2_joint")
    # the first is the joint the summary names (effort_metrics, from the same torques)
    m = effort_metrics(signals.array("tau"), talos.effort_limits_nm, talos.joint_names)
    assert drawn[0] == m.effort_saturated_joint
    assert m.effort_saturated_joint_fraction == pytest.approx(0.4)


def test_a_run_without_saturation_is_drawn_by_its_largest_ratios(
    talos: RobotModel, tmp_path: Path
) -> None:
    ratios = {"head_2_joint": np.full(50, 0.7), "leg_right_3_joint": np.full(50, 0.6)}
    signals = _log(talos, ratios, 50)
    drawn = plot_torque_margins(signals, talos, tmp_path / "fig15.png", "quiet")
    assert drawn[:2] == ("head_2_joint", "leg_right_3_joint")
    m = effort_metrics(signals.array("tau"), talos.effort_limits_nm, talos.joint_names)
    assert m.effort_saturated_joint == "" and m.effort_ratio_max == pytest.approx(0.7)


def test_joint_chains_group_each_limb(talos: RobotModel) -> None:
    chains = joint_chains(talos.model)
    names = talos.joint_names
    assert len(chains) == len(names)
    starts = [names[i] for i in range(len(names)) if i == 0 or chains[i] != chains[i - 1]]
    assert starts == [
        "leg_left_1_joint",
        "leg_right_1_joint",
        "torso_1_joint",
        "arm_left_1_joint",
        "arm_right_1_joint",
        "head_1_joint",
    ]
    assert chains[names.index("gripper_left_joint")] == chains[names.index("arm_left_7_joint")]
    assert list(chains) == sorted(chains)  # consecutive: Pinocchio orders depth first
