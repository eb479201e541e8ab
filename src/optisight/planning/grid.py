"""What the planner needs from a map: the :class:`PlanningGrid` protocol.

:class:`optisight.mapping.ObstacleMap` implements it; planning depends only on this protocol,
so the two layer-1 packages stay independent.
"""

from __future__ import annotations

from typing import Any, Protocol, runtime_checkable

import numpy as np


@runtime_checkable
class PlanningGrid(Protocol):
    """A square-celled floor grid with a keep-out mask and clearance fields.

    Layers are ``(ny, nx)`` arrays indexed ``[iy, ix]``; cells are ``(ix, iy)``.
    """

    @property
    def resolution_m(self) -> float:
        """Cell edge in metres."""
        ...

    @property
    def shape(self) -> tuple[int, int]:
        """``(ny, nx)``."""
        ...

    @property
    def unknown(self) -> np.ndarray:
        """``(ny, nx)`` bool: never observed."""
        ...

    @property
    def inflated(self) -> np.ndarray:
        """``(ny, nx)`` bool keep-out mask of the robot centre."""
        ...

    @property
    def obstacle_inflation_m(self) -> float:
        """Keep-out radius around furniture cells."""
        ...

    @property
    def structure_inflation_m(self) -> float:
        """Keep-out radius around wall cells."""
        ...

    def inflation_radii_m(self, margin_scale: float = 1.0) -> tuple[float, float]:
        """``(furniture_m, wall_m)`` keep-out radii with the margins scaled."""
        ...

    def keep_out(self, guard_cells: int = 0, margin_scale: float = 1.0) -> np.ndarray:
        """The keep-out mask (margins scaled) grown by ``guard_cells`` cells."""
        ...

    def clearance_m(self, kind: Any = "any") -> np.ndarray:
        """Distance field to occupied cells of ``kind`` (``furniture``, ``wall``, ``any`` ...)."""
        ...

    def sample(self, layer: np.ndarray, xy: Any, outside: Any = None) -> np.ndarray:
        """Layer values at world points (nearest cell)."""
        ...

    def world_to_cell(self, xy: Any) -> np.ndarray:
        """World points to ``(ix, iy)`` cells."""
        ...

    def cell_to_world(self, cells: Any) -> np.ndarray:
        """``(ix, iy)`` cells to world cell centres."""
        ...

    def contains_xy(self, xy: Any) -> np.ndarray:
        """True for world points inside the grid."""
        ...

    def bounds(self) -> tuple[float, float, float, float]:
        """``(x_min, y_min, x_max, y_max)`` in world metres."""
        ...
