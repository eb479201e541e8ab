"""The Find handler, driven through ``agent.act`` on real rendered observations.

The agent, its obstacle map, planner and controller are real; observations are rendered by
MuJoCo at 96 x 72 from the smoke scenarios; only the grounder and the reasoner are scripted
(see ``conftest.py``) unless a test uses the real sim-semantic grounder. Each test sets the
belief/state, calls ``agent.act(obs, last)`` and checks the decision: the action, the next
state and the reason.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pytest

from optisight.agent.base import State
from optisight.perception.base import make_grounder
from optisight.types import Action, ActionKind, Detection, Pose

SINGLE = "smoke-single-obstacle-v1"  # 4 x 4 m, exit at (2.0, 4.0) north, box at (2.0, 2.0)
TURN = "smoke-turn-around-v1"  # 3 x 3 m, empty, exit at (1.5, 0.0) south
NORTH, SOUTH = math.pi / 2, -math.pi / 2
SINGLE_FACING_EXIT = Pose(2.0, 0.8, NORTH)
TURN_FACING_EXIT = Pose(1.5, 1.6, SOUTH)
TURN_FACING_WALL = Pose(1.5, 1.6, NORTH)  # the north wall 1.4 m ahead


@pytest.mark.parametrize(
    ("passes", "min_passes", "pans", "fused"),
    [(3, 1, [3.0], 2), (1, 1, [], 1), (3, 3, [3.0, -6.0], 3)],
)
def test_find_fuses_passes_and_goes_to_scan(world, kit, passes, min_passes, pans, fused) -> None:
    obs, det = world.door_detection(SINGLE, SINGLE_FACING_EXIT)
    rig = kit.rig(obs, grounder=kit.Grounder([det]), find_passes=passes, find_min_passes=min_passes)
    rig.agent.belief.state = State.FIND
    decisions = [rig.agent.act(obs, None) for _ in range(len(pans) + 1)]
    *pan, last = decisions
    assert [d.action.signed_turn_deg for d in pan] == pans
    assert all(d.reason == "new view for the next pass" for d in pan)
    assert (last.action, last.next_state, last.reason) == (
        None,
        State.SCAN,
        "target localized in 3D",
    )
    (event,) = rig.of_type("door_target")
    assert event["passes"] == fused
    door = rig.agent.belief.door
    assert np.linalg.norm(door.center_xy - [2.0, 4.0]) < 0.1 and door.normal_xy[1] > 0.99


def test_find_fuses_real_views_from_the_real_grounder(world, kit) -> None:
    sim = world.sim(SINGLE, SINGLE_FACING_EXIT)
    rig = kit.rig(sim.observe(), grounder=make_grounder("sim-semantic"), find_min_passes=3)
    rig.agent.belief.state = State.FIND
    decisions, _ = kit.run(rig, sim, sim.observe(), 5, until=lambda d: d.next_state is State.SCAN)
    assert [d.action.signed_turn_deg for d in decisions[:-1]] == [3.0, -6.0]
    assert decisions[-1].next_state is State.SCAN
    assert np.linalg.norm(rig.agent.belief.door.center_xy - [2.0, 4.0]) < 0.1


def test_find_turns_to_centre_an_off_centre_target(world, kit) -> None:
    pose = Pose(2.0, 0.8, NORTH + math.radians(28.0))
    obs = world.observe(SINGLE, pose)
    rig = kit.rig(obs, grounder=make_grounder("sim-semantic"))
    rig.agent.belief.state = State.FIND
    d = rig.agent.act(obs, None)
    assert d.action.kind is ActionKind.TURN_RIGHT and d.action.amount == pytest.approx(28, abs=4)
    assert d.reason == "bring the whole target into view" and d.next_state is State.FIND


def _flat_panel(kit: Any) -> Detection:
    """A door-like detection on a solid wall (a painting): nothing seen through it."""
    mask = np.zeros((kit.HEIGHT, kit.WIDTH), dtype=bool)
    mask[10:60, 36:60] = True
    return Detection("doorway", 0.9, (36.0, 10.0, 59.0, 59.0), mask=mask, source="scripted")


@pytest.mark.parametrize("case", ["nothing detected", "flat panel"])
def test_find_goes_back_to_search_after_the_passes_fail(world, kit, case) -> None:
    obs = world.observe(TURN, TURN_FACING_WALL)
    dets = [] if case == "nothing detected" else [_flat_panel(kit)]
    rig = kit.rig(obs, grounder=kit.Grounder(dets))
    rig.agent.belief.state = State.FIND
    decisions = [rig.agent.act(obs, None) for _ in range(3)]
    assert [d.action.signed_turn_deg for d in decisions[:2]] == [3.0, -6.0]
    assert (decisions[2].action, decisions[2].next_state) == (None, State.SEARCH)
    assert "not confirmed" in decisions[2].reason
    assert rig.agent.belief.door is None and len(rig.grounder.calls) == 3
    assert len(rig.of_type("grounder_call")) == 3


def test_find_levels_the_camera_first(world, kit) -> None:
    obs = world.observe(SINGLE, SINGLE_FACING_EXIT, tilt_deg=-40.0)
    rig = kit.rig(obs)
    rig.agent.belief.state = State.FIND
    d = rig.agent.act(obs, None)
    assert d.action == Action.tilt(0.0) and "level the camera" in d.reason
    assert rig.grounder.calls == []
