"""The output stage's numbers (paper eq. 34, 38 and 24) from the QP's answer ``x = [qdd; lambda]``.

Torques (38), the integrated velocity and configuration step (34) and the
contacts' wrenches and corner forces (24), in one compiled call shared by the
controller's two ways through a tick (:mod:`cocarry.wbc.controller`,
:mod:`cocarry.wbc.plan`).
"""

from __future__ import annotations

import numba
import numpy as np


@numba.njit(cache=True)
def outputs(A, offset, x, v, dt, G, K_local, R, widths, starts):  # pragma: no cover
    """The output stage's numbers from the QP's ``x = [qdd; lambda]``.

    Returns the torques of eq. 38 ``A x + offset`` (nv) [N, N m], the velocity
    ``v + qdd dt`` and the configuration step ``v dt + qdd dt^2 / 2`` of eq. 34,
    and per contact (``G``, ``K_local``, ``widths``, ``starts`` as
    :attr:`~cocarry.wbc.qp.QpLayout.contact_stack` and
    :class:`~cocarry.wbc.constraints.TickData`, ``R`` the contact frames'
    orientations) the wrench ``G lambda_c`` (6) [N, N m] and
    the corner forces ``K_fc lambda_c`` (4 x 3) [N].
    """
    nv = v.size
    tau = offset.copy()
    for i in range(nv):
        acc = 0.0
        for c in range(x.size):
            acc += A[i, c] * x[c]
        tau[i] += acc
    v_next = np.empty(nv)
    dq = np.empty(nv)
    for i in range(nv):
        v_next[i] = v[i] + x[i] * dt
        dq[i] = (v[i] + 0.5 * x[i] * dt) * dt
    nc = widths.size
    wrenches = np.zeros((nc, 6))
    forces = np.zeros((nc, 4, 3))
    local = np.empty(12)
    for k in range(nc):
        Rk, start = R[k], starts[k]
        local[:] = 0.0
        for c in range(widths[k]):
            lam = x[start + c]
            for i in range(6):
                wrenches[k, i] += G[k, i, c] * lam
            for i in range(12):
                local[i] += K_local[k, i, c] * lam
        for p in range(4):
            for i in range(3):
                forces[k, p, i] = (
                    Rk[i, 0] * local[3 * p]
                    + Rk[i, 1] * local[3 * p + 1]
                    + Rk[i, 2] * local[3 * p + 2]
                )
    return tau, v_next, dq, wrenches, forces
