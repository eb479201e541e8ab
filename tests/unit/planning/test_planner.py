"""WaypointPlanner on maps built with the map's own marking API."""

from __future__ import annotations

import numpy as np
import pytest

from optisight.errors import PlanningError
from optisight.mapping import ObstacleMap
from optisight.planning import (
    PlannerConfig,
    WaypointPlanner,
    first_blocked,
    path_is_clear,
    polyline_samples,
)

RES = 0.05


def empty_map() -> ObstacleMap:
    return ObstacleMap(center_xy=(0.0, 0.0))


def mark_box(m: ObstacleMap, x0: float, y0: float, x1: float, y1: float, structure=False) -> None:
    """Fill a rectangle with occupied cells."""
    for x in np.arange(x0, x1 + 1e-9, RES / 2):
        for y in np.arange(y0, y1 + 1e-9, RES / 2):
            m.mark_obstacle((x, y), 0.0, structure=structure)


def mark_wall(m: ObstacleMap, x: float, y0: float, y1: float, gaps=()) -> None:
    """A vertical wall (structure) at ``x`` from ``y0`` to ``y1`` with ``(lo, hi)`` gaps."""
    for y in np.arange(y0, y1 + 1e-9, RES / 2):
        if not any(lo <= y <= hi for lo, hi in gaps):
            m.mark_obstacle((x, y), 0.0, wall=True)
            m.mark_obstacle((x + RES, y), 0.0, wall=True)


def dense(points: np.ndarray) -> np.ndarray:
    return polyline_samples(points, RES / 10)[0]


def assert_spacing_and_goal(plan, goal, spacing=0.5) -> None:
    steps = np.linalg.norm(np.diff(plan.path_xy, axis=0), axis=1)
    assert steps.max() <= spacing + 1e-9
    np.testing.assert_allclose(plan.waypoints_xy[-1], goal)


def test_direct_when_the_corridor_is_clear():
    m = empty_map()
    mark_box(m, 1.0, 1.5, 1.5, 2.0)  # off to the side: 1.5 m from the corridor
    plan = WaypointPlanner().plan((0.0, 0.0), (3.0, 0.2), m)
    assert plan.kind == "direct" and plan.blocked_by is None
    assert_spacing_and_goal(plan, (3.0, 0.2))
    assert plan.length_m == pytest.approx(np.hypot(3.0, 0.2))
    assert len(plan.waypoints_xy) == 7
    assert plan.min_furniture_clearance_m > 1.3


def test_bypass_when_blocked_keeps_the_margin_in_the_map():
    m = empty_map()
    mark_box(m, 1.3, -0.4, 1.7, 0.4)
    plan = WaypointPlanner().plan((0.0, 0.0), (3.0, 0.0), m)
    assert plan.kind == "bypass"
    assert plan.blocked_by is not None and plan.blocked_by.kind == "furniture"
    assert 0.0 < plan.blocked_by.distance_m < 1.3
    assert_spacing_and_goal(plan, (3.0, 0.0))
    clearance = m.sample(m.clearance_m("obstacle"), dense(plan.path_xy))
    assert clearance.min() >= m.config.obstacle_inflation_m - 1e-9
    assert plan.min_furniture_clearance_m >= m.config.obstacle_inflation_m - 1e-9
    assert path_is_clear(plan.path_xy, m)
    # It bends around, but not absurdly far.
    assert 3.0 < plan.length_m < 4.6


@pytest.mark.parametrize("seed", range(6))
def test_simplification_never_cuts_through_inflated_cells(seed):
    rng = np.random.default_rng(seed)
    m = empty_map()
    for _ in range(7):
        x, y = rng.uniform(-2.5, 2.5, size=2)
        w, h = rng.uniform(0.1, 0.6, size=2)
        mark_box(m, x, y, x + w, y + h)
    start, goal = np.array([-3.5, -3.0]), np.array([3.5, 3.2])
    plan = WaypointPlanner().plan(start, goal, m)
    pts = dense(plan.path_xy if not plan.start_snapped else plan.waypoints_xy)
    assert not m.sample(m.inflated, pts).any()
    assert_spacing_and_goal(plan, plan.waypoints_xy[-1])


def test_doorway_of_0_8_m_is_passable_but_a_furniture_gap_is_not():
    m = empty_map()
    mark_wall(m, 1.0, -3.0, 3.0, gaps=[(-0.4, 0.4)])
    plan = WaypointPlanner().plan((0.0, 1.5), (2.5, 1.0), m)
    assert plan.kind == "bypass" and plan.blocked_by.kind == "wall"
    crossing = dense(plan.path_xy)
    at_wall = crossing[np.abs(crossing[:, 0] - 1.0) < RES]
    assert np.abs(at_wall[:, 1]).max() < 0.4
    assert not m.sample(m.inflated, crossing).any()

    # Two pieces of furniture 0.8 m apart: the robot must keep 0.68 m from each.
    f = empty_map()
    mark_box(f, 1.0, 0.4, 1.4, 3.0)
    mark_box(f, 1.0, -3.0, 1.4, -0.4)
    mark_wall(f, 1.2, 3.0, 4.9)
    mark_wall(f, 1.2, -4.9, -3.0)
    with pytest.raises(PlanningError, match="no collision-free path"):
        WaypointPlanner().plan((0.0, 0.0), (2.5, 0.0), f)


def test_planning_error_when_the_goal_is_enclosed():
    m = empty_map()
    for a in np.linspace(0, 2 * np.pi, 120, endpoint=False):
        m.mark_obstacle((2.0 + 1.2 * np.cos(a), 1.2 * np.sin(a)), 0.0)
    with pytest.raises(PlanningError, match="no collision-free path"):
        WaypointPlanner().plan((-2.0, 0.0), (2.0, 0.0), m)


def test_goal_outside_the_window_plans_to_the_window_edge():
    m = empty_map()
    plan = WaypointPlanner().plan((0.0, 0.0), (8.0, 3.0), m)
    assert plan.goal_clipped and plan.goal_xy == (8.0, 3.0)
    end = plan.waypoints_xy[-1]
    assert end[0] == pytest.approx(4.9) and end[1] == pytest.approx(4.9 * 3.0 / 8.0)
    assert m.contains_xy(plan.waypoints_xy).all()
    with pytest.raises(PlanningError, match="follow"):
        WaypointPlanner().plan((7.0, 0.0), (0.0, 0.0), m)


def test_start_inside_the_margin_plans_from_the_nearest_free_cell():
    m = empty_map()
    mark_box(m, 0.3, -0.5, 0.6, 0.5)  # 0.3 m ahead: the robot is inside the 0.68 m margin
    plan = WaypointPlanner().plan((0.0, 0.0), (2.5, 0.0), m)
    assert plan.start_snapped and plan.notes and "nearest free cell" in plan.notes[0]
    first = plan.waypoints_xy[0]
    assert not m.sample(m.keep_out(1), first)
    assert not m.sample(m.inflated, dense(plan.waypoints_xy)).any()
    assert_spacing_and_goal(plan, (2.5, 0.0))


def test_goal_inside_the_margin_is_snapped_and_said_so():
    m = empty_map()
    mark_box(m, 2.0, -0.5, 2.3, 0.5)
    plan = WaypointPlanner().plan((0.0, 0.0), (1.8, 0.0), m)
    assert plan.goal_snapped and any("goal" in n for n in plan.notes)
    assert np.linalg.norm(plan.waypoints_xy[-1] - [1.8, 0.0]) <= 1.5
    assert not m.sample(m.inflated, plan.waypoints_xy[-1])


def test_path_is_clear_after_a_new_obstacle_appears():
    m = empty_map()
    plan = WaypointPlanner().plan((0.0, 0.0), (3.0, 0.0), m)
    assert path_is_clear(plan.path_xy, m)
    m.mark_obstacle((1.5, 0.3), 0.1)
    assert not path_is_clear(plan.path_xy, m)
    xy, dist = first_blocked(plan.path_xy, m)
    assert dist == pytest.approx(1.5 - np.sqrt(0.68**2 - 0.3**2), abs=0.1)
    assert abs(xy[1]) < 1e-9


def test_unknown_cells_cost_extra_but_are_traversable():
    # With the map entirely unknown the direct corridor is still taken.
    plan = WaypointPlanner().plan((0.0, 0.0), (3.0, 0.0), empty_map())
    assert plan.kind == "direct"
    # A bypass prefers observed free floor when it is available at similar length.
    m = empty_map()
    mark_box(m, 1.3, -0.3, 1.7, 0.3)
    for x in np.arange(-1.0, 4.0, 0.2):  # the y < 0 side has been observed free
        for y in np.arange(-2.0, -0.6, 0.2):
            m.mark_free((x, y), 0.15)
    plan = WaypointPlanner(PlannerConfig(unknown_cost=2.0)).plan((0.0, 0.0), (3.0, 0.0), m)
    assert plan.waypoints_xy[:, 1].min() < -0.5
    assert plan.waypoints_xy[:, 1].max() < 0.1


def test_plan_to_dict_is_json_ready():
    import json

    m = empty_map()
    mark_box(m, 1.3, -0.4, 1.7, 0.4)
    d = WaypointPlanner().plan((0.0, 0.0), (3.0, 0.0), m).to_dict()
    text = json.dumps(d)
    assert '"kind": "bypass"' in text and d["blocked_by"]["kind"] == "furniture"


def test_the_obstacle_map_is_a_planning_grid():
    from optisight.planning import PlanningGrid

    assert isinstance(empty_map(), PlanningGrid)


def test_scaled_margins_open_a_gap_the_full_margins_close():
    m = empty_map()
    mark_box(m, 1.0, 0.6, 1.4, 3.0)  # furniture 1.2 m apart: 1.36 m is needed at full margin
    mark_box(m, 1.0, -3.0, 1.4, -0.6)
    mark_wall(m, 1.2, 3.0, 4.9)
    mark_wall(m, 1.2, -4.9, -3.0)
    with pytest.raises(PlanningError):
        WaypointPlanner().plan((0.0, 0.0), (2.5, 0.0), m)
    plan = WaypointPlanner().plan((0.0, 0.0), (2.5, 0.0), m, margin_scale=0.6)
    assert any("scaled by 0.6" in n for n in plan.notes)
    furniture_m, _ = m.inflation_radii_m(0.6)
    clearance = m.sample(m.clearance_m("furniture"), dense(plan.path_xy))
    assert clearance.min() >= furniture_m - 1e-9
    assert path_is_clear(plan.path_xy, m, margin_scale=0.6)
    assert not path_is_clear(plan.path_xy, m)


@pytest.mark.parametrize(("gap_m", "passable"), [(0.40, False), (0.50, True)])
def test_no_margin_scale_brings_a_route_nearer_furniture_than_the_floor(gap_m, passable):
    """A squeeze (margins scaled to almost nothing) keeps furniture at the robot radius plus
    half a cell diagonal, where the forward guard stops a move: a 0.40 m gap between two
    pieces fits the 0.36 m robot but no route the guard would let it drive."""
    m = empty_map()
    mark_box(m, 1.0, gap_m / 2, 1.4, 3.0)
    mark_box(m, 1.0, -3.0, 1.4, -gap_m / 2)
    mark_wall(m, 1.2, 3.0, 4.9)
    mark_wall(m, 1.2, -4.9, -3.0)
    squeeze = WaypointPlanner(PlannerConfig(guard_cells=0))
    if not passable:
        with pytest.raises(PlanningError):
            squeeze.plan((0.0, 0.0), (2.5, 0.0), m, margin_scale=1e-3)
        return
    plan = squeeze.plan((0.0, 0.0), (2.5, 0.0), m, margin_scale=1e-3)
    assert m.inflation_radii_m(1e-3)[0] == m.config.furniture_floor_m
    clearance = m.sample(m.clearance_m("furniture"), dense(plan.path_xy))
    assert clearance.min() >= m.config.furniture_floor_m - 1e-9


def test_traversable_and_free_distance_queries():
    m = empty_map()
    mark_box(m, 2.0, -1.0, 2.2, 1.0)
    assert m.is_traversable((0.0, 0.0)) and not m.is_traversable((1.6, 0.0))
    assert m.is_traversable((9.0, 0.0))  # outside the window: like unknown space
    # Drive +x until the 0.18 m footprint meets the box face at x = 2.0 (cell-centre accuracy).
    assert m.free_distance_m((0.0, 0.0), 0.0, max_m=3.0) == pytest.approx(1.8, abs=RES)
    assert m.free_distance_m((0.0, 0.0), np.pi, max_m=3.0) == 3.0
    assert m.free_distance_m((0.0, 0.0), np.pi, max_m=3.0, unknown_is_free=False) == 0.0


def test_extended_plan_appends_resampled_waypoints():
    plan = WaypointPlanner().plan((0.0, 0.0), (1.0, 0.0), empty_map())
    longer = plan.extended([[2.0, 0.0], [2.0, 1.2]])
    np.testing.assert_allclose(longer.waypoints_xy[-1], [2.0, 1.2])
    assert longer.length_m == pytest.approx(plan.length_m + 1.0 + 1.2)
    assert np.linalg.norm(np.diff(longer.path_xy, axis=0), axis=1).max() <= 0.5 + 1e-9
    assert "not checked" in longer.notes[-1] and plan.extended([]) is plan


def test_ahead_of_drops_the_waypoints_behind_the_start():
    plan = WaypointPlanner().plan((0.0, 0.0), (-1.0, 0.0), empty_map())  # back to a threshold
    on = plan.extended([[-1.0, 0.0], [1.5, 0.0]]).ahead_of((1.0, 0.0))  # then on beyond it
    assert np.all(on.waypoints_xy[:, 0] > 0.0)
    np.testing.assert_allclose(on.waypoints_xy[-1], [1.5, 0.0])
    assert on.length_m == pytest.approx(1.5) and "behind the start dropped" in on.notes[-1]
    assert plan.ahead_of((-1.0, 0.0)) is plan  # nothing behind
