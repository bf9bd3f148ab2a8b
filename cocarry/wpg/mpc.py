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

from cocarry.errors import InvalidValueError, reraise_interrupt
from cocarry.robot.description import Side
from cocarry.wpg.model import Condensed, FloatArray, Propagator, integrator
from cocarry.wpg.params import GRAVITY_MPS2, WalkingParams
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
        follower_track: The follower's own impedance trajectory at the N sample
            ends (its admittance integrated ahead at constant velocity), tracked
            with the leader's law (eq. 19-20) besides eq. 17, or None.
    """

    leader_weight: float
    standing: bool
    p_world_equilibrium: FloatArray
    reference: CoMReferenceSamples | None
    p_world_stand: FloatArray
    follower_track: CoMReferenceSamples | None = None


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
        diagnosis: When the QP failed: the ZMP constraints that a solve with
            softened ZMP rows had to violate, worst first, e.g.
            ``"ZMP y (support frame) at sample 1 by 0.052 m"``.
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
    diagnosis: tuple[str, ...] = ()


@dataclass(frozen=True)
class _Blocks:
    """State-independent pieces of the QP for one first-interval length.

    Attributes:
        cond: Jerk-to-state maps.
        S: (3N, 3) initial state -> positions, velocities, accelerations.
        Gf, GfGf: Impedance residual map ``M acc_u + B vel_u + K pos_u`` (eq. 17)
            and its Gram matrix.
        Gt, GtGt: Tracking residual map ``acc_u + B vel_u + K pos_u`` (eq. 20)
            and its Gram matrix.
    """

    cond: Condensed
    S: FloatArray
    Gf: FloatArray
    GfGf: FloatArray
    Gt: FloatArray
    GtGt: FloatArray


@dataclass(frozen=True)
class _Geometry:
    """Where the supports of the preview are, as maps of the footstep variables d.

    Attributes:
        nf: Number of free footsteps.
        slot_const, slot_mat: Per support slot (last row: the double-support
            box), world centre = const (2,) + mat (2, 2 nf) @ d [m].
        P_const, P_mat: The same per preview sample.
        D_steps: (2N, 2 nf) ``-P_mat``, x rows then y rows: the footstep columns of the
            ZMP-minus-centre map D of :meth:`WalkingMpc.solve`.
        hx, hy, yaw: (N,) half extents [m] and yaw [rad] of each sample's box.
        rotated: Whether any box (or the next tick's) is rotated.
        d_lower, d_upper: (2 nf,) footstep bounds in the preceding foot's frame
            (eq. 14) [m].
    """

    nf: int
    slot_const: FloatArray
    slot_mat: FloatArray
    P_const: FloatArray
    P_mat: FloatArray
    D_steps: FloatArray
    hx: FloatArray
    hy: FloatArray
    yaw: FloatArray
    rotated: bool
    d_lower: FloatArray
    d_upper: FloatArray


class WalkingMpc:
    """Builds and solves the condensed QP for a given state, schedule and objective."""

    def __init__(self, params: WalkingParams) -> None:
        self.params = params
        t = params.timing
        self.N = t.horizon_samples
        self.propagator = Propagator(t.sample_period_s, self.N)
        # per first-interval length (a few values: one per control tick of a sample)
        self._cache: dict[int, _Blocks] = {}
        self._geometry_key: object = None
        self._geometry_value: _Geometry | None = None
        r, wb = params.robot, params.wrench_bounds
        self._weight = r.mass_kg * GRAVITY_MPS2
        self._lateral = (r.feet_distance_min_m, r.feet_distance_max_m)
        self._rows = np.arange(self.N)
        self._torque_sign = np.array([1.0, -1.0])  # [n_y, n_x] -> [n_y, -n_x], exactly
        self._jerk_diag = 2.0 * params.weights.jerk * np.eye(self.N)
        self._wrench_upper = np.repeat([wb.torque_nm, wb.force_n, wb.torque_nm, wb.force_n], self.N)
        self.bounds_hold_prediction = False
        """Widen each sample's wrench bounds (eq. 22) to the predicted wrench where that is
        larger (:attr:`WalkingPatternGenerator.braced`)."""
        self._tick_integrator = integrator(params.timing.control_period_s)

    def _cached(self, first_dt_s: float) -> _Blocks:
        """Condensed maps and the state-independent objective blocks for a first interval."""
        key = round(first_dt_s * 1e9)
        entry = self._cache.get(key)
        if entry is None:
            cond = self.propagator.condense(first_dt_s)
            imp, g = self.params.impedance, self.params.tracking
            Gf = (
                imp.mass_kg * cond.acc_u
                + imp.damping_ns_per_m * cond.vel_u
                + imp.stiffness_n_per_m * cond.pos_u
            )
            Gt = cond.acc_u + g.damping_per_s * cond.vel_u + g.stiffness_per_s2 * cond.pos_u
            S = np.vstack((cond.pos_s, cond.vel_s, cond.acc_s))
            entry = _Blocks(cond, S, Gf, Gf.T @ Gf, Gt, Gt.T @ Gt)
            if len(self._cache) > 4 * self.params.timing.ticks_per_sample:
                self._cache.clear()
            self._cache[key] = entry
        return entry

    def _geometry(self, schedule: SupportSchedule, tick_box: SupportBox | None) -> _Geometry:
        """Support geometry of the preview; recomputed only when the schedule changes
        (each sample boundary, touchdown or freeze), else reused."""
        box = schedule.box
        key = (
            schedule.sample_step.tobytes(),
            tuple((s.side, s.pose, s.yaw_rad) for s in schedule.steps),
            None
            if box is None
            else (*box.p_world_centre.tolist(), box.yaw_rad, box.half_x_m, box.half_y_m),
            None if tick_box is None else tick_box.yaw_rad != 0.0,
        )
        if self._geometry_key == key and self._geometry_value is not None:
            return self._geometry_value
        robot = self.params.robot
        steps_in = schedule.steps
        nf = sum(1 for slot in steps_in if slot.pose is None)
        nd = 2 * nf
        n_slots = len(steps_in)
        slot_const = np.zeros((n_slots + 1, 2))
        slot_mat = np.zeros((n_slots + 1, 2, nd))
        slot_yaw = np.zeros(n_slots + 1)
        slot_hx = np.full(n_slots + 1, robot.zmp_half_length_m)
        slot_hy = np.full(n_slots + 1, robot.zmp_half_width_m)
        d_lower, d_upper = np.empty(nd), np.empty(nd)
        j = 0
        prev_yaw = 0.0
        for i, slot in enumerate(steps_in):
            if slot.pose is not None:
                slot_const[i] = (slot.pose.x_m, slot.pose.y_m)
                prev_yaw = slot_yaw[i] = slot.pose.yaw_rad
                continue
            c, sn = math.cos(prev_yaw), math.sin(prev_yaw)
            slot_const[i] = slot_const[i - 1]
            slot_mat[i] = slot_mat[i - 1]
            slot_mat[i, 0, j] += c
            slot_mat[i, 1, j] += sn
            slot_mat[i, 0, nf + j] -= sn
            slot_mat[i, 1, nf + j] += c
            prev_yaw = slot_yaw[i] = slot.yaw_rad
            d_lower[j], d_upper[j] = robot.step_length_min_m, robot.step_length_max_m
            if slot.side == "left":
                d_lower[nf + j], d_upper[nf + j] = self._lateral
            else:
                d_lower[nf + j], d_upper[nf + j] = -self._lateral[1], -self._lateral[0]
            j += 1
        if box is not None:
            slot_const[-1], slot_yaw[-1] = box.p_world_centre, box.yaw_rad
            slot_hx[-1], slot_hy[-1] = box.half_x_m, box.half_y_m
        k = schedule.sample_step
        yaw = slot_yaw[k]
        rotated = bool(np.any(yaw != 0.0)) or (tick_box is not None and tick_box.yaw_rad != 0.0)
        value = _Geometry(
            nf=nf,
            slot_const=slot_const,
            slot_mat=slot_mat,
            P_const=slot_const[k],
            P_mat=slot_mat[k],
            D_steps=np.concatenate((-slot_mat[k][:, 0, :], -slot_mat[k][:, 1, :])),
            hx=slot_hx[k],
            hy=slot_hy[k],
            yaw=yaw,
            rotated=rotated,
            d_lower=d_lower,
            d_upper=d_upper,
        )
        self._geometry_key, self._geometry_value = key, value
        return value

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
        partner: tuple[FloatArray, FloatArray] | None = None,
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
            partner: The partner's spring (:class:`~cocarry.wpg.params.PartnerStiffness`):
                ``(K, c_mean)``, K (2, 2) in world axes [N/m] and the CoM mean (2,) [m]
                at which the wrench samples hold (true of a gait-averaged force held
                constant over the horizon, the default predictor; a predictor that
                extrapolates a trend moves that point); the force at CoM ``c`` is then
                ``f - K (c - c_mean)`` in every ZMP row (eq. 3). None: eq. 3 as it is.
        """
        started = time.perf_counter()
        p = self.params
        robot, w, N = p.robot, p.weights, self.N
        cached = self._cached(first_dt_s)
        cond = cached.cond
        s0 = np.asarray(state, dtype=float)
        x0 = cached.S @ s0  # (3N, 2): positions, velocities, accelerations
        pos0, vel0, acc0 = x0[:N], x0[N : 2 * N], x0[2 * N :]
        # eq. 3 coefficients per sample (f_z predicted, never a variable)
        reaction = self._weight - wrench_samples[:, 2]
        if reaction.min() <= 0.0:
            raise InvalidValueError(
                "predicted f_z", float(wrench_samples[:, 2].max()), f"< m g = {self._weight:.1f} N"
            )
        psi_n = 1.0 / reaction
        psi_f = robot.com_height_m * psi_n
        alpha = robot.mass_kg * psi_f
        with_wrench = objective.leader_weight > 0.0
        Zu = cond.pos_u - alpha[:, None] * cond.acc_u
        z0 = pos0 - alpha[:, None] * acc0
        if not with_wrench:
            torque = wrench_samples[:, 4:2:-1] * self._torque_sign  # [n_y, -n_x]
            z0 += psi_n[:, None] * (torque + robot.com_height_m * wrench_samples[:, :2])

        # footsteps: world position of each slot = const + mat @ d (eq. 7)
        steps_in = schedule.steps
        geo = self._geometry(schedule, tick_box)
        nd = 2 * geo.nf
        nw = 4 * N if with_wrench else 0
        ow, ou = nd, nd + nw
        nv = nd + nw + 2 * N
        P_const, P_mat, hx, hy, yaw, rotated = (
            geo.P_const,
            geo.P_mat,
            geo.hx,
            geo.hy,
            geo.yaw,
            geo.rotated,
        )
        d_lower, d_upper = geo.d_lower, geo.d_upper

        # global ZMP minus support centre: D x + e0 (x rows, then y rows)
        D = np.zeros((2 * N, nv))
        D[:N, ou : ou + N] = Zu
        D[N:, ou + N :] = Zu
        if partner is not None:  # z -= psi_f K (c - c_mean), c = pos0 + pos_u u
            K, c_mean = partner
            for i in range(2):
                for j in range(2):
                    if K[i, j] != 0.0:
                        D[i * N : (i + 1) * N, ou + j * N : ou + (j + 1) * N] -= (psi_f * K[i, j])[
                            :, None
                        ] * cond.pos_u
            z0 -= psi_f[:, None] * ((pos0 - np.asarray(c_mean)[None, :]) @ K.T)
        D[:, :nd] = geo.D_steps
        if with_wrench:
            rows = self._rows
            D[rows, ow + rows] = psi_n  # n_y -> z_x
            D[rows, ow + N + rows] = psi_f  # f_x -> z_x
            D[N + rows, ow + 2 * N + rows] = -psi_n  # n_x -> z_y
            D[N + rows, ow + 3 * N + rows] = psi_f  # f_y -> z_y
        e0 = (z0 - P_const).T.ravel()

        # constraints: the ZMP in the support box, local frame (eq. 12-13)
        n_rows = 2 * N + (2 if tick_box is not None and tick_dt_s < first_dt_s - 1e-9 else 0)
        A = np.empty((n_rows, nv))
        a_const = np.empty(n_rows)
        a_lim = np.empty(n_rows)
        if rotated:
            cth, sth = np.cos(yaw)[:, None], np.sin(yaw)[:, None]
            Dx, Dy = D[:N], D[N:]
            A[:N] = cth * Dx + sth * Dy
            A[N : 2 * N] = cth * Dy - sth * Dx
            ex, ey = e0[:N], e0[N:]
            a_const[:N] = cth[:, 0] * ex + sth[:, 0] * ey
            a_const[N : 2 * N] = cth[:, 0] * ey - sth[:, 0] * ex
        else:
            A[: 2 * N] = D
            a_const[: 2 * N] = e0
        a_lim[:N], a_lim[N : 2 * N] = hx, hy
        if n_rows > 2 * N and tick_box is not None:
            row, const = self._tick_rows(
                s0, tick_dt_s, wrench_tick, with_wrench, nv, ou, ow, N, partner
            )
            const = const - tick_box.p_world_centre
            c0, s0_ = math.cos(tick_box.yaw_rad), math.sin(tick_box.yaw_rad)
            A[2 * N] = c0 * row[0] + s0_ * row[1]
            A[2 * N + 1] = c0 * row[1] - s0_ * row[0]
            a_const[2 * N] = c0 * const[0] + s0_ * const[1]
            a_const[2 * N + 1] = c0 * const[1] - s0_ * const[0]
            a_lim[2 * N], a_lim[2 * N + 1] = tick_box.half_x_m, tick_box.half_y_m

        # cost: w_zmp ||D x + e0||^2 (eq. 11) + jerk (10) + roles (17, 20, 47) + wrench (21)
        H = D.T @ D
        H *= 2.0 * w.zmp
        f = D.T @ e0
        f *= 2.0 * w.zmp
        Huu = np.zeros((N, N))
        fu = np.zeros((N, 2))
        rho = objective.leader_weight
        if objective.standing:
            target = p.tracking.stiffness_per_s2 * np.asarray(objective.p_world_stand)[None, :]
            self._add_tracking(Huu, fu, cached, pos0, vel0, acc0, target, 2.0 * w.stand)
        else:
            if rho < 1.0 and w.follower > 0.0:
                imp = p.impedance
                g0 = imp.mass_kg * acc0 + imp.damping_ns_per_m * vel0
                if imp.stiffness_n_per_m > 0.0:
                    g0 += imp.stiffness_n_per_m * (pos0 - objective.p_world_equilibrium)
                g0 -= wrench_samples[:, :2] if follower_force is None else follower_force
                scale = 2.0 * (1.0 - rho) * w.follower
                Huu += scale * cached.GfGf
                fu += scale * (cached.Gf.T @ g0)
            track = objective.follower_track
            if rho < 1.0 and track is not None and w.follower_track > 0.0:
                g = p.tracking
                target = (
                    track.a_world_com
                    + g.damping_per_s * track.v_world_com
                    + g.stiffness_per_s2 * track.p_world_com
                )
                weight = 2.0 * (1.0 - rho) * w.follower_track
                self._add_tracking(Huu, fu, cached, pos0, vel0, acc0, target, weight)
            if rho > 0.0 and objective.reference is not None:
                cref = objective.reference
                g = p.tracking
                target = (
                    cref.a_world_com
                    + g.damping_per_s * cref.v_world_com
                    + g.stiffness_per_s2 * cref.p_world_com
                )
                self._add_tracking(Huu, fu, cached, pos0, vel0, acc0, target, 2.0 * rho * w.leader)
        Huu += self._jerk_diag
        H[ou : ou + N, ou : ou + N] += Huu
        H[ou + N :, ou + N :] += Huu
        f[ou : ou + N] += fu[:, 0]
        f[ou + N :] += fu[:, 1]
        step = nv + 1  # H.flat[i * step] is H[i, i]
        if nd:
            H.flat[: nd * step : step] += 1e-8
        if with_wrench:
            H.flat[ow * step : (ow + nw) * step : step] += 2.0 * w.wrench
            predicted = wrench_samples[:, [4, 0, 3, 1]].T.ravel()  # [n_y, f_x, n_x, f_y]
            if p.leader_wrench_reference == "predicted":
                f[ow : ow + nw] -= 2.0 * w.wrench * predicted
            w_upper = self._wrench_upper
            if self.bounds_hold_prediction:
                # the bounds (eq. 22) widened to hold the predicted wrench: a partner who
                # pushes harder than the leader may push back is felt all the same, and
                # a plan that caps it models a ZMP the robot does not have
                w_upper = np.maximum(w_upper, np.abs(predicted))
        else:
            w_upper = np.zeros(0)
        upper = np.concatenate((d_upper, w_upper, a_lim - a_const))
        lower = np.concatenate((d_lower, -w_upper, -a_lim - a_const))
        x, _, exitflag, _ = daqp.solve(H, f, A, upper, lower)
        ok = exitflag == 1 and bool(np.isfinite(x).all())
        status = "optimal" if ok else _daqp_status(exitflag)
        diagnosis: tuple[str, ...] = ()
        if not ok:
            x = np.zeros(nv)
            diagnosis = self._diagnose(H, f, A, upper, lower, len(upper) - len(a_lim), N)
            if diagnosis:
                status += "; violated if softened: " + ", ".join(diagnosis[:3])
        d = x[:nd]
        jerk = np.ascontiguousarray(x[ou:].reshape(2, N).T)  # (N, 2): [u_x, u_y]
        steps = []
        for i, slot in enumerate(steps_in):
            if i == 0:
                continue
            if slot.pose is None:
                xy = geo.slot_const[i] + geo.slot_mat[i] @ d
                pose = FootPose(float(xy[0]), float(xy[1]), slot.yaw_rad)
                steps.append(PlannedStep(slot.side, pose, slot.t_land_s, True))
            else:
                steps.append(PlannedStep(slot.side, slot.pose, slot.t_land_s, False))
        wrench = x[ow : ow + nw].reshape(4, N).T.copy() if with_wrench else None
        zg = D @ x + e0  # ZMP minus support centre
        p_zmp = zg.reshape(2, N).T + P_const
        if nd:
            p_zmp += P_mat @ d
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
            diagnosis=diagnosis,
        )

    def _diagnose(
        self,
        H: FloatArray,
        f: FloatArray,
        A: FloatArray,
        upper: FloatArray,
        lower: FloatArray,
        n_simple: int,
        N: int,
    ) -> tuple[str, ...]:
        """Which ZMP rows make the QP infeasible: re-solve with them soft (daqp sense 8)
        and name those left violated, worst first. Only runs after a failure."""
        sense = np.zeros(len(upper), dtype=np.int32)
        sense[n_simple:] = 8
        try:
            x, _, exitflag, _ = daqp.solve(H, f, A, upper, lower, sense)
        except Exception as exc:  # diagnostics must never raise
            reraise_interrupt(exc)
            return ()
        if exitflag not in (1, 2) or not np.all(np.isfinite(x)):
            return ("the footstep or wrench bounds themselves",)
        ax = A @ x
        excess = np.maximum(lower[n_simple:] - ax, ax - upper[n_simple:])
        order = np.argsort(-excess)
        names = []
        for row in order:
            if excess[row] <= 1e-6:
                break
            if row < 2 * N:
                axis, sample = "xy"[row // N], row % N + 1
                names.append(
                    f"ZMP {axis} (support frame) at sample {sample} by {excess[row]:.3f} m"
                )
            else:
                axis = "xy"[row - 2 * N]
                names.append(f"ZMP {axis} (support frame) at the next tick by {excess[row]:.3f} m")
        return tuple(names)

    def _add_tracking(
        self,
        Huu: FloatArray,
        fu: FloatArray,
        cached: _Blocks,
        pos0: FloatArray,
        vel0: FloatArray,
        acc0: FloatArray,
        target: FloatArray,
        scale: float,
    ) -> None:
        """Add ``scale/2 ||(cdd_ref - cdd) + B (cd_ref - cd) + K (c_ref - c)||^2`` (eq. 19-20)
        to the jerk blocks; ``target = cdd_ref + B cd_ref + K c_ref`` (N, 2)."""
        g = self.params.tracking
        g0 = acc0 + g.damping_per_s * vel0 + g.stiffness_per_s2 * pos0 - target
        Huu += scale * cached.GtGt
        fu += scale * (cached.Gt.T @ g0)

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
        partner: tuple[FloatArray, FloatArray] | None = None,
    ) -> tuple[FloatArray, FloatArray]:
        """Global ZMP at the next control tick: rows (2, nv) and constant (2,) (with the
        partner's spring of :meth:`solve`, if any)."""
        robot = self.params.robot
        if abs(tick_dt - self.params.timing.control_period_s) < 1e-12:
            A1, b1 = self._tick_integrator
        else:
            A1, b1 = integrator(tick_dt)
        s_t = A1 @ s0
        reaction = self._weight - float(wrench_tick[2])
        if reaction <= 0.0:
            raise InvalidValueError(
                "predicted f_z", float(wrench_tick[2]), f"< m g = {self._weight:.1f} N"
            )
        psi_n = 1.0 / reaction
        psi_f = robot.com_height_m * psi_n
        alpha = robot.mass_kg * psi_f
        row = np.zeros((2, nv))
        coef = b1[0] - alpha * b1[2]
        row[0, ou] = coef
        row[1, ou + N] = coef
        const = s_t[0] - alpha * s_t[2]
        if with_wrench:
            row[0, ow] = psi_n
            row[0, ow + N] = psi_f
            row[1, ow + 2 * N] = -psi_n
            row[1, ow + 3 * N] = psi_f
        else:
            const[0] += psi_n * wrench_tick[4] + psi_f * wrench_tick[0]
            const[1] += -psi_n * wrench_tick[3] + psi_f * wrench_tick[1]
        if partner is not None:
            K, c_mean = partner
            row[:, [ou, ou + N]] -= (psi_f * b1[0]) * K  # each axis' first jerk
            const -= psi_f * (K @ (s_t[0] - np.asarray(c_mean)))
        return row, const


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
