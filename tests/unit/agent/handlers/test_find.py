"""``handlers.find`` called directly: goal offset into localization and fusion, and the Find
constants of AgentConfig, on real MuJoCo frames with the real sim-semantic grounder."""

from __future__ import annotations

import math

import numpy as np
import pytest

from optisight.agent.base import State
from optisight.agent.handlers.find import agree, handle_find
from optisight.perception.base import make_grounder
from optisight.perception.door_target import DoorTarget
from optisight.types import Action, Detection, Pose

SINGLE = "smoke-single-obstacle-v1"  # 4 x 4 m, exit at (2.0, 4.0) north
NORTH = math.pi / 2
FACING_EXIT = Pose(2.0, 0.8, NORTH)


@pytest.mark.parametrize("offset_m", [0.5, 0.8])
def test_goal_offset_reaches_localization_and_fusion(world, kit, offset_m) -> None:
    obs = world.observe(SINGLE, FACING_EXIT)
    grounder = make_grounder("sim-semantic")
    core, events = kit.core(obs, grounder=grounder, goal_offset_m=offset_m, find_passes=1)
    core.belief.state = State.FIND
    d = handle_find(core, obs)
    assert (d.action, d.next_state) == (None, State.SCAN)
    door = core.belief.door
    assert door is not None
    np.testing.assert_allclose(door.goal_xy, door.center_xy + offset_m * door.normal_xy)
    (event,) = [e for e in events if e["type"] == "door_target"]
    np.testing.assert_allclose(event["goal_xy"], door.goal_xy)


@pytest.mark.parametrize("turn_deg", [20.0, 12.0])
def test_a_target_cut_by_the_left_edge_turns_by_find_cut_turn_deg(world, kit, turn_deg) -> None:
    obs = world.observe(SINGLE, FACING_EXIT)
    cut = Detection("doorway", 0.9, (0.0, 10.0, 30.0, 60.0), source="scripted")
    core, _ = kit.core(obs, grounder=kit.Grounder([cut]), find_cut_turn_deg=turn_deg)
    d = handle_find(core, obs)
    assert d.action == Action.turn(turn_deg) and d.reason == "bring the whole target into view"
    assert core.belief.find_pass == 1


@pytest.mark.parametrize(("limit_deg", "centres"), [(25.0, True), (35.0, False)])
def test_an_off_centre_target_is_centred_beyond_find_off_centre_deg(
    world, kit, limit_deg, centres
) -> None:
    obs = world.observe(SINGLE, Pose(2.0, 0.8, NORTH + math.radians(28.0)))
    grounder = make_grounder("sim-semantic")
    core, _ = kit.core(obs, grounder=grounder, find_off_centre_deg=limit_deg)
    d = handle_find(core, obs)
    assert (d.reason == "bring the whole target into view") is centres


def test_an_off_centre_whole_target_is_kept_as_a_pass_when_the_centred_view_loses_it(
    world, kit
) -> None:
    obs = world.observe(SINGLE, Pose(2.0, 0.8, NORTH + math.radians(28.0)))
    truth = make_grounder("sim-semantic")
    seen = {"first": True}

    def once(o):  # the doorway is found in the first view only
        found = truth.detect(o, ["doorway"]) if seen["first"] else []
        seen["first"] = False
        return found

    core, events = kit.core(obs, grounder=kit.Grounder(fn=once), find_passes=3)
    core.belief.state = State.FIND
    d = handle_find(core, obs)
    assert d.reason == "bring the whole target into view"
    assert len(core.belief.find_targets) == 1  # localized before turning
    while d.next_state is State.FIND:
        d = handle_find(core, obs)
    assert d.next_state is State.SCAN and d.reason == "target localized in 3D"
    door = core.belief.door
    assert (
        door is not None
        and abs(door.center_xy[0] - 2.0) < 0.2
        and abs(door.center_xy[1] - 4.0) < 0.2
    )
    assert [e["passes"] for e in events if e["type"] == "door_target"] == [1]


def _target(x_m: float) -> DoorTarget:
    return DoorTarget(
        center_xy=np.array([x_m, 4.0]),
        normal_xy=np.array([0.0, 1.0]),
        goal_xy=np.array([x_m, 4.5]),
        width_m=0.9,
        height_m=2.0,
        confidence=0.8,
        n_inliers=100,
        source="test",
    )


@pytest.mark.parametrize(("tol_m", "agreed"), [(0.2, True), (0.1, False)])
def test_two_passes_agree_within_find_agree_m(tol_m, agreed) -> None:
    assert agree([_target(2.0), _target(2.15)], tol_m) is agreed
    assert not agree([_target(2.0)], tol_m)
