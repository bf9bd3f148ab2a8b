"""Robot description files: the shipped ones load, bad ones are refused by key."""

from __future__ import annotations

import math
import tomllib
from pathlib import Path

import pytest

from cocarry.robot import get_description, robot_names
from cocarry.robot.files import RobotFileError, description_from_toml, load_description
from cocarry.robot.robots import DESCRIPTIONS_DIR


def _talos() -> dict:
    return tomllib.loads((DESCRIPTIONS_DIR / "talos.toml").read_text())


def test_every_shipped_file_is_a_registered_robot() -> None:
    assert robot_names() == ["g1", "romeo", "talos"]
    for name in robot_names():
        assert get_description(name).name == name


def test_frame_angles_are_read_in_degrees() -> None:
    chest = get_description("talos").surfaces["chest"]
    assert chest.rpy_rad == (0.0, 0.5 * math.pi, 0.0)
    assert get_description("g1").hands["left"].grasp.rpy_rad == (0.0, -0.5 * math.pi, 0.0)


@pytest.mark.parametrize(
    ("edit", "key", "says"),
    [
        (lambda d: d.update(armature=0.1), "armature", "unknown key"),
        (lambda d: d.pop("urdf"), "urdf", "missing"),
        (lambda d: d["feet"].pop("right"), "feet.right", "missing"),
        (lambda d: d["feet"]["left"].update(width_m="wide"), "feet.left.width_m", "number"),
        (lambda d: d["hands"]["left"]["grasp"].update(xyz_m=[0.0, 0.1]), "xyz_m", "3 numbers"),
        (lambda d: d["hands"]["left"]["grasp"].update(rpy_rad=[0, 0, 0]), "rpy_rad", "rpy_deg"),
        (lambda d: d["gains"][0].update(kp=-1.0), "gains[0].kp", ">= 0.0"),
        (lambda d: d.update(gains=[]), "gains", "non-empty"),
        (lambda d: d.update(armature_kg_m2=float("nan")), "armature_kg_m2", "finite"),
        (
            lambda d: d["feet"]["left"].update(contact_time_constant_s="stiff"),
            "feet.left.contact_time_constant_s",
            "number",
        ),
    ],
)
def test_a_bad_file_is_refused_naming_the_key(edit, key: str, says: str) -> None:
    data = _talos()
    edit(data)
    with pytest.raises(RobotFileError) as err:
        description_from_toml(data, "my_robot.toml")
    message = str(err.value)
    assert message.startswith("my_robot.toml: ") and key in message and says in message


def test_a_file_that_is_not_toml_names_itself(tmp_path: Path) -> None:
    path = tmp_path / "broken.toml"
    path.write_text("name = \n")
    with pytest.raises(RobotFileError, match=r"broken\.toml.*not valid TOML"):
        load_description(path)


def test_the_hold_position_is_optional_and_a_demo_refuses_a_robot_without_one() -> None:
    import dataclasses

    from cocarry.errors import CocarryError
    from cocarry.robot import load_robot
    from cocarry.sim.scenes import hold_position_m

    assert get_description("talos").hold_object_position_m == (0.55, 0.0, 0.95)
    data = _talos()
    data.pop("hold_object_position_m")
    assert description_from_toml(data, "my_robot.toml").hold_object_position_m is None
    robot = load_robot("g1")
    assert hold_position_m(robot) == (0.45, 0.0, 0.85)
    bare = dataclasses.replace(robot.description, hold_object_position_m=None)
    with pytest.raises(CocarryError, match="hold_object_position_m"):
        hold_position_m(type("Robot", (), {"description": bare})())


def test_a_foot_contact_time_constant_out_of_range_is_refused() -> None:
    from cocarry.errors import InvalidValueError

    data = _talos()
    data["feet"]["left"]["contact_time_constant_s"] = 0.001
    with pytest.raises(
        InvalidValueError, match=r"feet\.left\.contact_time_constant_s.*0\.002-0\.1 s"
    ):
        description_from_toml(data, "my_robot.toml")
    data["feet"]["left"]["contact_time_constant_s"] = 0.01
    assert description_from_toml(data, "my_robot.toml").feet["left"].contact_time_constant_s == 0.01
    assert get_description("talos").feet["left"].contact_time_constant_s is None
