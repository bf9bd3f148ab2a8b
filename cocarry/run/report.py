"""What a run leaves behind: the signal log, the paper's plots, ``summary.json``.

Files written into the output folder:

* ``log.csv.gz``: every signal at the control rate, one row per tick, one
  column per scalar (vectors as ``name_0``, ``name_1``...); read it with
  ``pandas.read_csv("log.csv.gz")``. Columns: ``t`` [s], ``state`` (index in
  :class:`cocarry.carry.fsm.CarryState`), ``support`` (0 double, 1 left, 2
  right), ``com_ref_*`` / ``com_*`` [m], ``zmp_ref_*`` / ``zmp_*`` [m] (the
  measured ZMP is the CoP of the foot contact forces), ``h_*`` (the wrench at
  the CoM, eq. 3) [N, N m], ``wrist_left_*`` / ``wrist_right_*`` (filtered
  F/T, sensor frame) [N, N m], ``human_force_*`` [N], ``object_*``, ``base_*`` [m]...
* ``fsm_log.json``: every FSM transition and role change with its cause.
* ``fig06_com_zmp.png`` (CoM and ZMP, reference vs achieved), ``fig10_follower.png``
  (CoM / ZMP with the pulling force), ``fig11_wrists.png`` (wrist F/T per hand),
  ``fig12_roles.png`` (role and interaction force), as in the paper.
* ``summary.json`` (see :func:`summarize`).
"""

from __future__ import annotations

import gzip
import json
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from cocarry.carry.fsm import CarryState
from cocarry.run.runner import RunResult, Signals

WALKING_STATES = [
    list(CarryState).index(s)
    for s in (CarryState.HOLD_WALK_DOUBLE, CarryState.HOLD_WALK_LEFT, CarryState.HOLD_WALK_RIGHT)
]
CARRY_STATES = [*WALKING_STATES, list(CarryState).index(CarryState.HOLD_STAND)]


def _stats_ms(values: list[float]) -> dict[str, float]:
    arr = np.asarray(values, dtype=float)
    if arr.size == 0:
        return {"median": float("nan"), "p99": float("nan")}
    return {"median": float(np.median(arr)), "p99": float(np.percentile(arr, 99))}


def partner_figures(signals: Signals, carrying: np.ndarray) -> dict[str, float | None]:
    """How hard the partner has to work to move the robot.

    ``partner_speed_ratio``: the human's mean achieved horizontal speed over its mean
    intended speed, over the ticks at which it intends to walk (None if it never does)
    [-]; 1 is a partner that walks as it means to, 0.4 one that drags the robot.
    ``partner_effort_mean_n``: mean norm of the horizontal force the human applies to the
    object while the robot carries (holding, standing or walking) [N].
    """
    v_body = np.linalg.norm(signals.array("human_v_body"), axis=1)
    v_intent = np.linalg.norm(signals.array("human_v_intent"), axis=1)
    force = np.linalg.norm(signals.array("human_force")[:, :2], axis=1)
    intends = v_intent > 1e-6
    ratio = float(np.mean(v_body[intends]) / np.mean(v_intent[intends])) if intends.any() else None
    effort = float(np.mean(force[carrying])) if carrying.any() else None
    return {"partner_speed_ratio": ratio, "partner_effort_mean_n": effort}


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
    partner = partner_figures(s, carrying)
    return {
        "scenario": sc.name,
        "robot": result.robot,
        "role": str(sc.role.default),
        "grasp": str(sc.grasp.type),
        "taxonomy": sc.taxonomy.label(),
        "refused": result.refused,
        "completed": result.completed,
        "fell": result.fell,
        "object_dropped": result.object_dropped,
        "sim_time_s": result.sim_time_s,
        "wall_time_s": result.wall_time_s,
        "real_time_factor": result.sim_time_s / result.wall_time_s
        if result.wall_time_s > 0
        else 0.0,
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
        "leader_fraction": float(np.mean(leader[carrying])) if carrying.any() else 0.0,
        **partner,
        "qp_failures": result.qp_failures,
        "fallbacks": result.fallbacks,
        "wbc_tick_ms": _stats_ms(result.wbc_tick_ms),
        "wpg_solve_ms": _stats_ms(result.wpg_solve_ms),
    }


def write_log(signals: Signals, path: Path) -> None:
    """Every signal as a gzip-compressed CSV (readable with ``pandas.read_csv``)."""
    names = list(signals.columns)
    data = np.column_stack([signals.columns[n] for n in names]) if names else np.zeros((0, 0))
    with gzip.open(path, "wt") as f:
        f.write(",".join(names) + "\n")
        np.savetxt(f, data, delimiter=",", fmt="%.6g")


def _phase_shading(ax: plt.Axes, t: np.ndarray, state: np.ndarray) -> None:
    walking = np.isin(state, WALKING_STATES)
    edges = np.flatnonzero(np.diff(np.r_[0, walking.astype(int), 0]))
    for start, end in zip(edges[::2], edges[1::2], strict=True):
        ax.axvspan(t[start], t[min(end, len(t) - 1)], color="0.92", lw=0)


def _com_zmp_axis(ax: plt.Axes, signals: Signals, i: int, zmp: bool = True) -> None:
    """CoM (and ZMP) along world axis ``i``: WPG reference dashed, measured solid."""
    name = "xy"[i]
    _phase_shading(ax, signals.array("t"), signals.array("state"))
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
    _phase_shading(axes[1], t, state)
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


def _json_ready(value: object) -> object:
    """``value`` with every non-finite float replaced by None (recursively)."""
    if isinstance(value, float) and not np.isfinite(value):
        return None
    if isinstance(value, dict):
        return {k: _json_ready(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_json_ready(v) for v in value]
    return value


def write_report(result: RunResult, out: Path) -> dict[str, object]:
    """Write every output file of a run into ``out`` and return the summary."""
    out.mkdir(parents=True, exist_ok=True)
    summary = summarize(result)
    # strict JSON: a figure that does not exist for this run (NaN) is written as null
    (out / "summary.json").write_text(json.dumps(_json_ready(summary), indent=2, allow_nan=False))
    (out / "fsm_log.json").write_text(json.dumps(result.fsm_log, indent=2))
    if result.signals.columns:
        write_log(result.signals, out / "log.csv.gz")
        title = f"{result.scenario.name} ({result.robot})"
        plot_com_zmp(result.signals, out / "fig06_com_zmp.png", title)
        plot_follower(result.signals, out / "fig10_follower.png", title)
        plot_wrists(result.signals, out / "fig11_wrists.png", title)
        plot_roles(result.signals, out / "fig12_roles.png", title)
    return summary
