"""The floor plan of a home: a rectangular start room and the rooms its doorways lead to.

Conventions (as in :mod:`optisight.scenarios.generators`): the start room is the rectangle
``[0, W] x [0, D]`` on the wall centrelines, counter-clockwise, so every start-room wall has the
room on its *left*. Its edges are ``0`` south, ``1`` east, ``2`` north, ``3`` west; a position
``s_m`` along edge ``k`` is measured from its first corner. Every wall is shifted by half its
thickness along itself so each corner is closed by exactly one wall.

Rooms attached outside an edge (hallway, closets, bathroom, balcony) occupy a strip
perpendicular to it within ``[corner margin, length - corner margin]``, so strips on different
edges never overlap; the rest of the home lies beyond the hallway, reached by a wide opening.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from optisight.errors import SceneSpecError
from optisight.scenarios.spec import (
    GlassSpec,
    LightSpec,
    OpeningSpec,
    RoomSpec,
    WallSpec,
)

Span = tuple[float, float]

WALL_THICKNESS_M = (0.08, 0.25)
CEILING_HEIGHT_M = (2.4, 3.0)
DOOR_HEIGHT_M = (2.0, 2.4)
DOOR_WIDTH_M = (0.7, 1.1)
EXIT_WIDTH_M = (0.8, 1.1)
CLOSET_DEPTH_M = (0.5, 1.5)
"""Clear depth of an open closet (inner face to inner face)."""

WALL_PAINTS = (
    "paint_beige",
    "paint_white",
    "paint_blue",
    "paint_green",
    "paint_grey",
    "paint_yellow",
    "paint_terracotta",
    "paint_lavender",
    "paint_sage",
)
FLOORS = {
    "bedroom": ("wood_floor", "carpet"),
    "office": ("wood_floor", "carpet"),
    "living_room": ("wood_floor", "carpet", "tile_floor"),
    "kitchen": ("tile_floor", "wood_floor"),
}
FRAMES = ("door_frame", "wood_dark", "wood_light")


class LayoutError(SceneSpecError):
    """A draw did not fit (no room for a dead end, ...): the generator redraws."""


@dataclass(frozen=True)
class Door:
    """A door-like opening of the start room.

    Attributes:
        name: Opening name.
        kind: ``exit`` or a dead-end kind.
        edge: Start-room edge index.
        s_m: Centre along the edge.
        width_m: Clear width.
        passable: True if a robot can drive through (the exit, closets, bathrooms).
        room: Name of the room behind it (``""`` for a closed door).
    """

    name: str
    kind: str
    edge: int
    s_m: float
    width_m: float
    passable: bool
    room: str = ""


@dataclass
class Layout:
    """A drawn floor plan (mutable while the generator furnishes it)."""

    name: str
    width_m: float
    depth_m: float
    thickness_m: float
    wall_height_m: float
    door_height_m: float
    wall_material: str
    floor_material: str
    frame_material: str
    exit_edge: int
    doors: list[Door] = field(default_factory=list)
    openings: list[list[OpeningSpec]] = field(default_factory=lambda: [[], [], [], []])
    outside: list[list[Span]] = field(default_factory=lambda: [[], [], [], []])
    reserved: list[list[Span]] = field(default_factory=lambda: [[], [], [], []])
    rooms: list[RoomSpec] = field(default_factory=list)
    walls: list[WallSpec] = field(default_factory=list)
    glass: list[GlassSpec] = field(default_factory=list)
    lights: list[LightSpec] = field(default_factory=list)
    attached: dict[str, tuple[np.ndarray, np.ndarray, np.ndarray, float]] = field(
        default_factory=dict
    )
    """Room name -> (corner p0, corner p1, outward normal, centreline depth) of attached rooms."""

    # ---- edge geometry ----------------------------------------------------------------------

    def corners(self) -> list[np.ndarray]:
        w, d = self.width_m, self.depth_m
        return [np.array(p, dtype=float) for p in ((0, 0), (w, 0), (w, d), (0, d))]

    def edge(self, k: int) -> tuple[np.ndarray, np.ndarray, float]:
        """``(first corner, unit direction, length)`` of edge ``k``."""
        c = self.corners()
        a, b = c[k], c[(k + 1) % 4]
        length = float(np.linalg.norm(b - a))
        return a, (b - a) / length, length

    def inward(self, k: int) -> np.ndarray:
        """Unit normal of edge ``k`` pointing into the start room."""
        _, d, _ = self.edge(k)
        return np.array([-d[1], d[0]])

    def point(self, k: int, s_m: float, inset_m: float = 0.0) -> np.ndarray:
        """The point ``s_m`` along edge ``k``, ``inset_m`` into the room from the centreline."""
        a, d, _ = self.edge(k)
        return a + d * s_m + self.inward(k) * inset_m

    @property
    def half_t(self) -> float:
        return self.thickness_m / 2.0

    def corner_margin(self) -> float:
        return self.thickness_m + 0.12

    def free_spans(self, k: int, taken: list[Span]) -> list[Span]:
        """Parts of edge ``k`` (corner margins removed) not covered by ``taken``."""
        _, _, length = self.edge(k)
        m = self.corner_margin()
        spans, s = [], m
        for lo, hi in sorted(taken):
            if lo > s:
                spans.append((s, lo))
            s = max(s, hi)
        if length - m > s:
            spans.append((s, length - m))
        return spans

    def draw_span(
        self, k: int, length_m: float, rng: np.random.Generator, taken: list[Span]
    ) -> Span | None:
        """A random ``length_m`` span on edge ``k`` avoiding ``taken``; ``None`` if none fits."""
        fits = [(lo, hi) for lo, hi in self.free_spans(k, taken) if hi - lo >= length_m]
        if not fits:
            return None
        room = np.array([hi - lo - length_m for lo, hi in fits]) + 1e-6
        lo, hi = fits[int(rng.choice(len(fits), p=room / room.sum()))]
        s0 = float(rng.uniform(lo, hi - length_m))
        return s0, s0 + length_m

    def wall_items_spans(self, k: int) -> list[Span]:
        """Free stretches of edge ``k`` where furniture may stand against the wall."""
        return self.free_spans(k, self.reserved[k])

    # ---- building ---------------------------------------------------------------------------

    def add_opening(self, k: int, o: OpeningSpec) -> None:
        self.openings[k].append(o)
        self.reserved[k].append(
            (
                o.center_m + self.half_t - o.width_m / 2 - 0.15,
                o.center_m + self.half_t + o.width_m / 2 + 0.15,
            )
        )

    def start_walls(self) -> list[WallSpec]:
        out = []
        for k in range(4):
            a, d, length = self.edge(k)
            out.append(
                WallSpec(
                    name=f"{self.name}_wall_{k}",
                    start=round_xy(a + d * self.half_t),
                    end=round_xy(a + d * (length + self.half_t)),
                    thickness_m=self.thickness_m,
                    height_m=self.wall_height_m,
                    material=self.wall_material,
                    openings=sorted(self.openings[k], key=lambda o: o.center_m),
                )
            )
        return out

    def attach_room(
        self,
        room: str,
        p0: np.ndarray,
        p1: np.ndarray,
        n_out: np.ndarray,
        depth_m: float,
        material: str,
        floor: str,
        far_openings: tuple[OpeningSpec, ...] = (),
    ) -> tuple[np.ndarray, np.ndarray]:
        """A rectangular room built outward from the segment ``p0 -> p1`` (its shared wall).

        Returns the far corners ``(q0, q1)``; ``far_openings`` are cut in the far wall
        (positions measured from its start, ``q0`` shifted by half a thickness).
        """
        q0, q1 = p0 + n_out * depth_m, p1 + n_out * depth_m
        poly = [(float(p[0]), float(p[1])) for p in (p0, p1, q1, q0)]
        from optisight.scenarios.spec import polygon_area

        if polygon_area(poly) < 0:
            poly = poly[::-1]
        self.rooms.append(RoomSpec(name=room, polygon=poly, floor_material=floor))
        ht = self.half_t
        segs = [(p0, q0, ht, ht, ()), (q0, q1, ht, ht, far_openings), (q1, p1, ht, 0.0, ())]
        for i, (s, e, ext_s, ext_e, ops) in enumerate(segs):
            u = (e - s) / np.linalg.norm(e - s)
            self.walls.append(
                WallSpec(
                    name=f"{room}_wall_{i}",
                    start=round_xy(s + u * ext_s),
                    end=round_xy(e + u * ext_e),
                    thickness_m=self.thickness_m,
                    height_m=self.wall_height_m,
                    material=material,
                    openings=list(ops),
                )
            )
        self.attached[room] = (p0, p1, n_out, depth_m)
        mid = (p0 + p1 + q0 + q1) / 4.0
        self.lights.append(
            LightSpec(
                name=f"{room}_light",
                position=(float(mid[0]), float(mid[1]), self.wall_height_m - 0.05),
                diffuse=(0.5, 0.5, 0.48),
            )
        )
        return q0, q1


def round_xy(p: np.ndarray) -> tuple[float, float]:
    return (round(float(p[0]), 9), round(float(p[1]), 9))


def start_room(lay: Layout) -> RoomSpec:
    """The start room's floor polygon (counter-clockwise, on the centrelines)."""
    return RoomSpec(
        name=f"{lay.name}_room",
        polygon=[tuple(map(float, c)) for c in lay.corners()],  # type: ignore[misc]
        floor_material=lay.floor_material,
        is_start=True,
    )


def edge_angle_rad(lay: Layout, k: int) -> float:
    """Heading of the inward normal of edge ``k`` (what faces into the room from that wall)."""
    n = lay.inward(k)
    return math.atan2(n[1], n[0])
