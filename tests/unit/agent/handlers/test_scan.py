"""``handlers.scan`` called directly: the route's shape constants and the blocked-route rule,
on real MuJoCo frames with the real planner and the exit localized by the real grounder."""

from __future__ import annotations

import math

import numpy as np
import pytest

from optisight.agent.base import State
from optisight.agent.belief import route_signature
from optisight.agent.handlers.scan import handle_scan, plan_route
from optisight.errors import PlanningError
from optisight.types import Action, Pose

TURN = "smoke-turn-around-v1"  # 3 x 3 m, empty, exit at (1.5, 0.0) south
SOUTH = -math.pi / 2
FACING_EXIT = Pose(1.5, 1.6, SOUTH)


@pytest.mark.parametrize(("beyond_m", "buffer_m"), [(0.1, 0.15), (0.4, 0.0)])
def test_the_route_ends_beyond_the_goal(world, kit, beyond_m, buffer_m) -> None:
    door = world.door(TURN, FACING_EXIT)
    obs = world.observe(TURN, FACING_EXIT, tilt_deg=-40.0)
    core, _ = kit.core(obs, route_beyond_goal_m=beyond_m, success_buffer_m=buffer_m)
    plan = plan_route(core, door, obs)
    assert np.linalg.norm(plan.waypoints_xy - door.center_xy, axis=1).min() < 1e-9
    expected = door.goal_xy + (beyond_m + buffer_m) * door.normal_xy
    np.testing.assert_allclose(plan.waypoints_xy[-1], expected)


@pytest.mark.parametrize("came_through", [True, False])
def test_beyond_the_threshold_the_route_goes_on_not_back(world, kit, came_through) -> None:
    """Through the opening already (a re-scan 0.3 m past it): on to beyond the goal; past
    the line without having come through the opening: back to its centre first."""
    door = world.door(TURN, FACING_EXIT)
    past = Pose(1.5, door.center_xy[1] - 0.3, SOUTH)
    obs = world.observe(TURN, past, tilt_deg=-40.0)
    core, _ = kit.core(obs)
    if came_through:
        core.belief.trail = [np.array([1.5, 1.0]), obs.pose.xy.copy()]
    plan = plan_route(core, door, obs)
    ahead = (plan.waypoints_xy - obs.pose.xy) @ door.normal_xy
    beyond_m = core.config.route_beyond_goal_m + core.config.success_buffer_m
    np.testing.assert_allclose(plan.waypoints_xy[-1], door.goal_xy + beyond_m * door.normal_xy)
    assert bool(np.all(ahead > 0.0)) is came_through


def test_a_route_that_was_blocked_is_not_planned_again(world, kit) -> None:
    door = world.door(TURN, FACING_EXIT)
    obs = world.observe(TURN, FACING_EXIT, tilt_deg=-40.0)
    core, _ = kit.core(obs)
    plan = plan_route(core, door, obs)
    core.belief.blocked_routes.append(route_signature(plan.waypoints_xy, 0.25))
    with pytest.raises(PlanningError, match="already blocked"):
        plan_route(core, door, obs)
    core.belief.state, core.belief.door = State.SCAN, door
    d = handle_scan(core, obs)
    assert (d.next_state, d.action) == (State.RECOVER, None)
    assert d.reason.startswith("invalid path") and core.belief.margin_scale == 0.6


@pytest.mark.parametrize(("tolerance_rad", "tilts"), [(1e-6, True), (0.2, False)])
def test_scan_tilts_unless_within_the_tilt_tolerance(world, kit, tolerance_rad, tilts) -> None:
    door = world.door(TURN, FACING_EXIT)
    obs = world.observe(TURN, FACING_EXIT, tilt_deg=-35.0)  # 5 deg (0.087 rad) short of -40
    core, _ = kit.core(obs, tilt_tolerance_rad=tolerance_rad)
    core.belief.state, core.belief.door = State.SCAN, door
    d = handle_scan(core, obs)
    assert (d.action == Action.tilt(-40.0)) is tilts
    assert (d.next_state is State.NAVIGATE) is not tilts
