"""The online API: what a whole-body controller reads at each tick."""

import numpy as np
import pytest

from cocarry.wpg import FootPose, WalkingParams, WalkingPatternGenerator
from cocarry.wpg.generator import STANDING_RECOVERY_MARGIN_M

PARAMS = WalkingParams()
PULL = np.array([10.0, 0, 0, 0, 0, 0])


@pytest.fixture(scope="module")
def references():
    gen = WalkingPatternGenerator(PARAMS, role="follower")
    return [gen.update(PULL) for _ in range(800)]  # 4 s


def test_reference_fields_and_phases(references) -> None:
    r = references[-1]
    assert r.t_s == pytest.approx(4.0)
    assert r.p_world_com.shape == (3,) and r.p_world_com[2] == PARAMS.robot.com_height_m
    assert r.role == "follower" and r.walking and r.mode == "walking"
    supports = {ref.support for ref in references}
    assert supports == {"double", "left", "right"}
    for ref in references:
        if ref.support == "double":
            assert ref.swing is None
        else:
            assert ref.swing is not None and ref.swing.side != ref.support
            assert 0.0 < ref.swing.phase <= 1.0
    # the first 0.3 s are the initial double support, then single supports of 0.7 s
    first_single = next(ref.t_s for ref in references if ref.support != "double")
    assert first_single == pytest.approx(0.3 + 0.005, abs=1e-9)
    assert all(ref.qp.ok and not ref.qp.fallback for ref in references)
    N = PARAMS.timing.horizon_samples
    assert {ref.qp.n_variables for ref in references} <= {2 * N + 2, 2 * N + 4, 2 * N + 6}
    standing = WalkingPatternGenerator(PARAMS).update(np.zeros(6))
    assert standing.qp.n_variables == 2 * N and standing.mode == "standing"  # jerks only


def test_touchdowns_land_where_planned_and_targets_freeze_before(references) -> None:
    downs = [i for i, ref in enumerate(references) if ref.touchdown is not None]
    assert len(downs) >= 3
    for i in downs:
        side = references[i].touchdown
        before = references[i - 1]
        assert before.swing is not None and before.swing.side == side
        assert before.swing.target_frozen
        landed = references[i].feet[side]
        np.testing.assert_allclose(before.swing.target.p_world_foot, landed.p_world_foot)
        # frozen 0.15 s before: the target 25 ticks before touchdown is already the landing
        early = references[i - 25].swing
        assert early is not None and early.target_frozen
        np.testing.assert_allclose(early.target.p_world_foot, landed.p_world_foot)
        late = references[i - 40].swing
        assert late is not None and not late.target_frozen
    planned = references[downs[-1] - 100].footsteps
    assert planned and all(s.t_land_s > references[downs[-1] - 100].t_s for s in planned)


def test_anchoring_a_measured_foot_moves_the_plan() -> None:
    gen = WalkingPatternGenerator(PARAMS, role="follower")
    refs = [gen.update(PULL) for _ in range(200)]  # the left foot lands at 0.3 + 0.7 s
    assert refs[-1].touchdown == "left"
    measured = FootPose(refs[-1].feet["left"].x_m + 0.01, refs[-1].feet["left"].y_m, 0.0)
    ref = gen.update(PULL, anchor={"left": measured})
    assert ref.feet["left"] == measured
    assert ref.zmp_bounds.p_world_centre[0] == pytest.approx(
        0.5 * (measured.x_m + ref.feet["right"].x_m)
    )


def test_cached_blocks_give_the_same_plan_as_a_fresh_build() -> None:
    from cocarry.wpg.mpc import WalkingMpc

    gen = WalkingPatternGenerator(PARAMS, role="follower")
    calls = []
    solve = gen.mpc.solve

    def spy(*args, **kwargs):
        calls.append((args, kwargs))
        return solve(*args, **kwargs)

    gen.mpc.solve = spy
    planned = [gen.update(PULL) for _ in range(420)]
    for i in (150, 151, 299, 333, 419):  # mid-sample, sample boundaries, after touchdowns
        args, kwargs = calls[i]
        fresh = WalkingMpc(PARAMS).solve(*args, **kwargs)
        np.testing.assert_allclose(fresh.jerk[0], gen_jerk(planned, i), atol=1e-9)
        again = solve(*args, **kwargs)
        np.testing.assert_allclose(again.jerk, fresh.jerk, atol=1e-9)
        xy_again = [(s.pose.x_m, s.pose.y_m) for s in again.steps]
        xy_fresh = [(s.pose.x_m, s.pose.y_m) for s in fresh.steps]
        np.testing.assert_allclose(xy_again, xy_fresh, atol=1e-9)


def gen_jerk(refs, i: int) -> np.ndarray:
    """The jerk the generator applied at update i, from its acceleration change."""
    dt = PARAMS.timing.control_period_s
    before = refs[i - 1].a_world_com[:2] if i else np.zeros(2)
    return (refs[i].a_world_com[:2] - before) / dt


def test_standing_com_near_the_zmp_bounds_is_moved_inside_them_and_held() -> None:
    """A CoM on (or past) a ZMP bound is one the MPC's pendulum cannot hold: the ZMP
    cannot get ahead of it, and a slight outward velocity runs away. It is put
    STANDING_RECOVERY_MARGIN_M inside the bound, from where the standing MPC brings
    it back over the feet, drifting outward at first included."""
    gen = WalkingPatternGenerator(PARAMS, role="follower")
    robot = PARAMS.robot
    front_edge = robot.sole_length_m / 2  # the feet start side by side at x = 0
    bound = front_edge - robot.zmp_margin_x_m
    gen.move_standing_com(np.array([front_edge - 0.005, 0.0]), np.array([0.01, 0.0]))
    refs = [gen.update(np.zeros(6)) for _ in range(400)]  # 2 s
    x = np.array([r.p_world_com[0] for r in refs])
    assert x[0] == pytest.approx(bound - STANDING_RECOVERY_MARGIN_M, abs=1e-3)
    assert x.max() < bound
    assert x[-1] < 0.5 * x[0]  # on its way back over the feet
    assert all(not r.walking for r in refs) and all(r.qp.ok for r in refs)


def test_standing_com_can_be_moved_over_the_support_only_while_standing() -> None:
    from cocarry.errors import InvalidValueError

    gen = WalkingPatternGenerator(PARAMS, role="follower")
    gen.move_standing_com(np.array([0.04, 0.0]), np.zeros(2))
    refs = [gen.update(np.zeros(6)) for _ in range(200)]
    # the reference continues from where the CoM was put, at rest, and stays standing
    assert refs[0].p_world_com[0] == pytest.approx(0.04, abs=1e-3)
    assert all(not r.walking for r in refs)
    with pytest.raises(InvalidValueError, match="support box"):
        gen.move_standing_com(np.array([0.5, 0.0]), np.zeros(2))
    for _ in range(400):
        ref = gen.update(PULL)
    assert ref.walking
    with pytest.raises(InvalidValueError, match="standing"):
        gen.move_standing_com(np.array([0.04, 0.0]), np.zeros(2))
