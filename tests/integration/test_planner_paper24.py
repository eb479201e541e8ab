"""The planner on maps built from real MuJoCo depth of every paper24 scenario (seed 0).

For each scenario the robot looks around from its start (level and tilted -40 deg, every
45 deg of heading), the map is built from those observations only, and a plan is made to the
point 0.5 m beyond the exit threshold (taken from the spec: target localisation is another
part's job). Where the plan runs into space the robot has not seen, the robot is placed at the
last seen point on it, looks around again and the plan is redone from the start (at most three
times), as the Scan state would. The final path is then checked against the oracle: whenever
the oracle's own grid holds a path with 0.5 m furniture clearance, the plan keeps 0.5 m from
every piece of furniture, and it never touches a wall.
"""

from __future__ import annotations

import math
import os

import numpy as np
import pytest
from scipy import ndimage

os.environ.setdefault("MUJOCO_GL", "egl")

from optisight.errors import PlanningError
from optisight.mapping import ObstacleMap, ObstacleMapConfig
from optisight.planning import Plan, WaypointPlanner, polyline_samples
from optisight.scenarios.footprint import cell_centers
from optisight.scenarios.suites import get_suite
from optisight.sim.base import SimConfig
from optisight.sim.mujoco import MujocoSimulator
from optisight.sim.oracle import Oracle
from optisight.types import Action, Pose

pytestmark = pytest.mark.slow

SCENARIOS = {s.id: s for s in get_suite("paper24")}
FURNITURE_CLEARANCE_M = 0.5
MAX_ROUNDS = 3


def look_around(sim: MujocoSimulator, obstacle_map: ObstacleMap, pose: Pose) -> None:
    """Integrate level and -40 deg views every 45 deg of heading from ``pose``."""
    sim.reset(seed=0, options={"start_pose": pose})
    for _ in range(8):
        for tilt_deg in (0.0, -40.0):
            obstacle_map.integrate(sim.step(Action.tilt(tilt_deg)).observation)
        sim.step(Action.turn(45.0))


def last_seen_point(plan: Plan, obstacle_map: ObstacleMap) -> np.ndarray | None:
    """The path point 0.3 m before it first enters unknown cells (``None`` if it never does)."""
    samples, dist = polyline_samples(plan.path_xy, obstacle_map.resolution_m / 2)
    unknown = obstacle_map.sample(obstacle_map.unknown, samples)
    hits = np.flatnonzero(unknown & (dist > 0.5))
    if hits.size == 0:
        return None
    before = np.flatnonzero(dist <= dist[hits[0]] - 0.3)
    return samples[before[-1]] if before.size else None


def oracle_path_exists(oracle: Oracle, start_xy: np.ndarray) -> bool:
    """Does the oracle grid connect the start to the success region with furniture clearance?"""
    centres = cell_centers(oracle.grid_shape, oracle.origin_xy, oracle.resolution_m)
    furniture = oracle.clearances_m(centres, ("object",)).reshape(oracle.grid_shape)
    ok = oracle.free & (furniture >= FURNITURE_CLEARANCE_M)
    labels, _ = ndimage.label(ok, structure=np.ones((3, 3), dtype=bool))
    i, j = oracle.cell_of(start_xy)
    if not ok[i, j]:
        return False
    return bool((oracle.success_region_mask() & (labels == labels[i, j])).any())


@pytest.mark.parametrize("scenario_id", list(SCENARIOS))
def test_plan_keeps_clear_of_furniture_and_walls(scenario_id):
    scenario = SCENARIOS[scenario_id]
    spec = scenario.scene(0)
    centre, normal, _ = spec.exit_threshold()
    goal = centre + 0.5 * normal
    config = SimConfig(width=320, height=240, render_segmentation=False)
    oracle = Oracle(spec, robot_radius_m=config.robot_radius_m)
    with MujocoSimulator(scenario, config) as sim:
        first, _ = sim.reset(seed=0)
        start = first.pose
        obstacle_map = ObstacleMap(ObstacleMapConfig(size_m=16.0), center_xy=(start.xy + goal) / 2)
        obstacle_map.integrate(first)
        look_around(sim, obstacle_map, start)
        planner = WaypointPlanner()
        plan: Plan | None = None
        for _ in range(MAX_ROUNDS):
            try:
                plan = planner.plan(start.xy, goal, obstacle_map)
            except PlanningError:
                plan = None
                break
            view = last_seen_point(plan, obstacle_map)
            if view is None:
                break
            heading = math.atan2(*(goal - view)[::-1])
            look_around(sim, obstacle_map, Pose(float(view[0]), float(view[1]), heading))

    exists = oracle_path_exists(oracle, start.xy)
    if plan is None:
        assert not exists, f"{scenario_id}: the oracle has a path but the planner found none"
        return
    assert not plan.goal_clipped
    points = polyline_samples(plan.path_xy, 0.01)[0]
    walls = oracle.clearances_m(points, ("wall",))
    assert walls.min() >= config.robot_radius_m, (
        f"{scenario_id}: the path comes {walls.min():.3f} m from a wall ({plan.kind})"
    )
    if exists:
        furniture = oracle.clearances_m(points, ("object",))
        assert furniture.min() >= FURNITURE_CLEARANCE_M, (
            f"{scenario_id}: the path comes {furniture.min():.3f} m from furniture"
        )
