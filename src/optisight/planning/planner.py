"""The waypoint planner: a direct corridor when it is clear, else a clearance-aware grid search.

It plans on any :class:`~optisight.planning.grid.PlanningGrid` (the agent's own
:class:`~optisight.mapping.ObstacleMap`), never on simulator ground truth.
"""

from __future__ import annotations

import logging
from typing import Any

import numpy as np
from skimage.graph import MCP_Geometric

from optisight.errors import PlanningError
from optisight.planning.corridor import first_blocked, polyline_samples, segment_samples
from optisight.planning.grid import PlanningGrid
from optisight.planning.plan import Blockage, Plan, PlannerConfig

logger = logging.getLogger(__name__)

_COARSE = 8
"""Line-of-sight pre-test stride (points) in :func:`_last_clear`."""
_FIRST_CHUNK = 4
"""Candidates in the first full line-of-sight chunk of :func:`_last_clear` (then doubling)."""


class WaypointPlanner:
    """Plans waypoint paths on an obstacle map.

    Args:
        config: Planner settings.
    """

    def __init__(self, config: PlannerConfig | None = None) -> None:
        self.config = config or PlannerConfig()

    def plan(
        self,
        start_xy: Any,
        goal_xy: Any,
        obstacle_map: PlanningGrid,
        margin_scale: float = 1.0,
    ) -> Plan:
        """Plan from ``start_xy`` to ``goal_xy`` (world metres).

        The straight corridor is taken when it stays out of the keep-out region (the map's
        inflated mask grown by ``guard_cells``); otherwise a minimum-cost grid search (8-connected
        Dijkstra, costs rising near obstacles and through unknown cells) finds a bypass, which
        is simplified by line of sight and resampled to ``waypoint_spacing_m``.

        Args:
            start_xy: World start ``(x, y)`` (the robot position).
            goal_xy: World goal ``(x, y)``.
            obstacle_map: The agent's map.
            margin_scale: Scale of the safety and wall margins (the robot radius is kept),
                e.g. ``0.6`` to squeeze through after repeated failures; noted in the plan.

        Raises:
            PlanningError: The start or goal lies outside the map window, or is enclosed by
                the keep-out region, or no collision-free path exists.
        """
        cfg = self.config
        start = np.asarray(start_xy, dtype=float).reshape(2)
        goal = np.asarray(goal_xy, dtype=float).reshape(2)
        if not bool(obstacle_map.contains_xy(start)):
            raise PlanningError(
                f"start {np.round(start, 3).tolist()} lies outside the map window "
                f"{np.round(obstacle_map.bounds(), 3).tolist()}; re-centre the map on the robot "
                f"(ObstacleMap.follow) before planning"
            )
        notes: list[str] = []
        goal_clipped = not bool(obstacle_map.contains_xy(goal))
        if goal_clipped:
            clipped = _clip_to_window(start, goal, obstacle_map)
            notes.append(
                f"goal {np.round(goal, 3).tolist()} lies outside the map window; planning to "
                f"{np.round(clipped, 3).tolist()} where the line to it leaves the window"
            )
            goal = clipped
        keep = obstacle_map.keep_out(cfg.guard_cells, margin_scale)
        if margin_scale != 1.0:
            notes.append(f"safety margins scaled by {margin_scale:g}")
        start_eff, start_snapped = self._snap(start, keep, obstacle_map, "start", notes)
        goal_eff, goal_snapped = self._snap(goal, keep, obstacle_map, "goal", notes)

        blocked = first_blocked(
            [start_eff, goal_eff], obstacle_map, cfg.guard_cells, margin_scale=margin_scale
        )
        if blocked is None:
            kind = "direct"
            blockage = None
            vertices = np.stack([start_eff, goal_eff])
        else:
            kind = "bypass"
            radii = obstacle_map.inflation_radii_m(margin_scale)
            blockage = _blockage(blocked, obstacle_map, radii)
            cells_path = self._search(start_eff, goal_eff, keep, obstacle_map, radii)
            vertices = _simplify(cells_path, keep, obstacle_map)
        if start_snapped:
            vertices = np.vstack([start[None], vertices])
        waypoints = _resample(vertices, cfg.waypoint_spacing_m)
        path = np.vstack([start[None], waypoints])
        lengths = np.linalg.norm(np.diff(path, axis=0), axis=1)
        requested = np.asarray(goal_xy, dtype=float).reshape(2)
        samples, _ = polyline_samples(path, obstacle_map.resolution_m / 2)  # as path_clearance_m
        return Plan(
            waypoints_xy=waypoints,
            kind=kind,  # type: ignore[arg-type]
            start_xy=(float(start[0]), float(start[1])),
            goal_xy=(float(requested[0]), float(requested[1])),
            min_clearance_m=_min_clearance_m(samples, obstacle_map, "any"),
            min_furniture_clearance_m=_min_clearance_m(samples, obstacle_map, "furniture"),
            length_m=float(lengths.sum()),
            blocked_by=blockage,
            reach_radius_m=cfg.reach_radius_m,
            start_snapped=start_snapped,
            goal_snapped=goal_snapped,
            goal_clipped=goal_clipped,
            notes=tuple(notes),
        )

    # ---- steps ---------------------------------------------------------------------------------

    def _snap(
        self, p: np.ndarray, keep: np.ndarray, m: PlanningGrid, name: str, notes: list[str]
    ) -> tuple[np.ndarray, bool]:
        """``p`` itself if it is outside the keep-out region, else the nearest free cell centre."""
        cell = m.world_to_cell(p)
        if not keep[cell[1], cell[0]]:
            return p, False
        r = int(np.ceil(self.config.max_snap_distance_m / m.resolution_m))
        n = m.shape[0]
        x0, x1 = max(cell[0] - r, 0), min(cell[0] + r + 1, n)
        y0, y1 = max(cell[1] - r, 0), min(cell[1] + r + 1, n)
        gy, gx = np.mgrid[y0:y1, x0:x1]
        centres = m.cell_to_world(np.stack([gx, gy], axis=-1))
        dist = np.linalg.norm(centres - p, axis=-1)
        dist[keep[y0:y1, x0:x1] | (dist > self.config.max_snap_distance_m)] = np.inf
        best = np.unravel_index(int(np.argmin(dist)), dist.shape)
        if not np.isfinite(dist[best]):
            raise PlanningError(
                f"the {name} {np.round(p, 3).tolist()} is enclosed: no cell outside the keep-out "
                f"margin within max_snap_distance_m={self.config.max_snap_distance_m} m; back "
                f"away, rescan, or lower the safety margins"
            )
        snapped = centres[best]
        notes.append(
            f"{name} {np.round(p, 3).tolist()} lay inside the keep-out margin; planning from the "
            f"nearest free cell {np.round(snapped, 3).tolist()} ({dist[best]:.2f} m away)"
        )
        return snapped, True

    def _search(
        self,
        start: np.ndarray,
        goal: np.ndarray,
        keep: np.ndarray,
        m: PlanningGrid,
        radii: tuple[float, float],
    ) -> np.ndarray:
        """Minimum-cost 8-connected path of cell centres from start to goal, ``(K, 2)`` world."""
        s_cell = m.world_to_cell(start)
        g_cell = m.world_to_cell(goal)
        n = m.shape[0]
        pad = int(np.ceil(self.config.search_margin_m / m.resolution_m))
        lo = np.maximum(np.minimum(s_cell, g_cell) - pad, 0)
        hi = np.minimum(np.maximum(s_cell, g_cell) + pad + 1, n)
        windows = [(lo, hi)]
        if lo.any() or (hi < n).any():
            windows.append((np.zeros(2, dtype=np.int64), np.full(2, n)))
        for lo, hi in windows:
            window = (slice(int(lo[1]), int(hi[1])), slice(int(lo[0]), int(hi[0])))
            sub = self._cost(keep, m, radii, window)
            s_rc = (int(s_cell[1] - lo[1]), int(s_cell[0] - lo[0]))
            g_rc = (int(g_cell[1] - lo[1]), int(g_cell[0] - lo[0]))
            mcp = MCP_Geometric(sub, fully_connected=True, sampling=(m.resolution_m,) * 2)
            cumulative, _ = mcp.find_costs([s_rc], [g_rc], find_all_ends=False)
            if np.isfinite(cumulative[g_rc]):
                rc = np.asarray(mcp.traceback(g_rc), dtype=np.int64) + lo[::-1]
                centres = m.cell_to_world(rc[:, ::-1])
                centres[0] = start
                centres[-1] = goal
                return centres
        raise PlanningError(
            f"no collision-free path from {np.round(start, 3).tolist()} to "
            f"{np.round(goal, 3).tolist()}: the goal is cut off by obstacles and their "
            f"margins on the current map; rescan from another view or replan later"
        )

    def _cost(
        self,
        keep: np.ndarray,
        m: PlanningGrid,
        radii: tuple[float, float],
        window: tuple[slice, slice],
    ) -> np.ndarray:
        """Cost per metre of the cells in ``window`` (rows, columns); ``inf`` in ``keep``."""
        cfg = self.config
        cost = np.ones(keep[window].shape, dtype=np.float64)
        for kind, radius in zip(("furniture", "wall"), radii, strict=True):
            extra = m.clearance_m(kind)[window] - radius
            closeness = np.clip(1.0 - extra / cfg.preferred_clearance_m, 0.0, 1.0)
            cost += cfg.clearance_weight * closeness**2
        cost += cfg.unknown_cost * m.unknown[window]
        cost[keep[window]] = np.inf
        return cost


def _clip_to_window(start: np.ndarray, goal: np.ndarray, m: PlanningGrid) -> np.ndarray:
    """The point where the segment start -> goal leaves the window (two cells inside it)."""
    x0, y0, x1, y1 = m.bounds()
    inset = 2 * m.resolution_m
    lo, hi = np.array([x0 + inset, y0 + inset]), np.array([x1 - inset, y1 - inset])
    d = goal - start
    t_exit = 1.0
    for axis in range(2):
        if d[axis] > 0:
            t_exit = min(t_exit, (hi[axis] - start[axis]) / d[axis])
        elif d[axis] < 0:
            t_exit = min(t_exit, (lo[axis] - start[axis]) / d[axis])
    return start + max(t_exit, 0.0) * d


def _min_clearance_m(samples: np.ndarray, m: PlanningGrid, kind: str) -> float:
    """Smallest clearance of ``kind`` at the samples of a path (see ``path_clearance_m``)."""
    values = m.sample(m.clearance_m(kind), samples, outside=np.inf)
    return float(np.min(values)) if values.size else float("inf")


def _blockage(
    blocked: tuple[np.ndarray, float], m: PlanningGrid, radii: tuple[float, float]
) -> Blockage:
    xy, distance = blocked
    c_furniture = float(m.sample(m.clearance_m("furniture"), xy, outside=np.inf))
    c_wall = float(m.sample(m.clearance_m("wall"), xy, outside=np.inf))
    if c_furniture - radii[0] <= c_wall - radii[1]:
        kind, clearance = "furniture", c_furniture
    else:
        kind, clearance = "wall", c_wall
    return Blockage(kind, (float(xy[0]), float(xy[1])), distance, clearance)


def _simplify(path: np.ndarray, keep: np.ndarray, m: PlanningGrid) -> np.ndarray:
    """Greedy line-of-sight shortcutting: from each vertex jump to the farthest visible one.

    Segments are sampled every half cell against the guarded keep-out mask; a single grid step
    is always allowed (the search only steps between cells outside the guarded mask).
    """
    step = m.resolution_m / 2
    out = [path[0]]
    i, n = 0, len(path)
    while i < n - 1:
        offsets = path[i + 1 :] - path[i]
        span = float(np.max(np.linalg.norm(offsets, axis=1)))
        t = np.linspace(0.0, 1.0, max(2, int(np.ceil(span / step)) + 1))
        j = i + 1 + _last_clear(path[i], offsets, t, keep, m)
        out.append(path[j])
        i = j
    return np.asarray(out)


def _last_clear(
    origin: np.ndarray, offsets: np.ndarray, t: np.ndarray, keep: np.ndarray, m: PlanningGrid
) -> int:
    """The largest ``k`` whose segment ``origin -> origin + offsets[k]``, sampled at the
    fractions ``t``, avoids ``keep`` (``0`` if none does).

    Every ``_COARSE``-th point of every segment is tested first (most blocked segments already
    fail there); the segments that pass are then tested at every point from the last one
    backwards, in chunks of doubling size, stopping at the farthest clear one.
    """
    coarse = origin + t[None, ::_COARSE, None] * offsets[:, None, :]
    candidates = np.flatnonzero(~_in_mask(keep, m, coarse).any(axis=1))
    hi, size = len(candidates), _FIRST_CHUNK
    while hi > 0:
        lo = max(hi - size, 0)
        chunk = candidates[lo:hi]
        pts = origin + t[None, :, None] * offsets[chunk, None, :]
        clear = chunk[~_in_mask(keep, m, pts).any(axis=1)]
        if clear.size:
            return int(clear[-1])
        hi, size = lo, 2 * size
    return 0


def _in_mask(mask: np.ndarray, m: PlanningGrid, xy: np.ndarray) -> np.ndarray:
    """``mask`` at world points ``(..., 2)`` (nearest cell; ``False`` outside the window), as
    ``m.sample(mask, xy, outside=False)`` for a boolean layer, with less overhead."""
    cells = m.world_to_cell(xy)
    ny, nx = mask.shape
    ix, iy = cells[..., 0], cells[..., 1]
    inside = (ix >= 0) & (ix < nx) & (iy >= 0) & (iy < ny)
    return mask[np.clip(iy, 0, ny - 1), np.clip(ix, 0, nx - 1)] & inside


def _resample(vertices: np.ndarray, spacing_m: float) -> np.ndarray:
    """Points along the polyline (first vertex excluded) at most ``spacing_m`` apart.

    Every vertex is kept, so the resampled path runs on the same segments.
    """
    if len(vertices) < 2:
        return vertices.copy()
    samples, _, _ = segment_samples(vertices, spacing_m, skip_below_m=1e-9)
    if len(samples) == 0:
        return vertices[-1:].copy()
    return samples
