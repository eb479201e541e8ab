"""Dead ends: the enclosure test on the agent's map, and the FSM on a home with a closet."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from optisight.evaluation.config import EVAL_SIM_CONFIG, RunConfig
from optisight.evaluation.runner import run_episode
from optisight.evaluation.trace import read_trace
from optisight.mapping import ObstacleMap
from optisight.mapping.enclosure import open_beside, region_beyond
from optisight.reports.failures import regions
from optisight.scenarios.suites import get_scenario

DOOR_XY = np.array([0.0, 0.0])
NORMAL = np.array([1.0, 0.0])  # the far side is x > 0


def _walls(m: ObstacleMap, segments: list[tuple[tuple[float, float], tuple[float, float]]]) -> None:
    for (x0, y0), (x1, y1) in segments:
        n = int(math.hypot(x1 - x0, y1 - y0) / 0.02) + 1
        for t in np.linspace(0.0, 1.0, n):
            m.mark_obstacle((x0 + t * (x1 - x0), y0 + t * (y1 - y0)), 0.03, wall=True)


def _closet(depth_m: float, open_back: bool) -> ObstacleMap:
    """A 1.4 m wide space beyond the line x = 0 (its front wall on the line has the doorway),
    seen free inside."""
    m = ObstacleMap(center_xy=(0.0, 0.0))
    for x in np.arange(0.0, depth_m, 0.025):
        for y in np.arange(-0.675, 0.68, 0.025):
            m.mark_free((x, y), 0.03)
    segs = [((0.0, -0.7), (depth_m, -0.7)), ((0.0, 0.7), (depth_m, 0.7))]
    segs += [((0.0, -0.7), (0.0, -0.45)), ((0.0, 0.45), (0.0, 0.7))]  # jambs of a 0.9 m door
    if not open_back:
        segs.append(((depth_m, -0.7), (depth_m, 0.7)))
    _walls(m, segs)
    return m


def test_a_seen_closet_is_enclosed_and_an_open_back_is_not():
    closed = region_beyond(_closet(1.0, open_back=False), np.array([0.5, 0.0]), DOOR_XY, NORMAL)
    assert closed.enclosed and closed.frontier_cells == 0
    assert 0.5 < closed.area_m2 < 1.4  # the inner space less the robot radius at the walls
    opened = region_beyond(_closet(1.0, open_back=True), np.array([0.5, 0.0]), DOOR_XY, NORMAL)
    assert not opened.enclosed and opened.frontier_cells > 0


def test_a_closet_whose_walls_were_seen_but_not_its_floor_is_enclosed():
    m = ObstacleMap(center_xy=(0.0, 0.0))
    _walls(m, [((0.0, -0.7), (1.0, -0.7)), ((0.0, 0.7), (1.0, 0.7)), ((1.0, -0.7), (1.0, 0.7))])
    _walls(m, [((0.0, -0.7), (0.0, -0.45)), ((0.0, 0.45), (0.0, 0.7))])
    region = region_beyond(m, np.array([0.5, 0.0]), DOOR_XY, NORMAL)
    assert region.enclosed and region.frontier_cells > 0  # the unseen floor is inside the walls
    assert 0.5 < region.area_m2 < 1.4


def _floor(m: ObstacleMap, x0: float, x1: float, y0: float, y1: float) -> None:
    for x in np.arange(x0, x1, 0.025):
        for y in np.arange(y0, y1, 0.025):
            m.mark_free((x, y), 0.03)


def test_a_doorway_has_wall_beside_it_and_a_gap_between_furniture_has_floor():
    in_wall = ObstacleMap(center_xy=(0.0, 0.0))
    _floor(in_wall, -2.0, 2.0, -2.0, 2.0)
    _walls(in_wall, [((0.0, -2.0), (0.0, -0.45)), ((0.0, 0.45), (0.0, 2.0))])
    assert not open_beside(in_wall, DOOR_XY, NORMAL, 0.9)
    gap = ObstacleMap(center_xy=(0.0, 0.0))
    _floor(gap, -2.0, 2.0, -2.0, 2.0)
    _walls(gap, [((-0.3, -0.95), (0.3, -0.95)), ((-0.3, -0.45), (0.3, -0.45))])  # a chest
    _walls(gap, [((-0.3, 0.45), (0.3, 0.45)), ((-0.3, 0.6), (0.3, 0.6))])  # a shelf beyond it
    for y in np.arange(-0.95, -0.44, 0.02):
        gap.mark_obstacle((0.0, y), 0.03)
    for y in np.arange(0.45, 0.61, 0.02):
        gap.mark_obstacle((0.0, y), 0.03)
    assert open_beside(gap, DOOR_XY, NORMAL, 0.9)  # floor past the shelf, 0.15 m deep
    shifted = np.array([0.0, 0.55])  # the centre estimated half a width off along its wall
    assert not open_beside(in_wall, shifted, NORMAL, 0.9)
    unseen = ObstacleMap(center_xy=(0.0, 0.0))  # nothing observed beside the opening
    assert not open_beside(unseen, DOOR_XY, NORMAL, 0.9)


def test_the_room_side_of_the_line_is_never_enclosed():
    m = _closet(1.0, open_back=False)
    assert not region_beyond(m, np.array([-0.5, 0.0]), DOOR_XY, NORMAL).enclosed


@pytest.mark.parametrize("seed", [19])  # a seed whose agent looks into the closet first
def test_the_agent_recognises_the_closet_and_does_not_stop_in_it(tmp_path, seed):
    sc = get_scenario("house-smoke-single-obstacle-v1")
    cfg = RunConfig(sim_config=replace(EVAL_SIM_CONFIG, sensors="realistic"))
    rec = run_episode(sc, seed, cfg, tmp_path)
    events = read_trace(tmp_path / "trace.jsonl")
    closets = [e for e in events if e["type"] == "dead_end" and "enclosed" in e["reason"]]
    assert closets, "the closet was not recognised"
    centre, _, width_m = sc.scene(seed).exit_threshold()
    assert all(math.dist(e["center_xy"], centre) > width_m for e in closets)  # not the exit
    assert regions(rec, sc)[-1] != "dead end"  # it left the closet (ground truth decides)
    assert rec.metrics is not None and rec.metrics.outcome != "truncated"


def test_frontiers_lie_where_free_space_meets_unknown_space():
    from optisight.mapping.frontiers import find_frontiers

    closed = _closet(1.0, open_back=False)
    robot = np.array([0.5, 0.0])
    only = find_frontiers(closed, robot, 0.0)  # the unseen room behind the doorway
    assert len(only) == 1 and abs(only[0].goal_xy[0]) < 0.1
    assert abs(only[0].bearing_rad) > math.radians(150)  # behind the robot
    opened = find_frontiers(_closet(1.0, open_back=True), robot, 0.0)
    assert opened, "the open back of the space is a frontier"
    best = max(opened, key=lambda f: f.goal_xy[0])
    assert best.goal_xy[0] > 0.8  # at the open back (x = 1 m), straight ahead
    assert abs(best.bearing_rad) < math.radians(30)
