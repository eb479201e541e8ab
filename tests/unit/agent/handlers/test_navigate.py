"""``handlers.navigate`` called directly: pushing on past exhausted waypoints and the typed
revalidation flags, on real MuJoCo frames with the real map, planner and controller."""

from __future__ import annotations

import math

import numpy as np
import pytest

from optisight.agent.base import State
from optisight.agent.handlers.navigate import handle_navigate, path_still_clear
from optisight.types import Pose

TURN = "smoke-turn-around-v1"  # 3 x 3 m, empty, exit at (1.5, 0.0) south
SOUTH = -math.pi / 2
FACING_EXIT = Pose(1.5, 1.6, SOUTH)


@pytest.mark.parametrize("push_m", [0.3, 0.7])
def test_exhausted_waypoints_push_on_beyond_the_goal(world, kit, push_m) -> None:
    door = world.door(TURN, FACING_EXIT)
    obs = world.observe(TURN, FACING_EXIT)
    core, _ = kit.core(obs, push_on_m=push_m)
    core.belief.state, core.belief.door = State.NAVIGATE, door
    core.follower = core.new_follower(np.asarray([obs.pose.xy]), obs)  # reached at once
    d = handle_navigate(core, obs)
    assert d.state is State.NAVIGATE and d.action is not None and d.action.is_motion
    assert core.follower is not None
    np.testing.assert_allclose(core.follower.current, door.goal_xy + push_m * door.normal_xy)


def test_a_plan_is_revalidated_only_when_checkable_and_the_map_changed(world, kit) -> None:
    door = world.door(TURN, FACING_EXIT)
    obs = world.observe(TURN, FACING_EXIT)
    core, _ = kit.core(obs)
    b = core.belief
    b.door = door
    approach = door.center_xy - 0.6 * door.normal_xy  # 1.0 m ahead; checked (before the jambs)
    core.follower = core.new_follower(np.asarray([approach, door.center_xy]), obs)
    assert path_still_clear(core, obs) and b.plan_map_version is None  # not checkable
    b.plan_checkable = True
    assert path_still_clear(core, obs) and b.plan_map_version == core.map.version
    version = core.map.version
    core.map.mark_obstacle(obs.pose.xy + 0.6 * door.normal_xy, 0.1)  # on the way there
    assert core.map.version != version
    assert not path_still_clear(core, obs)  # the new obstacle blocks the revalidated route
    assert b.plan_map_version == core.map.version
