"""Checking polylines against the map's keep-out region.

A polyline is sampled every half cell. With the keep-out mask grown by ``guard_cells >= 1``
cells, every point of a segment lies within half a cell of a sample, hence in the sample's cell
or one of its 8 neighbours; so a polyline whose samples all avoid the grown mask never touches
an inflated cell. The planner checks its segments that way (``guard_cells=1``); revalidation
with the default ``guard_cells=0`` then accepts every fresh plan, and rejects a plan only once
new evidence puts an inflated cell on it.
"""

from __future__ import annotations

import itertools
from typing import Any

import numpy as np

from optisight.planning.grid import PlanningGrid


def polyline_samples(points_xy: Any, step_m: float) -> tuple[np.ndarray, np.ndarray]:
    """Points every ``<= step_m`` along a polyline, both ends included.

    Args:
        points_xy: ``(N, 2)`` vertices (``N >= 1``).
        step_m: Largest spacing between samples.

    Returns:
        ``(samples, distance_m)``: ``(M, 2)`` points and their distance along the polyline.

    >>> s, d = polyline_samples([[0, 0], [1, 0]], 0.5)
    >>> s.tolist(), d.tolist()
    ([[0.0, 0.0], [0.5, 0.0], [1.0, 0.0]], [0.0, 0.5, 1.0])
    """
    p = np.asarray(points_xy, dtype=float).reshape(-1, 2)
    out = [p[:1]]
    dist = [np.zeros(1)]
    travelled = 0.0
    for a, b in itertools.pairwise(p):
        length = float(np.linalg.norm(b - a))
        n = max(1, int(np.ceil(length / step_m)))
        t = np.arange(1, n + 1) / n
        out.append(a + t[:, None] * (b - a))
        dist.append(travelled + t * length)
        travelled += length
    return np.concatenate(out), np.concatenate(dist)


def first_blocked(
    points_xy: Any,
    obstacle_map: PlanningGrid,
    guard_cells: int = 0,
    skip_start_m: float = 0.0,
    margin_scale: float = 1.0,
) -> tuple[np.ndarray, float] | None:
    """The first point of a polyline inside the keep-out region, or ``None`` if it is clear.

    Args:
        points_xy: ``(N, 2)`` world polyline, e.g. the robot position then the remaining
            waypoints.
        obstacle_map: The map to check against; points outside its window count as clear.
        guard_cells: Growth of the inflated mask (see the module docstring).
        skip_start_m: Ignore the first ``skip_start_m`` metres (e.g. when the robot itself
            stands inside the margin and the path leads out of it).
        margin_scale: Scale of the safety margins (as in ``WaypointPlanner.plan``).

    Returns:
        ``(xy, distance_m)`` of the first blocked sample along the polyline, or ``None``.
    """
    samples, dist = polyline_samples(points_xy, obstacle_map.resolution_m / 2)
    keep = obstacle_map.keep_out(guard_cells, margin_scale)
    blocked = obstacle_map.sample(keep, samples, outside=False)
    blocked &= dist >= skip_start_m
    hits = np.flatnonzero(blocked)
    if hits.size == 0:
        return None
    return samples[hits[0]], float(dist[hits[0]])


def path_is_clear(
    points_xy: Any,
    obstacle_map: PlanningGrid,
    guard_cells: int = 0,
    skip_start_m: float = 0.0,
    margin_scale: float = 1.0,
) -> bool:
    """True if the polyline stays out of the map's keep-out region (see :func:`first_blocked`).

    Use it to revalidate the rest of a plan after a new scan:
    ``path_is_clear(np.vstack([pose.xy, follower.remaining_xy]), obstacle_map)``.
    """
    return first_blocked(points_xy, obstacle_map, guard_cells, skip_start_m, margin_scale) is None


def path_clearance_m(points_xy: Any, obstacle_map: PlanningGrid, kind: str = "any") -> float:
    """Smallest map clearance (metres, to occupied cell centres of ``kind``) along a polyline.

    ``kind`` is e.g. ``"furniture"``, ``"wall"`` or ``"any"``; ``inf`` if no such
    cell is in the window.
    """
    samples, _ = polyline_samples(points_xy, obstacle_map.resolution_m / 2)
    values = obstacle_map.sample(obstacle_map.clearance_m(kind), samples, outside=np.inf)
    return float(np.min(values)) if values.size else float("inf")
