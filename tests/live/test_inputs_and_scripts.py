"""Live mode's inputs: the key table, the walking intention, scripts, and the drag path."""

import math

import glfw
import mujoco
import numpy as np
import pytest

from cocarry.carry.scenario import EVENTS, ScenarioError, load_scenario
from cocarry.live.drag import Drag, apply_perturbation, set_perturbation
from cocarry.live.inputs import (
    BINDINGS,
    FSM_ACTIONS,
    SPEED_DEFAULT_MPS,
    SPEED_MAX_MPS,
    TURN_STEP_DEG,
    Intention,
    action_for_key,
)
from cocarry.live.script import load_script, parse_script
from cocarry.run.runner import build_world


def test_key_codes_are_glfw_codes_and_unique() -> None:
    names = {"Up": "UP", "Down": "DOWN", "Left": "LEFT", "Right": "RIGHT", "Home": "HOME"}
    names |= {"End": "END", "=": "EQUAL", "-": "MINUS", "Enter": "ENTER"}
    for b in BINDINGS:
        assert b.code == getattr(glfw, f"KEY_{names.get(b.key, b.key)}"), b
        assert action_for_key(b.code) == b.action
    assert len({b.code for b in BINDINGS}) == len(BINDINGS)
    assert len({b.action for b in BINDINGS}) == len(BINDINGS)
    # the FSM events the issue asks for; the walking stop is "stand", not the FSM's stop
    assert set(FSM_ACTIONS) == {"start", "place", "lead", "follow"} <= set(EVENTS)
    assert action_for_key(glfw.KEY_A) is None  # letters are the viewer's


def test_intention_walks_turns_and_keeps_its_pace_in_range() -> None:
    i = Intention()
    assert np.allclose(i.v_world_mps(), 0.0)
    assert i.apply("forward") is None
    assert np.allclose(i.v_world_mps(), [SPEED_DEFAULT_MPS, 0.0])
    i.apply("left")
    assert np.allclose(i.v_world_mps(), [0.0, SPEED_DEFAULT_MPS])
    i.apply("forward")
    i.apply("turn_left")
    angle = math.radians(TURN_STEP_DEG)
    expected = SPEED_DEFAULT_MPS * np.array([math.cos(angle), math.sin(angle)])
    assert np.allclose(i.v_world_mps(), expected)
    for _ in range(20):
        i.apply("faster")
    assert i.speed_mps == SPEED_MAX_MPS
    i.apply("stand")
    assert np.allclose(i.v_world_mps(), 0.0)
    assert i.apply("place") == "place"


def test_the_demo_script_walks_stops_turns_walks_on_and_places() -> None:
    script = load_script("demo")
    actions = [i.action for i in script.inputs]
    assert actions[0] == "forward" and actions[-1] == "place"
    assert "stand" in actions and "turn_left" in actions
    assert actions.index("turn_left") < len(actions) - 1 - actions[::-1].index("forward")


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("[[inputs]]\ntime_s = 1.0\naction = 'jump'", "inputs[0].action: unknown name 'jump'"),
        ("[[inputs]]\ntime_s = -1.0\naction = 'forward'", "inputs[0].time_s: -1.0 is out of range"),
        ("[[inputs]]\ntime_s = 1.0\naction = 'forward'\nspeed = 2", "inputs[0].speed: unknown key"),
        (
            "[[inputs]]\ntime_s = 1\naction = 'drag'\nbody = 'robot'\noffset_m = [0, 0, 0]\n"
            "duration_s = 1",
            "inputs[0].body: unknown name 'robot'; valid: object, human_hand",
        ),
        (
            "[[inputs]]\ntime_s = 1\naction = 'drag'\nbody = 'object'\noffset_m = [0, 0]\n"
            "duration_s = 1",
            "inputs[0].offset_m: wrong type",
        ),
        ("description = 'nothing'", "keys.toml: inputs: missing field"),
        ("[[inputs]\n", "keys.toml: <top level>: not valid TOML"),
    ],
)
def test_bad_scripts_are_refused_naming_the_file_and_key(text: str, message: str) -> None:
    with pytest.raises(ScenarioError) as err:
        parse_script(text, "keys.toml")
    assert message in str(err.value)
    assert str(err.value).startswith("keys.toml: ")


def test_an_unknown_script_lists_the_shipped_ones() -> None:
    with pytest.raises(ScenarioError, match=r"no such script.*valid: demo"):
        load_script("walkabout")


def test_a_scripted_drag_is_the_viewers_spring_on_the_object_and_moves_the_hand() -> None:
    world = build_world(load_scenario("stretcher", short=True), "talos")
    assert world.human is not None
    pert = mujoco.MjvPerturb()
    set_perturbation(world, Drag("object", (0.0, 0.1, 0.0)), pert)
    apply_perturbation(world, pert, None)
    mass = world.object_spec.mass_kg if world.object_spec is not None else 0.0
    stiffness = world.model.vis.map.stiffness
    assert np.allclose(world.drag_wrench[:3], [0.0, stiffness * mass * 0.1, 0.0], atol=1e-6)
    assert np.allclose(world.data.xfrc_applied, 0.0)  # computed aside, the data untouched
    # the world adds it to the partner's force at every physics step
    world.step()
    b = world.model.body("object").id
    assert world.data.xfrc_applied[b, 1] == pytest.approx(
        world.human.force_on_object_n[1] + world.drag_wrench[1]
    )
    set_perturbation(world, Drag("human_hand", (0.0, 0.0, 0.05)), pert)
    apply_perturbation(world, pert, None)
    assert np.allclose(world.drag_wrench, 0.0)
    assert np.allclose(world.human.hand_drag_m, [0.0, 0.0, 0.05])
    pert.active = 0
    apply_perturbation(world, pert, None)
    assert np.allclose(world.human.hand_drag_m, 0.0)


def test_a_steered_partner_waits_for_its_start_then_walks_as_steered() -> None:
    world = build_world(load_scenario("stretcher", short=True), "talos")
    human = world.human
    assert human is not None
    human.steer((0.1, 0.05))
    assert np.allclose(human.intent(0.0), 0.0)  # not started (the carry starts it)
    human.start(1.0)
    assert np.allclose(human.intent(1.5), [0.1, 0.05])
    with pytest.raises(ValueError, match="steer"):
        human.steer((float("nan"), 0.0))
