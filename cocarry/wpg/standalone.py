"""Closed-loop runs of the walking MPC on its own model (the paper's ref. [33] simulations).

:func:`simulate` drives a :class:`WalkingPatternGenerator` with a force profile at
every control tick and records what happened; :func:`summarise` turns the record
into the figures of ``summary.json``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from cocarry.errors import require_positive
from cocarry.robot.description import Side
from cocarry.wpg.generator import WalkingPatternGenerator, WalkingReference
from cocarry.wpg.model import FloatArray, zmp_from_wrench
from cocarry.wpg.params import WalkingParams
from cocarry.wpg.profiles import ForceProfile
from cocarry.wpg.roles import LeaderPath
from cocarry.wpg.timing import FootPose, hull_violation_m, support_hull


@dataclass
class SimulationLog:
    """Per-tick record of a closed-loop run (arrays have one row per tick).

    Attributes:
        role: Role name.
        t_s: (K,) time [s].
        p_world_com, v_world_com, a_world_com: (K, 2) CoM [m, m/s, m/s^2].
        p_world_zmp: (K, 2) model ZMP with the planned wrench [m].
        p_world_zmp_measured: (K, 2) model ZMP with the profile's wrench [m].
        zmp_violation_m: (K,) distance of the model ZMP outside its box [m].
        zmp_violation_measured_m: (K,) same with the profile's wrench [m].
        zmp_outside_hull_m: (K,) distance of the model ZMP outside the convex hull
            of the grounded soles' margin-reduced boxes [m] (the exact support
            region; the MPC's double-support box is its bounding box).
        box_centre, box_half, box_yaw: (K, 2), (K, 2), (K,) the ZMP box.
        wrench: (K, 6) the profile's wrench [N, N m].
        leader_wrench: (K, 4) planned ``[n_y, f_x, n_x, f_y]`` (NaN if none).
        support: per-tick support phase.
        touchdowns: (time [s], side, pose) of each landing.
        solve_ms: (K,) MPC build + solve time [ms].
        qp_failures: Number of ticks whose QP failed.
        swing_z_m: (K,) swing foot height (0 in double support) [m].
        initial_feet: Foot poses before the first tick.
        p_world_com_start: (2,) CoM before the first tick [m].
        references: The raw references if kept.
    """

    role: str
    t_s: FloatArray
    p_world_com: FloatArray
    v_world_com: FloatArray
    a_world_com: FloatArray
    p_world_zmp: FloatArray
    p_world_zmp_measured: FloatArray
    zmp_violation_m: FloatArray
    zmp_violation_measured_m: FloatArray
    zmp_outside_hull_m: FloatArray
    box_centre: FloatArray
    box_half: FloatArray
    box_yaw: FloatArray
    wrench: FloatArray
    leader_wrench: FloatArray
    support: list[str]
    touchdowns: list[tuple[float, Side, FootPose]]
    solve_ms: FloatArray
    qp_failures: int
    swing_z_m: FloatArray
    initial_feet: dict[Side, FootPose]
    p_world_com_start: FloatArray
    references: list[WalkingReference] = field(default_factory=list)


def simulate(
    generator: WalkingPatternGenerator,
    profile: ForceProfile,
    duration_s: float,
    keep_references: bool = False,
    noise_n: float = 0.0,
    seed: int = 0,
) -> SimulationLog:
    """Run ``generator`` for ``duration_s`` [s] under ``profile`` (sampled at each tick).

    Args:
        noise_n: Standard deviation of white noise added to the measured
            forces [N] (torques get a tenth of it [N m]).
    """
    require_positive("duration_s", duration_s)
    dt = generator.params.timing.control_period_s
    robot = generator.params.robot
    ticks = round(duration_s / dt)
    rng = np.random.default_rng(seed)
    rows: dict[str, list] = {k: [] for k in ("t", "c", "v", "a", "z", "zm", "viol", "violm")}
    rows.update({k: [] for k in ("bc", "bh", "by", "h", "lw", "sup", "ms", "sz", "hull")})
    touchdowns: list[tuple[float, Side, FootPose]] = []
    references = []
    failures = 0
    initial = dict(generator.machine.feet)
    start = generator.state[0].copy()
    for _ in range(ticks):
        h = profile.at(generator.t_s)
        measured = h.copy()
        if noise_n > 0:
            measured[:3] += rng.normal(0.0, noise_n, 3)
            measured[3:5] += rng.normal(0.0, 0.1 * noise_n, 2)
        ref = generator.update(measured)
        h_next = profile.at(ref.t_s)
        h_zmp = h_next.copy()
        if ref.leader_wrench is not None:
            h_zmp[4], h_zmp[0], h_zmp[3], h_zmp[1] = ref.leader_wrench
        z = zmp_from_wrench(
            ref.p_world_com, ref.a_world_com, h_zmp, robot.mass_kg, robot.com_height_m
        )
        zm = zmp_from_wrench(
            ref.p_world_com, ref.a_world_com, h_next, robot.mass_kg, robot.com_height_m
        )
        failures += int(not ref.qp.ok)
        box = ref.zmp_bounds
        rows["t"].append(ref.t_s)
        rows["c"].append(ref.p_world_com[:2])
        rows["v"].append(ref.v_world_com[:2])
        rows["a"].append(ref.a_world_com[:2])
        rows["z"].append(z)
        rows["zm"].append(zm)
        rows["viol"].append(box.violation_m(z))
        grounded = [
            pose for side, pose in ref.feet.items() if ref.swing is None or side != ref.swing.side
        ]
        rows["hull"].append(hull_violation_m(support_hull(grounded, robot), z))
        rows["violm"].append(box.violation_m(zm))
        rows["bc"].append(box.p_world_centre)
        rows["bh"].append((box.half_x_m, box.half_y_m))
        rows["by"].append(box.yaw_rad)
        rows["h"].append(h_next)
        rows["lw"].append(
            ref.leader_wrench if ref.leader_wrench is not None else np.full(4, np.nan)
        )
        rows["sup"].append(ref.support)
        rows["ms"].append(ref.qp.solve_ms)
        rows["sz"].append(ref.swing.p_world_foot[2] if ref.swing is not None else 0.0)
        if ref.touchdown is not None:
            touchdowns.append((ref.t_s, ref.touchdown, ref.feet[ref.touchdown]))
        if keep_references:
            references.append(ref)
    arr = {k: np.array(v) for k, v in rows.items() if k != "sup"}
    return SimulationLog(
        role=generator.role.name,
        t_s=arr["t"],
        p_world_com=arr["c"],
        v_world_com=arr["v"],
        a_world_com=arr["a"],
        p_world_zmp=arr["z"],
        p_world_zmp_measured=arr["zm"],
        zmp_violation_m=arr["viol"],
        zmp_violation_measured_m=arr["violm"],
        zmp_outside_hull_m=arr["hull"],
        box_centre=arr["bc"],
        box_half=arr["bh"],
        box_yaw=arr["by"],
        wrench=arr["h"],
        leader_wrench=arr["lw"],
        support=rows["sup"],
        touchdowns=touchdowns,
        solve_ms=arr["ms"],
        qp_failures=failures,
        swing_z_m=arr["sz"],
        initial_feet=initial,
        p_world_com_start=start,
        references=references,
    )


def summarise(log: SimulationLog, max_lean_m: float = math.inf) -> dict:
    """The figures of ``summary.json``.

    ``distance_m`` is the CoM's straight-line displacement, ``com_velocity_mean_mps``
    that displacement over the duration; ``zmp_violation_max_m`` is how far the model
    ZMP (planned wrench for a leader) left its box (margins included) at any tick;
    ``balance_lost`` says the CoM got further than ``max_lean_m`` [m] from the ZMP
    (or went non-finite): the model kept its ZMP in bounds by diverging.
    """
    duration = float(log.t_s[-1]) if len(log.t_s) else 0.0
    start = log.p_world_com_start
    distance = float(np.linalg.norm(log.p_world_com[-1] - start)) if len(log.t_s) else 0.0
    ms = log.solve_ms
    gap = (
        np.linalg.norm(log.p_world_com - log.p_world_zmp_measured, axis=1)
        if len(ms)
        else np.zeros(1)
    )
    offset = float(gap.max()) if np.all(np.isfinite(gap)) else math.inf
    return {
        "role": log.role,
        "duration_s": duration,
        "steps": len(log.touchdowns),
        "distance_m": distance,
        "com_velocity_mean_mps": distance / duration if duration > 0 else 0.0,
        "zmp_violation_max_m": float(log.zmp_violation_m.max()) if len(ms) else 0.0,
        "zmp_violation_max_measured_wrench_m": float(log.zmp_violation_measured_m.max())
        if len(ms)
        else 0.0,
        "zmp_outside_support_hull_max_m": float(log.zmp_outside_hull_m.max()) if len(ms) else 0.0,
        "qp_failures": log.qp_failures,
        "solve_ms": {
            "median": float(np.median(ms)) if len(ms) else math.nan,
            "p99": float(np.percentile(ms, 99)) if len(ms) else math.nan,
        },
        "max_force_n": float(np.abs(log.wrench[:, :2]).max()) if len(ms) else 0.0,
        "com_zmp_offset_max_m": offset,
        "balance_lost": bool(not math.isfinite(offset) or offset > max_lean_m),
    }


def make_generator(
    role: str,
    params: WalkingParams | None = None,
    leader_weight: float | None = None,
    path: LeaderPath | None = None,
    predictor: str = "constant",
) -> WalkingPatternGenerator:
    """A generator standing at the origin; a leader or blend without a path walks
    forward at 0.1 m/s (the paper's speed) for 60 s."""
    if role != "follower" and path is None:
        path = LeaderPath.straight(0.1, 60.0)
    return WalkingPatternGenerator(
        params, role=role, leader_weight=leader_weight, path=path, predictor=predictor
    )


def prediction_error_rms(
    profile: ForceProfile,
    predictor: str,
    duration_s: float,
    params: WalkingParams | None = None,
    noise_n: float = 0.0,
    seed: int = 0,
) -> float:
    """RMS error [N] of a wrench predictor's horizontal force over the MPC horizon.

    The predictor is fed the profile (plus white noise of ``noise_n`` [N]) at every
    control tick; every sample period its predictions at the N sample ends are
    compared with the profile's true values.
    """
    from cocarry.wpg.predictors import make_predictor

    p = params if params is not None else WalkingParams()
    timing = p.timing
    pred = make_predictor(predictor)
    rng = np.random.default_rng(seed)
    ahead = timing.sample_period_s * np.arange(1, timing.horizon_samples + 1, dtype=np.float64)
    errors = []
    for k in range(round(duration_s / timing.control_period_s)):
        t = k * timing.control_period_s
        h = profile.at(t)
        if noise_n > 0:
            h[:3] += rng.normal(0.0, noise_n, 3)
        pred.update(t, h)
        if k % timing.ticks_per_sample == 0:
            truth = np.array([profile.at(t + a) for a in ahead])
            errors.append(
                (pred.predict(np.asarray(t + ahead, dtype=np.float64)) - truth)[:, :2].ravel()
            )
    e = np.concatenate(errors)
    return float(np.sqrt(np.mean(e * e)))
