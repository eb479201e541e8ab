"""RGB debug rendering of an obstacle map (north = +Y up)."""

from __future__ import annotations

import itertools
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:
    from optisight.mapping.obstacle_map import ObstacleMap

UNKNOWN_RGB = (120, 120, 120)
FREE_RGB = (236, 236, 236)
INFLATED_FREE_RGB = (250, 214, 170)
INFLATED_UNKNOWN_RGB = (170, 140, 110)
OBSTACLE_RGB = (214, 84, 28)
STRUCTURE_RGB = (30, 34, 60)
ROBOT_RGB = (30, 90, 230)
PATH_RGB = (20, 160, 60)


def render_map(
    obstacle_map: ObstacleMap,
    robot_xy: Any = None,
    path_xy: Any = None,
    scale: int = 2,
) -> np.ndarray:
    """Draw the map's classes, inflation, an optional robot position and path.

    Args:
        obstacle_map: The map to draw.
        robot_xy: World ``(x, y)`` of the robot, drawn as a blue disk of the robot radius.
        path_xy: ``(N, 2)`` world polyline drawn in green (e.g. a plan's waypoints).
        scale: Integer upsampling of each cell (pixels per cell).

    Returns:
        ``(ny*scale, nx*scale, 3) uint8`` RGB, image up = world +Y.
    """
    m = obstacle_map
    img = np.empty((*m.shape, 3), dtype=np.uint8)
    img[:] = UNKNOWN_RGB
    img[m.free] = FREE_RGB
    img[m.inflated & m.free] = INFLATED_FREE_RGB
    img[m.inflated & m.unknown] = INFLATED_UNKNOWN_RGB
    img[m.obstacle] = OBSTACLE_RGB
    img[m.structure] = STRUCTURE_RGB
    res = m.resolution_m
    if path_xy is not None:
        pts = np.asarray(path_xy, dtype=float).reshape(-1, 2)
        for a, b in itertools.pairwise(pts):
            n = max(2, int(np.ceil(np.linalg.norm(b - a) / (res / 2))) + 1)
            _paint(img, m, a + np.linspace(0, 1, n)[:, None] * (b - a), PATH_RGB)
        _paint(img, m, pts, PATH_RGB)
    if robot_xy is not None:
        c = np.asarray(robot_xy, dtype=float)
        r = m.config.robot_radius_m
        ang = np.linspace(0, 2 * np.pi, 8, endpoint=False)
        rings = [c + rr * np.stack([np.cos(ang), np.sin(ang)], -1) for rr in np.arange(0, r, res)]
        _paint(img, m, np.concatenate([c[None], *rings]), ROBOT_RGB)
    img = np.flipud(img)
    if scale > 1:
        img = np.repeat(np.repeat(img, scale, axis=0), scale, axis=1)
    return np.ascontiguousarray(img)


def _paint(img: np.ndarray, m: ObstacleMap, xy: np.ndarray, rgb: tuple[int, int, int]) -> None:
    cells = m.world_to_cell(xy)
    inside = m.in_window(cells)
    img[cells[inside, 1], cells[inside, 0]] = rgb
