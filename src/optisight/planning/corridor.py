"""Checking polylines against the map's keep-out region.

A polyline is sampled every half cell. With the keep-out mask grown by ``guard_cells >= 1``
cells, every point of a segment lies within half a cell of a sample, hence in the sample's cell
or one of its 8 neighbours; so a polyline whose samples all avoid the grown mask never touches
an inflated cell. The planner checks its segments that way (``guard_cells=1``); revalidation
with the default ``guard_cells=0`` then accepts every fresh plan, and rejects a plan only once
new evidence puts an inflated cell on it.
"""

from __future__ import annotations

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
    samples, seg, t = segment_samples(p, step_m)
    lengths = segment_lengths(p)
    travelled = np.concatenate([np.zeros(1), np.cumsum(lengths)])
    dist = travelled[seg] + t * lengths[seg] if len(seg) else np.zeros(0)
    return np.concatenate([p[:1], samples]), np.concatenate([np.zeros(1), dist])


def segment_lengths(points_xy: np.ndarray) -> np.ndarray:
    """``(N-1,)`` lengths of the segments of an ``(N, 2)`` polyline (metres).

    Computed as one dot product per segment, exactly like ``np.linalg.norm`` of each segment.
    """
    d = np.diff(points_xy, axis=0)
    return np.sqrt(np.matmul(d[:, None, :], d[:, :, None])[:, 0, 0])


def segment_samples(
    points_xy: np.ndarray, step_m: float, skip_below_m: float | None = None
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Points every ``<= step_m`` along each segment of a polyline, segment starts excluded.

    Segment ``k`` from ``a`` to ``b`` of length ``L`` gets ``n = max(1, ceil(L / step_m))``
    points ``a + (i / n) (b - a)``, ``i = 1 .. n``.

    Args:
        points_xy: ``(N, 2)`` vertices.
        step_m: Largest spacing between samples.
        skip_below_m: If given, segments shorter than this get no samples.

    Returns:
        ``(samples, segment, t)``: ``(M, 2)`` points, the index of each point's segment and
        its fraction ``i / n`` along it.
    """
    p = np.asarray(points_xy, dtype=float).reshape(-1, 2)
    lengths = segment_lengths(p)
    counts = np.maximum(1, np.ceil(lengths / step_m).astype(np.int64))
    if skip_below_m is not None:
        counts[lengths < skip_below_m] = 0
    seg = np.repeat(np.arange(len(lengths)), counts)
    first = np.cumsum(counts) - counts
    i = np.arange(len(seg)) - first[seg] + 1
    t = i / counts[seg]
    samples = p[seg] + t[:, None] * (p[seg + 1] - p[seg])
    return samples, seg, t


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
