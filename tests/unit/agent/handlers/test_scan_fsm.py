"""The Scan handler, driven through ``agent.act`` on real rendered observations.

The agent, its obstacle map, planner and controller are real; observations are rendered by
MuJoCo at 96 x 72 from the smoke scenarios; only the grounder and the reasoner are scripted
(see ``conftest.py``) unless a test uses the real sim-semantic grounder. Each test sets the
belief/state, calls ``agent.act(obs, last)`` and checks the decision: the action, the next
state and the reason.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from optisight.agent.base import State
from optisight.types import Action, Pose

SINGLE = "smoke-single-obstacle-v1"  # 4 x 4 m, exit at (2.0, 4.0) north, box at (2.0, 2.0)
TURN = "smoke-turn-around-v1"  # 3 x 3 m, empty, exit at (1.5, 0.0) south
NORTH, SOUTH = math.pi / 2, -math.pi / 2
SINGLE_FACING_EXIT = Pose(2.0, 0.8, NORTH)
TURN_FACING_EXIT = Pose(1.5, 1.6, SOUTH)
TURN_FACING_WALL = Pose(1.5, 1.6, NORTH)  # the north wall 1.4 m ahead


@pytest.mark.parametrize(
    ("scenario", "pose", "kind", "words"),
    [
        (TURN, TURN_FACING_EXIT, "direct", "direct path"),
        (SINGLE, SINGLE_FACING_EXIT, "bypass", "bypass around obstacles"),
    ],
)
def test_scan_tilts_down_first_then_plans(world, kit, scenario, pose, kind, words) -> None:
    door = world.door(scenario, pose)
    sim = world.sim(scenario, pose)
    rig = kit.rig(sim.observe())
    rig.agent.belief.state, rig.agent.belief.door = State.SCAN, door
    (tilt, plan, after), _ = kit.run(rig, sim, sim.observe(), 3)
    assert tilt.action == Action.tilt(-40.0) and "tilt down" in tilt.reason
    assert (plan.action, plan.state, plan.next_state) == (None, State.SCAN, State.NAVIGATE)
    assert words in plan.reason
    (event,) = rig.of_type("plan")
    assert event["kind"] == kind
    end = np.asarray(event["waypoints_xy"][-1])
    assert np.dot(end - door.center_xy, door.normal_xy) > 0.5  # the route leads out
    if kind == "direct":
        assert after.action == Action.tilt(0.0) and "restore the camera" in after.reason
    else:
        assert after.action.is_motion and "steer to waypoint" in after.reason
    assert after.state is State.NAVIGATE


def test_scan_without_a_target_goes_back_to_search(world, kit) -> None:
    obs = world.observe(TURN, TURN_FACING_EXIT, tilt_deg=-40.0)
    rig = kit.rig(obs)
    rig.agent.belief.state = State.SCAN
    d = rig.agent.act(obs, None)
    assert (d.action, d.next_state, d.reason) == (None, State.SEARCH, "no target to plan for")
