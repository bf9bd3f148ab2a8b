"""The torque margins of a run (``fig15_torque_margins.png``): how near each joint came
to its effort limit.

The simulator clips every actuator at its URDF effort limit, so a logged torque never
exceeds it: a joint whose ``|tau|`` reaches :data:`cocarry.run.metrics.SATURATED_RATIO`
of its limit asked for more and got the limit (:class:`cocarry.run.metrics.EffortMetrics`).

* Top: per joint, the largest ``|tau| / limit`` over the run, the joints in model order
  grouped by kinematic chain (:func:`joint_chains`: the legs, the torso, each arm, the
  head), with the share of the ticks it was saturated on over each saturated joint's bar.
* Bottom: ``|tau| / limit`` over time of the :data:`NEAREST_SHOWN` joints nearest their
  limits (:func:`cocarry.run.metrics.effort_ranking`: the most often saturated first, the
  summary's ``effort_saturated_joint`` among them), walking phases shaded.

Both panels draw the limit (1.0) and the saturation threshold.
"""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
import pinocchio as pin

from cocarry.robot.model import RobotModel
from cocarry.run.metrics import SATURATED_RATIO, effort_metrics, effort_ranking, effort_ratio
from cocarry.run.shading import phase_shading
from cocarry.run.signals import Signals

NEAREST_SHOWN = 4
"""How many joints the bottom panel draws over time, nearest their limits first."""


def joint_chains(model: pin.Model) -> tuple[int, ...]:
    """The kinematic chain of each actuated joint of ``model`` (free-flyer root, one-dof
    joints), in Pinocchio order: chains numbered from 0, a new one starting at each joint
    whose parent is the floating base or has more than one child (on a humanoid: each leg,
    the torso, each arm with its gripper, the head). Pinocchio orders the joints depth
    first, so a chain's joints are consecutive."""
    children = np.bincount(np.asarray(model.parents[2:], dtype=int), minlength=model.njoints)
    chains: list[int] = []
    for joint in range(2, model.njoints):
        parent = int(model.parents[joint])
        starts = parent == 1 or children[parent] > 1
        chains.append(chains[-1] + int(starts) if chains else 0)
    return tuple(chains)


def _percent(fraction: float) -> str:
    """A share of the ticks as a label: whole percents, tenths below 1 %, never "0 %"."""
    percent = 100.0 * fraction
    if percent >= 1.0:
        return f"{percent:.0f} %"
    return f"{percent:.1f} %" if percent >= 0.1 else "<0.1 %"


def _limit_lines(ax: plt.Axes) -> None:
    """The effort limit and the saturation threshold across ``ax`` [-]."""
    ax.axhline(1.0, color="k", lw=0.8, label="effort limit")
    ax.axhline(
        SATURATED_RATIO, color="0.4", ls="--", lw=0.8, label=f"saturated ({SATURATED_RATIO:g})"
    )


def plot_torque_margins(
    signals: Signals, robot: RobotModel, path: Path, title: str
) -> tuple[str, ...]:
    """Draw ``fig15_torque_margins.png`` from the run's log (``t``, ``state``, ``tau``)
    against ``robot``'s effort limits into ``path``.

    Returns:
        The joints drawn over time in the bottom panel, nearest their limits first.
    """
    t, state = signals.array("t"), signals.array("state")
    names, tau = robot.joint_names, signals.array("tau")
    ratio = effort_ratio(tau, robot.effort_limits_nm, names)
    ratio_max = np.max(ratio, axis=0)
    saturated = np.mean(ratio >= SATURATED_RATIO, axis=0)
    nearest = [int(i) for i in effort_ranking(ratio)[:NEAREST_SHOWN]]

    fig, axes = plt.subplots(2, 1, figsize=(11, 8), gridspec_kw={"height_ratios": [1.1, 1]})
    top, bottom = axes
    chains = np.asarray(joint_chains(robot.model))
    x = np.arange(len(names)) + chains  # a gap of one bar between two chains
    colours = np.where(chains % 2 == 0, "C0", "C2")
    top.bar(x, ratio_max, color=colours, width=0.8)
    for j in np.flatnonzero(saturated > 0.0):
        top.annotate(
            _percent(float(saturated[j])),
            (x[j], ratio_max[j]),
            xytext=(0, 2),
            textcoords="offset points",
            ha="center",
            fontsize=6,
        )
    _limit_lines(top)
    top.set_xticks(x, names, rotation=90, fontsize=6)
    top.set_ylim(0.0, 1.3)
    top.set_ylabel("max |tau| / limit [-]")
    top.legend(fontsize=8, loc="upper left", ncol=2)
    any_saturated = effort_metrics(tau, robot.effort_limits_nm, names).effort_saturated_fraction
    top.set_title(
        f"{title}: largest |tau| / limit per joint, by chain (over a bar: ticks saturated); "
        f"some joint saturated on {100 * any_saturated:.1f} % of the ticks",
        fontsize=9,
    )
    top.grid(alpha=0.3, axis="y")

    phase_shading(bottom, t, state)
    for k, i in enumerate(nearest):
        bottom.plot(t, ratio[:, i], f"C{k}", lw=0.6, label=names[i])
    _limit_lines(bottom)
    bottom.set_ylim(0.0, 1.3)
    bottom.set_ylabel("|tau| / limit [-]")
    bottom.set_xlabel("time [s]")
    bottom.legend(fontsize=8, loc="upper left", ncol=3)
    bottom.set_title(
        f"the {len(nearest)} joints nearest their limits (shaded: walking while holding)",
        fontsize=9,
    )
    bottom.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return tuple(names[i] for i in nearest)
