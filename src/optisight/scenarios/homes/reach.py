"""Where the robot centre may stand in a scene and what it can reach (for the validators).

Built on the exact footprint shapes of :mod:`optisight.scenarios.footprint`, like the simulator
oracle (which the scenario layer must not import): a grid of cell centres, their exact
clearance to the solids (and, to grid accuracy, to the outside of every room), free cells where
the clearance is at least the robot radius, 8-connected components, and grid geodesic
distances with :class:`skimage.graph.MCP_Geometric`.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from scipy import ndimage
from skimage.graph import MCP_Geometric

from optisight.scenarios.footprint import (
    cell_centers,
    doorway_shapes,
    footprint_shapes,
    grid_geometry,
    inside_mask_points,
    points_in_polygon,
    signed_distance_field,
)
from optisight.scenarios.spec import SceneSpec

_EIGHT = np.ones((3, 3), dtype=bool)


class FreeSpace:
    """Free robot-centre cells of a scene.

    Args:
        spec: The scene.
        robot_radius_m: Robot footprint radius.
        resolution_m: Cell size.

    Attributes:
        clearance_m: ``(rows, cols)`` clearance of each cell centre in metres.
        free: ``(rows, cols) bool`` cells where the robot centre may stand.
    """

    def __init__(self, spec: SceneSpec, robot_radius_m: float, resolution_m: float = 0.05) -> None:
        self.spec, self.radius_m, self.res = spec, robot_radius_m, resolution_m
        self.shape, self.origin = grid_geometry(spec, resolution_m, 0.3)
        self.centres = cell_centers(self.shape, self.origin, resolution_m)
        self.shapes = footprint_shapes(spec)
        inside = inside_mask_points(spec, self.centres, doorway_pad_m=resolution_m / 2)
        outside = (~inside).reshape(self.shape)
        d_out = ndimage.distance_transform_edt(~outside) * resolution_m - resolution_m / 2
        sdf = signed_distance_field(self.shapes, self.centres).reshape(self.shape)
        self.clearance_m = np.minimum(sdf, d_out)
        self.free = (~outside) & (self.clearance_m >= robot_radius_m)

    def cell(self, xy: Any) -> tuple[int, int]:
        """``(row, col)`` of the cell holding ``xy``."""
        return (
            math.floor((float(xy[1]) - self.origin[1]) / self.res),
            math.floor((float(xy[0]) - self.origin[0]) / self.res),
        )

    def room_mask(self, room_name: str) -> np.ndarray:
        """``(rows, cols) bool`` cells whose centre lies in the named room."""
        room = next(r for r in self.spec.rooms if r.name == room_name)
        return points_in_polygon(self.centres, room.polygon).reshape(self.shape)

    def component(self, xy: Any, sealed: tuple[str, ...] = ()) -> np.ndarray:
        """``(rows, cols) bool`` free cells 8-connected to ``xy``, with the named doorways
        sealed (their gap, padded by the robot radius, made solid); empty if ``xy`` is not
        free."""
        free = self.free.copy()
        for gap in doorway_shapes(self.spec, pad_m=self.radius_m):
            if gap.name in sealed:
                free &= (gap.signed_distance(self.centres) > self.res).reshape(self.shape)
        labels, _ = ndimage.label(free, structure=_EIGHT)
        i, j = self.cell(xy)
        if not (0 <= i < self.shape[0] and 0 <= j < self.shape[1]) or not labels[i, j]:
            return np.zeros(self.shape, dtype=bool)
        return labels == labels[i, j]

    def geodesic_m(self, xy: Any, target: np.ndarray) -> float:
        """Grid geodesic distance (8-connected) from ``xy`` to the nearest ``target`` cell;
        ``inf`` if none is reachable."""
        i, j = self.cell(xy)
        if not self.free[i, j]:
            return math.inf
        mcp = MCP_Geometric(np.where(self.free, 1.0, np.inf), fully_connected=True)
        cum, _ = mcp.find_costs([(i, j)])
        vals = cum[target & self.free]
        return float(vals.min() * self.res) if vals.size else math.inf
