"""What a run leaves behind: the signal log, the paper's plots, ``summary.json``.

Files written into the output folder (the first three streamed while the run runs:
:mod:`cocarry.run.record`):

* ``run.json``: what was run (scenario text, robot, options).
* ``log/part-*.parquet``: every signal at the control rate, one row per tick, one
  float64 column per scalar (vectors as ``name_0``, ``name_1``...), one file per
  simulated second; read it with ``pandas.read_parquet("out/NAME/log")``. Columns:

  - ``t`` [s], ``state`` (index in :class:`cocarry.carry.fsm.CarryState`), ``support``
    (0 double, 1 left, 2 right), ``walking``, ``touchdown``, ``leader`` (0/1);
  - ``com_ref_*``, ``com_vel_ref_*``, ``com_*``, ``zmp_ref_*``, ``zmp_*`` [m, m/s] (the
    measured ZMP is the CoP of the foot contact forces), ``zmp_in_support`` (0/1),
    ``zmp_margin`` [m], ``heading_ref`` (the walking plan's body heading, which the
    pelvis and the held object turn with) [rad];
  - ``h_*`` (the wrench at the CoM, eq. 3), ``pull_*`` (its gait-averaged pull),
    ``wrist_left_*`` / ``wrist_right_*`` (filtered F/T, sensor frame),
    ``hand_left_world_*`` / ``hand_right_world_*`` [N, N m];
  - ``human_force_*``, ``push_*`` [N], ``human_body_*`` [m], ``human_heading`` [rad],
    ``human_vel_*``, ``human_intent_*`` [m/s];
  - ``object_*`` [m], ``object_quat_*`` (x, y, z, w), ``base_*`` [m], ``tilt_deg``,
    ``foot_fz_left`` / ``foot_fz_right`` [N];
  - ``q_*``, ``v_*`` (the robot's configuration and velocity, Pinocchio order) [m, rad,
    m/s, rad/s], ``q_set_*`` (joint set-points) [rad], ``tau_*`` (actuator torques) [N m];
  - ``sim_qpos_*``, ``sim_mocap_pos_*``, ``sim_mocap_quat_*``, ``supports_on``: MuJoCo's
    own state, from which ``cocarry replay`` draws the run again;
  - ``fallback``, ``wpg_ok``, ``dropped``, ``fell``, ``unstable`` (0/1 flags).
* ``fsm_log.json``: every FSM transition and role change with its cause.
* ``fig06_com_zmp.png`` (CoM and ZMP, reference vs achieved), ``fig10_follower.png``
  (CoM / ZMP with the pulling force), ``fig11_wrists.png`` (wrist F/T per hand),
  ``fig12_roles.png`` (role and interaction force), as in the paper;
  ``fig13_collaboration.png`` (the partner's force and speeds, :mod:`cocarry.run.metrics`);
  ``fig14_top_view.png`` (paths, footsteps and the object seen from above,
  :mod:`cocarry.run.topview`); ``fig15_torque_margins.png`` (each joint's largest
  ``|tau|`` over its effort limit, and the joints nearest their limits over time,
  :mod:`cocarry.run.torque_plot`).
* ``summary.json`` (see :func:`summarize`): the same bytes for the same scenario, robot
  and seed.
* ``timing.json``: wall-clock figures (real-time factor, whole-body and MPC times), which
  differ from run to run (:func:`timing_summary`).
"""

from __future__ import annotations

import json
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from cocarry.robot import load_robot
from cocarry.run.metrics import (
    CARRY_STATES,
    WALKING_STATES,
    CollaborationMetrics,
    EffortMetrics,
    TurnMetrics,
    collaboration_metrics,
    effort_metrics,
    outcome,
    path_speed_mps,
    turn_metrics,
)
from cocarry.run.record import RunResult, write_fsm_log
from cocarry.run.runner import CALIBRATION_S
from cocarry.run.shading import phase_shading
from cocarry.run.signals import Signals
from cocarry.run.topview import plot_top_view
from cocarry.run.torque_plot import plot_torque_margins
from cocarry.sim.objects import get_object


def _stats_ms(values: list[float]) -> dict[str, float]:
    arr = np.asarray(values, dtype=float)
    if arr.size == 0:
        return {"median": float("nan"), "p99": float("nan")}
    return {"median": float(np.median(arr)), "p99": float(np.percentile(arr, 99))}


def summarize(result: RunResult) -> dict[str, object]:
    """The run's summary: outcome, walking figures, forces and timings."""
    s = result.signals
    t = s.array("t")
    state = s.array("state")
    walking = np.isin(state, WALKING_STATES)
    carrying = np.isin(state, CARRY_STATES)
    base = s.array("base")
    # net horizontal displacement of the base (the sway of each step does not count)
    distance = float(np.linalg.norm(base[-1, :2] - base[0, :2])) if len(t) > 1 else 0.0
    com_err = s.array("com")[:, :2] - s.array("com_ref")[:, :2]
    wrist_z = s.array("hand_left_world")[:, 2] + s.array("hand_right_world")[:, 2]
    sc = result.scenario
    # a body grasp loads the chest, forearms or shoulder, which have no force sensor (the
    # paper's closing remark): the wrists cannot tell the robot's share
    share: float | None = None
    if sc.grasp.type != "body":
        share = (
            float(np.mean(-wrist_z[walking]) / result.object_weight_n)
            if walking.any()
            else float("nan")
        )
    com = s.array("com")
    walk_idx = np.flatnonzero(walking)
    speed = 0.0
    if walk_idx.size > 1 and t[walk_idx[-1]] > t[walk_idx[0]]:
        first, last = walk_idx[0], walk_idx[-1]
        speed = float(np.linalg.norm(com[last, :2] - com[first, :2]) / (t[last] - t[first]))
    h = s.array("h")
    leader = s.array("leader")
    collaboration = _collaboration(s)
    return {
        "scenario": sc.name,
        "robot": result.robot,
        "role": str(sc.role.default),
        "grasp": str(sc.grasp.type),
        "taxonomy": sc.taxonomy.label(),
        "outcome": outcome(
            result.completed,
            result.fell,
            result.object_dropped,
            result.refused is not None,
            result.interrupted,
            result.unstable,
        ),
        "outcome_cause": result.fsm_cause,
        "refused": result.refused,
        "completed": result.completed,
        "fell": result.fell,
        "object_dropped": result.object_dropped,
        "interrupted": result.interrupted,
        "unstable": result.unstable,
        "sim_time_s": result.sim_time_s,
        "fsm_states": result.fsm_states,
        "distance_walked_m": distance,
        "steps": result.steps,
        "com_tracking_rms_m": float(np.sqrt(np.mean(np.sum(com_err**2, axis=1))))
        if len(t)
        else 0.0,
        "zmp_in_support_fraction": float(np.mean(s.array("zmp_in_support"))) if len(t) else 0.0,
        "load_share_robot": share,
        "max_interaction_force_n": float(np.max(np.linalg.norm(h[carrying, :2], axis=1)))
        if carrying.any()
        else 0.0,
        "mean_walking_speed_mps": speed,
        "mean_path_speed_mps": path_speed_mps(t, com, walking),
        "leader_fraction": float(np.mean(leader[carrying])) if carrying.any() else 0.0,
        **collaboration.as_dict(),
        **_turns(s).as_dict(),
        **_efforts(s, result.robot).as_dict(),
        "qp_failures": result.qp_failures,
        "fallbacks": result.fallbacks,
    }


def timing_summary(result: RunResult) -> dict[str, object]:
    """The run's wall-clock figures (``timing.json``); empty for a rebuilt run."""
    timing = result.timing
    if timing is None:
        return {}
    return {
        "wall_time_s": timing.wall_time_s,
        "real_time_factor": result.sim_time_s / timing.wall_time_s
        if timing.wall_time_s > 0
        else 0.0,
        "wbc_tick_ms": _stats_ms(timing.wbc_tick_ms),
        "wpg_solve_ms": _stats_ms(timing.wpg_solve_ms),
        "stages_ms": {stage: _stats_ms(ms) for stage, ms in timing.stages_ms.items()},
    }


def _collaboration(s: Signals) -> CollaborationMetrics:
    return collaboration_metrics(
        s.array("t"),
        s.array("state"),
        s.array("human_force"),
        s.array("human_vel"),
        s.array("human_intent"),
        s.array("com"),
        s.array("zmp_margin"),
        CALIBRATION_S,
    )


def _efforts(s: Signals, robot_name: str) -> EffortMetrics:
    """The effort figures against the robot's URDF effort limits."""
    robot = load_robot(robot_name)
    return effort_metrics(s.array("tau"), robot.effort_limits_nm, robot.joint_names)


def _turns(s: Signals) -> TurnMetrics:
    """The turn figures; without a partner (its body logged at the origin throughout)
    the partner's turn and the gap to it are NaN (None in the summary)."""
    partner = np.any(s.array("human_body"))
    return turn_metrics(
        s.array("state"),
        s.array("q")[:, 3:7],
        s.array("object_quat"),
        s.array("human_heading").ravel() if partner else None,
    )


def _com_zmp_axis(ax: plt.Axes, signals: Signals, i: int, zmp: bool = True) -> None:
    """CoM (and ZMP) along world axis ``i``: WPG reference dashed, measured solid."""
    name = "xy"[i]
    phase_shading(ax, signals.array("t"), signals.array("state"))
    t = signals.array("t")
    ax.plot(t, signals.array("com_ref")[:, i], "C0--", label=f"CoM {name} reference")
    ax.plot(t, signals.array("com")[:, i], "C0", label=f"CoM {name} measured")
    if zmp:
        ax.plot(t, signals.array("zmp_ref")[:, i], "C3--", label=f"ZMP {name} reference (model)")
        ax.plot(
            t,
            signals.array("zmp")[:, i],
            "C3",
            lw=0.7,
            alpha=0.7,
            label=f"ZMP {name} measured (CoP)",
        )
    ax.set_ylabel(f"{name} [m]")


def _finish(fig: plt.Figure, axes: np.ndarray, path: Path) -> None:
    for ax in axes:
        ax.grid(alpha=0.3)
    axes[-1].set_xlabel("time [s]")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def plot_com_zmp(signals: Signals, path: Path, title: str) -> None:
    """Fig. 6: CoM and ZMP, reference (WPG) and achieved, along x and y."""
    fig, axes = plt.subplots(2, 1, figsize=(9, 6), sharex=True)
    for i, ax in enumerate(axes):
        _com_zmp_axis(ax, signals, i)
    axes[0].legend(loc="best", fontsize=8)
    axes[0].set_title(title + " (shaded: walking while holding)")
    _finish(fig, axes, path)


def plot_follower(signals: Signals, path: Path, title: str) -> None:
    """Fig. 10: forward CoM / ZMP and the pulling force at the CoM."""
    t, state = signals.array("t"), signals.array("state")
    fig, axes = plt.subplots(2, 1, figsize=(9, 6), sharex=True)
    _com_zmp_axis(axes[0], signals, 0)
    axes[0].legend(fontsize=8)
    axes[0].set_title(title)
    phase_shading(axes[1], t, state)
    axes[1].plot(t, signals.array("h")[:, 0], "C2", label="f_x at the CoM (wrist sensors)")
    axes[1].plot(
        t, signals.array("human_force")[:, 0], "C1", lw=0.7, label="human force x (ground truth)"
    )
    axes[1].axhline(1.0, color="k", ls=":", lw=0.8, label="walking trigger 1 N")
    axes[1].set_ylabel("force [N]")
    axes[1].legend(fontsize=8)
    _finish(fig, axes, path)


def plot_wrists(signals: Signals, path: Path, title: str) -> None:
    """Fig. 11: low-pass filtered wrist forces in the sensor frames, one panel per hand."""
    t = signals.array("t")
    fig, axes = plt.subplots(2, 1, figsize=(9, 6), sharex=True)
    for ax, side in zip(axes, ("left", "right"), strict=True):
        w = signals.array(f"wrist_{side}")
        for i, axis in enumerate("xyz"):
            ax.plot(t, w[:, i], f"C{i}", label=f"f_{axis}")
        ax.set_ylabel(f"{side} wrist [N]")
        ax.legend(fontsize=8, loc="upper right")
    axes[0].set_title(title + ": filtered F/T readings, sensor frames")
    _finish(fig, axes, path)


def plot_collaboration(signals: Signals, path: Path, title: str) -> None:
    """The partner's side of the carry (beside the paper's figures): the horizontal
    force the human applies, and its intended and achieved speeds against the robot's."""
    t, state = signals.array("t"), signals.array("state")
    m = _collaboration(signals)
    fig, axes = plt.subplots(2, 1, figsize=(9, 6), sharex=True)
    for ax in axes:
        phase_shading(ax, t, state)
    force = signals.array("human_force")[:, :2]
    axes[0].plot(t, np.linalg.norm(force, axis=1), "C1", lw=0.8, label="partner force |f_xy|")
    push = signals.array("push")
    if np.any(push):
        axes[0].plot(t, np.linalg.norm(push, axis=1), "C4", lw=0.8, label="push on the object")
    axes[0].set_ylabel("force [N]")
    axes[0].legend(fontsize=8)
    axes[0].set_title(
        f"{title}: partner effort mean {m.partner_effort_mean_n:.2f} N, "
        f"speed ratio {m.partner_speed_ratio:.2f}, lag {m.follower_lag_s:.2f} s",
        fontsize=10,
    )
    com = signals.array("com")[:, :2]
    v_robot = np.linalg.norm(np.gradient(com, t, axis=0), axis=1) if len(t) > 1 else t * 0
    window = max(1, round(0.8 / float(np.median(np.diff(t))))) if len(t) > 1 else 1
    window = min(window, len(t))  # a run shorter than the window: "same" would lengthen it
    v_robot = np.convolve(v_robot, np.ones(window) / window, mode="same")
    axes[1].plot(
        t,
        np.linalg.norm(signals.array("human_intent"), axis=1),
        "k--",
        lw=0.8,
        label="partner intended speed",
    )
    axes[1].plot(
        t, np.linalg.norm(signals.array("human_vel"), axis=1), "C1", lw=0.8, label="partner speed"
    )
    axes[1].plot(t, v_robot, "C0", lw=0.8, label="robot CoM speed (one-step average)")
    axes[1].set_ylabel("speed [m/s]")
    axes[1].legend(fontsize=8)
    _finish(fig, axes, path)


def plot_roles(signals: Signals, path: Path, title: str) -> None:
    """Fig. 12: the role, the CoM reference and the interaction force."""
    t = signals.array("t")
    fig, axes = plt.subplots(3, 1, figsize=(9, 7), sharex=True)
    axes[0].plot(t, signals.array("leader"), "k", drawstyle="steps-post")
    axes[0].set_yticks([0, 1], ["follower", "leader"])
    axes[0].set_title(title + ": role switching")
    _com_zmp_axis(axes[1], signals, 0, zmp=False)
    axes[1].legend(fontsize=8)
    axes[2].plot(t, signals.array("h")[:, 0], "C2", label="f_x at the CoM")
    axes[2].set_ylabel("force [N]")
    axes[2].legend(fontsize=8)
    _finish(fig, axes, path)


def json_ready(value: object) -> object:
    """``value`` with every non-finite float replaced by None (recursively)."""
    if isinstance(value, float) and not np.isfinite(value):
        return None
    if isinstance(value, dict):
        return {k: json_ready(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [json_ready(v) for v in value]
    return value


def _write_json(path: Path, value: object) -> None:
    # strict JSON: a figure that does not exist for this run (NaN) is written as null
    path.write_text(json.dumps(json_ready(value), indent=2, allow_nan=False) + "\n")


def write_report(result: RunResult, out: Path, plots: bool = True) -> dict[str, object]:
    """Write the run's summary, timing, FSM log and (with ``plots``) plots into ``out``,
    and return the summary with the timing. The signal log is not written here: a run
    given a folder streams it there while it runs (``RunOptions.record``)."""
    out.mkdir(parents=True, exist_ok=True)
    summary = summarize(result)
    timing = timing_summary(result)
    _write_json(out / "summary.json", summary)
    if timing:
        _write_json(out / "timing.json", timing)
    write_fsm_log(out, result.fsm_log)
    if len(result.signals) and plots:
        title = f"{result.scenario.name} ({result.robot})"
        plot_com_zmp(result.signals, out / "fig06_com_zmp.png", title)
        plot_follower(result.signals, out / "fig10_follower.png", title)
        plot_wrists(result.signals, out / "fig11_wrists.png", title)
        plot_roles(result.signals, out / "fig12_roles.png", title)
        plot_collaboration(result.signals, out / "fig13_collaboration.png", title)
        spec = get_object(result.scenario.object.kind)
        plot_top_view(result.signals, result.robot, spec, out / "fig14_top_view.png", title)
        robot = load_robot(result.robot)
        plot_torque_margins(result.signals, robot, out / "fig15_torque_margins.png", title)
    # what a run prints: the summary and the timing's totals (the stages are in timing.json)
    return {**summary, **{k: v for k, v in timing.items() if k != "stages_ms"}}
