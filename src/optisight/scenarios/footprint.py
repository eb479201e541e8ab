"""The 2D solid footprint of a scene: what a robot on the floor can bump into. Pure numpy.

Every solid part of a :class:`~optisight.scenarios.spec.SceneSpec` becomes a :class:`Shape`
with a name, a kind and a vectorized signed distance ``(N, 2) -> (N,)`` in metres (negative
inside):

* ``wall`` — wall segments, split around **doorways only**. Windows, closed closet doors,
  paintings and mirrors do not open a wall for a robot on the floor.
* ``door_leaf`` — an open door panel (a thin rectangle from its hinge jamb).
* ``object`` — furniture and obstacles: oriented rectangles of their footprint; cylinders and
  plants are circles.
* ``glass`` — free-standing glass panes (see-through but solid).

Door leaf convention: the leaf swings into ``leaf_side`` of its wall. Seen by a person standing
on that side and facing the wall, ``open_left`` hinges on the jamb to their left and
``open_right`` on the jamb to their right; ``leaf_angle_deg`` is the angle between the leaf and
the closed position (90 = perpendicular to the wall). See :func:`door_leaf_segment`.

Grids (:func:`rasterize`, :func:`outside_mask`) are indexed ``grid[row, col]`` with rows along
+Y and columns along +X; ``origin_xy`` is the world position of the *lower-left corner* of cell
``[0, 0]``, so cell ``[i, j]`` is centred at ``origin_xy + ((j + 0.5) * res, (i + 0.5) * res)``.

>>> from optisight.scenarios.spec import scene_from_dict
>>> spec = scene_from_dict({
...     "name": "box", "rooms": [{"name": "r", "polygon": [[0, 0], [4, 0], [4, 3], [0, 3]],
...     "is_start": True}],
...     "walls": [{"name": "s", "start": [0, 0], "end": [4, 0], "openings": [
...         {"name": "d", "kind": "doorway", "center_m": 2.0, "width_m": 1.0, "height_m": 2.0,
...          "is_exit": True}]}]})
>>> round(clearance_m(spec, (2.0, 1.0)), 3)    # the doorway is open: nearest is a jamb corner
1.065
>>> round(clearance_m(spec, (1.0, 1.0)), 3)    # wall face at y = 0.06
0.94
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np

from optisight.geometry.polygon import points_in_polygon
from optisight.scenarios.spec import OpeningSpec, SceneSpec, WallSpec

ShapeKind = Literal["wall", "object", "glass", "door_leaf"]
SHAPE_KINDS: tuple[ShapeKind, ...] = ("wall", "object", "glass", "door_leaf")
"""Every shape kind, in drawing order."""

DOOR_LEAF_THICKNESS_M = 0.04
"""Thickness of an open door leaf."""

ROUND_KINDS = frozenset({"cylinder", "plant"})
"""Object kinds whose footprint is a circle (diameter = ``size[0]``)."""


@dataclass(frozen=True)
class Shape:
    """One solid 2D shape: an oriented rectangle or a circle.

    Attributes:
        name: The spec name it comes from (``wall_n#1`` for the second piece of wall ``wall_n``).
        kind: ``wall``, ``object``, ``glass`` or ``door_leaf``.
        center_xy: Centre in world metres.
        half_extents_m: ``(hx, hy)`` half sizes along the shape's own axes (rectangles), or
            ``(r, r)`` for circles.
        yaw_rad: Rotation of the shape's X axis from world +X.
        is_circle: True for circles (radius ``half_extents_m[0]``).
    """

    name: str
    kind: ShapeKind
    center_xy: tuple[float, float]
    half_extents_m: tuple[float, float]
    yaw_rad: float = 0.0
    is_circle: bool = False

    def signed_distance(self, points_xy: Any) -> np.ndarray:
        """Signed distance in metres from points to the boundary (negative inside).

        Args:
            points_xy: ``(N, 2)`` (or ``(2,)``) world points.

        Returns:
            ``(N,)`` float distances.
        """
        p = np.atleast_2d(np.asarray(points_xy, dtype=float)) - np.asarray(self.center_xy)
        if self.is_circle:
            return np.hypot(p[:, 0], p[:, 1]) - self.half_extents_m[0]
        c, s = math.cos(self.yaw_rad), math.sin(self.yaw_rad)
        local = np.stack([c * p[:, 0] + s * p[:, 1], -s * p[:, 0] + c * p[:, 1]], axis=1)
        q = np.abs(local) - np.asarray(self.half_extents_m)
        outside = np.hypot(np.maximum(q[:, 0], 0.0), np.maximum(q[:, 1], 0.0))
        inside = np.minimum(np.maximum(q[:, 0], q[:, 1]), 0.0)
        return outside + inside

    def corners(self) -> np.ndarray:
        """``(4, 2)`` corners counter-clockwise (rectangles; the bounding square for circles)."""
        hx, hy = self.half_extents_m
        local = np.array([[-hx, -hy], [hx, -hy], [hx, hy], [-hx, hy]])
        c, s = math.cos(self.yaw_rad), math.sin(self.yaw_rad)
        R = np.array([[c, -s], [s, c]])
        return local @ R.T + np.asarray(self.center_xy)


def segment_shape(name: str, kind: ShapeKind, a_xy: Any, b_xy: Any, thickness_m: float) -> Shape:
    """A rectangle of ``thickness_m`` around the segment from ``a_xy`` to ``b_xy``."""
    a, b = np.asarray(a_xy, dtype=float), np.asarray(b_xy, dtype=float)
    d = b - a
    length = float(np.hypot(*d))
    centre = (a + b) / 2.0
    return Shape(
        name,
        kind,
        (float(centre[0]), float(centre[1])),
        (length / 2.0, thickness_m / 2.0),
        math.atan2(d[1], d[0]),
    )


def door_leaf_segment(wall: WallSpec, opening: OpeningSpec) -> tuple[np.ndarray, np.ndarray]:
    """The hinge and the free edge of an open door leaf, on the wall centreline plane.

    Args:
        wall: The wall holding the doorway.
        opening: A doorway with ``leaf`` ``open_left`` or ``open_right``.

    Returns:
        ``(hinge_xy, tip_xy)``, each ``(2,)``; the leaf is ``opening.width_m`` long.
    """
    d, n = wall.direction, wall.left_normal
    side_n = n if opening.leaf_side == "left" else -n
    # A viewer on the leaf side faces -side_n; their left (facing rotated +90 deg) is +d when
    # the leaf side is the wall's left and -d when it is the wall's right.
    viewer_left = d if opening.leaf_side == "left" else -d
    toward_hinge = viewer_left if opening.leaf == "open_left" else -viewer_left
    hinge = wall.point_at(opening.center_m) + toward_hinge * opening.width_m / 2.0
    closed_dir = -toward_hinge  # from the hinge across the opening
    ang = math.radians(opening.leaf_angle_deg)
    tip_dir = math.cos(ang) * closed_dir + math.sin(ang) * side_n
    return hinge, hinge + tip_dir * opening.width_m


def _wall_pieces(wall: WallSpec) -> list[tuple[float, float]]:
    """Spans ``(s0, s1)`` of solid wall along the centreline (doorways removed)."""
    doors = sorted(
        (o.center_m - o.width_m / 2.0, o.center_m + o.width_m / 2.0)
        for o in wall.openings
        if o.kind == "doorway"
    )
    pieces, s = [], 0.0
    for lo, hi in doors:
        if lo > s + 1e-9:
            pieces.append((s, lo))
        s = max(s, hi)
    if wall.length_m > s + 1e-9:
        pieces.append((s, wall.length_m))
    return pieces


def footprint_shapes(spec: SceneSpec) -> list[Shape]:
    """Every solid 2D shape of the scene (walls split around doorways, leaves, objects, glass).

    Args:
        spec: The scene.

    Returns:
        The shapes; names are unique.
    """
    shapes: list[Shape] = []
    for wall in spec.walls:
        for i, (s0, s1) in enumerate(_wall_pieces(wall)):
            shapes.append(
                segment_shape(
                    f"{wall.name}#{i}",
                    "wall",
                    wall.point_at(s0),
                    wall.point_at(s1),
                    wall.thickness_m,
                )
            )
        for o in wall.openings:
            if o.kind == "doorway" and o.leaf != "none":
                hinge, tip = door_leaf_segment(wall, o)
                shapes.append(segment_shape(o.name, "door_leaf", hinge, tip, DOOR_LEAF_THICKNESS_M))
    for obj in spec.objects:
        if obj.kind in ROUND_KINDS:
            r = obj.size[0] / 2.0
            shapes.append(Shape(obj.name, "object", obj.position, (r, r), 0.0, is_circle=True))
        else:
            shapes.append(
                Shape(
                    obj.name,
                    "object",
                    obj.position,
                    (obj.size[0] / 2.0, obj.size[1] / 2.0),
                    math.radians(obj.yaw_deg),
                )
            )
    for g in spec.glass:
        shapes.append(segment_shape(g.name, "glass", g.start, g.end, g.thickness_m))
    return shapes


def _select(shapes: Iterable[Shape], kinds: Sequence[str] | None) -> list[Shape]:
    if kinds is None:
        return list(shapes)
    unknown = set(kinds) - set(SHAPE_KINDS)
    if unknown:
        from optisight.errors import ConfigError

        raise ConfigError(f"unknown shape kinds {sorted(unknown)}; valid: {list(SHAPE_KINDS)}")
    return [s for s in shapes if s.kind in kinds]


def signed_distance_field(
    shapes: Sequence[Shape], points_xy: Any, kinds: Sequence[str] | None = None
) -> np.ndarray:
    """Distance from each point to the nearest selected shape (negative inside one).

    Args:
        shapes: Shapes from :func:`footprint_shapes`.
        points_xy: ``(N, 2)`` world points.
        kinds: Restrict to these shape kinds (``None`` = all).

    Returns:
        ``(N,)`` distances in metres; ``inf`` if no shape is selected.
    """
    pts = np.atleast_2d(np.asarray(points_xy, dtype=float))
    out = np.full(len(pts), np.inf)
    selected = _select(shapes, kinds)
    rects = [sh for sh in selected if not sh.is_circle]
    circles = [sh for sh in selected if sh.is_circle]
    for chunk in range(0, len(pts), _CHUNK):
        p = pts[chunk : chunk + _CHUNK]
        if rects:
            np.minimum(
                out[chunk : chunk + _CHUNK], _rects_sdf(rects, p), out=out[chunk : chunk + _CHUNK]
            )
        if circles:
            c = np.array([sh.center_xy for sh in circles])
            r = np.array([sh.half_extents_m[0] for sh in circles])
            ddx, ddy = p[:, None, 0] - c[None, :, 0], p[:, None, 1] - c[None, :, 1]
            d = np.sqrt(ddx * ddx + ddy * ddy) - r
            np.minimum(out[chunk : chunk + _CHUNK], d.min(axis=1), out=out[chunk : chunk + _CHUNK])
    return out


_CHUNK = 8192


def _rects_sdf(rects: Sequence[Shape], p: np.ndarray) -> np.ndarray:
    """Minimum signed distance of points ``(N, 2)`` to oriented rectangles, broadcast."""
    c = np.array([sh.center_xy for sh in rects])
    h = np.array([sh.half_extents_m for sh in rects])
    yaw = np.array([sh.yaw_rad for sh in rects])
    cos, sin = np.cos(yaw), np.sin(yaw)
    dx = p[:, None, 0] - c[None, :, 0]
    dy = p[:, None, 1] - c[None, :, 1]
    qx = np.abs(cos * dx + sin * dy) - h[:, 0]
    qy = np.abs(cos * dy - sin * dx) - h[:, 1]
    ox, oy = np.maximum(qx, 0.0), np.maximum(qy, 0.0)
    # sqrt of squares, not np.hypot: several times faster on these large arrays
    d = np.sqrt(ox * ox + oy * oy) + np.minimum(np.maximum(qx, qy), 0.0)
    return d.min(axis=1)


def clearance_m(spec: SceneSpec, xy: Any, kinds: Sequence[str] | None = None) -> float:
    """Distance from a floor point to the nearest solid surface (negative inside a solid).

    Args:
        spec: The scene.
        xy: ``(x, y)`` in world metres.
        kinds: Restrict to these shape kinds, e.g. ``("object",)`` (``None`` = all).

    Returns:
        The clearance in metres (``inf`` if nothing of the selected kinds exists).
    """
    return float(signed_distance_field(_shapes_cached(spec), xy, kinds)[0])


_SHAPES_CACHE: dict[int, tuple[SceneSpec, list[Shape]]] = {}


def _shapes_cached(spec: SceneSpec) -> list[Shape]:
    hit = _SHAPES_CACHE.get(id(spec))
    if hit is not None and hit[0] is spec:
        return hit[1]
    if len(_SHAPES_CACHE) > 64:
        _SHAPES_CACHE.clear()
    shapes = footprint_shapes(spec)
    _SHAPES_CACHE[id(spec)] = (spec, shapes)
    return shapes


def grid_geometry(
    spec: SceneSpec, resolution_m: float, pad_m: float = 0.3
) -> tuple[tuple[int, int], np.ndarray]:
    """Shape ``(rows, cols)`` and ``origin_xy`` of the grid covering the scene.

    Args:
        spec: The scene.
        resolution_m: Cell size in metres (> 0).
        pad_m: Margin around the scene bounds.
    """
    if not resolution_m > 0:
        from optisight.errors import ConfigError

        raise ConfigError(f"resolution_m must be > 0, got {resolution_m}")
    x0, y0, x1, y1 = spec.bounds(pad_m)
    cols = math.ceil((x1 - x0) / resolution_m)
    rows = math.ceil((y1 - y0) / resolution_m)
    return (rows, cols), np.array([x0, y0])


def cell_centers(shape: tuple[int, int], origin_xy: Any, resolution_m: float) -> np.ndarray:
    """``(rows * cols, 2)`` world centres of every cell, row-major."""
    rows, cols = shape
    xs = origin_xy[0] + (np.arange(cols) + 0.5) * resolution_m
    ys = origin_xy[1] + (np.arange(rows) + 0.5) * resolution_m
    gx, gy = np.meshgrid(xs, ys)
    return np.stack([gx.ravel(), gy.ravel()], axis=1)


def doorway_shapes(spec: SceneSpec, pad_m: float = 0.0) -> list[Shape]:
    """The clear gap of every doorway (width x wall thickness, padded), as rectangles."""
    out = []
    for wall in spec.walls:
        for o in wall.openings:
            if o.kind != "doorway":
                continue
            c = wall.point_at(o.center_m)
            out.append(
                Shape(
                    o.name,
                    "wall",
                    (float(c[0]), float(c[1])),
                    (o.width_m / 2.0, wall.thickness_m / 2.0 + pad_m),
                    math.atan2(wall.direction[1], wall.direction[0]),
                )
            )
    return out


def inside_mask_points(spec: SceneSpec, points_xy: Any, doorway_pad_m: float = 0.0) -> np.ndarray:
    """True for points inside some room polygon or in a doorway gap, ``(N, 2) -> (N,)``."""
    pts = np.atleast_2d(np.asarray(points_xy, dtype=float))
    inside = np.zeros(len(pts), dtype=bool)
    for room in spec.rooms:
        inside |= points_in_polygon(pts, room.polygon)
    for gap in doorway_shapes(spec, doorway_pad_m):
        inside |= gap.signed_distance(pts) <= 0.0
    return inside


def outside_mask(
    spec: SceneSpec, resolution_m: float, pad_m: float = 0.3
) -> tuple[np.ndarray, np.ndarray]:
    """Cells outside every room polygon and not in a doorway (they count as solid).

    Returns:
        ``(mask, origin_xy)``: ``(rows, cols) bool`` and the grid origin (see the module doc).
    """
    shape, origin = grid_geometry(spec, resolution_m, pad_m)
    centres = cell_centers(shape, origin, resolution_m)
    inside = inside_mask_points(spec, centres, doorway_pad_m=resolution_m / 2.0)
    return (~inside).reshape(shape), origin


def rasterize(
    spec: SceneSpec,
    resolution_m: float,
    kinds: Sequence[str] | None = None,
    pad_m: float = 0.3,
    include_outside: bool = True,
) -> tuple[np.ndarray, np.ndarray]:
    """Occupancy grid of the scene's solids.

    A cell is solid if a selected shape comes within half a cell diagonal of its centre (so thin
    panes and leaves stay 4-connected), or, with ``include_outside``, if it lies outside every
    room and doorway.

    Args:
        spec: The scene.
        resolution_m: Cell size in metres.
        kinds: Shape kinds to draw (``None`` = all).
        pad_m: Margin around the scene bounds.
        include_outside: Also mark :func:`outside_mask` cells solid.

    Returns:
        ``(grid, origin_xy)``: ``(rows, cols) bool`` (True = solid) and the origin.
    """
    shape, origin = grid_geometry(spec, resolution_m, pad_m)
    centres = cell_centers(shape, origin, resolution_m)
    sdf = signed_distance_field(_shapes_cached(spec), centres, kinds)
    grid = (sdf <= resolution_m * math.sqrt(0.5)).reshape(shape)
    if include_outside:
        grid |= outside_mask(spec, resolution_m, pad_m)[0]
    return grid, origin
