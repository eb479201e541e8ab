"""A world-anchored, robot-centred 2D obstacle map built from the agent's own depth images.

Grid convention: arrays are indexed ``[iy, ix]``; cell ``(ix, iy)`` covers world
``[x0 + ix*res, x0 + (ix+1)*res) x [y0 + iy*res, y0 + (iy+1)*res)`` where ``(x0, y0)`` is
:attr:`ObstacleMap.origin_xy`, always a multiple of the resolution so that re-centring shifts
the data by whole cells.

The map keeps a log-odds occupancy per cell (hits add, floor sightings subtract, clamped), so a
noisy pixel fades after the next clean view, plus a flag for cells that ever showed points above
the structure height. Derived layers (classes, clearance fields, inflated keep-out mask) are
computed on demand and cached until the next update. It never reads
``Observation.ground_truth``.
"""

from __future__ import annotations

import logging
from typing import Any, Literal

import numpy as np

from optisight.errors import ConfigError
from optisight.mapping.config import CellClass, ObstacleMapConfig
from optisight.mapping.evidence import frame_evidence
from optisight.mapping.layers import (
    distance_m,
    grow_square,
    long_regions,
    readonly,
    shift_cells,
)
from optisight.types import CameraIntrinsics, Observation

logger = logging.getLogger(__name__)

ClearanceKind = Literal["obstacle", "structure", "wall", "furniture", "any"]
"""Cell sets a clearance can be measured to: the OBSTACLE or STRUCTURE class, the wall-like
part of STRUCTURE (``wall``: gets the wall margin), everything else occupied (``furniture``:
gets the furniture margin), or any occupied cell."""


class ObstacleMap:
    """Local floor/obstacle grid around the robot.

    Args:
        config: Map settings.
        center_xy: World point the window starts centred on; if ``None`` the first
            integrated observation's robot position is used.

    >>> m = ObstacleMap(center_xy=(0.0, 0.0))
    >>> m.shape, m.origin_xy.tolist()
    ((200, 200), [-5.0, -5.0])
    >>> m.world_to_cell([0.01, -0.01]).tolist()
    [100, 99]
    """

    def __init__(
        self,
        config: ObstacleMapConfig | None = None,
        center_xy: tuple[float, float] | np.ndarray | None = None,
    ) -> None:
        self.config = config or ObstacleMapConfig()
        n = self.config.cells
        self._n = n
        self._origin_cell = np.zeros(2, dtype=np.int64)
        self._anchored = False
        self._log_odds = np.zeros((n, n), dtype=np.float32)
        self._seen = np.zeros((n, n), dtype=bool)
        self._tall = np.zeros((n, n), dtype=bool)
        self._wall = np.zeros((n, n), dtype=bool)
        self._max_height_m = np.full((n, n), -np.inf, dtype=np.float32)
        self._frames = 0
        self._recenters = 0
        self._version = 0
        self._cache: dict[str, Any] = {}
        self._memo: dict[str, tuple[tuple[np.ndarray, ...], np.ndarray]] = {}
        if center_xy is not None:
            self.recenter(center_xy)

    # ---- geometry of the window ---------------------------------------------------------------

    @property
    def shape(self) -> tuple[int, int]:
        """``(rows, cols)`` = ``(ny, nx)`` of every layer."""
        return (self._n, self._n)

    @property
    def resolution_m(self) -> float:
        """Cell edge in metres."""
        return self.config.resolution_m

    @property
    def obstacle_inflation_m(self) -> float:
        """Keep-out radius of the robot centre around furniture cells."""
        return self.config.obstacle_inflation_m

    @property
    def structure_inflation_m(self) -> float:
        """Keep-out radius of the robot centre around wall cells."""
        return self.config.structure_inflation_m

    @property
    def origin_xy(self) -> np.ndarray:
        """World ``(x, y)`` of the lower-left window corner, metres."""
        return self._origin_cell.astype(float) * self.config.resolution_m

    @property
    def version(self) -> int:
        """Incremented on every change (for callers that cache derived data)."""
        return self._version

    @property
    def frames_integrated(self) -> int:
        """Number of depth images integrated so far."""
        return self._frames

    def bounds(self) -> tuple[float, float, float, float]:
        """``(x_min, y_min, x_max, y_max)`` of the window in world metres."""
        x0, y0 = self.origin_xy
        size = self.config.size_m
        return (float(x0), float(y0), float(x0 + size), float(y0 + size))

    def world_to_cell(self, xy: Any) -> np.ndarray:
        """World points ``(..., 2)`` to integer cells ``(..., 2)`` as ``(ix, iy)``.

        Cells may lie outside the window; check with :meth:`in_window`.
        """
        p = np.asarray(xy, dtype=float)
        return np.floor(p / self.config.resolution_m).astype(np.int64) - self._origin_cell

    def cell_to_world(self, cells: Any) -> np.ndarray:
        """Integer cells ``(..., 2)`` as ``(ix, iy)`` to the world ``(x, y)`` of their centres."""
        c = np.asarray(cells, dtype=float)
        return (c + self._origin_cell + 0.5) * self.config.resolution_m

    def in_window(self, cells: Any) -> np.ndarray:
        """``(...)`` bool: the ``(ix, iy)`` cells lie inside the window."""
        c = np.asarray(cells)
        return (c[..., 0] >= 0) & (c[..., 0] < self._n) & (c[..., 1] >= 0) & (c[..., 1] < self._n)

    def contains_xy(self, xy: Any) -> np.ndarray:
        """``(...)`` bool: the world points lie inside the window."""
        return self.in_window(self.world_to_cell(xy))

    def recenter(self, center_xy: Any) -> None:
        """Move the window so it is centred on ``center_xy``, keeping the overlapping data."""
        c = np.asarray(center_xy, dtype=float)
        new_origin = np.round(c / self.config.resolution_m).astype(np.int64) - self._n // 2
        if not self._anchored:
            self._origin_cell = new_origin
            self._anchored = True
            self._touch()
            return
        shift = new_origin - self._origin_cell
        if not shift.any():
            return
        self._log_odds = shift_cells(self._log_odds, shift, 0.0)
        self._seen = shift_cells(self._seen, shift, False)
        self._tall = shift_cells(self._tall, shift, False)
        self._wall = shift_cells(self._wall, shift, False)
        self._max_height_m = shift_cells(self._max_height_m, shift, -np.inf)
        self._origin_cell = new_origin
        self._recenters += 1
        logger.debug("obstacle map re-centred by %s cells", shift.tolist())
        self._touch()

    def follow(self, robot_xy: Any) -> bool:
        """Re-centre on the robot if it came within ``recenter_margin_m`` of an edge.

        Returns:
            True if the window moved.
        """
        if not self._anchored:
            self.recenter(robot_xy)
            return True
        x0, y0, x1, y1 = self.bounds()
        x, y = np.asarray(robot_xy, dtype=float)
        margin = self.config.recenter_margin_m
        if min(x - x0, x1 - x, y - y0, y1 - y) < margin:
            self.recenter((x, y))
            return True
        return False

    # ---- updates ------------------------------------------------------------------------------

    def integrate(self, observation: Observation) -> dict[str, int]:
        """Fuse one observation (any camera tilt) using only its depth, intrinsics and pose.

        Returns:
            Counts for traces: ``hit_cells``, ``free_cells``, ``points``.
        """
        return self.integrate_depth(
            observation.depth_m,
            observation.intrinsics,
            observation.T_world_camera,
            robot_xy=observation.pose.xy,
        )

    def integrate_depth(
        self,
        depth_m: np.ndarray,
        intrinsics: CameraIntrinsics,
        T_world_camera: np.ndarray,
        robot_xy: Any = None,
    ) -> dict[str, int]:
        """Fuse a depth image given explicitly (see :meth:`integrate`).

        Args:
            depth_m: ``(H, W)`` z-depth in metres, ``inf`` for no hit.
            intrinsics: Camera intrinsics matching ``depth_m``.
            T_world_camera: ``(4, 4)`` camera-to-world transform.
            robot_xy: Robot position used to re-centre the window; defaults to the camera's.
        """
        if depth_m.shape != (intrinsics.height, intrinsics.width):
            raise ConfigError(
                f"depth_m is {depth_m.shape} but the intrinsics say "
                f"{(intrinsics.height, intrinsics.width)}; pass the intrinsics of this image"
            )
        T = np.asarray(T_world_camera, dtype=float)
        self.follow(T[:2, 3] if robot_xy is None else robot_xy)
        ev = frame_evidence(depth_m, intrinsics, T, self.origin_xy, self._n, self.config)
        cfg = self.config
        lo = self._log_odds.reshape(-1)
        lo[ev.hit] += cfg.log_odds_hit
        lo[ev.free] += cfg.log_odds_miss
        np.clip(lo, cfg.log_odds_min, cfg.log_odds_max, out=lo)
        seen = self._seen.reshape(-1)
        seen |= ev.hit | ev.free
        self._tall.reshape(-1)[ev.tall] = True
        self._wall.reshape(-1)[ev.wall] = True
        np.maximum.at(self._max_height_m.reshape(-1), ev.height_idx, ev.height_z_m)
        self._frames += 1
        self._touch()
        return {
            "hit_cells": int(ev.hit.sum()),
            "free_cells": int(ev.free.sum()),
            "points": ev.points_used,
        }

    def mark_obstacle(
        self, xy: Any, radius_m: float, structure: bool = False, wall: bool = False
    ) -> int:
        """Mark a disk as occupied (e.g. where the robot collided).

        Args:
            xy: World centre ``(x, y)`` in metres.
            radius_m: Disk radius; the cell containing ``xy`` is always marked.
            structure: Mark it STRUCTURE (tall: furniture margin) instead of OBSTACLE.
            wall: Mark it a wall (STRUCTURE with the smaller wall margin).

        Returns:
            The number of cells marked inside the window.
        """
        centre = np.asarray(xy, dtype=float)
        if not self._anchored:
            self.recenter(centre)
        rows, cols = self._disk(centre, radius_m)
        self._log_odds[rows, cols] = self.config.log_odds_max
        self._seen[rows, cols] = True
        if structure or wall:
            self._tall[rows, cols] = True
        if wall:
            self._wall[rows, cols] = True
        self._touch()
        return len(rows)

    def mark_free(self, xy: Any, radius_m: float) -> int:
        """Mark a disk as seen free (e.g. the footprint the robot itself stands on).

        Occupied evidence there is reset to the free clamp; returns the cells marked.
        """
        centre = np.asarray(xy, dtype=float)
        if not self._anchored:
            self.recenter(centre)
        rows, cols = self._disk(centre, radius_m)
        self._log_odds[rows, cols] = self.config.log_odds_min
        self._seen[rows, cols] = True
        self._touch()
        return len(rows)

    def clear(self) -> None:
        """Forget everything (the window stays where it is)."""
        self._log_odds[:] = 0.0
        self._seen[:] = False
        self._tall[:] = False
        self._wall[:] = False
        self._max_height_m[:] = -np.inf
        self._frames = 0
        self._touch()

    # ---- derived layers -----------------------------------------------------------------------

    @property
    def log_odds(self) -> np.ndarray:
        """``(ny, nx)`` float32 occupancy log-odds (read-only view)."""
        return readonly(self._log_odds)

    @property
    def max_height_m(self) -> np.ndarray:
        """``(ny, nx)`` highest point seen per cell (``-inf`` where none), read-only."""
        return readonly(self._max_height_m)

    @property
    def occupied(self) -> np.ndarray:
        """``(ny, nx)`` bool: OBSTACLE or STRUCTURE."""
        return self._cached("occupied", lambda: self._log_odds > self.config.occupied_log_odds)

    @property
    def structure(self) -> np.ndarray:
        """``(ny, nx)`` bool: occupied cells with structure-height points seen in them or
        within ``structure_neighbourhood_m`` (walls, tall furniture)."""
        return self._cached(
            "structure",
            lambda: self.occupied & self._near(self._tall),
            inputs=lambda: (self.occupied, self._tall),
        )

    @property
    def wall(self) -> np.ndarray:
        """``(ny, nx)`` bool: walls, which get the wall margin.

        The core is STRUCTURE cells with points above ``wall_height_m`` seen in them or within
        ``structure_neighbourhood_m``, plus STRUCTURE cells in occupied regions at least
        ``wall_min_length_m`` long (a wall whose top is out of view, possibly broken by
        low-seen cells, is one long region); any occupied cell within
        ``structure_neighbourhood_m`` of the core belongs to the wall too (a skirting board, a
        door casing, the far face of a wall seen low through a doorway).
        """

        def build() -> np.ndarray:
            s = self.structure
            core = s & (self._near(self._wall) | long_regions(self.occupied, self.config))
            return self.occupied & self._near(core)

        return self._cached(
            "wall", build, inputs=lambda: (self.occupied, self.structure, self._wall)
        )

    def _near(self, evidence: np.ndarray) -> np.ndarray:
        """``evidence`` grown by ``structure_neighbourhood_m`` (square)."""
        k = int(self.config.structure_neighbourhood_m / self.resolution_m + 1e-9)
        if k <= 0 or not evidence.any():
            return evidence
        return grow_square(evidence, k)

    @property
    def obstacle(self) -> np.ndarray:
        """``(ny, nx)`` bool: occupied cells that are not structure (furniture)."""
        return self._cached("obstacle", lambda: self.occupied & ~self.structure)

    @property
    def free(self) -> np.ndarray:
        """``(ny, nx)`` bool: observed and not occupied."""
        return self._cached("free", lambda: self._seen & ~self.occupied)

    @property
    def unknown(self) -> np.ndarray:
        """``(ny, nx)`` bool: never observed."""
        return self._cached("unknown", lambda: ~self._seen)

    @property
    def classes(self) -> np.ndarray:
        """``(ny, nx)`` uint8 :class:`CellClass` per cell."""

        def build() -> np.ndarray:
            out = np.full(self.shape, CellClass.UNKNOWN, dtype=np.uint8)
            out[self.free] = CellClass.FREE
            out[self.obstacle] = CellClass.OBSTACLE
            out[self.structure] = CellClass.STRUCTURE
            return out

        return self._cached("classes", build)

    def clearance_m(self, kind: ClearanceKind = "any") -> np.ndarray:
        """``(ny, nx)`` float distance in metres from each cell centre to the nearest occupied
        cell centre of ``kind`` (see :data:`ClearanceKind`; ``inf`` if there is none)."""
        masks = {
            "obstacle": lambda: self.obstacle,
            "structure": lambda: self.structure,
            "wall": lambda: self.wall,
            "furniture": lambda: self.occupied & ~self.wall,
        }
        if kind == "any":
            return self._cached(
                "clearance_any",
                lambda: np.minimum(self.clearance_m("furniture"), self.clearance_m("wall")),
            )
        if kind not in masks:
            raise ConfigError(f"kind must be one of {[*masks, 'any']}, got {kind!r}")
        return self._cached(
            f"clearance_{kind}",
            lambda: distance_m(masks[kind](), self.resolution_m),
            inputs=lambda: (masks[kind](),),
        )

    @property
    def inflated(self) -> np.ndarray:
        """``(ny, nx)`` bool keep-out mask for the robot centre: within
        ``robot_radius + safety_margin`` of furniture cells (OBSTACLE and compact STRUCTURE) or
        ``robot_radius + wall_margin`` of wall cells."""
        return self.keep_out(0, 1.0)

    def inflation_radii_m(self, margin_scale: float = 1.0) -> tuple[float, float]:
        """``(furniture_m, wall_m)`` keep-out radii with both margins scaled by
        ``margin_scale`` (the robot radius is never scaled, and furniture keeps at least
        ``ObstacleMapConfig.furniture_floor_m``)."""
        cfg = self.config
        return (
            max(cfg.robot_radius_m + margin_scale * cfg.safety_margin_m, cfg.furniture_floor_m),
            cfg.robot_radius_m + margin_scale * cfg.wall_margin_m,
        )

    def keep_out(self, guard_cells: int = 0, margin_scale: float = 1.0) -> np.ndarray:
        """``(ny, nx)`` bool: the keep-out mask with margins scaled by ``margin_scale``, grown
        by ``guard_cells`` cells (square)."""
        if margin_scale <= 0:
            raise ConfigError(f"margin_scale must be > 0, got {margin_scale}")
        key = f"keep_out_{guard_cells}_{margin_scale:.6f}"

        def build() -> np.ndarray:
            if guard_cells > 0:
                base = self.keep_out(0, margin_scale)
                return grow_square(base, guard_cells)
            furniture_m, wall_m = self.inflation_radii_m(margin_scale)
            return (self.clearance_m("furniture") < furniture_m) | (
                self.clearance_m("wall") < wall_m
            )

        def inputs() -> tuple[np.ndarray, ...]:
            if guard_cells > 0:
                return (self.keep_out(0, margin_scale),)
            return (self.clearance_m("furniture"), self.clearance_m("wall"))

        return self._cached(key, build, inputs=inputs)

    def is_traversable(self, xy: Any, margin_scale: float = 1.0) -> bool:
        """True if the robot centre may stand at ``xy``: outside the keep-out mask (points
        outside the window count as traversable, like unknown cells)."""
        return not bool(self.sample(self.keep_out(0, margin_scale), xy, outside=False))

    def free_distance_m(
        self, xy: Any, heading_rad: float, max_m: float = 3.0, unknown_is_free: bool = True
    ) -> float:
        """How far the robot can drive from ``xy`` along ``heading_rad`` before its footprint
        touches an occupied cell (or, with ``unknown_is_free=False``, enters unknown space);
        at most ``max_m``. Points outside the window count as unknown."""
        step = self.resolution_m / 2
        dist = np.arange(1, int(np.ceil(max_m / step)) + 1) * step
        dist = np.minimum(dist, max_m)
        d = np.array([np.cos(heading_rad), np.sin(heading_rad)])
        pts = np.asarray(xy, dtype=float).reshape(2) + dist[:, None] * d
        blocked = self.sample(self.clearance_m("any"), pts, outside=np.inf) < (
            self.config.robot_radius_m
        )
        if not unknown_is_free:
            blocked |= self.sample(self.unknown, pts, outside=True).astype(bool)
        hits = np.flatnonzero(blocked)
        return float(max_m if hits.size == 0 else (dist[hits[0]] - step if hits[0] else 0.0))

    def sample(self, layer: np.ndarray, xy: Any, outside: Any = None) -> np.ndarray:
        """Values of a ``(ny, nx)`` layer at world points ``(..., 2)`` (nearest cell).

        Points outside the window get ``outside`` (default: ``nan`` for float layers, else
        0 / False); the result keeps the layer's dtype for non-float layers.
        """
        cells = self.world_to_cell(xy)
        inside = self.in_window(cells)
        ix = np.clip(cells[..., 0], 0, self._n - 1)
        iy = np.clip(cells[..., 1], 0, self._n - 1)
        values = layer[iy, ix]
        is_float = np.issubdtype(layer.dtype, np.floating)
        if outside is None:
            outside = np.nan if is_float else 0
        out = np.where(inside, values, outside)
        return out if is_float else out.astype(layer.dtype)

    def to_dict(self) -> dict[str, Any]:
        """A JSON-ready summary for traces."""
        return {
            "resolution_m": self.config.resolution_m,
            "size_m": self.config.size_m,
            "origin_xy": [float(v) for v in self.origin_xy],
            "frames": self._frames,
            "recenters": self._recenters,
            "cells": {
                "free": int(self.free.sum()),
                "obstacle": int(self.obstacle.sum()),
                "structure": int(self.structure.sum()),
                "wall": int(self.wall.sum()),
                "unknown": int(self.unknown.sum()),
                "inflated": int(self.inflated.sum()),
            },
        }

    def render_rgb(self, **kwargs: Any) -> np.ndarray:
        """An RGB debug image of the map; see :func:`optisight.mapping.render.render_map`."""
        from optisight.mapping.render import render_map

        return render_map(self, **kwargs)

    # ---- internals ----------------------------------------------------------------------------

    def _disk(self, centre: np.ndarray, radius_m: float) -> tuple[np.ndarray, np.ndarray]:
        """Rows and columns of the window cells whose centres lie within ``radius_m`` of
        ``centre``, plus the cell containing it."""
        c = self.world_to_cell(centre)
        r_cells = int(np.ceil(radius_m / self.config.resolution_m)) + 1
        gx, gy = np.meshgrid(
            np.arange(c[0] - r_cells, c[0] + r_cells + 1),
            np.arange(c[1] - r_cells, c[1] + r_cells + 1),
        )
        centres = self.cell_to_world(np.stack([gx, gy], axis=-1))
        disk = np.hypot(*(centres - centre).transpose(2, 0, 1)) <= radius_m
        disk |= (gx == c[0]) & (gy == c[1])
        disk &= (gx >= 0) & (gx < self._n) & (gy >= 0) & (gy < self._n)
        return gy[disk], gx[disk]

    def _touch(self) -> None:
        self._version += 1
        self._cache.clear()

    def _cached(self, key: str, build: Any, inputs: Any = None) -> np.ndarray:
        """The layer ``key`` of this version, built on first use.

        With ``inputs`` (a callable returning the arrays the layer is a function of), the
        layer built for an earlier version is reused while those arrays are unchanged: most
        frames leave the occupied masks as they were, so their distance transforms and
        keep-out masks need not be recomputed.
        """
        value = self._cache.get(key)
        if value is not None:
            return value
        if inputs is None:
            value = readonly(build())
        else:
            args = inputs()
            memo = self._memo.get(key)
            if memo is not None and _same_arrays(memo[0], args):
                value = memo[1]
            else:
                value = build()
                value.setflags(write=False)
                self._memo[key] = (tuple(a.copy() if a.flags.writeable else a for a in args), value)
        self._cache[key] = value
        return value


def _same_arrays(old: tuple[np.ndarray, ...], new: tuple[np.ndarray, ...]) -> bool:
    """True if the two tuples hold equal arrays (the same objects, or equal shape and content)."""
    return len(old) == len(new) and all(
        a is b or (a.shape == b.shape and np.array_equal(a, b))
        for a, b in zip(old, new, strict=True)
    )
