"""Triangle-mesh primitives for the GLB export, built in OUR world frame (Z up, metres).

Boxes, cylinders, flat floor polygons and the furniture of
:class:`~optisight.scenarios.spec.ObjectSpec` (the MuJoCo backend's parts), and their surfaces
(:func:`surface_mesh`): the procedural texture of a scene material
(:func:`optisight.scenarios.materials.texture`, the images the MuJoCo backend uses) mapped with
UVs as MuJoCo maps it — *tiling* materials repeat every ``tile_m`` metres on every face,
*picture* materials (door panels, paintings) are stretched once over each face, upright — or a
flat colour. Unlit stages get MuJoCo-like brightness baked into the materials by the way faces
look (:data:`BAKED_LIGHT`: floors brighter than walls, ceilings dark), since Habitat draws them
without lights. Uses trimesh and Pillow (and MuJoCo's furniture part list).
"""

from __future__ import annotations

import math
import zlib
from collections.abc import Sequence
from dataclasses import dataclass
from functools import cache
from typing import Any

import numpy as np
import trimesh
from PIL import Image

from optisight.scenarios.materials import MATERIALS, texture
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
    "mirror": (0.45, 0.45, 0.47),  # MuJoCo's mirror shows the room; about this on average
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

OBJECT_ROLE_RGB = {"leaf": (0.2, 0.5, 0.18)}
"""Fixed colours of furniture colour roles (the MuJoCo backend's); see :func:`object_groups`."""


def _role_rgb(role: str, rgb: np.ndarray) -> tuple[float, float, float]:
    if role == "dark":
        return tuple(rgb * 0.55)  # type: ignore[return-value]
    if role == "soft":
        return tuple(np.clip(rgb * 0.8 + 0.15, 0.0, 1.0))  # type: ignore[return-value]
    return OBJECT_ROLE_RGB[role]


def object_groups(obj: ObjectSpec) -> list[tuple[list[trimesh.Trimesh], Surface]]:
    """The primitives of a piece of furniture, placed in the world, grouped by surface.

    The parts are the MuJoCo backend's (:func:`optisight.sim.mujoco.furniture.object_parts`:
    boxes, cylinders and ellipsoids in the object's frame), turned by ``yaw_deg`` and moved to
    ``position``, so both backends show the same shapes. Colour roles as there: ``main`` is the
    object's material (or colour), ``dark`` and ``soft`` are shades of its colour, ``leaf`` green.
    """
    from optisight.sim.mujoco.furniture import SHAPE_NAMES, object_parts

    T = trimesh.transformations.rotation_matrix(math.radians(obj.yaw_deg), [0.0, 0.0, 1.0])
    T[:2, 3] = obj.position
    rgb = np.asarray(obj.color, dtype=float)
    groups: dict[str, list[trimesh.Trimesh]] = {}
    for _, gtype, c, size, role in object_parts(obj):
        shape = SHAPE_NAMES[int(gtype)]
        if shape == "box":
            mesh = box(c, [2 * size[0], 2 * size[1], 2 * size[2]])
        elif shape == "cylinder":
            d = 2 * size[0]
            mesh = cylinder(c[:2], (d, d), c[2] - size[1], c[2] + size[1])
        else:  # ellipsoid
            mesh = ellipsoid(c, [2 * size[0], 2 * size[1], 2 * size[2]])
        mesh.apply_transform(T)
        groups.setdefault(role, []).append(mesh)
    out = []
    for role, parts in groups.items():
        if role == "main":
            surface = Surface.of(obj.material) if obj.material else Surface(to_rgba(obj.color))
        else:
            surface = Surface(to_rgba(_role_rgb(role, rgb)))
        out.append((parts, surface))
    return out


@dataclass(frozen=True)
class Surface:
    """What a group of primitives looks like.

    Attributes:
        rgba: Flat 8-bit colour (multiplies the texture, if any).
        material: A scene material name of :data:`~optisight.scenarios.materials.MATERIALS`
            whose procedural texture is mapped onto the faces, or ``None`` for a flat colour.
    """

    rgba: RGBA
    material: str | None = None

    @classmethod
    def of(cls, material: str, alpha: float = 1.0) -> Surface:
        """The textured surface of a scene material, or its flat palette colour when the name
        has no texture (``glass``, ``mirror``, ``window`` ...)."""
        if material in MATERIALS:
            return cls((255, 255, 255, round(255 * alpha)), material)
        return cls(to_rgba(material_rgb(material), alpha))


@cache
def texture_image(material: str) -> Image.Image:
    """The (cached) PIL image of a material's default procedural texture."""
    return Image.fromarray(np.ascontiguousarray(texture(material)))


BAKED_LIGHT: dict[str, float] = {"up": 0.87, "side": 0.65, "down": 0.25}
"""Brightness baked into unlit surfaces by the way they face: MuJoCo's mean brightness of
floors (up), walls (side) and ceilings (down) relative to their textures, over the paper24 start
views at 160x120 (``benchmarks/habitat_rgb_diff.py``; its lights hang below the ceiling)."""


def facing(normals: np.ndarray) -> np.ndarray:
    """``"up"``, ``"side"`` or ``"down"`` per unit face normal (our frame, Z up)."""
    nz = np.asarray(normals, dtype=float)[:, 2]
    return np.where(nz > 0.5, "up", np.where(nz < -0.5, "down", "side"))


@cache
def pbr_material(
    surface: Surface, unlit: bool, brightness: float = 1.0
) -> trimesh.visual.material.PBRMaterial:
    """The glTF material of a surface: its flat colour times ``brightness`` as the base colour
    factor (white for textured surfaces), the texture as ``baseColorTexture``; non-metallic,
    fully rough; blended when translucent."""
    r, g, b, alpha = surface.rgba
    factor = [round(min(max(c * brightness, 0.0), 255.0)) for c in (r, g, b)]
    return trimesh.visual.material.PBRMaterial(
        name=f"{surface.material or 'flat'}-{'unlit' if unlit else 'lit'}-{factor}-{alpha}",
        baseColorFactor=[*factor, alpha],
        baseColorTexture=texture_image(surface.material) if surface.material else None,
        metallicFactor=0.0,
        roughnessFactor=1.0,
        alphaMode="BLEND" if alpha < 255 else "OPAQUE",
        doubleSided=False,
    )


def face_uv(part: trimesh.Trimesh, tile_m: float | None) -> np.ndarray:
    """UVs (``(3 F, 2)``, v up) of an unmerged primitive: one vertex triple per face.

    Horizontal faces use world (x, y); vertical faces (distance along the face to the right of
    a viewer looking at it, z). Tiling materials repeat every ``tile_m`` metres; picture
    materials (``tile_m=None``) span each planar face of the primitive exactly once.
    """
    n = np.asarray(part.face_normals, dtype=float)
    tri = np.asarray(part.vertices, dtype=float)[np.asarray(part.faces)]  # (F, 3, 3)
    flat = np.abs(n[:, 2]) > 0.5
    t = np.column_stack([-n[:, 1], n[:, 0]])
    norm = np.linalg.norm(t, axis=1, keepdims=True)
    t = np.where(norm > 1e-9, t / np.maximum(norm, 1e-9), [[1.0, 0.0]])
    along = np.einsum("fvk,fk->fv", tri[..., :2], t)
    u = np.where(flat[:, None], tri[..., 0], along)
    w = np.where(flat[:, None], tri[..., 1], tri[..., 2])
    if tile_m is not None:
        return np.stack([u, w], axis=-1).reshape(-1, 2) / tile_m
    offset = np.einsum("fk,fk->f", n, tri[:, 0, :])
    keys = np.column_stack([np.round(n, 3), np.round(offset, 4)])
    _, group = np.unique(keys, axis=0, return_inverse=True)
    group = group.reshape(-1)
    uv = np.empty((len(n), 3, 2))
    for g in np.unique(group):
        sel = group == g
        for k, coord in enumerate((u, w)):
            lo, hi = coord[sel].min(), coord[sel].max()
            uv[sel, :, k] = (coord[sel] - lo) / max(hi - lo, 1e-9)
    return uv.reshape(-1, 2)


def surface_meshes(
    parts: Sequence[trimesh.Trimesh], surface: Surface, shade: bool = True, unlit: bool = True
) -> list[trimesh.Trimesh]:
    """``parts`` with the surface's glTF material and UVs for its texture, as one mesh (lit, or
    ``shade=False``) or one per way the faces look (up, side, down; unlit with ``shade``), each
    with :data:`BAKED_LIGHT` baked into its material's base colour. Vertices are unshared."""
    tile = MATERIALS[surface.material].tile_m if surface.material else None
    verts, uvs, normals = [], [], []
    for part in parts:
        p = part.copy()
        p.unmerge_vertices()
        verts.append(np.asarray(p.vertices, dtype=float)[np.asarray(p.faces)])
        uvs.append(face_uv(p, tile).reshape(-1, 3, 2))
        normals.append(np.asarray(p.face_normals, dtype=float))
    tri, uv, n = np.concatenate(verts), np.concatenate(uvs), np.concatenate(normals)
    side = facing(n) if shade else np.full(len(n), "all")
    out = []
    for key in ("up", "side", "down", "all"):
        sel = side == key
        if not sel.any():
            continue
        v = tri[sel].reshape(-1, 3)
        mesh = trimesh.Trimesh(vertices=v, faces=np.arange(len(v)).reshape(-1, 3), process=False)
        mesh.visual = trimesh.visual.TextureVisuals(
            uv=uv[sel].reshape(-1, 2) if surface.material else None,
            material=pbr_material(surface, unlit, BAKED_LIGHT.get(key, 1.0)),
        )
        out.append(mesh)
    return out
