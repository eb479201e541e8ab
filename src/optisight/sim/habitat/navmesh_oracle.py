"""The oracle for external Habitat scenes: geodesics and clearance from the navmesh.

:class:`NavmeshOracle` has the method names of :class:`optisight.sim.oracle.Oracle` (the
occupancy-grid oracle of our own scenes), so the metrics code uses either: ``is_success``,
``clearance_m``, ``object_clearance_m``, ``geodesic_distance_m``, ``shortest_path``. All points
are OUR floor coordinates ``(x, y)`` in metres; the conversion to Habitat's frame happens here.

Habitat's navmesh is the free space *eroded by the agent radius* it was built with, so the
distance from a navmesh point to the navmesh edge plus that radius is the distance from the
robot centre to the nearest obstacle surface; points off the navmesh have clearance 0.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from optisight.scenarios.spec import point_in_polygon, polygon_area
from optisight.sim.habitat.frames import xy_from_habitat, xy_to_habitat


def polygon_grid_points(polygon: Any, spacing_m: float) -> np.ndarray:
    """Grid points (``spacing_m`` apart) strictly inside a polygon, at least one.

    >>> polygon_grid_points([(0, 0), (1, 0), (1, 1), (0, 1)], 0.5).tolist()
    [[0.25, 0.25], [0.75, 0.25], [0.25, 0.75], [0.75, 0.75]]
    """
    poly = np.asarray(polygon, dtype=float)
    lo, hi = poly.min(axis=0), poly.max(axis=0)
    xs = np.arange(lo[0] + spacing_m / 2, hi[0], spacing_m)
    ys = np.arange(lo[1] + spacing_m / 2, hi[1], spacing_m)
    pts = [(float(x), float(y)) for y in ys for x in xs if point_in_polygon((x, y), poly)]
    if not pts:
        # a sliver thinner than the spacing: its area centroid (or vertex mean) still counts
        x, y = poly[:, 0], poly[:, 1]
        a = polygon_area(poly)
        cross = x * np.roll(y, -1) - np.roll(x, -1) * y
        c = np.array([((x + np.roll(x, -1)) * cross).sum(), ((y + np.roll(y, -1)) * cross).sum()])
        c = c / (6.0 * a) if abs(a) > 1e-12 else poly.mean(axis=0)
        pts = [(float(c[0]), float(c[1]))]
    return np.asarray(pts, dtype=float)


class NavmeshOracle:
    """Ground-truth geometry of an external scene from a loaded Habitat pathfinder.

    Args:
        pathfinder: ``habitat_sim.nav.PathFinder`` with a loaded navmesh (``sim.pathfinder``).
        exit_region: The success polygon ``[(x, y), ...]`` in our frame.
        floor_height_m: Habitat Y of the episode's floor (where query points are placed).
        navmesh_radius_m: Agent radius the navmesh was built with (added to edge distances).
        goal_spacing_m: Spacing of the goal samples inside the exit region.
        max_search_radius_m: Search radius of ``distance_to_closest_obstacle``.
    """

    def __init__(
        self,
        pathfinder: Any,
        exit_region: Any,
        *,
        floor_height_m: float,
        navmesh_radius_m: float,
        goal_spacing_m: float = 0.25,
        max_search_radius_m: float = 3.0,
    ) -> None:
        if not getattr(pathfinder, "is_loaded", False):
            from optisight.errors import SimulatorError

            raise SimulatorError(
                "the Habitat pathfinder has no navmesh loaded; reset the "
                "simulator (which loads or recomputes one) before the oracle"
            )
        self.pathfinder = pathfinder
        self.exit_region = tuple((float(x), float(y)) for x, y in exit_region)
        self.floor_height_m = float(floor_height_m)
        self.navmesh_radius_m = float(navmesh_radius_m)
        self.max_search_radius_m = float(max_search_radius_m)
        self._goal_spacing_m = float(goal_spacing_m)
        self._goals: np.ndarray | None = None

    def _to_hab(self, xy: Any) -> np.ndarray:
        return xy_to_habitat(np.asarray(xy, dtype=float)[:2], self.floor_height_m).astype(
            np.float32
        )

    @property
    def goal_points_hab(self) -> np.ndarray:
        """Navigable goal samples inside the exit region, ``(N, 3)`` Habitat points (may be
        empty if the region misses the navmesh)."""
        if self._goals is None:
            goals = []
            for xy in polygon_grid_points(self.exit_region, self._goal_spacing_m):
                p = np.asarray(self.pathfinder.snap_point(self._to_hab(xy)), dtype=float)
                if np.all(np.isfinite(p)) and point_in_polygon(
                    xy_from_habitat(p), self.exit_region
                ):
                    goals.append(p)
            self._goals = np.asarray(goals, dtype=np.float32).reshape(-1, 3)
        return self._goals

    def is_success(self, xy: Any) -> bool:
        """True if the robot centre ``xy`` lies inside the exit region."""
        return point_in_polygon(xy, self.exit_region)

    def clearance_m(self, xy: Any) -> float:
        """Distance from ``xy`` to the nearest obstacle surface (walls included), metres."""
        p = self._to_hab(xy)
        if not self.pathfinder.is_navigable(p):
            return 0.0
        d = float(self.pathfinder.distance_to_closest_obstacle(p, self.max_search_radius_m))
        return d + self.navmesh_radius_m

    def object_clearance_m(self, xy: Any) -> float:
        """Same as :meth:`clearance_m`: a navmesh cannot tell furniture from walls."""
        return self.clearance_m(xy)

    def geodesic_distance_m(self, xy: Any) -> float:
        """Shortest navigable path length from ``xy`` into the exit region (0 inside it,
        ``inf`` when unreachable)."""
        if self.is_success(xy):
            return 0.0
        path = self._multi_goal_path(xy)
        return float(path.geodesic_distance) if path is not None else math.inf

    def shortest_path(self, xy_from: Any, xy_to: Any | None = None) -> np.ndarray:
        """The shortest path ``(N, 2)`` (our frame) from ``xy_from`` to ``xy_to``, or into the
        exit region when ``xy_to`` is ``None``; empty ``(0, 2)`` when there is none."""
        import habitat_sim

        if xy_to is None:
            path = self._multi_goal_path(xy_from)
        else:
            path = habitat_sim.ShortestPath()
            path.requested_start = self._to_hab(xy_from)
            path.requested_end = self._to_hab(xy_to)
            if not self.pathfinder.find_path(path):
                path = None
        if path is None or len(path.points) == 0:
            return np.zeros((0, 2))
        return xy_from_habitat(np.asarray(path.points, dtype=float))

    def _multi_goal_path(self, xy: Any) -> Any:
        import habitat_sim

        goals = self.goal_points_hab
        if len(goals) == 0:
            return None
        path = habitat_sim.MultiGoalShortestPath()
        path.requested_start = self._to_hab(xy)
        path.requested_ends = [g for g in goals]
        found = self.pathfinder.find_path(path)
        return path if found and math.isfinite(path.geodesic_distance) else None
