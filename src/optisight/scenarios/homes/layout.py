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
from optisight.scenarios.homes.recipe import DeadEnd, HomeRecipe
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
    "paint_beige", "paint_white", "paint_blue", "paint_green", "paint_grey", "paint_yellow",
    "paint_terracotta", "paint_lavender", "paint_sage",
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

    def draw_span(self, k: int, length_m: float, rng: np.random.Generator,
                  taken: list[Span]) -> Span | None:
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
        self.reserved[k].append((o.center_m + self.half_t - o.width_m / 2 - 0.15,
                                 o.center_m + self.half_t + o.width_m / 2 + 0.15))

    def start_walls(self) -> list[WallSpec]:
        out = []
        for k in range(4):
            a, d, length = self.edge(k)
            out.append(
                WallSpec(
                    name=f"{self.name}_wall_{k}",
                    start=_xy(a + d * self.half_t),
                    end=_xy(a + d * (length + self.half_t)),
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
                    start=_xy(s + u * ext_s),
                    end=_xy(e + u * ext_e),
                    thickness_m=self.thickness_m,
                    height_m=self.wall_height_m,
                    material=material,
                    openings=list(ops),
                )
            )
        self.attached[room] = (p0, p1, n_out, depth_m)
        mid = (p0 + p1 + q0 + q1) / 4.0
        self.lights.append(
            LightSpec(name=f"{room}_light", position=(float(mid[0]), float(mid[1]),
                                                       self.wall_height_m - 0.05),
                      diffuse=(0.5, 0.5, 0.48))
        )
        return q0, q1


def _xy(p: np.ndarray) -> tuple[float, float]:
    return (round(float(p[0]), 9), round(float(p[1]), 9))


# ---- drawing a layout -------------------------------------------------------------------------


def draw_layout(recipe: HomeRecipe, name: str, rng: np.random.Generator) -> Layout:
    """Draw the floor plan: the start room, the way out with hallway and home beyond, dead ends.

    Raises:
        LayoutError: The draw did not fit (the caller redraws).
    """
    far = recipe.viewpoint == "far"
    width = float(rng.uniform(8.0, 9.5)) if far else float(rng.uniform(*recipe.room_width_m))
    depth = float(rng.uniform(3.4, 4.4)) if far else float(rng.uniform(*recipe.room_depth_m))
    wall_h = float(rng.uniform(*CEILING_HEIGHT_M))
    lay = Layout(
        name=name,
        width_m=width,
        depth_m=depth,
        thickness_m=float(rng.uniform(*WALL_THICKNESS_M)),
        wall_height_m=wall_h,
        door_height_m=float(rng.uniform(DOOR_HEIGHT_M[0], min(DOOR_HEIGHT_M[1], wall_h - 0.15))),
        wall_material=str(rng.choice(WALL_PAINTS)),
        floor_material=str(rng.choice(FLOORS[recipe.room_type])),
        frame_material=str(rng.choice(FRAMES)),
        exit_edge=int(rng.choice([1, 3])) if far else int(rng.integers(4)),
    )
    _place_exit(lay, rng)
    for i, kind in enumerate(_draw_dead_ends(recipe, rng)):
        _place_dead_end(lay, kind, i, rng)
    _start_room_lights(lay, rng)
    return lay


def _draw_dead_ends(recipe: HomeRecipe, rng: np.random.Generator) -> list[DeadEnd]:
    lo, hi = recipe.doorways
    n = int(rng.integers(max(lo, 1 + len(recipe.required_dead_ends)), hi + 1)) - 1
    kinds: list[DeadEnd] = list(recipe.required_dead_ends)
    pool = list(recipe.optional_dead_ends)
    while len(kinds) < n and pool:
        kinds.append(pool[int(rng.integers(len(pool)))])
    open_pool = [k for k in pool if k in ("closet", "bathroom")] or ["closet"]
    n_open = sum(k in ("closet", "bathroom") for k in kinds)
    for j in range(len(kinds) - 1, -1, -1):
        if n_open >= recipe.min_open_dead_ends:
            break
        if kinds[j] not in ("closet", "bathroom") and j >= len(recipe.required_dead_ends):
            kinds[j] = open_pool[int(rng.integers(len(open_pool)))]
            n_open += 1
    return kinds


def _door_opening(lay: Layout, name: str, kind: str, s_m: float, width_m: float,
                  **kw: object) -> OpeningSpec:
    return OpeningSpec(
        name=name,
        kind=kind,  # type: ignore[arg-type]
        center_m=s_m - lay.half_t,
        width_m=width_m,
        height_m=lay.door_height_m,
        frame_material=lay.frame_material,
        **kw,  # type: ignore[arg-type]
    )


def _place_exit(lay: Layout, rng: np.random.Generator) -> None:
    k = lay.exit_edge
    a, d, length = lay.edge(k)
    w = float(rng.uniform(*EXIT_WIDTH_M))
    span_len = float(rng.uniform(max(w + 1.0, 2.0), max(w + 1.0, min(3.4, length - 0.6))))
    span = lay.draw_span(k, span_len, rng, lay.outside[k])
    if span is None:
        raise LayoutError(f"edge {k} ({length:.2f} m) is too short for the hallway")
    lo, hi = span
    m = lay.half_t + 0.15 + w / 2
    s_door = float(rng.uniform(lo + m, hi - m))
    leaf = str(rng.choice(["none", "open_left", "open_right"]))
    lay.add_opening(k, _door_opening(
        lay, f"{lay.name}_exit", "doorway", s_door, w, is_exit=True, leaf=leaf,
        leaf_side="right", leaf_angle_deg=float(rng.uniform(75.0, 100.0)),
    ))
    lay.outside[k].append((lo - lay.thickness_m, hi + lay.thickness_m))
    lay.doors.append(Door(f"{lay.name}_exit", "exit", k, s_door, w, True, f"{lay.name}_hallway"))
    n_out = -lay.inward(k)
    hall_depth = float(rng.uniform(1.3, 1.8)) + w * 0.3 + lay.thickness_m
    p0, p1 = a + d * lo, a + d * hi
    home_w = float(rng.uniform(1.0, min(1.4, span_len - 0.5)))
    # the far wall starts flush with one side wall; the other side wall covers its last 2 ht
    c_home = float(rng.uniform(0.1 + home_w / 2, span_len - lay.thickness_m - 0.1 - home_w / 2))
    hall_mat = str(rng.choice(WALL_PAINTS))
    home_open = OpeningSpec(name=f"{lay.name}_home_opening", kind="doorway", center_m=c_home,
                            width_m=home_w, height_m=lay.door_height_m,
                            frame_material=lay.frame_material)
    q0, q1 = lay.attach_room(f"{lay.name}_hallway", p0, p1, n_out, hall_depth, hall_mat,
                             "tile_floor", (home_open,))
    lay.attach_room(f"{lay.name}_home", q0, q1, n_out, float(rng.uniform(2.5, 3.5)),
                    str(rng.choice(WALL_PAINTS)), "wood_floor")


_DEAD_END_SIZES: dict[str, tuple[tuple[float, float], tuple[float, float], tuple[float, float]]] = {
    # door width, extra span beyond the door, clear depth
    "closet": ((0.7, 1.0), (0.3, 0.9), CLOSET_DEPTH_M),
    "bathroom": ((0.7, 0.9), (1.0, 1.6), (1.6, 2.2)),
    "balcony": ((0.8, 1.1), (1.0, 2.0), (1.0, 1.6)),
    "closed_door": (EXIT_WIDTH_M, (0.3, 0.3), (0.0, 0.0)),
}


def _place_dead_end(lay: Layout, kind: str, i: int, rng: np.random.Generator) -> None:
    (w_lo, w_hi), (x_lo, x_hi), (c_lo, c_hi) = _DEAD_END_SIZES[kind]
    w = float(rng.uniform(w_lo, w_hi))
    span_len = w + 2 * (lay.half_t + 0.12) + float(rng.uniform(x_lo, x_hi))
    edges = [int(e) for e in rng.permutation(4)]
    for k in edges:
        taken = lay.outside[k] + lay.reserved[k]
        span = lay.draw_span(k, span_len, rng, taken)
        if span is not None:
            break
    else:
        raise LayoutError(f"no wall has {span_len:.2f} m free for a {kind}")
    lo, hi = span
    m = lay.half_t + 0.12 + w / 2
    s_door = float(rng.uniform(lo + m, hi - m)) if hi - lo > 2 * m else (lo + hi) / 2
    name = f"{lay.name}_{kind}_{i}"
    room = f"{lay.name}_{kind}_room_{i}" if kind != "closed_door" else ""
    if kind == "closed_door":
        lay.add_opening(k, _door_opening(lay, name, "closet_door", s_door, w,
                                         panel_material="door_panel"))
        lay.outside[k].append((lo, hi))
        lay.doors.append(Door(name, kind, k, s_door, w, False, room))
        return
    leaf = "none"
    if kind == "bathroom" and rng.uniform() < 0.6:
        leaf = str(rng.choice(["open_left", "open_right"]))
    lay.add_opening(k, _door_opening(lay, name, "doorway", s_door, w, leaf=leaf,
                                     leaf_side="right", leaf_angle_deg=float(rng.uniform(80, 95))))
    lay.outside[k].append((lo - lay.thickness_m, hi + lay.thickness_m))
    lay.doors.append(Door(name, kind, k, s_door, w, kind != "balcony", room))
    a, d, _ = lay.edge(k)
    clear = float(rng.uniform(c_lo, c_hi))
    if kind == "bathroom" and leaf != "none":
        clear = max(clear, w + 0.45)
    floor = {"closet": lay.floor_material, "bathroom": "tile_floor", "balcony": "tile_floor"}
    lay.attach_room(room, a + d * lo, a + d * hi, -lay.inward(k), clear + lay.thickness_m,
                    "paint_white" if kind == "bathroom" else lay.wall_material, floor[kind])
    if kind == "balcony":
        c = lay.point(k, s_door)
        lay.glass.append(GlassSpec(
            name=f"{name}_glass",
            start=_xy(c - d * w / 2), end=_xy(c + d * w / 2),
            height_m=lay.door_height_m, thickness_m=0.02,
        ))


def _start_room_lights(lay: Layout, rng: np.random.Generator) -> None:
    n = 2 if lay.width_m * lay.depth_m < 24 else 3
    for j in range(n):
        f = (j + 0.5) / n
        along_x = lay.width_m >= lay.depth_m
        x = lay.width_m * (f if along_x else 0.5) + float(rng.uniform(-0.3, 0.3))
        y = lay.depth_m * (0.5 if along_x else f) + float(rng.uniform(-0.3, 0.3))
        g = float(rng.uniform(0.4, 0.6))
        lay.lights.append(LightSpec(
            name=f"{lay.name}_room_light_{j}", position=(x, y, lay.wall_height_m - 0.05),
            diffuse=(g, g, g * float(rng.uniform(0.9, 1.0))),
        ))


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
