"""Triangle-mesh primitives for the GLB export, built in OUR world frame (Z up, metres).

Boxes, cylinders, flat floor polygons and the furniture shapes of
:class:`~optisight.scenarios.spec.ObjectSpec` (``table``, ``chair`` ...), plus the flat colour
palette and the per-face shading baked into vertex colours (Habitat renders stages without
lights by default, so a little baked shading keeps walls and floor apart). Uses trimesh only.
"""

from __future__ import annotations

import math
import zlib
from collections.abc import Sequence
from typing import Any

import numpy as np
import trimesh

from optisight.scenarios.spec import ObjectSpec, polygon_area

RGBA = tuple[int, int, int, int]

MATERIAL_RGB: dict[str, tuple[float, float, float]] = {
    "wood_floor": (0.55, 0.38, 0.24),
    "tile_floor": (0.78, 0.78, 0.74),
    "carpet": (0.45, 0.42, 0.5),
    "concrete": (0.6, 0.6, 0.58),
    "paint_beige": (0.86, 0.8, 0.68),
    "paint_white": (0.92, 0.92, 0.9),
    "paint_grey": (0.7, 0.7, 0.72),
    "paint_blue": (0.55, 0.66, 0.8),
    "paint_green": (0.6, 0.75, 0.6),
    "brick": (0.62, 0.3, 0.24),
    "door_frame": (0.95, 0.95, 0.93),
    "door_panel": (0.5, 0.32, 0.2),
    "ceiling": (0.95, 0.95, 0.95),
    "mirror": (0.75, 0.8, 0.85),
    "glass": (0.7, 0.85, 0.95),
    "window": (0.65, 0.8, 0.95),
}
"""Flat colours (linear RGB in ``[0, 1]``) of the texture names used by scene specs."""


def material_rgb(name: str) -> tuple[float, float, float]:
    """The flat colour of a material name; unknown names get a stable colour from their hash.

    >>> material_rgb("door_panel")
    (0.5, 0.32, 0.2)
    >>> material_rgb("some_new_texture") == material_rgb("some_new_texture")
    True
    """
    if name in MATERIAL_RGB:
        return MATERIAL_RGB[name]
    h = zlib.crc32(name.encode())
    return tuple(0.35 + 0.5 * ((h >> s) & 0xFF) / 255.0 for s in (0, 8, 16))  # type: ignore[return-value]


def to_rgba(rgb: Sequence[float], alpha: float = 1.0) -> RGBA:
    """Linear ``[0, 1]`` RGB plus alpha to 8-bit RGBA."""
    r, g, b = (round(255 * min(max(c, 0.0), 1.0)) for c in rgb)
    return (r, g, b, round(255 * alpha))


# ---- elementary shapes ---------------------------------------------------------------------


def box(center: Sequence[float], extents: Sequence[float], yaw_rad: float = 0.0) -> trimesh.Trimesh:
    """An axis-aligned box of ``extents`` (x, y, z) turned by ``yaw_rad`` about Z at ``center``."""
    T = trimesh.transformations.rotation_matrix(yaw_rad, [0.0, 0.0, 1.0])
    T[:3, 3] = center
    return trimesh.creation.box(extents=extents, transform=T)


def segment_box(p0: Any, p1: Any, thickness_m: float, z0_m: float, z1_m: float) -> trimesh.Trimesh:
    """A box along the floor segment ``p0 -> p1`` (its centreline), ``thickness_m`` wide, from
    height ``z0_m`` to ``z1_m``."""
    a, b = np.asarray(p0, dtype=float), np.asarray(p1, dtype=float)
    d = b - a
    length = float(np.hypot(*d))
    mid = (a + b) / 2.0
    yaw = math.atan2(d[1], d[0])
    return box((mid[0], mid[1], (z0_m + z1_m) / 2.0), (length, thickness_m, z1_m - z0_m), yaw)


def cylinder(
    center_xy: Sequence[float],
    diameter_xy: Sequence[float],
    z0_m: float,
    z1_m: float,
    yaw_rad: float = 0.0,
    sections: int = 24,
) -> trimesh.Trimesh:
    """An upright (elliptic) cylinder standing from ``z0_m`` to ``z1_m``."""
    m = trimesh.creation.cylinder(radius=0.5, height=1.0, sections=sections)
    m.apply_scale([diameter_xy[0], diameter_xy[1], z1_m - z0_m])
    T = trimesh.transformations.rotation_matrix(yaw_rad, [0.0, 0.0, 1.0])
    T[:3, 3] = [center_xy[0], center_xy[1], (z0_m + z1_m) / 2.0]
    m.apply_transform(T)
    return m


def ellipsoid(center: Sequence[float], extents: Sequence[float]) -> trimesh.Trimesh:
    """An ellipsoid with full ``extents`` (x, y, z) at ``center``."""
    m = trimesh.creation.icosphere(subdivisions=2, radius=0.5)
    m.apply_scale(extents)
    m.apply_translation(center)
    return m


def triangulate_polygon(polygon: Any) -> np.ndarray:
    """Ear-clipping triangulation of a simple polygon; ``(n - 2, 3)`` vertex indices, each
    triangle counter-clockwise seen from +Z whatever the polygon's winding.

    >>> triangulate_polygon([(0, 0), (2, 0), (2, 1), (0, 1)]).shape
    (2, 3)
    """
    pts = np.asarray(polygon, dtype=float)
    idx = list(range(len(pts)))
    if polygon_area(pts) < 0:
        idx.reverse()
    tris: list[tuple[int, int, int]] = []

    def cross(o: np.ndarray, a: np.ndarray, b: np.ndarray) -> float:
        return float((a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0]))

    guard = 0
    while len(idx) > 3 and guard < 10 * len(pts) ** 2:
        guard += 1
        n = len(idx)
        for k in range(n):
            i0, i1, i2 = idx[k - 1], idx[k], idx[(k + 1) % n]
            a, b, c = pts[i0], pts[i1], pts[i2]
            if cross(a, b, c) <= 1e-12:
                continue  # reflex or degenerate corner
            inside = any(
                cross(a, b, pts[j]) >= 0 and cross(b, c, pts[j]) >= 0 and cross(c, a, pts[j]) >= 0
                for j in idx
                if j not in (i0, i1, i2)
            )
            if not inside:
                tris.append((i0, i1, i2))
                idx.pop(k)
                break
        else:
            raise ValueError("polygon is not simple: no ear found")
    tris.append((idx[0], idx[1], idx[2]))
    return np.asarray(tris, dtype=np.int64)


def flat_polygon(polygon: Any, z_m: float, facing_up: bool = True) -> trimesh.Trimesh:
    """A flat horizontal polygon at height ``z_m`` whose front faces +Z (or -Z)."""
    pts = np.asarray(polygon, dtype=float)
    faces = triangulate_polygon(pts)
    if not facing_up:
        faces = faces[:, ::-1]
    verts = np.column_stack([pts, np.full(len(pts), z_m)])
    return trimesh.Trimesh(vertices=verts, faces=faces, process=False)


# ---- furniture ---------------------------------------------------------------------------


def object_parts(obj: ObjectSpec) -> list[trimesh.Trimesh]:
    """The primitives of a piece of furniture, placed in the world.

    Shapes are built in the object's frame (footprint centred on the origin, local +X along
    ``size[0]``) then turned by ``yaw_deg`` and moved to ``position``. Backs of chairs and beds
    are at local -X; the back of a sofa is at local -Y.
    """
    sx, sy, sz = obj.size
    parts: list[trimesh.Trimesh] = []
    kind = obj.kind
    if kind in ("box", "wardrobe", "desk", "nightstand", "counter", "tv_stand", "bin", "bag"):
        parts.append(box((0, 0, sz / 2), (sx, sy, sz)))
    elif kind == "cylinder":
        parts.append(cylinder((0, 0), (sx, sy), 0.0, sz))
    elif kind in ("table", "coffee_table"):
        top = min(0.04, 0.1 * sz)
        leg = min(0.06, 0.12 * min(sx, sy))
        parts.append(box((0, 0, sz - top / 2), (sx, sy, top)))
        parts += _legs(sx, sy, leg, sz - top)
    elif kind == "chair":
        seat_z, slab = 0.5 * sz, min(0.05, 0.08 * sz)
        leg = min(0.045, 0.1 * min(sx, sy))
        parts.append(box((0, 0, seat_z - slab / 2), (sx, sy, slab)))
        parts += _legs(sx, sy, leg, seat_z - slab)
        back = min(0.05, 0.12 * sx)
        parts.append(box((-sx / 2 + back / 2, 0, (seat_z + sz) / 2), (back, sy, sz - seat_z)))
    elif kind == "shelf":
        side = min(0.03, 0.1 * sx)
        parts.append(box((-sx / 2 + side / 2, 0, sz / 2), (side, sy, sz)))
        parts.append(box((sx / 2 - side / 2, 0, sz / 2), (side, sy, sz)))
        parts.append(box((0, -sy / 2 + side / 2, sz / 2), (sx - 2 * side, side, sz)))
        for k in range(5):
            z = side / 2 + k * (sz - side) / 4
            parts.append(box((0, 0, z), (sx - 2 * side, sy, side)))
    elif kind == "plant":
        pot_h = 0.35 * sz
        parts.append(cylinder((0, 0), (0.6 * sx, 0.6 * sy), 0.0, pot_h))
        parts.append(ellipsoid((0, 0, pot_h + (sz - pot_h) / 2), (sx, sy, sz - pot_h)))
    elif kind == "bed":
        base = 0.5 * sz
        head = min(0.08, 0.05 * sx)
        parts.append(box((head / 2, 0, base / 2), (sx - head, sy, base)))
        parts.append(box((-sx / 2 + head / 2, 0, sz / 2), (head, sy, sz)))
    elif kind == "sofa":
        seat = 0.45 * sz
        back = min(0.2, 0.25 * sy)
        arm = min(0.15, 0.1 * sx)
        parts.append(box((0, back / 2, seat / 2), (sx - 2 * arm, sy - back, seat)))
        parts.append(box((0, -sy / 2 + back / 2, sz / 2), (sx, back, sz)))
        arm_h = 0.65 * sz
        for sgn in (-1.0, 1.0):
            parts.append(
                box((sgn * (sx / 2 - arm / 2), back / 2, arm_h / 2), (arm, sy - back, arm_h))
            )
    else:  # pragma: no cover - the spec's Literal forbids other kinds
        raise ValueError(f"unknown object kind {kind!r}")
    T = trimesh.transformations.rotation_matrix(math.radians(obj.yaw_deg), [0.0, 0.0, 1.0])
    T[:2, 3] = obj.position
    for p in parts:
        p.apply_transform(T)
    return parts


def _legs(sx: float, sy: float, leg: float, height: float) -> list[trimesh.Trimesh]:
    return [
        box((i * (sx / 2 - leg / 2), j * (sy / 2 - leg / 2), height / 2), (leg, leg, height))
        for i in (-1.0, 1.0)
        for j in (-1.0, 1.0)
    ]


# ---- colouring ---------------------------------------------------------------------------


def shade_factor(normals: np.ndarray) -> np.ndarray:
    """Baked brightness per face from its unit normal (our frame): tops brightest, bottoms
    darkest, vertical faces in between and a little different per direction."""
    n = np.asarray(normals, dtype=float)
    f = 0.8 + 0.2 * n[:, 2] + 0.07 * n[:, 0] + 0.035 * n[:, 1]
    return np.clip(f, 0.5, 1.0)


def colored(parts: Sequence[trimesh.Trimesh], rgba: RGBA, shade: bool = True) -> trimesh.Trimesh:
    """Concatenate ``parts`` into one mesh with per-face colours baked into unshared vertices."""
    mesh: trimesh.Trimesh = (
        trimesh.util.concatenate(list(parts)) if len(parts) > 1 else parts[0].copy()  # type: ignore[assignment]
    )
    mesh.unmerge_vertices()
    factor = shade_factor(mesh.face_normals) if shade else np.ones(len(mesh.faces))
    rgb = np.clip(np.outer(factor, rgba[:3]), 0, 255).round().astype(np.uint8)
    face_rgba = np.column_stack([rgb, np.full(len(rgb), rgba[3], dtype=np.uint8)])
    vertex_rgba = np.zeros((len(mesh.vertices), 4), dtype=np.uint8)
    vertex_rgba[mesh.faces.reshape(-1)] = np.repeat(face_rgba, 3, axis=0)
    mesh.visual = trimesh.visual.ColorVisuals(mesh, vertex_colors=vertex_rgba)
    return mesh
