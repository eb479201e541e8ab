"""Planar polygons: even-odd point-in-polygon tests and signed area (pure numpy).

One implementation, vectorized over points; :func:`point_in_polygon` is its one-point form.
"""

from __future__ import annotations

from typing import Any

import numpy as np


def points_in_polygon(points_xy: Any, polygon: Any) -> np.ndarray:
    """Vectorized even-odd point-in-polygon test, ``(N, 2) -> (N,) bool``.

    >>> points_in_polygon([[1, 0.5], [3, 0.5]], [(0, 0), (2, 0), (2, 1), (0, 1)]).tolist()
    [True, False]
    """
    pts = np.atleast_2d(np.asarray(points_xy, dtype=float))
    poly = np.asarray(polygon, dtype=float)
    x, y = pts[:, 0], pts[:, 1]
    inside = np.zeros(len(pts), dtype=bool)
    for (x0, y0), (x1, y1) in zip(poly, np.roll(poly, -1, axis=0), strict=True):
        crosses = (y0 > y) != (y1 > y)
        if not crosses.any():
            continue
        with np.errstate(divide="ignore", invalid="ignore"):
            xc = x0 + (y - y0) * (x1 - x0) / (y1 - y0)
        inside ^= crosses & (xc > x)
    return inside


def point_in_polygon(xy: Any, polygon: Any) -> bool:
    """Whether one point ``(x, y)`` lies inside ``polygon`` (see :func:`points_in_polygon`).

    >>> point_in_polygon((1, 0.5), [(0, 0), (2, 0), (2, 1), (0, 1)])
    True
    """
    return bool(points_in_polygon([(float(xy[0]), float(xy[1]))], polygon)[0])


def polygon_area(polygon: Any) -> float:
    """Signed area of a polygon (positive if counter-clockwise).

    >>> polygon_area([(0, 0), (2, 0), (2, 1), (0, 1)])
    2.0
    """
    p = np.asarray(polygon, dtype=float)
    x, y = p[:, 0], p[:, 1]
    return float(0.5 * (np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1))))
