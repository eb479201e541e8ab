"""Furniture and obstacles built from primitives, one instance per :class:`ObjectSpec`.

Each object lives in its own frame: origin at the footprint centre on the floor, local X along
``size[0]``, Y along ``size[1]``, Z up, rotated by ``yaw_deg``. Chairs, sofas, shelves and
wardrobes face local +X (their back is on the -X side); a bed's headboard is at -X. Every
part stays inside the ``size`` bounding box, so the solid footprint of
:mod:`optisight.scenarios.footprint` (the oriented rectangle, or a circle for cylinders and
plants) bounds what the robot can hit.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import mujoco
import numpy as np

from optisight.scenarios.spec import ObjectSpec
from optisight.sim.mujoco.builder import SceneBuilder, yaw_matrix
from optisight.types import SemanticClass

FURNITURE_KINDS = frozenset(
    {
        "table",
        "chair",
        "shelf",
        "wardrobe",
        "bed",
        "sofa",
        "desk",
        "nightstand",
        "counter",
        "tv_stand",
        "coffee_table",
    }
)
"""Object kinds labelled :attr:`SemanticClass.FURNITURE` (the rest are obstacles)."""

_BOX = mujoco.mjtGeom.mjGEOM_BOX
_CYL = mujoco.mjtGeom.mjGEOM_CYLINDER
_ELL = mujoco.mjtGeom.mjGEOM_ELLIPSOID
SHAPE_NAMES: dict[int, str] = {int(_BOX): "box", int(_CYL): "cylinder", int(_ELL): "ellipsoid"}
"""Geom type of a part -> its shape name, for exporters that do not speak MuJoCo."""

Part = tuple[str, int, tuple[float, float, float], tuple[float, ...], str]
"""``(part name, mjtGeom, local centre, MuJoCo size, colour role)``; roles: main, dark, soft."""


def _box(
    name: str, lo: tuple[float, float, float], hi: tuple[float, float, float], role: str = "main"
) -> Part:
    centre = tuple((a + b) / 2.0 for a, b in zip(lo, hi, strict=True))
    half = tuple((b - a) / 2.0 for a, b in zip(lo, hi, strict=True))
    return (name, _BOX, centre, half, role)  # type: ignore[return-value]


def _legs(hx: float, hy: float, z1: float, r: float, inset: float) -> list[Part]:
    out: list[Part] = []
    for sx in (-1, 1):
        for sy in (-1, 1):
            c = (sx * (hx - inset - r), sy * (hy - inset - r), z1 / 2.0)
            out.append(("leg", _CYL, c, (r, z1 / 2.0), "dark"))
    return out


def _table(sx: float, sy: float, sz: float) -> list[Part]:
    hx, hy, top = sx / 2, sy / 2, min(0.04, sz / 4)
    return [_box("top", (-hx, -hy, sz - top), (hx, hy, sz)), *_legs(hx, hy, sz - top, 0.025, 0.03)]


def _chair(sx: float, sy: float, sz: float) -> list[Part]:
    """A chair facing +X: seat at about 0.46 m, backrest along the -X edge."""
    hx, hy = sx / 2, sy / 2
    seat_z = min(0.46, 0.55 * sz)
    seat_t, back_t = 0.05, 0.05
    return [
        _box("seat", (-hx, -hy, seat_z - seat_t), (hx, hy, seat_z), "soft"),
        _box("back", (-hx, -hy, seat_z), (-hx + back_t, hy, sz)),
        *_legs(hx, hy, seat_z - seat_t, 0.02, 0.01),
    ]


def _shelf(sx: float, sy: float, sz: float) -> list[Part]:
    """An open bookshelf facing +X: two sides, a back, four boards."""
    hx, hy, t = sx / 2, sy / 2, 0.025
    parts = [
        _box("side", (-hx, -hy, 0), (hx, -hy + t, sz)),
        _box("side", (-hx, hy - t, 0), (hx, hy, sz)),
        _box("back", (-hx, -hy + t, 0), (-hx + t, hy - t, sz), "dark"),
    ]
    boards = 4
    for i in range(boards + 1):
        z = i * (sz - t) / boards
        parts.append(_box("board", (-hx + t, -hy + t, z), (hx, hy - t, z + t)))
    return parts


def _wardrobe(sx: float, sy: float, sz: float) -> list[Part]:
    """A closed wardrobe facing +X with two doors and handles."""
    hx, hy = sx / 2, sy / 2
    parts = [
        _box("body", (-hx, -hy, 0.05), (hx - 0.02, hy, sz)),
        _box("plinth", (-hx, -hy + 0.02, 0), (hx - 0.04, hy - 0.02, 0.05), "dark"),
        _box("door", (hx - 0.02, -hy + 0.01, 0.06), (hx, -0.005, sz - 0.01), "soft"),
        _box("door", (hx - 0.02, 0.005, 0.06), (hx, hy - 0.01, sz - 0.01), "soft"),
    ]
    for sgn in (-1, 1):
        parts.append(
            _box(
                "handle",
                (hx - 0.02, sgn * 0.03 - 0.01, sz * 0.45),
                (hx - 0.001, sgn * 0.03 + 0.01, sz * 0.6),
                "dark",
            )
        )
    return parts


def _bed(sx: float, sy: float, sz: float) -> list[Part]:
    """A bed with its headboard at -X; ``sz`` is the headboard height."""
    hx, hy = sx / 2, sy / 2
    frame_z, mat_z = 0.3, 0.5
    return [
        _box("frame", (-hx, -hy, 0), (hx, hy, frame_z), "dark"),
        _box(
            "mattress",
            (-hx + 0.06, -hy + 0.02, frame_z),
            (hx - 0.02, hy - 0.02, min(mat_z, sz)),
            "soft",
        ),
        _box("headboard", (-hx, -hy, 0), (-hx + 0.06, hy, sz), "dark"),
        _box(
            "pillow",
            (-hx + 0.1, -hy * 0.7, min(mat_z, sz)),
            (-hx + 0.4, hy * 0.7, min(mat_z, sz) + 0.1),
            "soft",
        ),
    ]


def _sofa(sx: float, sy: float, sz: float) -> list[Part]:
    """A sofa facing +X: base, seat cushion, back along -X, two arms."""
    hx, hy = sx / 2, sy / 2
    arm = min(0.18, sy / 6)
    back = min(0.2, sx / 3)
    seat = min(0.45, 0.6 * sz)
    return [
        _box("base", (-hx, -hy, 0.05), (hx, hy, seat - 0.12)),
        _box("cushion", (-hx + back, -hy + arm, seat - 0.12), (hx, hy - arm, seat), "soft"),
        _box("back", (-hx, -hy, seat - 0.12), (-hx + back, hy, sz)),
        _box("arm", (-hx + back, -hy, seat - 0.12), (hx, -hy + arm, seat + 0.15)),
        _box("arm", (-hx + back, hy - arm, seat - 0.12), (hx, hy, seat + 0.15)),
        *_legs(hx, hy, 0.05, 0.025, 0.03),
    ]


def _plant(sx: float, sy: float, sz: float) -> list[Part]:
    """A potted plant: pot cylinder plus an ellipsoid of foliage, inside diameter ``sx``."""
    r = min(sx, sy) / 2
    pot_h = 0.35 * sz
    fol_h = (sz - pot_h) / 2 + 0.05
    return [
        ("pot", _CYL, (0.0, 0.0, pot_h / 2), (0.6 * r, pot_h / 2), "main"),
        ("soil", _CYL, (0.0, 0.0, pot_h), (0.55 * r, 0.01), "dark"),
        ("foliage", _ELL, (0.0, 0.0, sz - fol_h), (r, r, fol_h), "leaf"),
    ]


def _cylinder(sx: float, sy: float, sz: float) -> list[Part]:
    return [("body", _CYL, (0.0, 0.0, sz / 2), (min(sx, sy) / 2, sz / 2), "main")]


def _solid_box(sx: float, sy: float, sz: float) -> list[Part]:
    return [_box("body", (-sx / 2, -sy / 2, 0), (sx / 2, sy / 2, sz))]


def _desk(sx: float, sy: float, sz: float) -> list[Part]:
    """A desk facing +X: top, a drawer pedestal at +Y, a modesty panel at -X, two legs at -Y."""
    hx, hy, top = sx / 2, sy / 2, min(0.035, sz / 4)
    ped = min(0.4, sy / 3)
    z1 = sz - top
    return [
        _box("top", (-hx, -hy, z1), (hx, hy, sz)),
        _box("pedestal", (-hx + 0.02, hy - ped, 0), (hx - 0.02, hy - 0.01, z1), "dark"),
        _box("panel", (-hx + 0.02, -hy + 0.03, 0.25), (-hx + 0.04, hy - ped, z1)),
        ("leg", _CYL, (hx - 0.05, -hy + 0.05, z1 / 2), (0.025, z1 / 2), "dark"),
        ("leg", _CYL, (-hx + 0.05, -hy + 0.05, z1 / 2), (0.025, z1 / 2), "dark"),
    ]


def _cabinet(sx: float, sy: float, sz: float, drawers: int) -> list[Part]:
    """A closed cabinet facing +X (nightstand, TV stand, counter): body, top, drawer fronts."""
    hx, hy = sx / 2, sy / 2
    top = min(0.04, sz / 8)
    parts = [
        _box("body", (-hx, -hy, 0.04), (hx - 0.015, hy, sz - top)),
        _box("plinth", (-hx + 0.02, -hy + 0.02, 0), (hx - 0.05, hy - 0.02, 0.04), "dark"),
        _box("top", (-hx, -hy, sz - top), (hx, hy, sz), "dark"),
    ]
    h = (sz - top - 0.06) / drawers
    for i in range(drawers):
        z0 = 0.05 + i * h
        parts.append(
            _box("front", (hx - 0.015, -hy + 0.02, z0), (hx, hy - 0.02, z0 + h - 0.02), "soft")
        )
    return parts


def _nightstand(sx: float, sy: float, sz: float) -> list[Part]:
    return _cabinet(sx, sy, sz, 2)


def _counter(sx: float, sy: float, sz: float) -> list[Part]:
    return _cabinet(sx, sy, sz, 1)


def _tv_stand(sx: float, sy: float, sz: float) -> list[Part]:
    """A low cabinet (0.5 m) facing +X with a flat TV standing on it up to ``sz``."""
    base = min(0.5, sz * 0.45)
    parts = _cabinet(sx, sy, base, 1)
    tv_w = min(sy * 0.9, 1.4)
    parts.append(_box("tv_foot", (-0.1, -0.15, base), (0.05, 0.15, base + 0.05), "dark"))
    parts.append(_box("tv", (-0.05, -tv_w / 2, base + 0.05), (0.0, tv_w / 2, sz), "dark"))
    return parts


def _coffee_table(sx: float, sy: float, sz: float) -> list[Part]:
    hx, hy = sx / 2, sy / 2
    return [
        _box("top", (-hx, -hy, sz - 0.05), (hx, hy, sz)),
        _box("shelf", (-hx + 0.05, -hy + 0.05, 0.08), (hx - 0.05, hy - 0.05, 0.11), "dark"),
        *_legs(hx, hy, sz - 0.05, 0.025, 0.02),
    ]


def _bin(sx: float, sy: float, sz: float) -> list[Part]:
    """A square waste bin with a darker rim."""
    hx, hy = sx / 2, sy / 2
    return [
        _box("body", (-hx + 0.01, -hy + 0.01, 0), (hx - 0.01, hy - 0.01, sz - 0.03)),
        _box("rim", (-hx, -hy, sz - 0.03), (hx, hy, sz), "dark"),
    ]


def _bag(sx: float, sy: float, sz: float) -> list[Part]:
    """A soft bag: a rounded body (ellipsoid) on a flat bottom, with a handle strap."""
    hx, hy = sx / 2, sy / 2
    body_h = sz * 0.8
    return [
        _box("bottom", (-hx, -hy, 0), (hx, hy, 0.03), "dark"),
        ("body", _ELL, (0.0, 0.0, body_h / 2 + 0.01), (hx, hy, body_h / 2), "soft"),
        _box("strap", (-0.02, -hy * 0.5, body_h), (0.02, hy * 0.5, sz), "dark"),
    ]


_BUILDERS: dict[str, Callable[[float, float, float], list[Part]]] = {
    "box": _solid_box,
    "cylinder": _cylinder,
    "table": _table,
    "chair": _chair,
    "shelf": _shelf,
    "wardrobe": _wardrobe,
    "plant": _plant,
    "bed": _bed,
    "sofa": _sofa,
    "desk": _desk,
    "nightstand": _nightstand,
    "counter": _counter,
    "tv_stand": _tv_stand,
    "coffee_table": _coffee_table,
    "bin": _bin,
    "bag": _bag,
}


def object_parts(obj: ObjectSpec) -> list[Part]:
    """The primitives of an object in its own frame (see the module docstring)."""
    return _BUILDERS[obj.kind](*obj.size)


def build_object(b: SceneBuilder, obj: ObjectSpec) -> int:
    """Add one object; all its geoms share one instance id, which is returned."""
    cls = SemanticClass.FURNITURE if obj.kind in FURNITURE_KINDS else SemanticClass.OBSTACLE
    inst = b.new_instance(obj.name, obj.label, cls)
    color = np.asarray(obj.color, dtype=float)
    main = b.textured(obj.material) if obj.material else b.flat((*color, 1.0))
    roles = {
        "main": main,
        "dark": b.flat((*(color * 0.55), 1.0)),
        "soft": b.flat((*np.clip(color * 0.8 + 0.15, 0, 1), 1.0), specular=0.05),
        "leaf": b.flat((0.2, 0.5, 0.18, 1.0), specular=0.05),
    }
    R = yaw_matrix(math.radians(obj.yaw_deg))
    origin = np.array([obj.position[0], obj.position[1], 0.0])
    for part, gtype, centre, size, role in object_parts(obj):
        pos = origin + R @ np.asarray(centre)
        b.geom(inst, part, gtype, list(size), pos, R, roles[role])
    return inst
