"""Controller settings by dotted name: applied through the receiving parameter set's checks."""

import pytest

from cocarry.run.settings import SettingError, apply_settings, parse_assignment
from cocarry.wbc.controller import WbcParams
from cocarry.wpg.generator import WalkingPatternGenerator
from cocarry.wpg.params import WalkingParams
from cocarry.wpg.predictors import LinearPredictor


def test_nested_values_are_applied_and_the_rest_kept() -> None:
    p = apply_settings(
        WalkingParams(), {"impedance.damping_ns_per_m": 40.0, "predictor": "linear"}, "wpg"
    )
    assert p.impedance.damping_ns_per_m == 40.0 and p.predictor == "linear"
    assert p.impedance.mass_kg == WalkingParams().impedance.mass_kg
    assert p.robot == WalkingParams().robot
    # the generator takes its predictor from the parameters
    assert isinstance(WalkingPatternGenerator(p).predictor, LinearPredictor)


def test_a_weight_tuple_is_set_on_every_axis() -> None:
    p = apply_settings(WbcParams(), {"torso.weight": 3.0}, "wbc")
    assert p.torso.weight == (3.0,) * 6


@pytest.mark.parametrize(
    ("settings", "needle"),
    [
        ({"impedance.damping": 3.0}, "valid: mass_kg, damping_ns_per_m"),
        ({"impedance.damping_ns_per_m": -1.0}, "> 0"),
        ({"predictor": "quadratic"}, "'constant', 'linear'"),
        ({"predictor": 2.0}, "not a name"),
        ({"timing.horizon_samples": 2.5}, "not an integer"),
        ({"impedance": 2.0}, "cannot be set"),
    ],
)
def test_bad_settings_name_the_key_and_the_valid_values(settings, needle) -> None:
    with pytest.raises(SettingError) as err:
        apply_settings(WalkingParams(), settings, "wpg")
    assert needle in str(err.value) and str(err.value).startswith("wpg.")


def test_assignments_parse_numbers_and_names() -> None:
    assert parse_assignment("wpg.predictor=linear") == ("wpg", "predictor", "linear")
    assert parse_assignment("wbc.com.weight = 50") == ("wbc", "com.weight", 50.0)
    for bad in ("predictor=linear", "xyz.a=1", "wpg.a=", "wpg.a=nan"):
        with pytest.raises(SettingError):
            parse_assignment(bad)
