"""The typed, versioned scene description (schema version 1).

A scene is plain data: rooms (floor polygons), walls (segments with thickness and height, each
with openings), furniture and obstacles, wall decor (paintings, door-like paintings, mirrors),
glass panes, and lights. Materials are names of procedurally generated textures (see
:mod:`optisight.scenarios.materials`); nothing is downloaded.

All coordinates are world metres, Z up, the floor at ``z = 0`` (see :mod:`optisight.types`).
A wall runs from ``start`` to ``end``; positions along it (``center_m``) are measured from
``start``. Its *left* side is the side a walker going from ``start`` to ``end`` has on the left.

Load files with :func:`load_scene` / :func:`scene_from_dict`; a malformed description raises
:class:`~optisight.errors.SceneSpecError` naming the offending field, e.g.
``walls.2.openings.0.width_m: Input should be greater than 0``. Numbers must be finite and
within the sanity limits of :mod:`optisight.scenarios.spec_limits` (coordinates within 200 m
of the origin, a scene at most 200 m across, at most 4096 items per list).
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any, Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, ValidationError, field_validator, model_validator

from optisight.errors import SceneSpecError
from optisight.geometry.polygon import point_in_polygon, polygon_area
from optisight.scenarios.spec_limits import (
    MAX_ITEMS,
    Extent,
    Point2,
    Point3,
    repeated_names,
    span_problem,
)

SCHEMA_VERSION = 1

Vec2 = tuple[float, float]
Vec3 = tuple[float, float, float]
RGB = tuple[float, float, float]

ObjectKind = Literal[
    "box",
    "cylinder",
    "table",
    "chair",
    "shelf",
    "wardrobe",
    "plant",
    "bed",
    "sofa",
    "desk",
    "nightstand",
    "counter",
    "tv_stand",
    "coffee_table",
    "bin",
    "bag",
]
OpeningKind = Literal["doorway", "window", "closet_door"]
DecorKind = Literal["painting", "door_painting", "mirror"]
LeafKind = Literal["none", "open_left", "open_right"]


class _Spec(BaseModel):
    model_config = ConfigDict(frozen=True, extra="forbid", allow_inf_nan=False)


class RoomSpec(_Spec):
    """A room: a simple floor polygon (counter-clockwise or clockwise).

    Attributes:
        name: Unique room name.
        polygon: Floor outline vertices ``[(x, y), ...]`` (at least 3).
        floor_material: Floor texture name.
        is_start: True for the room the robot starts in (exactly one).
    """

    name: str = Field(min_length=1)
    polygon: list[Point2] = Field(min_length=3, max_length=MAX_ITEMS)
    floor_material: str = "wood_floor"
    is_start: bool = False

    @field_validator("polygon")
    @classmethod
    def _non_degenerate(cls, v: list[Vec2]) -> list[Vec2]:
        if abs(polygon_area(v)) < 1e-6:
            raise ValueError("polygon has zero area")
        return v

    def contains(self, xy: Any) -> bool:
        """True if the point lies inside the floor polygon."""
        return point_in_polygon(xy, self.polygon)


class OpeningSpec(_Spec):
    """An opening in a wall.

    Attributes:
        name: Unique name.
        kind: ``doorway`` (passable), ``window`` (sill above the floor) or ``closet_door``
            (a closed door panel: looks like a door, not passable).
        center_m: Position of the opening's centre along the wall, from the wall's start.
        width_m: Clear width.
        height_m: Clear height (top of the opening above its sill).
        sill_m: Height of the bottom edge above the floor (0 for doors, > 0 for windows).
        leaf: For doorways, an open door panel hinged on the left or right jamb, or none.
        leaf_angle_deg: How far the leaf is open (90 = perpendicular to the wall).
        leaf_side: Which side of the wall the open leaf swings into.
        is_exit: True for the doorway that leads out of the start room (exactly one).
        frame_material: Texture of the door frame / casing.
        panel_material: Texture of door panels (leaf, closet door).
    """

    name: str = Field(min_length=1)
    kind: OpeningKind
    center_m: float = Field(gt=0)
    width_m: float = Field(gt=0)
    height_m: float = Field(gt=0)
    sill_m: float = Field(default=0.0, ge=0)
    leaf: LeafKind = "none"
    leaf_angle_deg: float = Field(default=80.0, ge=0, le=180)
    leaf_side: Literal["left", "right"] = "right"
    is_exit: bool = False
    frame_material: str = "door_frame"
    panel_material: str = "door_panel"

    @model_validator(mode="after")
    def _consistent(self) -> OpeningSpec:
        if self.kind == "window" and self.sill_m <= 0:
            raise ValueError("a window needs sill_m > 0")
        if self.kind != "window" and self.sill_m != 0:
            raise ValueError(f"a {self.kind} reaches the floor: sill_m must be 0")
        if self.kind != "doorway" and (self.leaf != "none" or self.is_exit):
            raise ValueError(f"only a doorway can have a leaf or be the exit, not a {self.kind}")
        return self


class WallSpec(_Spec):
    """A straight wall segment (its centreline), with openings.

    Attributes:
        name: Unique name.
        start: Centreline start ``(x, y)``.
        end: Centreline end ``(x, y)``.
        thickness_m: Wall thickness.
        height_m: Wall height.
        material: Texture name of both faces.
        openings: Openings cut through the wall; they must not overlap or reach the ends.
    """

    name: str = Field(min_length=1)
    start: Point2
    end: Point2
    thickness_m: float = Field(default=0.12, gt=0, le=1.0)
    height_m: float = Field(default=2.6, gt=0, le=10.0)
    material: str = "paint_beige"
    openings: list[OpeningSpec] = Field(default_factory=list, max_length=MAX_ITEMS)

    @property
    def length_m(self) -> float:
        """Centreline length."""
        return float(math.dist(self.start, self.end))

    @property
    def direction(self) -> np.ndarray:
        """Unit vector from start to end."""
        d = np.subtract(self.end, self.start).astype(float)
        return d / np.linalg.norm(d)

    @property
    def left_normal(self) -> np.ndarray:
        """Unit normal pointing to the wall's left side."""
        dx, dy = self.direction
        return np.array([-dy, dx])

    def point_at(self, s_m: float) -> np.ndarray:
        """The centreline point ``s_m`` metres from the start."""
        return np.asarray(self.start, dtype=float) + s_m * self.direction

    @model_validator(mode="after")
    def _openings_fit(self) -> WallSpec:
        length = self.length_m
        if length < 1e-3:
            raise ValueError("wall has zero length")
        spans = sorted(
            ((o.center_m - o.width_m / 2, o.center_m + o.width_m / 2, o) for o in self.openings),
            key=lambda span: (span[0], span[1]),  # never compare the specs themselves
        )
        prev_end, prev_name = 0.0, ""
        for lo, hi, o in spans:
            if lo < prev_end + 0.02 and prev_name:
                raise ValueError(
                    f"opening {o.name!r} spans [{lo:.2f}, {hi:.2f}] m, which overlaps opening "
                    f"{prev_name!r} (ending at {prev_end:.2f} m); move or narrow one of them"
                )
            if lo < 0.02 or hi > length - 0.02:
                raise ValueError(
                    f"opening {o.name!r} spans [{lo:.2f}, {hi:.2f}] m, which leaves the wall "
                    f"(length {length:.2f} m)"
                )
            if o.sill_m + o.height_m > self.height_m - 0.02:
                raise ValueError(
                    f"opening {o.name!r} is {o.sill_m + o.height_m:.2f} m tall, more than the "
                    f"wall height {self.height_m:.2f} m allows"
                )
            prev_end, prev_name = hi, o.name
        return self


class ObjectSpec(_Spec):
    """A piece of furniture or an obstacle standing on the floor.

    Attributes:
        name: Unique name.
        kind: Shape family; compiled into one or more primitives.
        label: Open-vocabulary label (``"table"``, ``"potted plant"``, ``"box"`` ...).
        position: Centre of the footprint ``(x, y)``.
        yaw_deg: Rotation about Z.
        size: Full extents ``(sx, sy, sz)`` of the bounding box in the object's frame
            (for a cylinder or plant: diameter, diameter, height).
        color: Base colour (linear RGB in ``[0, 1]``).
        material: Optional texture name instead of a flat colour.
    """

    name: str = Field(min_length=1)
    kind: ObjectKind
    label: str = Field(min_length=1)
    position: Point2
    yaw_deg: float = 0.0
    size: tuple[Extent, Extent, Extent]
    color: RGB = (0.55, 0.4, 0.3)
    material: str | None = None

    @field_validator("size")
    @classmethod
    def _positive(cls, v: Vec3) -> Vec3:
        if min(v) <= 0:
            raise ValueError("all extents must be > 0")
        return v

    @field_validator("color")
    @classmethod
    def _unit_color(cls, v: RGB) -> RGB:
        if not all(0.0 <= c <= 1.0 for c in v):
            raise ValueError("colour channels must be in [0, 1]")
        return v


class DecorSpec(_Spec):
    """A flat item hung on one face of a wall.

    Attributes:
        name: Unique name.
        kind: ``painting``, ``door_painting`` (a painting that looks like a door) or ``mirror``.
        wall: Name of the wall it hangs on.
        side: The wall face it is on (see the module docstring).
        center_m: Position of its centre along the wall.
        bottom_m: Height of its bottom edge.
        width_m: Width.
        height_m: Height.
        material: Texture for paintings (ignored for mirrors).
    """

    name: str = Field(min_length=1)
    kind: DecorKind
    wall: str
    side: Literal["left", "right"]
    center_m: float = Field(gt=0)
    bottom_m: float = Field(ge=0)
    width_m: float = Field(gt=0)
    height_m: float = Field(gt=0)
    material: str = "painting_abstract"


class GlassSpec(_Spec):
    """A free-standing glass pane from ``start`` to ``end``: see-through but solid."""

    name: str = Field(min_length=1)
    start: Point2
    end: Point2
    height_m: float = Field(default=2.0, gt=0, le=50.0)
    thickness_m: float = Field(default=0.02, gt=0)
    bottom_m: float = Field(default=0.0, ge=0)


class LightSpec(_Spec):
    """A light: ``spot`` lights shine from ``position`` along ``direction`` (down by default);
    ``directional`` lights shine along ``direction``."""

    name: str = Field(min_length=1)
    kind: Literal["spot", "directional"] = "spot"
    position: Point3
    direction: Vec3 = (0.0, 0.0, -1.0)
    diffuse: RGB = (0.6, 0.6, 0.6)
    cast_shadow: bool = False


class StartSpec(_Spec):
    """A start pose drawn with the scene (procedural homes draw one per seed).

    Attributes:
        position: Robot centre ``(x, y)`` in world metres.
        yaw_deg: Heading in degrees (0 = +X, counter-clockwise).
    """

    position: Vec2
    yaw_deg: float = 0.0


class SceneSpec(_Spec):
    """A whole indoor scene.

    Attributes:
        schema_version: Must be :data:`SCHEMA_VERSION`.
        name: Scene name.
        rooms: Floor polygons; exactly one has ``is_start``.
        walls: Wall segments with their openings; exactly one opening has ``is_exit``.
        objects: Furniture and obstacles.
        decor: Paintings and mirrors on walls.
        glass: Glass panes.
        lights: Lights (a default ceiling light per room is added when empty).
        wall_material: Default texture of walls.
        ceiling: Whether to close the scene with a ceiling.
        start: Optional start pose drawn with the scene (used by scenarios with
            ``start_from_scene``); ``None`` for scenes whose scenario holds the start.
    """

    schema_version: Literal[1] = 1
    name: str = Field(min_length=1)
    rooms: list[RoomSpec] = Field(min_length=1, max_length=MAX_ITEMS)
    walls: list[WallSpec] = Field(min_length=1, max_length=MAX_ITEMS)
    objects: list[ObjectSpec] = Field(default_factory=list, max_length=MAX_ITEMS)
    decor: list[DecorSpec] = Field(default_factory=list, max_length=MAX_ITEMS)
    glass: list[GlassSpec] = Field(default_factory=list, max_length=MAX_ITEMS)
    lights: list[LightSpec] = Field(default_factory=list, max_length=MAX_ITEMS)
    ceiling: bool = True
    start: StartSpec | None = None

    @model_validator(mode="after")
    def _references(self) -> SceneSpec:
        starts = [r.name for r in self.rooms if r.is_start]
        if len(starts) != 1:
            raise ValueError(f"exactly one room must have is_start=true, found {len(starts)}")
        exits = [o.name for w in self.walls for o in w.openings if o.is_exit]
        if len(exits) != 1:
            raise ValueError(f"exactly one doorway must have is_exit=true, found {len(exits)}")
        names = (
            [r.name for r in self.rooms]
            + [w.name for w in self.walls]
            + [o.name for w in self.walls for o in w.openings]
            + [o.name for o in self.objects]
            + [d.name for d in self.decor]
            + [g.name for g in self.glass]
        )
        dup = repeated_names(names)
        if dup:
            raise ValueError(f"names must be unique, repeated: {dup}")
        span = span_problem(self.bounds())
        if span:
            raise ValueError(span)
        walls = {w.name: w for w in self.walls}
        for d in self.decor:
            if d.wall not in walls:
                raise ValueError(f"decor {d.name!r} names unknown wall {d.wall!r}")
            w = walls[d.wall]
            if d.center_m + d.width_m / 2 > w.length_m or d.center_m - d.width_m / 2 < 0:
                raise ValueError(f"decor {d.name!r} does not fit on wall {d.wall!r}")
        return self

    # ---- derived geometry -------------------------------------------------------------------

    @property
    def start_room(self) -> RoomSpec:
        """The room the robot starts in."""
        return next(r for r in self.rooms if r.is_start)

    @property
    def exit(self) -> tuple[WallSpec, OpeningSpec]:
        """The exit doorway and the wall it is in."""
        return next((w, o) for w in self.walls for o in w.openings if o.is_exit)

    def exit_threshold(self) -> tuple[np.ndarray, np.ndarray, float]:
        """The exit's threshold: centre on the floor ``(2,)``, outward unit normal ``(2,)``
        (pointing out of the start room) and clear width in metres."""
        return self._threshold(*self.exit)

    def opening_threshold(self, name: str) -> tuple[np.ndarray, np.ndarray, float]:
        """Like :meth:`exit_threshold`, for the opening called ``name``."""
        for wall in self.walls:
            for opening in wall.openings:
                if opening.name == name:
                    return self._threshold(wall, opening)
        raise SceneSpecError(f"no opening named {name!r} in scene {self.name!r}")

    def _threshold(
        self, wall: WallSpec, opening: OpeningSpec
    ) -> tuple[np.ndarray, np.ndarray, float]:
        centre = wall.point_at(opening.center_m)
        normal = wall.left_normal
        probe = centre + normal * (wall.thickness_m / 2 + 0.05)
        if self.start_room.contains(probe):
            normal = -normal
        return centre, normal, opening.width_m

    def bounds(self, pad_m: float = 0.0) -> tuple[float, float, float, float]:
        """``(x_min, y_min, x_max, y_max)`` of all rooms and walls, padded."""
        pts = [p for r in self.rooms for p in r.polygon] + [
            p for w in self.walls for p in (w.start, w.end)
        ]
        arr = np.asarray(pts, dtype=float)
        lo, hi = arr.min(axis=0) - pad_m, arr.max(axis=0) + pad_m
        return float(lo[0]), float(lo[1]), float(hi[0]), float(hi[1])

    def to_dict(self) -> dict[str, Any]:
        """A JSON-ready dict (round-trips through :func:`scene_from_dict`)."""
        return self.model_dump(mode="json")


def scene_from_dict(data: Any) -> SceneSpec:
    """Validate a scene description; raises :class:`SceneSpecError` naming the bad field."""
    try:
        return SceneSpec.model_validate(data)
    except ValidationError as exc:
        raise SceneSpecError(format_validation_error(exc, "scene")) from None


def load_scene(path: str | Path) -> SceneSpec:
    """Load a scene from a JSON (or YAML) file."""
    p = Path(path)
    try:
        text = p.read_text(encoding="utf-8")
    except OSError as exc:
        raise SceneSpecError(f"cannot read scene file {p}: {exc.strerror}") from None
    except UnicodeDecodeError as exc:
        raise SceneSpecError(
            f"{p}: not UTF-8 text (byte 0x{exc.object[exc.start]:02x} at offset {exc.start}); "
            "save the scene file as UTF-8"
        ) from None
    try:
        if p.suffix in (".yaml", ".yml"):
            import yaml

            data = yaml.safe_load(text)
        else:
            data = json.loads(text)
    except Exception as exc:
        raise SceneSpecError(f"{p}: not valid {p.suffix.lstrip('.') or 'JSON'}: {exc}") from None
    try:
        return SceneSpec.model_validate(data)
    except ValidationError as exc:
        raise SceneSpecError(format_validation_error(exc, str(p))) from None


def format_validation_error(exc: ValidationError, what: str) -> str:
    """One line per problem, each naming the field path (``walls.2.openings.0.width_m``)."""
    lines = []
    for err in exc.errors():
        loc = ".".join(str(part) for part in err["loc"]) or "(top level)"
        lines.append(f"  {loc}: {err['msg']}")
    return f"invalid {what}:\n" + "\n".join(lines)
