"""Bad setups fail at construction with errors naming the value."""

import numpy as np
import pytest

from cocarry.errors import InvalidValueError, UnknownNameError
from cocarry.wpg import RobotParams, TimingParams, WalkingParams, WalkingPatternGenerator
from cocarry.wpg.roles import Role


@pytest.mark.parametrize(
    ("kwargs", "name"),
    [
        ({"com_height_m": 0.0}, "com_height_m"),
        ({"com_height_m": -0.9}, "com_height_m"),
        ({"step_length_min_m": 0.3, "step_length_max_m": 0.2}, "step_length_min_m"),
        ({"feet_distance_min_m": 0.3, "feet_distance_max_m": 0.2}, "feet_distance_min_m"),
        ({"zmp_margin_x_m": 0.12}, "zmp_margin_x_m"),
        ({"mass_kg": 0.0}, "mass_kg"),
        ({"feet_distance_m": 0.5}, "feet_distance_m"),
    ],
)
def test_bad_robot_parameters_raise_naming_the_field(kwargs: dict, name: str) -> None:
    with pytest.raises(InvalidValueError) as err:
        RobotParams(**kwargs)
    assert name in str(err.value)


def test_bad_timing_raises() -> None:
    with pytest.raises(InvalidValueError, match="single_support_s"):
        TimingParams(single_support_s=0.75)
    with pytest.raises(InvalidValueError, match="sample_period_s"):
        TimingParams(sample_period_s=0.0123)
    with pytest.raises(InvalidValueError, match="horizon_samples"):
        TimingParams(horizon_samples=1)


def test_roles_are_validated() -> None:
    with pytest.raises(UnknownNameError) as err:
        Role.make("boss")
    assert "follower" in str(err.value) and "blend" in str(err.value)
    with pytest.raises(InvalidValueError, match="leader_weight"):
        Role.make("blend", 1.5)
    with pytest.raises(InvalidValueError, match="path"):
        WalkingPatternGenerator(WalkingParams(), role="leader")  # no path to lead along


def test_the_braking_damping_acts_only_where_the_force_opposes_the_velocity() -> None:
    from cocarry.wpg.params import Impedance

    imp = Impedance(mass_kg=30.0, damping_ns_per_m=4.0, braking_damping_ns_per_m=60.0)
    damping = imp.damping_per_axis(np.array([-2.0, 1.0]), np.array([0.1, 0.05]))
    assert damping.tolist() == [60.0, 4.0]  # x brakes, y pushes along
    off = Impedance(mass_kg=30.0, damping_ns_per_m=4.0)
    assert off.damping_per_axis(np.array([-2.0, 1.0]), np.array([0.1, 0.05])).tolist() == [
        4.0,
        4.0,
    ]
    with pytest.raises(ValueError, match="braking_damping_ns_per_m"):
        Impedance(braking_damping_ns_per_m=-1.0)
