"""The condensed walking MPC with the external wrench (eq. 6-22 and 47).

Decision vector, in this order (the bounded variables first, as daqp wants)::

    x = [ d_x (n_f), d_y (n_f) | n_y, f_x, n_x, f_y (N each, leader/blend only) | u_x (N), u_y (N) ]

``d`` are the free footstep displacements, each in the frame of the preceding
support foot (Herdt et al. 2010), so that their bounds (eq. 14-15) are boxes;
``u`` the CoM jerks; the wrench variables (eq. 22) exist when the role has a
leader share. f_z is always predicted (it enters the ZMP matrices, eq. 3).

Objectives (eq. 10, 11, 17, 20, 21, combined as eq. 47 with the role's leader
share rho): ``w_com ||u||^2 + w_zmp ||z - p_support||^2 + (1 - rho) w_fol ||M cdd
+ B cd + K (c - c_eq) - f||^2 + rho w_lea ||(cdd_ref - cdd) + B (cd_ref - cd) + K
(c_ref - c)||^2 + w_for ||w - w_ref||^2``. Constraints: the ZMP in the (rotated)
support box at every sample end and at the next control tick (eq. 12-13), the
footstep boxes (eq. 14-15), the wrench bounds (eq. 22).
"""

from __future__ import annotations

import logging
import math
import time
from dataclasses import dataclass

import daqp
import numpy as np

from cocarry.robot.description import Side
from cocarry.wpg.model import Condensed, FloatArray, Propagator, integrator, zmp_coefficients
from cocarry.wpg.params import WalkingParams
from cocarry.wpg.roles import CoMReferenceSamples
from cocarry.wpg.timing import FootPose, SupportBox, SupportSchedule

log = logging.getLogger(__name__)

_INF = 1e30


@dataclass(frozen=True)
class MpcObjective:
    """What drives the CoM in one MPC solve.

    Attributes:
        leader_weight: Role share rho in [0, 1] (eq. 47).
        standing: Replace follower and leader objectives by the standing one
            (CoM at rest at ``p_world_stand``).
        p_world_equilibrium: (2,) follower impedance equilibrium c_eq [m].
        reference: Leader reference at the N sample ends, or None.
        p_world_stand: (2,) where the CoM rests when standing [m].
    """

    leader_weight: float
    standing: bool
    p_world_equilibrium: FloatArray
    reference: CoMReferenceSamples | None
    p_world_stand: FloatArray


@dataclass(frozen=True)
class PlannedStep:
    """A footstep of the current plan.

    Attributes:
        side: Which foot lands.
        pose: Where it lands (world frame).
        t_land_s: When [s].
        optimised: True if the MPC chose it in this solve (not frozen, not a
            stop step, not on the ground).
    """

    side: Side
    pose: FootPose
    t_land_s: float
    optimised: bool


@dataclass(frozen=True)
class MpcSolution:
    """Result of one MPC solve.

    Attributes:
        ok: The QP was solved to optimality.
        status: ``"optimal"`` or the solver's failure description.
        jerk: (N, 2) CoM jerk per interval [m/s^3].
        dt_s: (N,) interval lengths [s].
        steps: Future footsteps (index >= 1 of the schedule).
        wrench: (N, 4) leader wrench variables ``[n_y, f_x, n_x, f_y]`` [N m, N]
            at the sample ends, or None for the follower.
        p_world_zmp: (N, 2) predicted ZMP at the sample ends [m].
        p_world_com: (N, 2) predicted CoM at the sample ends [m].
        n_variables: Size of the decision vector.
        solve_ms: Build + solve time [ms].
    """

    ok: bool
    status: str
    jerk: FloatArray
    dt_s: FloatArray
    steps: tuple[PlannedStep, ...]
    wrench: FloatArray | None
    p_world_zmp: FloatArray
    p_world_com: FloatArray
    n_variables: int
    solve_ms: float


class WalkingMpc:
    """Builds and solves the condensed QP for a given state, schedule and objective."""

    def __init__(self, params: WalkingParams) -> None:
        self.params = params
        t = params.timing
        self.N = t.horizon_samples
        self.propagator = Propagator(t.sample_period_s, self.N)

    def solve(
        self,
        state: FloatArray,
        first_dt_s: float,
        tick_dt_s: float,
        wrench_samples: FloatArray,
        wrench_tick: FloatArray,
        schedule: SupportSchedule,
        objective: MpcObjective,
        tick_box: SupportBox | None = None,
        follower_force: FloatArray | None = None,
    ) -> MpcSolution:
        """One MPC iteration.

        Args:
            state: (3, 2) ``[c, cd, cdd]`` per axis now [m, m/s, m/s^2].
            first_dt_s: Length of the first interval (what is left of the
                current sample) [s], in (0, T].
            tick_dt_s: Control period [s]; the ZMP at ``now + tick_dt`` is also
                constrained when it falls inside the first interval.
            wrench_samples: (N, 6) predicted wrench at the sample ends [N, N m].
            wrench_tick: (6,) predicted wrench at the next tick [N, N m].
            schedule: Supports of the samples.
            objective: Role weights and references.
            tick_box: The box of the feet on the ground at the next tick (the
                ZMP there is constrained to it), or None to skip that constraint.
            follower_force: (N, 2) force for the impedance objective (eq. 17)
                [N]; default the predicted one.
        """
        started = time.perf_counter()
        p = self.params
        robot, w, N = p.robot, p.weights, self.N
        cond = self.propagator.condense(first_dt_s)
        s0 = np.asarray(state, dtype=float)
        pos0, vel0, acc0 = cond.pos_s @ s0, cond.vel_s @ s0, cond.acc_s @ s0
        alpha, psi_n, psi_f = zmp_coefficients(
            robot.mass_kg, robot.com_height_m, wrench_samples[:, 2]
        )
        with_wrench = objective.leader_weight > 0.0
        Zu = cond.pos_u - alpha[:, None] * cond.acc_u
        z0 = pos0 - alpha[:, None] * acc0
        if not with_wrench:
            z0 += psi_n[:, None] * np.column_stack((wrench_samples[:, 4], -wrench_samples[:, 3]))
            z0 += psi_f[:, None] * wrench_samples[:, :2]

        # footsteps: world position of each slot = const + mat @ d
        free = [s for s in schedule.steps if s.pose is None]
        nf = len(free)
        nd, nw = 2 * nf, (4 * N if with_wrench else 0)
        od, ow, ou = 0, nd, nd + nw
        nv = nd + nw + 2 * N
        n_slots = len(schedule.steps)
        slot_const = np.zeros((n_slots + 1, 2))
        slot_mat = np.zeros((n_slots + 1, 2, max(nd, 1)))
        slot_yaw = np.zeros(n_slots + 1)
        slot_hx = np.full(n_slots + 1, robot.zmp_half_length_m)
        slot_hy = np.full(n_slots + 1, robot.zmp_half_width_m)
        d_lower, d_upper = np.zeros(nd), np.zeros(nd)
        j = 0
        prev_yaw = 0.0
        for i, slot in enumerate(schedule.steps):
            if slot.pose is not None:
                slot_const[i] = slot.pose.p_world_foot
                slot_yaw[i] = slot.pose.yaw_rad
            else:
                c, s = math.cos(prev_yaw), math.sin(prev_yaw)
                slot_const[i] = slot_const[i - 1]
                slot_mat[i] = slot_mat[i - 1]
                slot_mat[i, :, j] += (c, s)
                slot_mat[i, :, nf + j] += (-s, c)
                slot_yaw[i] = slot.yaw_rad
                d_lower[j], d_upper[j] = robot.step_length_min_m, robot.step_length_max_m
                if slot.side == "left":
                    d_lower[nf + j], d_upper[nf + j] = (
                        robot.feet_distance_min_m,
                        robot.feet_distance_max_m,
                    )
                else:
                    d_lower[nf + j], d_upper[nf + j] = (
                        -robot.feet_distance_max_m,
                        -robot.feet_distance_min_m,
                    )
                j += 1
            prev_yaw = slot_yaw[i]
        if schedule.box is not None:
            box = schedule.box
            slot_const[-1], slot_yaw[-1] = box.p_world_centre, box.yaw_rad
            slot_hx[-1], slot_hy[-1] = box.half_x_m, box.half_y_m
        k = schedule.sample_step
        P_const, P_mat = slot_const[k], slot_mat[k][:, :, :nd]
        cth, sth = np.cos(slot_yaw[k]), np.sin(slot_yaw[k])
        hx, hy = slot_hx[k], slot_hy[k]

        # global ZMP minus support centre: D x + e0  (2N rows, x rows then y rows)
        D = np.zeros((2 * N, nv))
        D[:N, ou : ou + N] = Zu
        D[N:, ou + N :] = Zu
        D[:N, od : od + nd] = -P_mat[:, 0, :]
        D[N:, od : od + nd] = -P_mat[:, 1, :]
        rows = np.arange(N)
        if with_wrench:
            D[rows, ow + rows] = psi_n  # n_y -> z_x
            D[rows, ow + N + rows] = psi_f  # f_x -> z_x
            D[N + rows, ow + 2 * N + rows] = -psi_n  # n_x -> z_y
            D[N + rows, ow + 3 * N + rows] = psi_f  # f_y -> z_y
        e0 = np.concatenate((z0[:, 0] - P_const[:, 0], z0[:, 1] - P_const[:, 1]))

        # constraints: local ZMP in the box (eq. 13), and at the next tick
        Dx, Dy = D[:N], D[N:]
        ex, ey = e0[:N], e0[N:]
        A_rows = [cth[:, None] * Dx + sth[:, None] * Dy, -sth[:, None] * Dx + cth[:, None] * Dy]
        a0 = [cth * ex + sth * ey, -sth * ex + cth * ey]
        lim = [hx, hy]
        if tick_box is not None and tick_dt_s < first_dt_s - 1e-9:
            row, const = self._tick_rows(s0, tick_dt_s, wrench_tick, with_wrench, nv, ou, ow, N)
            const = const - tick_box.p_world_centre
            c0, s0_ = math.cos(tick_box.yaw_rad), math.sin(tick_box.yaw_rad)
            A_rows += [c0 * row[0:1] + s0_ * row[1:2], -s0_ * row[0:1] + c0 * row[1:2]]
            a0 += [
                np.array([c0 * const[0] + s0_ * const[1]]),
                np.array([-s0_ * const[0] + c0 * const[1]]),
            ]
            lim += [np.array([tick_box.half_x_m]), np.array([tick_box.half_y_m])]
        A = np.vstack(A_rows)
        a_const = np.concatenate(a0)
        a_lim = np.concatenate(lim)

        # cost
        H = (2.0 * w.zmp) * (D.T @ D)
        f = (2.0 * w.zmp) * (D.T @ e0)
        ux, uy = slice(ou, ou + N), slice(ou + N, ou + 2 * N)
        Huu = np.zeros((N, N))
        fu = np.zeros((N, 2))
        rho = objective.leader_weight
        if objective.standing:
            weight, Gt, gt = self._tracking(cond, pos0, vel0, acc0, None, objective.p_world_stand)
            Huu += weight * w.stand * Gt
            fu += weight * w.stand * gt
        else:
            if rho < 1.0 and w.follower > 0.0:
                imp = p.impedance
                G = (
                    imp.mass_kg * cond.acc_u
                    + imp.damping_ns_per_m * cond.vel_u
                    + imp.stiffness_n_per_m * cond.pos_u
                )
                g0 = (
                    imp.mass_kg * acc0
                    + imp.damping_ns_per_m * vel0
                    + imp.stiffness_n_per_m * (pos0 - objective.p_world_equilibrium)
                    - (wrench_samples[:, :2] if follower_force is None else follower_force)
                )
                scale = 2.0 * (1.0 - rho) * w.follower
                Huu += scale * (G.T @ G)
                fu += scale * (G.T @ g0)
            if rho > 0.0 and objective.reference is not None:
                weight, Gt, gt = self._tracking(cond, pos0, vel0, acc0, objective.reference, None)
                Huu += rho * w.leader * Gt
                fu += rho * w.leader * gt
        Huu[np.diag_indices(N)] += 2.0 * w.jerk
        H[ux, ux] += Huu
        H[uy, uy] += Huu
        f[ux] += fu[:, 0]
        f[uy] += fu[:, 1]
        if nd:
            H[np.arange(nd), np.arange(nd)] += 1e-8
        if with_wrench:
            idx = np.arange(ow, ow + nw)
            H[idx, idx] += 2.0 * w.wrench
            if p.leader_wrench_reference == "predicted":
                ref = np.concatenate(
                    (
                        wrench_samples[:, 4],
                        wrench_samples[:, 0],
                        wrench_samples[:, 3],
                        wrench_samples[:, 1],
                    )
                )
                f[ow : ow + nw] -= 2.0 * w.wrench * ref
            b = p.wrench_bounds
            w_upper = np.concatenate(
                (
                    np.full(N, b.torque_nm),
                    np.full(N, b.force_n),
                    np.full(N, b.torque_nm),
                    np.full(N, b.force_n),
                )
            )
        else:
            w_upper = np.zeros(0)
        upper = np.concatenate((d_upper, w_upper, a_lim - a_const))
        lower = np.concatenate((d_lower, -w_upper, -a_lim - a_const))
        x, _, exitflag, _ = daqp.solve(H, f, A, upper, lower)
        ok = exitflag == 1 and bool(np.all(np.isfinite(x)))
        status = "optimal" if ok else _daqp_status(exitflag)
        if not ok:
            x = np.zeros(nv)
        d = x[od : od + nd]
        jerk = np.column_stack((x[ux], x[uy]))
        steps = []
        j = 0
        for i, slot in enumerate(schedule.steps):
            if i == 0:
                continue
            if slot.pose is None:
                xy = slot_const[i] + slot_mat[i, :, :nd] @ d
                steps.append(
                    PlannedStep(
                        slot.side, FootPose(xy[0], xy[1], slot.yaw_rad), slot.t_land_s, True
                    )
                )
                j += 1
            else:
                steps.append(PlannedStep(slot.side, slot.pose, slot.t_land_s, False))
        wrench = (
            np.column_stack([x[ow + i * N : ow + (i + 1) * N] for i in range(4)])
            if with_wrench
            else None
        )
        zg = D @ x + e0
        p_zmp = np.column_stack(
            (
                zg[:N] + P_const[:, 0] + P_mat[:, 0, :] @ d,
                zg[N:] + P_const[:, 1] + P_mat[:, 1, :] @ d,
            )
        )
        p_com = pos0 + cond.pos_u @ jerk
        return MpcSolution(
            ok=ok,
            status=status,
            jerk=jerk,
            dt_s=cond.dt_s,
            steps=tuple(steps),
            wrench=wrench,
            p_world_zmp=p_zmp,
            p_world_com=p_com,
            n_variables=nv,
            solve_ms=1e3 * (time.perf_counter() - started),
        )

    def _tracking(
        self,
        cond: Condensed,
        pos0: FloatArray,
        vel0: FloatArray,
        acc0: FloatArray,
        reference: CoMReferenceSamples | None,
        p_stand: FloatArray | None,
    ) -> tuple[float, FloatArray, FloatArray]:
        """Hessian and gradient blocks of the tracking residual (eq. 19-20)."""
        g = self.params.tracking
        B, K = g.damping_per_s, g.stiffness_per_s2
        G = cond.acc_u + B * cond.vel_u + K * cond.pos_u
        if reference is None:
            target = K * np.asarray(p_stand)[None, :]
        else:
            target = reference.a_world_com + B * reference.v_world_com + K * reference.p_world_com
        g0 = acc0 + B * vel0 + K * pos0 - target
        return 2.0, G.T @ G, G.T @ g0

    def _tick_rows(
        self,
        s0: FloatArray,
        tick_dt: float,
        wrench_tick: FloatArray,
        with_wrench: bool,
        nv: int,
        ou: int,
        ow: int,
        N: int,
    ) -> tuple[FloatArray, FloatArray]:
        """ZMP at the next control tick: rows (2, nv) and constant (2,)."""
        robot = self.params.robot
        A1, b1 = integrator(tick_dt)
        s_t = A1 @ s0
        alpha, psi_n, psi_f = zmp_coefficients(robot.mass_kg, robot.com_height_m, wrench_tick[2])
        row = np.zeros((2, nv))
        coef = b1[0] - float(alpha) * b1[2]
        row[0, ou] = coef
        row[1, ou + N] = coef
        const = s_t[0] - alpha * s_t[2]
        if with_wrench:
            row[0, ow] = psi_n
            row[0, ow + N] = psi_f
            row[1, ow + 2 * N] = -psi_n
            row[1, ow + 3 * N] = psi_f
        else:
            const = (
                const
                + psi_n * np.array([wrench_tick[4], -wrench_tick[3]])
                + psi_f * wrench_tick[:2]
            )
        return row, np.asarray(const, dtype=float)


_DAQP_FLAGS = {
    2: "soft optimal",
    -1: "infeasible",
    -2: "cycling",
    -3: "unbounded",
    -4: "iteration limit",
    -5: "nonconvex",
    -6: "initial working set overdetermined",
}


def _daqp_status(exitflag: int) -> str:
    return f"qp failed: {_DAQP_FLAGS.get(exitflag, 'exitflag')} ({exitflag})"
