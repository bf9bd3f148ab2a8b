"""The part of a measured hand wrench an arm can carry within its torque limits.

The wrist F/T sensors measure what the object and the partner apply to the
hands, and the whole-body dynamics take it as a known external wrench (the
``tau_ext`` of eq. 38). A wrench the arm cannot hold statically (a 40 N push on
a bucket held by one hand: 80 N at the wrist, against elbow and wrist joints of
18 and 3 N m on Talos) has no answer that keeps every torque inside eq. 39's
bounds without the arm accelerating away, so the QP either turns infeasible or
spends the whole body's freedom (pelvis tilt, torso, yaw) on the hand task. The
real arm, whose servos are torque-limited as well, yields under the push and
passes at most its joints' limits to the body.

The controller's model therefore gets, per external wrench, the largest share
``alpha`` in [0, 1] of it whose static joint torques, the gravity and velocity
terms ``nle`` included, stay within ``margin x`` the limits on the joints that
carry it: those between its frame and the floating base (arm, wrist, torso).
Legs are left out: they carry the load through the contact forces, which the
QP distributes. The joints one wrench loads alone bound its own share; joints
several wrenches load (the torso, for two hands) then scale all of them by one
common factor. A joint already beyond the bound without the wrench bounds
nothing, unless the wrench pushes it further (its share is then 0, even where a part
of it would bring the joint back within: a rare case, kept simple).

Static torques at a joint ``j``, with the shares ``alpha_e`` (eq. 38 at
``qdd = 0``, no contact in the arm's chain):
``tau_j = nle_j - sum_e alpha_e (J_e^T w_e)_j``.
"""

from __future__ import annotations

import functools
from collections.abc import Mapping

import numpy as np

from cocarry.wbc.kinematics import KinematicState


def _share(g: list[float], u: list[float], bound: list[float]) -> float:
    """Largest ``a`` in [0, 1] with ``|g + a u| <= bound`` where ``|g| <= bound``.

    Joints already beyond the bound give 1 if ``u`` lowers ``|g|``, else 0. On floats:
    a dozen joints, where numpy's per-call cost dominates."""
    share = 1.0
    for gj, uj, bj in zip(g, u, bound, strict=True):
        full = gj + uj
        if not abs(full) > bj:
            continue
        if abs(gj) > bj:  # beyond the bound before the wrench: only forbid making it worse
            if abs(full) > abs(gj):
                return 0.0
            continue
        limit = bj if uj > 0 else -bj
        share = min(share, (limit - gj) / uj)
    return float(min(1.0, max(0.0, share)))


@functools.lru_cache(maxsize=64)
def _chains(masks: bytes, shape: tuple[int, int]) -> tuple[list[list[int]], list[int], list[int]]:
    """The joints each wrench loads alone and those several load, from the wrenches'
    support masks (``masks``: their bytes, ``shape``: k x n).

    Returns ``(own, shared, loads)``: ``own[i]`` the joints only wrench ``i`` loads,
    ``shared`` the joints several wrenches load, ``loads`` the wrenches that reach one
    of those (indices).
    """
    chains = np.frombuffer(masks, dtype=bool).reshape(shape)
    several = chains.sum(axis=0) > 1
    own = [np.flatnonzero(chain & ~several).tolist() for chain in chains]
    loads = np.flatnonzero((chains & several).any(axis=1)).tolist()
    return own, np.flatnonzero(several).tolist(), loads


def carried_shares(
    kin: KinematicState,
    wrenches: Mapping[str, np.ndarray],
    tau_max: np.ndarray,
    margin: float,
) -> dict[str, float]:
    """Each external wrench's share the arm carries (module docstring) [-].

    Args:
        kin: Kinematics at the tick (``nle`` and the frames' Jacobians).
        wrenches: Frame name -> wrench on the robot, world axes ``[f; n]`` [N, N m].
        tau_max: Torque limits of the actuated joints [N m] (nv - 6).
        margin: Fraction of the limits the static torques may use [-].

    Returns:
        Frame name -> share in [0, 1] (1: the whole wrench).
    """
    if not wrenches:
        return {}
    names = tuple(wrenches)
    masks = kin.support_masks(names)[:, 6:]
    own, shared, loads = _chains(masks.tobytes(), masks.shape)
    # on floats from here: a few joints per chain
    bias = kin.nle[6:].tolist()
    bound = (margin * tau_max).tolist()
    # minus the joint torques each wrench causes: tau_j = nle_j + alpha * u_ej
    u = [
        (-(frame.J.T @ np.asarray(wrenches[name], dtype=float))[6:]).tolist()
        for name, frame in zip(names, kin.frames(names), strict=True)
    ]
    shares = [
        _share([bias[j] for j in js], [u_i[j] for j in js], [bound[j] for j in js])
        for u_i, js in zip(u, own, strict=True)
    ]
    if shared:
        # the loads on the shared joints summed as numpy sums rows: from 0.0, in order
        load = [sum((shares[i] * u[i][j] for i in loads), 0.0) for j in shared]
        common = _share([bias[j] for j in shared], load, [bound[j] for j in shared])
        for i in loads:
            shares[i] *= common
    return dict(zip(names, shares, strict=True))
