"""Parametric scene builders: a start room, its exit into a corridor, wall features, furniture.

A scene is described by a :class:`RoomPlan` (plain, validated data that scenario files carry
as their ``plan`` scene, see :mod:`optisight.scenarios.file_format`) and built by
:func:`build_scene`, which draws the seeded details (small furniture jitter, colour variations)
from a ``numpy.random.Generator``. Every wall feature and the exit are placed by a world point
``at`` near a wall of the start room: the nearest polygon edge is used, so plans read like floor
plans.

Geometry conventions:

* The start-room polygon lies on the wall **centrelines** (a 5 x 4 m room has ~4.88 x 3.88 m
  of clear floor with 0.12 m walls). It is made counter-clockwise, so every start-room wall has
  the room on its *left* side.
* Each wall is shifted by half its thickness along itself, so every corner is closed by
  exactly one wall without overlapping, coplanar faces (no z-fighting in renders).
* The exit doorway leads into a rectangular corridor room built outward from the exit wall;
  its span is clipped to the wall (it never wraps around corners). The success region lies there.

>>> import numpy as np
>>> plan = RoomPlan("demo", rect_polygon(5.0, 4.0), ExitPlan(at=(2.5, 4.0)))
>>> spec = build_scene(plan, np.random.default_rng(0))
>>> [r.name for r in spec.rooms], len(spec.walls)
(['demo_room', 'demo_corridor'], 7)
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Annotated, Literal

import numpy as np
from pydantic import ConfigDict, Field
from pydantic.dataclasses import dataclass

from optisight.errors import SceneSpecError
from optisight.scenarios.spec import (
    DecorSpec,
    GlassSpec,
    ObjectKind,
    ObjectSpec,
    OpeningSpec,
    RoomSpec,
    SceneSpec,
    WallSpec,
    polygon_area,
)

Vec2 = tuple[float, float]
FeatureKind = Literal["window", "closet_door", "painting", "door_painting", "mirror"]

DEFAULT_SIZES: dict[str, tuple[float, float, float]] = {
    "box": (0.5, 0.5, 0.5),
    "cylinder": (0.4, 0.4, 0.7),
    "table": (1.2, 0.8, 0.75),
    "chair": (0.5, 0.5, 0.9),
    "shelf": (1.0, 0.35, 1.8),
    "wardrobe": (1.2, 0.6, 2.0),
    "plant": (0.5, 0.5, 1.1),
    "bed": (2.0, 1.4, 0.55),
    "sofa": (1.9, 0.85, 0.85),
}
"""Full extents ``(sx, sy, sz)`` in metres per object kind when a plan gives none."""

DEFAULT_LABELS: dict[str, str] = {
    "box": "box",
    "cylinder": "trash can",
    "table": "table",
    "chair": "chair",
    "shelf": "bookshelf",
    "wardrobe": "wardrobe",
    "plant": "potted plant",
    "bed": "bed",
    "sofa": "sofa",
}
"""Open-vocabulary label per object kind when a plan gives none."""

DEFAULT_COLORS: dict[str, tuple[float, float, float]] = {
    "box": (0.62, 0.46, 0.28),
    "cylinder": (0.35, 0.38, 0.42),
    "table": (0.5, 0.33, 0.2),
    "chair": (0.3, 0.3, 0.34),
    "shelf": (0.45, 0.3, 0.18),
    "wardrobe": (0.55, 0.42, 0.3),
    "plant": (0.2, 0.5, 0.22),
    "bed": (0.75, 0.72, 0.65),
    "sofa": (0.3, 0.4, 0.6),
}
"""Base colour (linear RGB) per object kind; :func:`build_scene` varies it per seed."""

_PLAN_CONFIG = ConfigDict(extra="forbid")
"""Plans are validated data (pydantic dataclasses): unknown fields are errors, so a plan read
from a scenario file names its bad field (``scene.plan.furniture.0.kind``)."""


@dataclass(frozen=True, config=_PLAN_CONFIG)
class ExitPlan:
    """The exit doorway of the start room and the corridor behind it.

    Attributes:
        at: A world point on (or near) the start-room wall holding the exit: the doorway is
            centred at its projection onto the nearest wall.
        width_m: Clear width (0.8-1.2 m in the built-in suites).
        height_m: Clear height (2.0-2.2 m).
        leaf: ``none``, ``open_left`` or ``open_right`` (see :mod:`~optisight.scenarios.footprint`).
        leaf_angle_deg: Opening angle of the leaf.
        leaf_side: ``outside`` (into the corridor) or ``inside`` (into the start room).
        corridor_depth_m: Centreline depth of the corridor room beyond the exit wall.
        corridor_length_m: Span of the corridor along the exit wall (clipped to the wall).
        corridor_floor: Floor material of the corridor.
        corridor_wall_material: Wall material of the corridor.
    """

    at: Vec2
    width_m: float = 0.9
    height_m: float = 2.1
    leaf: Literal["none", "open_left", "open_right"] = "none"
    leaf_angle_deg: float = 90.0
    leaf_side: Literal["outside", "inside"] = "outside"
    corridor_depth_m: float = 2.0
    corridor_length_m: float = 3.2
    corridor_floor: str = "tile_floor"
    corridor_wall_material: str = "paint_white"


@dataclass(frozen=True, config=_PLAN_CONFIG)
class WallFeature:
    """A window, closed closet door, painting, door-like painting or mirror on a start-room wall.

    Attributes:
        kind: What it is.
        at: A world point near the wall; the feature is centred at its projection.
        width_m: Width.
        height_m: Height.
        bottom_m: Height of the lower edge (the sill for windows; 0 for closet doors).
        material: Texture (paintings; ``None`` picks the kind's default).
    """

    kind: FeatureKind
    at: Vec2
    width_m: float
    height_m: float
    bottom_m: float = 0.0
    material: str | None = None


@dataclass(frozen=True, config=_PLAN_CONFIG)
class Furniture:
    """A piece of furniture or an obstacle.

    Attributes:
        kind: Shape family (see :data:`DEFAULT_SIZES`).
        position: Footprint centre ``(x, y)`` in metres.
        yaw_deg: Rotation about Z in degrees.
        size: Full extents ``(sx, sy, sz)``; ``None`` uses :data:`DEFAULT_SIZES`.
        label: Open-vocabulary label; ``None`` uses :data:`DEFAULT_LABELS`.
        color: Base colour; ``None`` uses :data:`DEFAULT_COLORS`.
        jitter: Apply the plan's seeded position/yaw jitter.
        material: Optional texture name.
    """

    kind: ObjectKind
    position: Vec2
    yaw_deg: float = 0.0
    size: tuple[float, float, float] | None = None
    label: str | None = None
    color: tuple[float, float, float] | None = None
    jitter: bool = True
    material: str | None = None


@dataclass(frozen=True, config=_PLAN_CONFIG)
class RoomPlan:
    """A whole scene as a floor plan.

    Attributes:
        name: Scene name (rooms and walls are named after it).
        polygon: Start-room outline on the wall centrelines (any orientation).
        exit: The exit doorway and corridor.
        features: Windows, closet doors, paintings and mirrors on start-room walls.
        furniture: Objects in the rooms.
        glass: Free-standing glass panes ``(start, end)``.
        wall_material: Start-room wall texture.
        floor_material: Start-room floor texture.
        wall_thickness_m: Thickness of every wall.
        wall_height_m: Height of every wall.
        position_jitter_m: Seeded furniture position jitter (uniform, +-).
        yaw_jitter_deg: Seeded furniture yaw jitter (uniform, +-).
        color_jitter: Seeded per-channel colour jitter (uniform, +-).
    """

    name: str
    polygon: Annotated[tuple[Vec2, ...], Field(min_length=3)]
    exit: ExitPlan
    features: tuple[WallFeature, ...] = ()
    furniture: tuple[Furniture, ...] = ()
    glass: tuple[tuple[Vec2, Vec2], ...] = ()
    wall_material: str = "paint_beige"
    floor_material: str = "wood_floor"
    wall_thickness_m: float = 0.12
    wall_height_m: float = 2.6
    position_jitter_m: float = 0.05
    yaw_jitter_deg: float = 10.0
    color_jitter: float = 0.06


def rect_polygon(width_m: float, depth_m: float, origin: Vec2 = (0.0, 0.0)) -> tuple[Vec2, ...]:
    """A counter-clockwise rectangle ``[x0, x0 + width] x [y0, y0 + depth]``.

    >>> rect_polygon(3.0, 2.0)
    ((0.0, 0.0), (3.0, 0.0), (3.0, 2.0), (0.0, 2.0))
    """
    x0, y0 = float(origin[0]), float(origin[1])
    return ((x0, y0), (x0 + width_m, y0), (x0 + width_m, y0 + depth_m), (x0, y0 + depth_m))


def l_polygon(
    width_m: float, depth_m: float, cut_width_m: float, cut_depth_m: float
) -> tuple[Vec2, ...]:
    """A counter-clockwise L: the ``width x depth`` rectangle minus its north-east corner.

    Args:
        width_m: Overall X extent.
        depth_m: Overall Y extent.
        cut_width_m: X extent of the removed north-east block.
        cut_depth_m: Y extent of the removed north-east block.

    >>> l_polygon(6.0, 5.0, 3.0, 2.0)
    ((0.0, 0.0), (6.0, 0.0), (6.0, 3.0), (3.0, 3.0), (3.0, 5.0), (0.0, 5.0))
    """
    if not (0 < cut_width_m < width_m and 0 < cut_depth_m < depth_m):
        raise SceneSpecError("l_polygon: the cut must be smaller than the room in both axes")
    w, d = float(width_m), float(depth_m)
    cx, cy = w - cut_width_m, d - cut_depth_m
    return ((0.0, 0.0), (w, 0.0), (w, cy), (cx, cy), (cx, d), (0.0, d))


def _ccw(polygon: Sequence[Vec2]) -> list[Vec2]:
    pts = [(float(x), float(y)) for x, y in polygon]
    return pts if polygon_area(pts) > 0 else pts[::-1]


def _nearest_edge(polygon: Sequence[Vec2], at: Vec2) -> tuple[int, float]:
    """Index of the polygon edge nearest ``at`` and the projection's distance along it."""
    best = (0, 0.0, math.inf)
    p = np.asarray(at, dtype=float)
    for k in range(len(polygon)):
        a, b = np.asarray(polygon[k]), np.asarray(polygon[(k + 1) % len(polygon)])
        d = b - a
        length = float(np.linalg.norm(d))
        s = float(np.clip((p - a) @ d / length, 0.0, length))
        dist = float(np.linalg.norm(a + d / length * s - p))
        if dist < best[2]:
            best = (k, s, dist)
    return best[0], best[1]


class _Walls:
    """Walls of the start room, one per polygon edge, collecting openings and decor."""

    def __init__(self, plan: RoomPlan, polygon: list[Vec2]) -> None:
        self.plan = plan
        self.polygon = polygon
        self.half_t = plan.wall_thickness_m / 2.0
        self.openings: list[list[OpeningSpec]] = [[] for _ in polygon]
        self.names = [f"{plan.name}_wall_{k}" for k in range(len(polygon))]

    def edge(self, k: int) -> tuple[np.ndarray, np.ndarray]:
        a = np.asarray(self.polygon[k], dtype=float)
        b = np.asarray(self.polygon[(k + 1) % len(self.polygon)], dtype=float)
        return a, b

    def specs(self) -> list[WallSpec]:
        out = []
        for k, name in enumerate(self.names):
            a, b = self.edge(k)
            d = (b - a) / np.linalg.norm(b - a)
            # Shift every wall by half its thickness along itself: each corner (convex or
            # reflex) is then closed by exactly one wall, with no coplanar faces in view.
            out.append(
                WallSpec(
                    name=name,
                    start=_xy(a + d * self.half_t),
                    end=_xy(b + d * self.half_t),
                    thickness_m=self.plan.wall_thickness_m,
                    height_m=self.plan.wall_height_m,
                    material=self.plan.wall_material,
                    openings=self.openings[k],
                )
            )
        return out


def _xy(p: np.ndarray) -> Vec2:
    return (round(float(p[0]), 9), round(float(p[1]), 9))


def _corridor(
    plan: RoomPlan, walls: _Walls, k: int, s_door: float
) -> tuple[RoomSpec, list[WallSpec]]:
    """The corridor room outside edge ``k`` of the start room, centred on the doorway."""
    ex = plan.exit
    a, b = walls.edge(k)
    length = float(np.linalg.norm(b - a))
    d = (b - a) / length
    n_out = np.array([d[1], -d[0]])  # the start room is on the left of a CCW edge
    margin = plan.wall_thickness_m
    half = ex.corridor_length_m / 2.0
    lo, hi = max(margin, s_door - half), min(length - margin, s_door + half)
    if hi - lo < ex.width_m + 0.3:
        raise SceneSpecError(
            f"plan {plan.name!r}: the exit wall is too short for a corridor around the doorway"
        )
    p0, p1 = a + d * lo, a + d * hi
    q0, q1 = p0 + n_out * ex.corridor_depth_m, p1 + n_out * ex.corridor_depth_m
    poly = _ccw([tuple(p0), tuple(p1), tuple(q1), tuple(q0)])
    room = RoomSpec(name=f"{plan.name}_corridor", polygon=poly, floor_material=ex.corridor_floor)
    ht = walls.half_t
    # (start, end, extend start, extend end): the first wall starts at the start-room wall's
    # outer face, the last one ends on its centreline (inside it), so no face is coplanar.
    # Counter-clockwise around the corridor, leaving out the shared edge p1 -> p0.
    segments = [(p0, q0, ht, ht), (q0, q1, ht, ht), (q1, p1, ht, 0.0)]
    out = []
    for i, (s, e, ext_s, ext_e) in enumerate(segments):
        u = (e - s) / np.linalg.norm(e - s)
        out.append(
            WallSpec(
                name=f"{plan.name}_corridor_wall_{i}",
                start=_xy(s + u * ext_s),
                end=_xy(e + u * ext_e),
                thickness_m=plan.wall_thickness_m,
                height_m=plan.wall_height_m,
                material=ex.corridor_wall_material,
            )
        )
    return room, out


_FEATURE_MATERIAL = {
    "painting": "painting_abstract",
    "door_painting": "door_painting",
    "mirror": "painting_abstract",
}


def build_scene(plan: RoomPlan, rng: np.random.Generator) -> SceneSpec:
    """Build the :class:`SceneSpec` of a plan, drawing seeded details from ``rng``.

    Args:
        plan: The floor plan.
        rng: Source of the furniture jitter and colour variations.

    Returns:
        The validated scene.

    Raises:
        SceneSpecError: If the plan does not make a valid scene (the message says which part).
    """
    polygon = _ccw(plan.polygon)
    walls = _Walls(plan, polygon)
    ht = walls.half_t

    k_exit, s_exit = _nearest_edge(polygon, plan.exit.at)
    ex = plan.exit
    walls.openings[k_exit].append(
        OpeningSpec(
            name=f"{plan.name}_exit",
            kind="doorway",
            center_m=s_exit - ht,
            width_m=ex.width_m,
            height_m=ex.height_m,
            leaf=ex.leaf,
            leaf_angle_deg=ex.leaf_angle_deg,
            # the start room is on each start-room wall's left side
            leaf_side="right" if ex.leaf_side == "outside" else "left",
            is_exit=True,
        )
    )
    decor: list[DecorSpec] = []
    for i, f in enumerate(plan.features):
        k, s = _nearest_edge(polygon, f.at)
        if f.kind in ("window", "closet_door"):
            walls.openings[k].append(
                OpeningSpec(
                    name=f"{plan.name}_{f.kind}_{i}",
                    kind=f.kind,
                    center_m=s - ht,
                    width_m=f.width_m,
                    height_m=f.height_m,
                    sill_m=f.bottom_m if f.kind == "window" else 0.0,
                )
            )
        else:
            decor.append(
                DecorSpec(
                    name=f"{plan.name}_{f.kind}_{i}",
                    kind=f.kind,  # type: ignore[arg-type]  # window/closet handled above
                    wall=walls.names[k],
                    side="left",
                    center_m=s - ht,
                    bottom_m=f.bottom_m,
                    width_m=f.width_m,
                    height_m=f.height_m,
                    material=f.material or _FEATURE_MATERIAL[f.kind],
                )
            )
    corridor_room, corridor_walls = _corridor(plan, walls, k_exit, s_exit)

    objects = [_object(plan, i, f, rng) for i, f in enumerate(plan.furniture)]
    glass = [
        GlassSpec(name=f"{plan.name}_glass_{i}", start=s, end=e, height_m=2.0)
        for i, (s, e) in enumerate(plan.glass)
    ]
    start_room = RoomSpec(
        name=f"{plan.name}_room",
        polygon=polygon,
        floor_material=plan.floor_material,
        is_start=True,
    )
    try:
        return SceneSpec(
            name=plan.name,
            rooms=[start_room, corridor_room],
            walls=walls.specs() + corridor_walls,
            objects=objects,
            decor=decor,
            glass=glass,
        )
    except ValueError as exc:  # pydantic ValidationError derives from ValueError
        raise SceneSpecError(f"plan {plan.name!r} does not make a valid scene: {exc}") from None


def _object(plan: RoomPlan, i: int, f: Furniture, rng: np.random.Generator) -> ObjectSpec:
    """One object with seeded jitter (always drawn, so the stream does not depend on flags)."""
    dx, dy = rng.uniform(-1.0, 1.0, size=2) * plan.position_jitter_m
    dyaw = rng.uniform(-1.0, 1.0) * plan.yaw_jitter_deg
    dcol = rng.uniform(-1.0, 1.0, size=3) * plan.color_jitter
    base = np.asarray(f.color if f.color is not None else DEFAULT_COLORS[f.kind])
    color = tuple(float(c) for c in np.clip(base + dcol, 0.0, 1.0))
    x, y = f.position
    yaw = f.yaw_deg
    if f.jitter:
        x, y, yaw = x + dx, y + dy, yaw + dyaw
    return ObjectSpec(
        name=f"{plan.name}_{f.kind}_{i}",
        kind=f.kind,
        label=f.label or DEFAULT_LABELS[f.kind],
        position=(float(x), float(y)),
        yaw_deg=float(yaw),
        size=f.size or DEFAULT_SIZES[f.kind],
        color=color,  # type: ignore[arg-type]
        material=f.material,
    )
