"""Campaign files and the variants drawn from them: the declared envelope, precise errors,
variants that are valid scenarios with the drawn structure, reproducible draws."""

import tomllib

import numpy as np
import pytest

from cocarry.campaign.cli import draw_variants
from cocarry.campaign.spec import CampaignError, load_campaign, parse_campaign
from cocarry.carry.scenario import load_scenario, parse_scenario, shipped_scenario_path

ENVELOPE = load_campaign()


def test_the_shipped_envelope_declares_the_issue_ranges() -> None:
    e = ENVELOPE.envelope()
    assert e["partner_speed_mps"] == {"uniform": [0.03, 0.2]}
    assert e["stops"] == {"integers": [0, 3]}
    assert e["heading_change_deg"] == {"uniform": [-30.0, 30.0]}
    assert e["partner_damping_n_s_per_m"] == {"uniform": [30.0, 120.0]}
    assert e["object_mass_scale"] == {"uniform": [0.5, 1.5]}
    assert e["mass_belief_error"] == {"uniform": [-0.2, 0.2]}
    assert e["sustained_force_n"] == {"uniform": [0.0, 30.0]}
    assert e["push_force_n"] == {"value": [40.0]} and e["push_duration_s"] == {"value": [0.2]}


TEXT = """
name = "t"
walk_s = 10.0
[parameters.partner_speed_mps]
uniform = [0.05, 0.1]
[parameters.stops]
integers = [1, 2]
"""


@pytest.mark.parametrize(
    ("old", "new", "key"),
    [
        ("partner_speed_mps]", "partner_sped_mps]", "parameters.partner_sped_mps"),
        ("[0.05, 0.1]", "[0.05, 3.0]", "parameters.partner_speed_mps.uniform[1]"),
        ("[0.05, 0.1]", "[0.1, 0.05]", "parameters.partner_speed_mps.uniform"),
        ("integers = [1, 2]", "integers = [1.5, 2]", "parameters.stops.integers[0]"),
        ("integers = [1, 2]", "gauss = [1, 2]", "parameters.stops.gauss"),
        ("uniform = [0.05, 0.1]", "integers = [0, 0]", "parameters.partner_speed_mps.integers"),
        ("walk_s = 10.0", "walk_s = 1e9", "walk_s"),
        ("walk_s = 10.0", "walk_s = 10.0\ncolour = 1", "colour"),
    ],
)
def test_bad_campaign_files_name_the_key(old: str, new: str, key: str) -> None:
    with pytest.raises(CampaignError) as err:
        parse_campaign(TEXT.replace(old, new), "c.toml")
    assert err.value.key == key and "c.toml" in str(err.value)


def test_draws_stay_in_their_distributions() -> None:
    spec = parse_campaign(TEXT)
    for i in range(50):
        v = spec.draw(np.random.default_rng(i))
        assert 0.05 <= v["partner_speed_mps"] <= 0.1 and v["stops"] in (1.0, 2.0)


def test_a_follower_variant_has_the_drawn_path_and_is_a_valid_scenario() -> None:
    values = {
        "partner_speed_mps": 0.15,
        "stops": 2,
        "stop_duration_s": 1.5,
        "heading_change_deg": 20.0,
        "partner_damping_n_s_per_m": 40.0,
        "object_mass_scale": 1.5,
        "mass_belief_error": -0.2,
        "sustained_force_n": 10.0,
        "sustained_force_side": -1,
        "push_force_n": 40.0,
        "push_heading_deg": 45.0,
        "push_duration_s": 0.2,
        "push_time_fraction": 0.5,
        "floor_friction": 0.7,
    }
    from cocarry.campaign.variants import variant_toml

    data = tomllib.loads(shipped_scenario_path("stretcher").read_text())
    s = parse_scenario(variant_toml(data, "v", "d", values, 12.0), "v.toml")
    walking = [p for p in s.human.path if p.speed_mps > 0]
    stops = [p for p in s.human.path[:-1] if p.speed_mps == 0]
    assert [p.heading_deg for p in walking] == [0.0, 20.0, 0.0]
    assert sum(p.duration_s for p in walking) == pytest.approx(12.0)
    assert [p.duration_s for p in stops] == [1.5, 1.5]
    assert s.human.path[-1].speed_mps == 0.0  # the family's final stop is kept
    assert all(p.speed_mps == 0.15 for p in walking)
    assert s.human.admittance_damping_n_s_per_m == 40.0
    nominal = load_scenario("stretcher").object.mass_kg
    assert s.object.mass_kg == pytest.approx(1.5 * nominal)
    assert s.object.controller_mass_kg == pytest.approx(0.8 * 1.5 * nominal)
    assert s.floor_friction == 0.7
    sustained, push = s.pushes
    assert sustained.heading_deg == -90.0 and sustained.duration_s is None
    assert push.time_s == pytest.approx(0.5 * s.durations.carry_s)
    # the carry time keeps its distance to the walk's end (the shipped file: 2 s after it)
    assert s.durations.carry_s == pytest.approx(12.0 + 3.0 + 2.0)


def test_a_role_switch_variant_switches_where_the_family_does() -> None:
    """Shipped: the human walks 20 s, the switch at 19.5 s, the leader's path starts at 20 s."""
    from cocarry.campaign.variants import variant_toml

    data = tomllib.loads(shipped_scenario_path("role-switch").read_text())
    values = {"partner_speed_mps": 0.1, "stops": 0, "heading_change_deg": 0.0}
    s = parse_scenario(variant_toml(data, "v", "d", values, 10.0), "v.toml")
    assert s.role.switches[0].time_s == pytest.approx(9.75)
    assert s.leader_path[0].speed_mps == 0.0
    assert s.leader_path[0].duration_s == pytest.approx(10.0)
    assert s.leader_path[1].speed_mps == 0.02  # the backward lead itself is unchanged


def test_variants_are_reproducible_and_independent_of_the_number_of_runs() -> None:
    a = draw_variants(ENVELOPE, ["table", "bucket"], 4, 7, True, {})
    b = draw_variants(ENVELOPE, ["table", "bucket"], 6, 7, True, {})
    c = draw_variants(ENVELOPE, ["table", "bucket"], 4, 8, True, {})
    assert [v.toml for v in a] == [v.toml for v in b[:4]]
    assert [v.family for v in b] == ["table", "bucket"] * 3
    assert a[0].toml != c[0].toml
    for v in a:
        s = parse_scenario(v.toml, v.name)
        assert s.name == v.name
        assert v.seed == int(v.values["noise_seed"])


def test_settings_reach_the_variant_files() -> None:
    settings = {"wpg": {"predictor": "linear", "impedance.damping_ns_per_m": 40.0}, "wbc": {}}
    (v,) = draw_variants(ENVELOPE, ["stretcher"], 1, 0, True, settings)
    s = parse_scenario(v.toml, v.name)
    assert dict(s.gains["wpg"]) == settings["wpg"]


@pytest.mark.parametrize("name", ["stretcher", "role-switch", "sustained-force", "shoulder-box"])
def test_short_data_is_the_short_scenario(name: str) -> None:
    """The TOML-level short version equals Scenario.shortened (the variants of a --short
    campaign start from it)."""
    import dataclasses

    from cocarry.campaign.variants import shortened_data

    data = tomllib.loads(shipped_scenario_path(name).read_text())
    text = __import__("tomli_w").dumps(shortened_data(data))
    from_data = parse_scenario(text, "x")
    shipped = load_scenario(name, short=True)
    assert dataclasses.replace(from_data, name=shipped.name, source="x") == dataclasses.replace(
        shipped, source="x"
    )
