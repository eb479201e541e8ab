"""The geometric oracle of a scene: occupancy, exact clearance, the exit test, geodesic distance.

The oracle is for metrics and tests only; the agent never reads it.

* **Clearance** is exact: the signed distance from a point (the robot centre) to the nearest
  solid surface of :func:`~optisight.scenarios.footprint.footprint_shapes`.
* **Success** (:meth:`Oracle.is_success`) is topological: the robot centre stands in the space
  that the start room reaches only through its exit doorway (the hallway and what lies beyond
  it) *and* at least ``success_margin_m`` past the exit threshold along its outward normal. That
  space is a 4-connected flood fill over the scene's floor (room polygons and doorway gaps, walls
  and glass solid) from just beyond the exit, with the start room, the exit gap and every other
  doorway of the start room closed. A closet, ensuite or balcony entered through another
  doorway of the start room never counts, even where it lies beyond the exit's line.
* **Geodesic distance** (:meth:`Oracle.geodesic_distance_m`): the length of the shortest
  collision-free path of the robot centre to the success region. A cost-to-go map is computed
  once with :class:`skimage.graph.MCP_Geometric` (8-connected) on the grid of free robot-centre
  cells; the grid path is then shortened by line-of-sight checks against the exact clearance, so
  the length has no 8-connectivity bias on diagonals.
"""

from __future__ import annotations

import logging
import math
from typing import Any

import numpy as np
from scipy import ndimage
from skimage.graph import MCP_Geometric

from optisight.errors import ConfigError
from optisight.scenarios.footprint import (
    Shape,
    cell_centers,
    doorway_shapes,
    footprint_shapes,
    grid_geometry,
    inside_mask_points,
    signed_distance_field,
)
from optisight.scenarios.spec import SceneSpec

log = logging.getLogger(__name__)

_PAD_M = 0.3


class Oracle:
    """Privileged geometry of one scene.

    Args:
        spec: The scene.
        resolution_m: Grid cell size in metres (at most 0.05 for metrics).
        robot_radius_m: Radius of the robot footprint; a centre is free if its clearance is at
            least this.
        success_margin_m: How far past the exit threshold the robot centre must stand.

    Attributes:
        spec: The scene.
        shapes: The solid footprint shapes.
        resolution_m: Cell size.
        origin_xy: World position of the lower-left corner of cell ``[0, 0]``.
        occupancy: ``(rows, cols) bool``: solid cells (shapes and outside the rooms), not inflated.
        clearance_grid_m: ``(rows, cols)`` clearance of each cell centre (exact to the shapes,
            to the grid for the outside region).
        free: ``(rows, cols) bool``: cells where the robot centre may stand.
    """

    def __init__(
        self,
        spec: SceneSpec,
        resolution_m: float = 0.05,
        robot_radius_m: float = 0.18,
        success_margin_m: float = 0.5,
    ) -> None:
        if not 0.0 < resolution_m <= 0.25:
            raise ConfigError(f"resolution_m must be in (0, 0.25], got {resolution_m}")
        if robot_radius_m <= 0.0 or success_margin_m < 0.0:
            raise ConfigError("robot_radius_m must be > 0 and success_margin_m >= 0")
        self.spec = spec
        self.resolution_m = float(resolution_m)
        self.robot_radius_m = float(robot_radius_m)
        self.success_margin_m = float(success_margin_m)
        self.shapes: list[Shape] = footprint_shapes(spec)
        self.grid_shape, self.origin_xy = grid_geometry(spec, resolution_m, _PAD_M)
        centres = cell_centers(self.grid_shape, self.origin_xy, resolution_m)
        self._centres = centres
        inside = inside_mask_points(spec, centres, doorway_pad_m=resolution_m / 2.0)
        sdf = signed_distance_field(self.shapes, centres)
        outside = (~inside).reshape(self.grid_shape)
        # Distance from a cell centre to the nearest outside cell's edge (grid accuracy).
        d_out = ndimage.distance_transform_edt(~outside) * resolution_m - resolution_m / 2.0
        self.clearance_grid_m: np.ndarray = np.minimum(sdf.reshape(self.grid_shape), d_out)
        self.occupancy: np.ndarray = outside | (
            sdf.reshape(self.grid_shape) <= resolution_m * math.sqrt(0.5)
        )
        self.free: np.ndarray = (~outside) & (self.clearance_grid_m >= self.robot_radius_m)
        self._inside = inside.reshape(self.grid_shape)
        self._costs: dict[bool, np.ndarray] = {}
        self._mcp: dict[bool, MCP_Geometric] = {}
        self._success_cells: np.ndarray | None = None
        self._beyond_exit: np.ndarray | None = None
        self._kind_fields: tuple[np.ndarray, np.ndarray] | None = None

    # ---- exact queries ------------------------------------------------------------------------

    def clearances_m(self, points_xy: Any, kinds: tuple[str, ...] | None = None) -> np.ndarray:
        """Exact clearance of many points, ``(N, 2) -> (N,)`` metres (negative inside a solid)."""
        return signed_distance_field(self.shapes, points_xy, kinds)

    def clearance_m(self, xy: Any) -> float:
        """Distance from the robot centre at ``xy`` to the nearest obstacle surface, metres."""
        return float(self.clearances_m(xy)[0])

    def object_clearance_m(self, xy: Any) -> float:
        """Like :meth:`clearance_m` but to furniture and obstacles only (walls, door leaves and
        glass excluded); ``inf`` in a scene without objects."""
        return float(self.clearances_m(xy, ("object",))[0])

    def is_free(self, xy: Any) -> bool:
        """True if a robot centred at ``xy`` touches nothing and stands inside the scene."""
        pts = np.atleast_2d(np.asarray(xy, dtype=float))
        clear = self.clearances_m(pts)[0] >= self.robot_radius_m
        return bool(clear and inside_mask_points(self.spec, pts)[0])

    def is_success(self, xy: Any) -> bool:
        """True if the robot centre at ``xy`` has left the room through the exit.

        The centre must be outside the start-room polygon and at least ``success_margin_m``
        past the exit threshold along its outward normal.
        """
        return bool(self._success_points(np.atleast_2d(np.asarray(xy, dtype=float)))[0])

    def _success_points(self, pts: np.ndarray) -> np.ndarray:
        from optisight.scenarios.footprint import points_in_polygon

        centre, normal, _ = self.spec.exit_threshold()
        past = (pts - centre) @ normal >= self.success_margin_m
        ok = past & ~points_in_polygon(pts, self.spec.start_room.polygon)
        idx = np.floor((pts - self.origin_xy) / self.resolution_m).astype(int)
        rows, cols = idx[:, 1], idx[:, 0]
        n_rows, n_cols = self.grid_shape
        on_grid = (rows >= 0) & (rows < n_rows) & (cols >= 0) & (cols < n_cols)
        beyond = np.zeros(len(pts), dtype=bool)
        mask = self.beyond_exit_mask()
        beyond[on_grid] = mask[rows[on_grid], cols[on_grid]]
        return ok & beyond

    def start_room_doorways(self) -> list[str]:
        """Names of the doorways in the start room's walls (the exit among them)."""
        from optisight.scenarios.footprint import points_in_polygon

        names = []
        room = self.spec.start_room.polygon
        for wall in self.spec.walls:
            n = wall.left_normal
            for o in wall.openings:
                if o.kind != "doorway":
                    continue
                c = wall.point_at(o.center_m)
                off = wall.thickness_m / 2.0 + 2.0 * self.resolution_m
                probes = np.array([c + n * off, c - n * off])
                if points_in_polygon(probes, room).any():
                    names.append(o.name)
        return names

    def beyond_exit_mask(self) -> np.ndarray:
        """``(rows, cols) bool`` floor cells the start room reaches only through its exit.

        Cached. The flood runs over cells inside a room or doorway gap whose centre is at least
        half a cell from any wall or glass surface, with the start room, the exit gap and the
        start room's other doorways removed, seeded just beyond the exit threshold.
        """
        if self._beyond_exit is not None:
            return self._beyond_exit
        from optisight.scenarios.footprint import points_in_polygon

        res = self.resolution_m
        solid = signed_distance_field(self.shapes, self._centres, ("wall", "glass"))
        domain = self._inside & (solid.reshape(self.grid_shape) > res / 2.0)
        start = points_in_polygon(self._centres, self.spec.start_room.polygon)
        domain &= ~start.reshape(self.grid_shape)
        closed = set(self.start_room_doorways())
        for gap in doorway_shapes(self.spec, pad_m=res):
            if gap.name in closed:
                domain &= ~(gap.signed_distance(self._centres) <= res).reshape(self.grid_shape)
        labels, _ = ndimage.label(domain)
        centre, normal, _ = self.spec.exit_threshold()
        wall, _ = self.spec.exit
        seeds = set()
        for k in range(1, 9):
            i, j = self.cell_of(centre + normal * (wall.thickness_m / 2.0 + k * res))
            if 0 <= i < self.grid_shape[0] and 0 <= j < self.grid_shape[1] and labels[i, j]:
                seeds.add(int(labels[i, j]))
        if not seeds:
            log.warning("scene %s: no floor beyond the exit of the start room", self.spec.name)
        self._beyond_exit = np.isin(labels, sorted(seeds)) & (labels > 0)
        return self._beyond_exit

    def success_region_mask(self, free_only: bool = True) -> np.ndarray:
        """``(rows, cols) bool`` cells whose centre passes :meth:`is_success`.

        Args:
            free_only: Keep only cells where the robot centre may stand (else: inside the scene).
        """
        if self._success_cells is None:
            self._success_cells = self._success_points(self._centres).reshape(self.grid_shape)
        return self._success_cells & (self.free if free_only else self._inside)

    # ---- grid helpers -------------------------------------------------------------------------

    def cell_of(self, xy: Any) -> tuple[int, int]:
        """``(row, col)`` of the cell containing ``xy`` (may lie outside the grid)."""
        j = math.floor((float(xy[0]) - self.origin_xy[0]) / self.resolution_m)
        i = math.floor((float(xy[1]) - self.origin_xy[1]) / self.resolution_m)
        return i, j

    def cell_center(self, cell: tuple[int, int]) -> np.ndarray:
        """World centre ``(2,)`` of cell ``(row, col)``."""
        i, j = cell
        return self.origin_xy + (np.array([j, i], dtype=float) + 0.5) * self.resolution_m

    def exit_seal_mask(self) -> np.ndarray:
        """Cells covering the exit doorway gap (padded by the robot radius)."""
        _, opening = self.spec.exit
        pad = self.robot_radius_m
        gap = next(g for g in doorway_shapes(self.spec, pad_m=pad) if g.name == opening.name)
        d = gap.signed_distance(self._centres) <= self.resolution_m
        return d.reshape(self.grid_shape)

    def cost_to_go_m(self, seal_exit: bool = False) -> np.ndarray:
        """``(rows, cols)`` grid geodesic distance (8-connected) to the success region, metres;
        ``inf`` where unreachable or blocked. Computed once per oracle (and per ``seal_exit``).

        Args:
            seal_exit: Treat the exit doorway as solid (the region must then be unreachable).
        """
        if seal_exit not in self._costs:
            free = self.free & ~self.exit_seal_mask() if seal_exit else self.free
            costs = np.where(free, 1.0, np.inf)
            region = self.success_region_mask() & free
            # Seed the front only on the region's rim (the interior is at distance 0 anyway):
            # far fewer start points for MCP, same distances outside the region.
            rim = region & ndimage.binary_dilation(free & ~region, structure=np.ones((3, 3)))
            targets = np.argwhere(rim)
            mcp = MCP_Geometric(costs, fully_connected=True)
            if len(targets):
                cum, _ = mcp.find_costs([tuple(t) for t in targets])
                cum = np.where(np.isfinite(cum) & free, cum * self.resolution_m, np.inf)
                cum[region] = 0.0
            else:
                log.warning("scene %s has no free success cell", self.spec.name)
                cum = np.full(self.grid_shape, np.inf)
            self._costs[seal_exit] = cum
            self._mcp[seal_exit] = mcp
        return self._costs[seal_exit]

    def _entry_cell(self, xy: np.ndarray, seal_exit: bool) -> tuple[int, int] | None:
        """The reachable cell near ``xy`` (its own, else the best of its 5x5 block)."""
        cost = self.cost_to_go_m(seal_exit)
        i0, j0 = self.cell_of(xy)
        best, best_val = None, math.inf
        for di in range(-2, 3):
            for dj in range(-2, 3):
                i, j = i0 + di, j0 + dj
                if not (0 <= i < self.grid_shape[0] and 0 <= j < self.grid_shape[1]):
                    continue
                if not np.isfinite(cost[i, j]):
                    continue
                val = cost[i, j] + float(np.linalg.norm(self.cell_center((i, j)) - xy))
                if (di, dj) == (0, 0):
                    return i, j
                if val < best_val:
                    best, best_val = (i, j), val
        return best

    def free_mask(
        self, object_margin_m: float = 0.0, structure_margin_m: float = 0.0
    ) -> np.ndarray:
        """``(rows, cols) bool`` cells where the robot centre keeps extra margins.

        Args:
            object_margin_m: Extra distance from furniture/obstacles beyond the robot radius
                (the agent keeps 0.5 m).
            structure_margin_m: Extra distance from walls, door leaves and glass.
        """
        if object_margin_m == 0.0 and structure_margin_m == 0.0:
            return self.free
        if self._kind_fields is None:
            obj = signed_distance_field(self.shapes, self._centres, ("object",))
            structure = ("wall", "glass", "door_leaf")
            other = signed_distance_field(self.shapes, self._centres, structure)
            self._kind_fields = (obj.reshape(self.grid_shape), other.reshape(self.grid_shape))
        obj_f, other_f = self._kind_fields
        r = self.robot_radius_m
        return self.free & (obj_f >= r + object_margin_m) & (other_f >= r + structure_margin_m)

    def reachable(
        self,
        xy: Any,
        seal_exit: bool = False,
        object_margin_m: float = 0.0,
        structure_margin_m: float = 0.0,
    ) -> bool:
        """True if the success region is connected to the free cell at ``xy`` (8-connected).

        Cheaper than :meth:`geodesic_distance_m` (connected components, no distances).

        Args:
            xy: Start point in world metres.
            seal_exit: Treat the exit doorway as solid.
            object_margin_m: See :meth:`free_mask`.
            structure_margin_m: See :meth:`free_mask`.
        """
        free = self.free_mask(object_margin_m, structure_margin_m)
        if seal_exit:
            free = free & ~self.exit_seal_mask()
        labels, _ = ndimage.label(free, structure=np.ones((3, 3)))
        i, j = self.cell_of(xy)
        if not (0 <= i < self.grid_shape[0] and 0 <= j < self.grid_shape[1]) or not labels[i, j]:
            return False
        return bool(np.any(self.success_region_mask(free_only=False) & (labels == labels[i, j])))

    # ---- paths --------------------------------------------------------------------------------

    def shortest_path(self, xy: Any, seal_exit: bool = False) -> np.ndarray:
        """The shortest collision-free path of the robot centre from ``xy`` to the success region.

        Args:
            xy: Start point in world metres.
            seal_exit: Plan as if the exit doorway were solid.

        Returns:
            ``(N, 2)`` world points from ``xy`` to a point in the success region (line-of-sight
            shortened); ``(1, 2)`` if ``xy`` already succeeds; ``(0, 2)`` if unreachable.
        """
        start = np.asarray(xy, dtype=float).reshape(2)
        if self.is_success(start):
            return start[None, :]
        cell = self._entry_cell(start, seal_exit)
        if cell is None:
            return np.zeros((0, 2))
        mcp = self._mcp[seal_exit]
        cells = mcp.traceback(cell)[::-1]  # from the start cell to a success cell
        pts = np.array([self.cell_center(c) for c in cells])
        pts = np.vstack([start[None, :], pts])
        return self._shorten(pts)

    def geodesic_distance_m(self, xy: Any, seal_exit: bool = False) -> float:
        """Length of :meth:`shortest_path` in metres: 0 inside the success region, ``inf`` if
        the region cannot be reached from ``xy``."""
        path = self.shortest_path(xy, seal_exit)
        if len(path) == 0:
            return math.inf
        return float(np.sum(np.linalg.norm(np.diff(path, axis=0), axis=1)))

    def _visible(self, a: np.ndarray, b: np.ndarray) -> bool:
        """True if the robot can move straight from ``a`` to ``b`` (exact clearance check).

        Samples every half cell. The clearance is 1-Lipschitz, so a sample whose cell-centre
        clearance minus its offset from that centre already exceeds the radius is free; only the
        remaining samples are checked against the exact shapes.
        """
        n = max(2, math.ceil(np.linalg.norm(b - a) / (self.resolution_m / 2.0)) + 1)
        samples = (a + np.linspace(0.0, 1.0, n)[:, None] * (b - a))[1:]
        idx = np.floor((samples - self.origin_xy) / self.resolution_m).astype(int)
        rows, cols = idx[:, 1], idx[:, 0]
        if np.any(
            (rows < 0) | (rows >= self.grid_shape[0]) | (cols < 0) | (cols >= self.grid_shape[1])
        ):
            return False
        if not np.all(self._inside[rows, cols]):
            return False
        centres = self.origin_xy + (np.stack([cols, rows], axis=1) + 0.5) * self.resolution_m
        bound = self.clearance_grid_m[rows, cols] - np.linalg.norm(samples - centres, axis=1)
        unsure = bound < self.robot_radius_m
        if not unsure.any():
            return True
        return bool(np.all(self.clearances_m(samples[unsure]) >= self.robot_radius_m - 1e-9))

    def _shorten(self, pts: np.ndarray) -> np.ndarray:
        """Line-of-sight shortcutting of a grid path.

        From each anchor, the farthest path point in straight view is found by galloping then
        bisection (every accepted segment is checked, so the result stays collision-free).
        """
        if len(pts) <= 2:
            return pts
        out = [pts[0]]
        anchor, last = 0, len(pts) - 1
        while anchor < last:
            good, step = anchor + 1, 1
            probe = min(anchor + 2, last)
            while probe > good and self._visible(pts[anchor], pts[probe]):
                good = probe
                step *= 2
                probe = min(anchor + 1 + step, last)
            bad = probe if probe > good else good + 1
            while bad - good > 1:
                mid = (good + bad) // 2
                if self._visible(pts[anchor], pts[mid]):
                    good = mid
                else:
                    bad = mid
            out.append(pts[good])
            anchor = good
        return np.array(out)
