"""Controller settings by dotted name: applied through the receiving parameter set's checks."""

import dataclasses
from pathlib import Path

import pytest

from cocarry.carry.scenario import shipped_scenario_path
from cocarry.cli import main
from cocarry.robot import get_description, load_robot, robot_names
from cocarry.run.runner import walking_params
from cocarry.run.settings import SettingError, apply_settings, parse_assignment, robot_settings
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


@pytest.mark.parametrize("name", robot_names())
def test_each_robot_walks_with_its_own_parameters_and_a_zmp_band_its_soles_allow(
    name: str,
) -> None:
    """A robot's own settings (its description) reach the walking MPC, and the ZMP box
    they leave inside each sole is at least a quarter of the sole each way (Talos's
    defaults on the G1's 7 cm sole would leave 1 cm)."""
    robot = load_robot(name)
    params = walking_params(robot)
    for key, value in robot.description.controller_settings.get("wpg", {}).items():
        field = params
        for part in key.split("."):
            field = getattr(field, part)
        assert field == value, key
    p = params.robot
    assert p.sole_width_m - 2.0 * p.zmp_margin_y_m >= 0.25 * p.sole_width_m
    assert p.sole_length_m - 2.0 * p.zmp_margin_x_m >= 0.25 * p.sole_length_m
    # a step forward is shorter than the leg: at most 0.3 x the CoM height
    assert p.step_length_max_m <= 0.3 * p.com_height_m


def test_a_description_naming_an_unknown_controller_is_refused() -> None:
    bad = dataclasses.replace(get_description("g1"), controller_settings={"mpc": {"a": 1.0}})
    with pytest.raises(SettingError) as err:
        robot_settings(bad, "wpg")
    assert "'mpc'" in str(err.value) and "wpg, wbc" in str(err.value)


@pytest.mark.parametrize(
    "order",
    [("feet_distance_m", "feet_distance_min_m"), ("feet_distance_min_m", "feet_distance_m")],
)
def test_the_fields_of_one_parameter_set_are_set_together_in_any_order(order) -> None:
    """Each field is validated against the others once all are set: a feet distance
    below the robot's minimum is accepted with the new minimum named after it."""
    values = {"feet_distance_m": 0.20, "feet_distance_min_m": 0.18}
    params = walking_params(load_robot("g1"))  # its own minimum: 0.213 m
    assert params.robot.feet_distance_min_m > 0.20
    settings = {f"robot.{name}": values[name] for name in order}
    robot = apply_settings(params, settings, "wpg").robot
    assert (robot.feet_distance_m, robot.feet_distance_min_m) == (0.20, 0.18)
    with pytest.raises(SettingError, match=r"wpg\.robot\.feet_distance_m = 0\.2: .*feet_distance"):
        apply_settings(params, {"robot.feet_distance_m": 0.20}, "wpg")


def test_a_setting_the_robot_refuses_is_refused_before_the_run(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """A setting valid for the defaults but not for the chosen robot (the G1's feet stand
    at least 0.21 m apart) is refused in one line before anything runs; set with a new
    minimum, in either order, it is accepted (checked, not run: see test_settings)."""
    path = tmp_path / "narrow.toml"
    stretcher = shipped_scenario_path("stretcher").read_text(encoding="utf-8")
    path.write_text(stretcher + '\n[gains.wpg]\n"robot.feet_distance_m" = 0.2\n')
    code = main(["run", str(path), "--robot", "g1", "--short", "--out", str(tmp_path / "out")])
    captured = capsys.readouterr()
    lines = [line for line in captured.err.splitlines() if line.strip()]
    assert code == 2, captured.err
    assert len(lines) == 1 and "Traceback" not in captured.err, captured.err
    assert "gains.wpg.robot.feet_distance_m" in lines[0] and "0.213" in lines[0], lines[0]
    assert not (tmp_path / "out" / "summary.json").exists()  # (checked after feasibility)
