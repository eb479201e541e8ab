"""Walls with their openings: doorways (jambs, header, casing, open leaf), windows (sill,
header, glass) and closet doors (a closed panel, frame and handle on both faces of a solid wall).

Solid pieces follow :mod:`optisight.scenarios.footprint` exactly: a wall occupies its centreline
rectangle from ``start`` to ``end`` and only doorways cut it for a robot on the floor. The jamb
linings of a doorway are carved out of the wall beside the opening, so the clear width is the
spec's ``width_m``. Casings, sill ledges, handles and closet panels stand a few centimetres
proud of the wall and are visual only (no collision), so the solid footprint is unchanged.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from optisight.scenarios.footprint import DOOR_LEAF_THICKNESS_M, door_leaf_segment
from optisight.scenarios.spec import OpeningSpec, SceneSpec, WallSpec
from optisight.sim.mujoco.builder import SceneBuilder, face_frame
from optisight.types import OpeningTruth, SemanticClass

JAMB_M = 0.05
"""Width of a doorway's jamb lining along the wall (carved from the wall beside it)."""

HEADER_M = 0.06
"""Height of the header board above a doorway."""

CASING_W_M = 0.07
"""Width of the casing strips around doorways, windows and closet doors."""

CASING_PROUD_M = 0.015
"""How far casings stand out of the wall face."""

HANDLE_HALF_M = (0.06, 0.015, 0.015)
"""Half extents of a door handle (along the face, up, out)."""

GLASS_RGBA = (0.75, 0.88, 0.95, 0.25)
"""Colour of glass panes (translucent, still solid for the robot)."""


def facing_start(spec: SceneSpec, wall: WallSpec, s_m: float) -> np.ndarray:
    """Unit normal of the wall face at ``s_m`` that looks into the start room.

    Falls back to the wall's left normal when neither face borders the start room.
    """
    n = wall.left_normal
    centre = wall.point_at(s_m)
    probe = wall.thickness_m / 2.0 + 0.05
    if spec.start_room.contains(centre + n * probe):
        return n
    if spec.start_room.contains(centre - n * probe):
        return -n
    return n


def viewer_right(out_xy: np.ndarray) -> np.ndarray:
    """The right hand of a viewer facing a face whose normal is ``out_xy``."""
    return np.array([-out_xy[1], out_xy[0]])


def face_quad(
    centre_xy: np.ndarray, out_xy: np.ndarray, width_m: float, z0: float, z1: float
) -> np.ndarray:
    """``(4, 3)`` corners bottom-left, bottom-right, top-right, top-left seen from ``out_xy``."""
    r = viewer_right(out_xy) * width_m / 2.0
    left, right = centre_xy - r, centre_xy + r
    return np.array([[*left, z0], [*right, z0], [*right, z1], [*left, z1]], dtype=float)


class _WallPainter:
    """Places boxes in one wall's frame: ``s`` along the centreline, ``z`` up, offset ``n``."""

    def __init__(self, b: SceneBuilder, wall: WallSpec) -> None:
        self.b, self.wall = b, wall
        self.d, self.n = wall.direction, wall.left_normal

    def slab(
        self,
        inst: int,
        part: str,
        s0: float,
        s1: float,
        z0: float,
        z1: float,
        material: str,
        *,
        offset_m: float = 0.0,
        thickness_m: float | None = None,
        out_xy: np.ndarray | None = None,
        collide: bool = True,
    ) -> None:
        if s1 - s0 < 1e-6 or z1 - z0 < 1e-6:
            return
        t = self.wall.thickness_m if thickness_m is None else thickness_m
        out = -self.n if out_xy is None else out_xy
        xy = self.wall.point_at((s0 + s1) / 2.0) + self.n * offset_m
        self.b.panel(
            inst, part, [xy[0], xy[1], (z0 + z1) / 2.0], out, s1 - s0, z1 - z0, t, material, collide
        )

    def casing(
        self,
        inst: int,
        lo: float,
        hi: float,
        z0: float,
        z1: float,
        widths: tuple[float, float],
        top: float,
        material: str,
    ) -> None:
        """Casing strips around ``[lo, hi] x [z0, z1]`` on both faces (visual only)."""
        off = self.wall.thickness_m / 2.0 + CASING_PROUD_M / 2.0
        wl, wr = widths
        for sign in (1.0, -1.0):
            out = self.n * sign
            strips = [
                (lo - wl, lo, z0, z1 + top),
                (hi, hi + wr, z0, z1 + top),
                (lo, hi, z1, z1 + top),
            ]
            if z0 > 0:
                strips.append((lo - wl, hi + wr, z0 - top, z0))
            for s0, s1, za, zb in strips:
                self.slab(
                    inst,
                    "casing",
                    s0,
                    s1,
                    za,
                    zb,
                    material,
                    offset_m=sign * off,
                    thickness_m=CASING_PROUD_M,
                    out_xy=out,
                    collide=False,
                )


def _side_space(openings: Sequence[OpeningSpec], length_m: float) -> dict[str, tuple[float, float]]:
    """Free wall length left and right of each opening that may hold its frame parts."""
    spans = sorted(
        (o.center_m - o.width_m / 2.0, o.center_m + o.width_m / 2.0, o.name) for o in openings
    )
    out: dict[str, tuple[float, float]] = {}
    for i, (lo, hi, name) in enumerate(spans):
        left = lo if i == 0 else (lo - spans[i - 1][1]) / 2.0
        right = length_m - hi if i == len(spans) - 1 else (spans[i + 1][0] - hi) / 2.0
        out[name] = (left, right)
    return out


def build_wall(b: SceneBuilder, spec: SceneSpec, wall: WallSpec) -> list[OpeningTruth]:
    """Add one wall with its openings; returns the ground-truth quads of its openings."""
    p = _WallPainter(b, wall)
    H, L = wall.height_m, wall.length_m
    wall_inst = b.new_instance(wall.name, "wall", SemanticClass.WALL)
    wall_mat = b.textured(wall.material)
    space = _side_space(wall.openings, L)
    truths: list[OpeningTruth] = []

    cuts = sorted((o for o in wall.openings if o.kind != "closet_door"), key=lambda o: o.center_m)
    cursor = 0.0
    for o in cuts:
        lo, hi = o.center_m - o.width_m / 2.0, o.center_m + o.width_m / 2.0
        left, right = space[o.name]
        jl, jr = (min(JAMB_M, left), min(JAMB_M, right)) if o.kind == "doorway" else (0.0, 0.0)
        p.slab(wall_inst, "piece", cursor, lo - jl, 0.0, H, wall_mat)
        cursor = hi + jr
        if o.kind == "doorway":
            truths.append(
                _doorway(b, p, spec, o, lo, hi, (jl, jr), (left, right), wall_inst, wall_mat)
            )
        else:
            truths.append(_window(b, p, spec, o, lo, hi, (left, right), wall_inst, wall_mat))
    p.slab(wall_inst, "piece", cursor, L, 0.0, H, wall_mat)

    for o in wall.openings:
        if o.kind == "closet_door":
            truths.append(_closet_door(b, p, spec, o, space[o.name]))
    return truths


def _doorway(
    b: SceneBuilder,
    p: _WallPainter,
    spec: SceneSpec,
    o: OpeningSpec,
    lo: float,
    hi: float,
    jambs: tuple[float, float],
    space: tuple[float, float],
    wall_inst: int,
    wall_mat: str,
) -> OpeningTruth:
    wall, H, h = p.wall, p.wall.height_m, o.height_m
    inst = b.new_instance(o.name, "doorway", SemanticClass.DOORWAY, o.is_exit)
    frame = b.textured(o.frame_material)
    jl, jr = jambs
    p.slab(inst, "jamb", lo - jl, lo, 0.0, h, frame)
    p.slab(inst, "jamb", hi, hi + jr, 0.0, h, frame)
    top = min(HEADER_M, H - h)
    p.slab(inst, "header", lo - jl, hi + jr, h, h + top, frame)
    p.slab(wall_inst, "lintel", lo - jl, hi + jr, h + top, H, wall_mat)
    widths = (min(CASING_W_M, space[0] - 0.01), min(CASING_W_M, space[1] - 0.01))
    p.casing(
        inst,
        lo,
        hi,
        0.0,
        h,
        (max(widths[0], 0.0), max(widths[1], 0.0)),
        min(CASING_W_M, H - h),
        frame,
    )
    if o.leaf != "none":
        hinge, tip = door_leaf_segment(wall, o)
        along = (tip - hinge) / np.linalg.norm(tip - hinge)
        out = np.array([along[1], -along[0]])
        leaf_inst = b.new_instance(f"{o.name}_leaf", "door", SemanticClass.DOOR_LEAF)
        mid = (hinge + tip) / 2.0
        lh = h - 0.01
        b.panel(
            leaf_inst,
            "leaf",
            [mid[0], mid[1], 0.005 + lh / 2.0],
            out,
            o.width_m,
            lh,
            DOOR_LEAF_THICKNESS_M,
            b.textured(o.panel_material),
        )
        handle = b.flat((0.25, 0.22, 0.15, 1.0), specular=0.6)
        knob = hinge + along * (o.width_m - 0.08)
        for sign in (1.0, -1.0):
            c = knob + out * sign * (DOOR_LEAF_THICKNESS_M / 2.0 + 0.03)
            b.box(
                leaf_inst,
                "handle",
                [c[0], c[1], 1.0],
                HANDLE_HALF_M,
                face_frame(out),
                handle,
                False,
            )
    centre = wall.point_at(o.center_m)
    m = facing_start(spec, wall, o.center_m)
    return OpeningTruth(inst, o.name, "doorway", face_quad(centre, m, o.width_m, 0.0, h), o.is_exit)


def _window(
    b: SceneBuilder,
    p: _WallPainter,
    spec: SceneSpec,
    o: OpeningSpec,
    lo: float,
    hi: float,
    space: tuple[float, float],
    wall_inst: int,
    wall_mat: str,
) -> OpeningTruth:
    wall, H = p.wall, p.wall.height_m
    z0, z1 = o.sill_m, o.sill_m + o.height_m
    inst = b.new_instance(o.name, "window", SemanticClass.WINDOW)
    frame = b.textured(o.frame_material)
    p.slab(wall_inst, "below", lo, hi, 0.0, z0, wall_mat)
    p.slab(wall_inst, "above", lo, hi, z1, H, wall_mat)
    glass = b.flat(GLASS_RGBA, specular=0.6)
    p.slab(inst, "glass", lo, hi, z0, z1, glass, thickness_m=0.01)
    widths = (
        max(min(CASING_W_M, space[0] - 0.01), 0.0),
        max(min(CASING_W_M, space[1] - 0.01), 0.0),
    )
    top = min(CASING_W_M, H - z1, z0)
    p.casing(inst, lo, hi, z0, z1, widths, top, frame)
    # The sill: a ledge through the wall, standing out of both faces.
    ledge = wall.thickness_m + 2 * 0.05
    p.slab(
        inst,
        "sill",
        lo - widths[0],
        hi + widths[1],
        z0 - 0.03,
        z0,
        frame,
        thickness_m=ledge,
        collide=False,
    )
    centre = wall.point_at(o.center_m)
    m = facing_start(spec, wall, o.center_m)
    return OpeningTruth(inst, o.name, "window", face_quad(centre, m, o.width_m, z0, z1))


def _closet_door(
    b: SceneBuilder, p: _WallPainter, spec: SceneSpec, o: OpeningSpec, space: tuple[float, float]
) -> OpeningTruth:
    wall, H, h = p.wall, p.wall.height_m, o.height_m
    inst = b.new_instance(o.name, "closet door", SemanticClass.CLOSET_DOOR)
    frame = b.textured(o.frame_material)
    panel = b.textured(o.panel_material)
    handle = b.flat((0.25, 0.22, 0.15, 1.0), specular=0.6)
    lo, hi = o.center_m - o.width_m / 2.0, o.center_m + o.width_m / 2.0
    proud = 0.012
    off = wall.thickness_m / 2.0 + proud / 2.0
    for sign in (1.0, -1.0):
        out = p.n * sign
        p.slab(
            inst,
            "panel",
            lo,
            hi,
            0.0,
            h,
            panel,
            offset_m=sign * off,
            thickness_m=proud,
            out_xy=out,
            collide=False,
        )
        right = viewer_right(out)
        s_knob = hi - 0.08 if float(np.dot(right, p.d)) > 0 else lo + 0.08
        c = wall.point_at(s_knob) + out * (wall.thickness_m / 2.0 + proud + 0.03)
        b.box(inst, "handle", [c[0], c[1], 1.0], HANDLE_HALF_M, face_frame(out), handle, False)
    widths = (
        max(min(CASING_W_M, space[0] - 0.01), 0.0),
        max(min(CASING_W_M, space[1] - 0.01), 0.0),
    )
    p.casing(inst, lo, hi, 0.0, h, widths, min(CASING_W_M, H - h), frame)
    m = facing_start(spec, wall, o.center_m)
    centre = wall.point_at(o.center_m) + m * (wall.thickness_m / 2.0 + proud)
    return OpeningTruth(inst, o.name, "closet_door", face_quad(centre, m, o.width_m, 0.0, h))
