"""What the robot's camera can see from a pose, in the floor plan (for the validators).

A target point is *visible* when it lies inside the horizontal field of view and the straight
sight line from the camera does not cross a wall, a door leaf or an object at least
:data:`OCCLUDER_MIN_HEIGHT_M` tall (lower furniture hides the bottom of a door, not all of it).
Glass does not occlude (RGB sees through it). The test is 2D, like the oracle.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from optisight.scenarios.footprint import Shape, footprint_shapes, signed_distance_field
from optisight.scenarios.spec import SceneSpec

OCCLUDER_MIN_HEIGHT_M = 1.6
"""Objects at least this tall hide what lies behind them (above the 1.25 m camera)."""


def occluders(spec: SceneSpec) -> list[Shape]:
    """Walls, door leaves and tall objects of the scene as 2D shapes."""
    tall = {o.name for o in spec.objects if o.size[2] >= OCCLUDER_MIN_HEIGHT_M}
    return [
        s
        for s in footprint_shapes(spec)
        if s.kind in ("wall", "door_leaf") or (s.kind == "object" and s.name in tall)
    ]


def in_fov(cam_xy: Any, yaw_rad: float, hfov_deg: float, points_xy: Any) -> np.ndarray:
    """``(N,) bool``: points within the horizontal field of view of a camera at ``cam_xy``.

    >>> in_fov((0, 0), 0.0, 90.0, [[1, 0.5], [1, 2], [-1, 0]]).tolist()
    [True, False, False]
    """
    p = np.atleast_2d(np.asarray(points_xy, dtype=float)) - np.asarray(cam_xy, dtype=float)
    bearing = np.arctan2(p[:, 1], p[:, 0]) - yaw_rad
    bearing = (bearing + math.pi) % (2 * math.pi) - math.pi
    return np.abs(bearing) <= math.radians(hfov_deg) / 2


def line_of_sight(shapes: list[Shape], a_xy: Any, b_xy: Any, step_m: float = 0.02) -> bool:
    """True if the segment from ``a_xy`` to ``b_xy`` stays out of every shape."""
    a, b = np.asarray(a_xy, dtype=float), np.asarray(b_xy, dtype=float)
    n = max(2, math.ceil(float(np.linalg.norm(b - a)) / step_m) + 1)
    samples = a + np.linspace(0.0, 1.0, n)[:, None] * (b - a)
    if not shapes:
        return True
    return bool(np.all(signed_distance_field(shapes, samples) > 0.0))


def visible(
    spec: SceneSpec,
    cam_xy: Any,
    yaw_rad: float,
    hfov_deg: float,
    points_xy: Any,
    shapes: list[Shape] | None = None,
) -> np.ndarray:
    """``(N,) bool``: which target points the camera sees (field of view and sight line)."""
    pts = np.atleast_2d(np.asarray(points_xy, dtype=float))
    shapes = occluders(spec) if shapes is None else shapes
    fov = in_fov(cam_xy, yaw_rad, hfov_deg, pts)
    return np.array(
        [bool(f) and line_of_sight(shapes, cam_xy, p) for f, p in zip(fov, pts, strict=True)]
    )


def opening_points(spec: SceneSpec, name: str, inset_m: float = 0.03, n: int = 5) -> np.ndarray:
    """``(n, 2)`` points across an opening, just inside the start room (``inset_m`` off the
    wall face), 10 cm in from each jamb."""
    for wall in spec.walls:
        for o in wall.openings:
            if o.name != name:
                continue
            n_in = wall.left_normal
            probe = wall.point_at(o.center_m) + n_in * (wall.thickness_m / 2 + 0.05)
            if not spec.start_room.contains(probe):
                n_in = -n_in
            half = max(o.width_m / 2 - 0.1, 0.0)
            ss = o.center_m + np.linspace(-half, half, n)
            return np.array(
                [wall.point_at(s) + n_in * (wall.thickness_m / 2 + inset_m) for s in ss]
            )
    raise KeyError(name)
