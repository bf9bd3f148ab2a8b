"""Scenario files: shipped scenarios carry the paper's numbers; bad files get precise errors."""

import math
from pathlib import Path

import pytest

from cocarry.carry.scenario import (
    OBJECT_KINDS,
    Role,
    ScenarioError,
    load_scenario,
    parse_scenario,
    scenario_names,
    shipped_scenario_path,
)
from cocarry.carry.taxonomy import GraspType, classify
from cocarry.robot import robot_names

SHIPPED = (
    "table",
    "stretcher",
    "bucket",
    "shoulder-box",
    "front-wrap-box",
    "side-carry",
    "role-switch",
    "sustained-force",
    "blend",
)
STRETCHER_TEXT = shipped_scenario_path("stretcher").read_text()


def test_every_scenario_of_the_issue_is_shipped() -> None:
    assert set(SHIPPED) <= set(scenario_names())


@pytest.mark.parametrize("name", SHIPPED)
def test_shipped_scenarios_load_and_declare_their_geometric_class(name: str) -> None:
    s = load_scenario(name)
    assert s.name == name and s.robot in robot_names()
    assert s.object.kind in OBJECT_KINDS
    assert classify(s.grasp.type, s.robot_pose(), s.human.pose()) == s.taxonomy
    assert set(s.grasp.pregrasp) == set(s.grasp.frames) == set(s.grasp.squeeze)
    # every walking intention is finite and the carry time covers the human's path
    assert sum(seg.duration_s for seg in s.human.path) > 0


def test_paper_numbers() -> None:
    weights = {n: load_scenario(n).object.weight_n for n in ("stretcher", "bucket", "shoulder-box")}
    assert weights == pytest.approx(
        {"stretcher": 13.0, "bucket": 8.0, "shoulder-box": 15.0}, abs=0.01
    )
    assert load_scenario("front-wrap-box").object.weight_n == pytest.approx(15.0, abs=0.01)
    for name in ("shoulder-box", "front-wrap-box"):
        s = load_scenario(name)
        assert s.role.default == Role.LEADER and s.grasp.type == GraspType.BODY
        moving = [seg for seg in s.leader_path if seg.speed_mps > 0]
        assert moving and all(seg.speed_mps == pytest.approx(0.1) for seg in moving)
    for name in ("table", "stretcher", "bucket"):
        s = load_scenario(name)
        assert s.role.default == Role.FOLLOWER
        assert s.role.follower_trigger_force_n == pytest.approx(1.0)
    assert load_scenario("bucket").grasp.frames == ("right_grasp",)
    assert load_scenario("shoulder-box").grasp.frames[0] == "right_shoulder"
    assert "chest" in load_scenario("front-wrap-box").grasp.frames


def test_stretcher_partner_stops_mid_walk() -> None:
    path = load_scenario("stretcher").human.path
    speeds = [seg.speed_mps for seg in path]
    assert speeds[0] > 0 and 0.0 in speeds[1:-1] and speeds[speeds.index(0.0) + 1] > 0


def test_role_switch_leads_two_decimetres_backwards_in_ten_seconds() -> None:
    s = load_scenario("role-switch")
    (switch,) = s.role.switches
    assert s.role.role_at(switch.time_s - 1e-6) == Role.FOLLOWER
    assert s.role.role_at(switch.time_s) == Role.LEADER
    # the leader path after the switch: 0.2 m along -x in 10 s
    t, dx, moving_time = 0.0, 0.0, 0.0
    for seg in s.leader_path:
        if seg.speed_mps > 0:
            assert t >= switch.time_s - 1e-9
            dx += seg.displacement_m[0]
            moving_time += seg.duration_s
        t += seg.duration_s
    assert dx == pytest.approx(-0.2) and moving_time == pytest.approx(10.0)


def test_a_path_segment_may_turn_along_an_arc() -> None:
    from cocarry.carry.scenario import PathSegment, sample_path

    quarter = PathSegment(speed_mps=0.1, heading_deg=0.0, duration_s=10.0, turn_deg=90.0)
    r = 1.0 / (math.pi / 2)
    assert quarter.displacement_m == pytest.approx((r, r))
    mid = sample_path((quarter,), 5.0)
    eighth = math.pi / 4
    assert mid.displacement_m == pytest.approx((r * math.sin(eighth), r * (1 - math.cos(eighth))))
    assert mid.velocity_mps == pytest.approx((0.1 * math.cos(eighth), 0.1 * math.sin(eighth)))
    straight = PathSegment(speed_mps=0.1, heading_deg=90.0, duration_s=10.0)
    assert straight.displacement_m == pytest.approx((0.0, 1.0), abs=1e-12)


def test_sustained_force_ramps_both_ways_to_40_newtons() -> None:
    forces = [seg.force_n for seg in load_scenario("sustained-force").human.force_profile]
    assert max(forces) == pytest.approx(40.0) and min(forces) == pytest.approx(-40.0)
    assert forces[-1] == 0.0


def test_short_version_scales_walking_times_only() -> None:
    full = load_scenario("role-switch")
    short = load_scenario("role-switch", short=True)
    k = full.short_time_scale
    assert short.name == "role-switch-short"
    assert sum(s.duration_s for s in short.human.path) == pytest.approx(
        k * sum(s.duration_s for s in full.human.path)
    )
    assert short.role.switches[0].time_s == pytest.approx(k * full.role.switches[0].time_s)
    assert short.durations.carry_s == pytest.approx(k * full.durations.carry_s)
    assert [s.speed_mps for s in short.leader_path] == [s.speed_mps for s in full.leader_path]
    assert short.timeouts == full.timeouts and short.lift_height_m == full.lift_height_m
    with pytest.raises(ScenarioError):
        full.shortened(1.5)


def test_grasp_targets_place_frames_relative_to_the_object() -> None:
    s = load_scenario("bucket")  # object yawed by -90 deg
    squeeze = s.grasp_targets("squeeze")["right_grasp"].translation
    obj = s.object.position_m
    # object-frame (-0.05, 0, 0.22) rotated by -90 deg about z -> world (0, +0.05, 0.22)
    assert squeeze == pytest.approx([obj[0], obj[1] + 0.05, obj[2] + 0.22], abs=1e-12)
    lifted = s.grasp_targets("squeeze", lift_m=0.05)["right_grasp"].translation
    assert lifted[2] - squeeze[2] == pytest.approx(0.05)


def test_a_user_file_loads_by_path(tmp_path: Path) -> None:
    path = tmp_path / "my-stretcher.toml"
    path.write_text(STRETCHER_TEXT.replace('name = "stretcher"', 'name = "mine"'))
    assert load_scenario(path).name == "mine"
    assert load_scenario(str(path)).source == str(path)


# ------------------------------------------------------------------ bad input
def _error(text: str) -> ScenarioError:
    with pytest.raises(ScenarioError) as err:
        parse_scenario(text, "user.toml")
    return err.value


def test_unknown_key_names_file_key_and_valid_keys() -> None:
    err = _error(STRETCHER_TEXT.replace("[role]\n", "[role]\ncolour = 3\n", 1))
    assert err.source == "user.toml" and err.key == "role.colour"
    assert "default" in err.valid and "follower_trigger_force_n" in err.valid
    assert "user.toml" in str(err) and "role.colour" in str(err)


def test_wrong_unit_suffix_points_to_the_right_key() -> None:
    text = STRETCHER_TEXT.replace("duration_s = 3.0", "duration_ms = 3000.0", 1)
    err = _error(text)
    assert err.key == "human.path[1].duration_ms"
    assert "duration_s" in str(err) and "wrong unit" in str(err)


def test_missing_field_is_named() -> None:
    err = _error(STRETCHER_TEXT.replace("lift_height_m = 0.05\n", ""))
    assert err.key == "lift_height_m" and "missing" in err.problem


def test_missing_pose_of_a_grasp_frame() -> None:
    start = STRETCHER_TEXT.index("[grasp.squeeze.right_grasp]")
    text = STRETCHER_TEXT[:start] + STRETCHER_TEXT[start:].replace(
        "[grasp.squeeze.right_grasp]\nposition_m = [-0.74, -0.25, 0.0]\n", "", 1
    )
    err = _error(text.replace("rpy_deg = [0.0, -55.0, 0.0]\n\n[role]", "\n[role]"))
    assert err.key.startswith("grasp.squeeze.right_grasp")


def test_wrong_type() -> None:
    err = _error(STRETCHER_TEXT.replace("mass_kg = 1.325", 'mass_kg = "13 N"'))
    assert err.key == "object.mass_kg" and "wrong type" in err.problem
    err = _error(
        STRETCHER_TEXT.replace("position_m = [1.14, 0.0, 0.90]", "position_m = [1.14, 0.0]")
    )
    assert err.key == "object.position_m" and "3 numbers" in err.problem


@pytest.mark.parametrize(
    ("old", "new", "key", "valid"),
    [
        ('robot = "talos"', 'robot = "hrp4"', "robot", "talos"),
        ('kind = "stretcher"', 'kind = "sofa"', "object.kind", "stretcher"),
        ('default = "follower"', 'default = "boss"', "role.default", "leader"),
        (
            'frames = ["left_grasp", "right_grasp"]',
            'frames = ["left_grasp", "nose"]',
            "grasp.frames",
            "right_forearm",
        ),
    ],
)
def test_unknown_names_list_the_valid_choices(old, new, key, valid) -> None:
    err = _error(STRETCHER_TEXT.replace(old, new, 1))
    assert err.key == key and valid in err.valid
    assert valid in str(err)


def test_hand_grasp_with_a_body_frame_is_refused() -> None:
    text = STRETCHER_TEXT.replace('frames = ["left_grasp", "right_grasp"]', 'frames = ["chest"]')
    err = _error(text)
    assert err.key == "grasp.frames" and "left_grasp" in err.valid


def test_taxonomy_that_contradicts_the_geometry_is_refused() -> None:
    err = _error(STRETCHER_TEXT.replace('proximity = "far"', 'proximity = "near"'))
    assert err.key == "taxonomy" and "proximity=far" in err.valid


def test_out_of_range_values() -> None:
    err = _error(STRETCHER_TEXT.replace("weight_share = 0.5", "weight_share = 1.5"))
    assert err.key == "human.weight_share" and err.valid == ("[0, 1]",)
    err = _error(STRETCHER_TEXT.replace("duration_s = 8.0", "duration_s = -8.0", 1))
    assert err.key == "human.path[0].duration_s"


def test_unknown_scenario_name_and_missing_file() -> None:
    with pytest.raises(ScenarioError) as err:
        load_scenario("hammock")
    assert "stretcher" in err.value.valid
    with pytest.raises(ScenarioError) as err:
        load_scenario("/nonexistent/mine.toml")
    assert "no such file" in str(err.value)


def test_invalid_toml_names_the_file() -> None:
    err = _error("name = \n")
    assert "not valid TOML" in err.problem and "user.toml" in str(err)


def test_leader_without_a_reference_path_is_refused() -> None:
    text = load_scenario("shoulder-box").source
    body = Path(text).read_text()
    start = body.index("[leader]")
    end = body.index("[durations]")
    err = _error(body[:start] + body[end:])
    assert err.key.startswith("leader")
    assert math.isfinite(load_scenario("shoulder-box").lift_height_m)


def test_object_kinds_match_the_simulation_catalogue() -> None:
    objects = pytest.importorskip("cocarry.sim.objects")
    assert sorted(OBJECT_KINDS) == objects.object_names()
    for name, kind in OBJECT_KINDS.items():
        assert kind.default_mass_kg == pytest.approx(objects.get_object(name).mass_kg, rel=1e-3)


def test_sample_path_integrates_the_segments() -> None:
    from cocarry.carry.scenario import sample_path

    s = load_scenario("role-switch")
    before = sample_path(s.leader_path, 19.0)
    assert before.displacement_m == pytest.approx((0.0, 0.0)) and not before.finished
    mid = sample_path(s.leader_path, 25.0)
    assert mid.displacement_m == pytest.approx((-0.1, 0.0), abs=1e-12)
    assert mid.velocity_mps == pytest.approx((-0.02, 0.0), abs=1e-12)
    end = sample_path(s.leader_path, 100.0)
    assert end.finished and end.displacement_m == pytest.approx((-0.2, 0.0), abs=1e-12)
    assert end.velocity_mps == (0.0, 0.0)


def test_sample_force_ramps_between_segments() -> None:
    from cocarry.carry.scenario import sample_force

    profile = load_scenario("sustained-force").human.force_profile
    assert sample_force(profile, 0.5)[0] == pytest.approx(5.0)  # half of the 0 -> 10 N ramp
    assert sample_force(profile, 2.0)[0] == pytest.approx(10.0)  # held
    assert sample_force(profile, 3.5)[0] == pytest.approx(15.0)  # half of 10 -> 20 N
    total = sum(seg.duration_s for seg in profile)
    assert sample_force(profile, total + 1.0) == (0.0, 0.0)
    peak = max(abs(sample_force(profile, 0.01 * k)[0]) for k in range(int(total * 100)))
    assert peak == pytest.approx(40.0, abs=1.0)


def test_press_frames_and_supports_are_validated() -> None:
    sc = load_scenario("shoulder-box")
    assert sc.grasp.press_frames == ("right_grasp",)
    assert sc.object.supports == "ends"
    assert load_scenario("stretcher").object.supports == "centre"
    text = STRETCHER_TEXT.replace(
        'frames = ["left_grasp", "right_grasp"]',
        'frames = ["left_grasp", "right_grasp"]\npress_frames = ["chest"]',
    )
    err = _error(text)
    assert err.key == "grasp.press_frames" and "left_grasp" in err.valid
    text = STRETCHER_TEXT.replace(
        'frames = ["left_grasp", "right_grasp"]',
        'frames = ["left_grasp", "right_grasp"]\npress_frames = ["left_grasp", "right_grasp"]',
    )
    assert "at least one frame must hold" in _error(text).problem
    err = _error(
        STRETCHER_TEXT.replace('kind = "stretcher"', 'kind = "stretcher"\nsupports = "wall"')
    )
    assert err.key == "object.supports" and "ends" in err.valid


PUSHES_TEXT = (
    STRETCHER_TEXT.replace("[durations]", "[world]\nfloor_friction = 0.6\n\n[durations]").replace(
        "yaw_deg = 0.0\n\n[grasp]", "yaw_deg = 0.0\nbelieved_mass_kg = 1.6\n\n[grasp]"
    )
    + """
[[pushes]]
time_s = 4.0
duration_s = 0.2
force_n = 40.0
heading_deg = 90.0
[[pushes]]
time_s = 1.0
force_n = 20.0
heading_deg = -90.0
ramp_s = 1.0

[gains.wpg]
predictor = "linear"
impedance.damping_ns_per_m = 40
"""
)


def test_pushes_friction_belief_and_gains_are_read() -> None:
    s = parse_scenario(PUSHES_TEXT, "pushes.toml")
    assert s.floor_friction == 0.6
    assert s.object.controller_mass_kg == 1.6 and s.object.mass_kg == pytest.approx(1.325)
    assert [p.time_s for p in s.pushes] == [1.0, 4.0]  # in time order
    sustained, bump = s.pushes
    assert sustained.duration_s is None and sustained.end_s(s.durations.carry_s) == 19.0
    assert bump.end_s(19.0) == pytest.approx(4.2)
    assert dict(s.gains["wpg"]) == {"predictor": "linear", "impedance.damping_ns_per_m": 40.0}
    short = s.shortened(0.5)
    # a push starts at the scaled time and keeps its duration
    assert [p.time_s for p in short.pushes] == [0.5, 2.0]
    assert short.pushes[1].duration_s == 0.2


@pytest.mark.parametrize(
    ("old", "new", "key"),
    [
        ("force_n = 40.0", "force_n = 900.0", "pushes[0].force_n"),
        ("force_n = 40.0", "force_n = -5.0", "pushes[0].force_n"),
        ("duration_s = 0.2\n", "duration_s = 0.2\nramp_s = 0.5\n", "pushes[0].ramp_s"),
        ("floor_friction = 0.6", "floor_friction = 0.0", "world.floor_friction"),
        ("believed_mass_kg = 1.6", "believed_mass_kg = 0", "object.believed_mass_kg"),
        ("time_s = 1.0\nforce_n", "time_s = 30.0\nforce_n", "pushes[1].time_s"),
        ('predictor = "linear"', "predictor = [1]", "gains.wpg.predictor"),
    ],
)
def test_bad_pushes_friction_belief_and_gains_are_refused(old: str, new: str, key: str) -> None:
    assert old in PUSHES_TEXT
    err = _error(PUSHES_TEXT.replace(old, new))
    assert err.key == key, str(err)
