"""Furniture by room type, placed the way people place it.

Large pieces stand with their back against a wall (local -X at the wall, facing into the room),
never in front of a doorway or closed door (a 0.9 m deep zone in front of each stays free) and
at least 5 cm from each other; companions go where they belong (nightstands beside the bed's
head, a chair at the desk, a coffee table in front of the sofa, chairs around the kitchen table).
Floor clutter (boxes, bags, bins, plants) fills up to the drawn object count, along walls, in
corners or loose on the floor. Reachability of the way out is checked afterwards by the oracle.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from optisight.scenarios.homes.layout import Layout, edge_angle_rad
from optisight.scenarios.homes.placement import Placed, Rect
from optisight.scenarios.homes.recipe import RoomType
from optisight.scenarios.spec import ObjectKind, ObjectSpec

Range = tuple[float, float]


@dataclass(frozen=True)
class Item:
    """A kind of object: footprint depth ``sx`` (from the wall), width ``sy``, height ``sz``."""

    kind: ObjectKind
    label: str
    sx: Range
    sy: Range
    sz: Range
    colors: tuple[tuple[float, float, float], ...]


_WOODS = ((0.5, 0.33, 0.2), (0.62, 0.48, 0.32), (0.36, 0.24, 0.15), (0.8, 0.78, 0.74))
_FABRICS = ((0.3, 0.4, 0.6), (0.55, 0.3, 0.28), (0.4, 0.45, 0.38), (0.6, 0.58, 0.55))

BED = Item(
    "bed", "bed", (1.95, 2.1), (0.9, 1.8), (0.8, 1.1), ((0.75, 0.72, 0.65), (0.6, 0.65, 0.75))
)
NIGHTSTAND = Item("nightstand", "nightstand", (0.38, 0.45), (0.4, 0.5), (0.5, 0.62), _WOODS)
WARDROBE = Item("wardrobe", "wardrobe", (0.55, 0.62), (1.0, 1.8), (1.9, 2.2), _WOODS)
DESK = Item("desk", "desk", (0.55, 0.7), (1.0, 1.4), (0.72, 0.76), _WOODS)
CHAIR = Item(
    "chair", "chair", (0.45, 0.52), (0.45, 0.52), (0.85, 0.95), ((0.3, 0.3, 0.34), *_WOODS)
)
SHELF = Item("shelf", "bookshelf", (0.3, 0.38), (0.7, 1.1), (1.2, 2.0), _WOODS)
CABINET = Item(
    "nightstand",
    "filing cabinet",
    (0.45, 0.55),
    (0.4, 0.5),
    (0.65, 0.75),
    ((0.5, 0.52, 0.55), (0.3, 0.32, 0.35)),
)
SOFA = Item("sofa", "sofa", (0.85, 0.95), (1.7, 2.3), (0.8, 0.9), _FABRICS)
ARMCHAIR = Item("chair", "armchair", (0.7, 0.8), (0.7, 0.8), (0.8, 0.9), _FABRICS)
COFFEE = Item("coffee_table", "coffee table", (0.5, 0.65), (0.9, 1.2), (0.38, 0.45), _WOODS)
TV = Item("tv_stand", "tv stand", (0.4, 0.48), (1.2, 1.8), (1.05, 1.3), _WOODS)
COUNTER = Item(
    "counter",
    "kitchen counter",
    (0.6, 0.62),
    (1.2, 2.4),
    (0.88, 0.92),
    ((0.85, 0.85, 0.82), (0.45, 0.5, 0.55), (0.6, 0.5, 0.38)),
)
FRIDGE = Item(
    "wardrobe",
    "refrigerator",
    (0.65, 0.72),
    (0.6, 0.75),
    (1.75, 1.95),
    ((0.9, 0.9, 0.9), (0.6, 0.62, 0.64)),
)
TABLE = Item("table", "table", (0.8, 0.95), (1.1, 1.6), (0.73, 0.77), _WOODS)
BOX = Item(
    "box", "box", (0.3, 0.6), (0.3, 0.6), (0.25, 0.6), ((0.62, 0.46, 0.28), (0.7, 0.6, 0.45))
)
BAG = Item(
    "bag", "bag", (0.25, 0.35), (0.35, 0.5), (0.3, 0.45), ((0.2, 0.25, 0.4), (0.5, 0.2, 0.2))
)
BIN = Item(
    "bin",
    "trash bin",
    (0.28, 0.36),
    (0.28, 0.36),
    (0.4, 0.6),
    ((0.35, 0.38, 0.42), (0.8, 0.8, 0.8)),
)
PLANT = Item("plant", "potted plant", (0.35, 0.55), (0.35, 0.55), (0.6, 1.3), ((0.55, 0.35, 0.25),))
CLUTTER = (BOX, BAG, BIN, PLANT)

DOOR_KEEP_OUT_M = 0.9
"""Depth of the object-free zone in front of every door-like opening."""


class Furnisher:
    """Places objects in the start room of a layout, one call per object."""

    def __init__(self, lay: Layout, rng: np.random.Generator) -> None:
        self.lay, self.rng = lay, rng
        self.objects: list[ObjectSpec] = []
        self.placed = Placed(rects=[], keep_out=[])
        self.wall_used: list[list[tuple[float, float]]] = [list(r) for r in lay.reserved]
        ht = lay.half_t
        for door in lay.doors:
            c = lay.point(door.edge, door.s_m, ht + DOOR_KEEP_OUT_M / 2)
            self.placed.keep_out.append(
                Rect(
                    (float(c[0]), float(c[1])),
                    edge_angle_rad(lay, door.edge),
                    DOOR_KEEP_OUT_M,
                    door.width_m + 0.3,
                )
            )

    # ---- primitives -------------------------------------------------------------------------

    def _size(self, item: Item) -> tuple[float, float, float]:
        return tuple(float(self.rng.uniform(*r)) for r in (item.sx, item.sy, item.sz))  # type: ignore[return-value]

    def _inside(self, r: Rect) -> bool:
        ht = self.lay.half_t
        return r.inside(ht, ht, self.lay.width_m - ht, self.lay.depth_m - ht)

    def add(self, item: Item, rect: Rect, sz: float, tag: str = "") -> ObjectSpec:
        """Record an object with footprint ``rect`` and height ``sz``; ``tag`` goes into its
        name (``obstacle`` marks the obstacles placed in the way)."""
        base = np.asarray(item.colors[int(self.rng.integers(len(item.colors)))])
        color = np.clip(base + self.rng.uniform(-0.05, 0.05, size=3), 0.0, 1.0)
        obj = ObjectSpec(
            name=f"{self.lay.name}_{tag + '_' if tag else ''}{item.kind}_{len(self.objects)}",
            kind=item.kind,
            label=item.label,
            position=(round(rect.center[0], 6), round(rect.center[1], 6)),
            yaw_deg=round(math.degrees(rect.yaw_rad), 6),
            size=(rect.sx_m, rect.sy_m, sz),
            color=tuple(float(c) for c in color),  # type: ignore[arg-type]
        )
        self.objects.append(obj)
        self.placed.rects.append(rect)
        return obj

    def against_wall(
        self, item: Item, edges: tuple[int, ...] | None = None, tries: int = 16
    ) -> tuple[Rect, int, float, float] | None:
        """Place ``item`` with its back to a wall; returns ``(rect, edge, s_m, sz)`` or None."""
        lay = self.lay
        sx, sy, sz = self._size(item)
        for _ in range(tries):
            k = int(self.rng.choice(edges)) if edges else int(self.rng.integers(4))
            spans = [sp for sp in lay.free_spans(k, self.wall_used[k]) if sp[1] - sp[0] >= sy]
            if not spans:
                continue
            lo, hi = spans[int(self.rng.integers(len(spans)))]
            s = float(self.rng.uniform(lo + sy / 2, hi - sy / 2))
            c = lay.point(k, s, lay.half_t + sx / 2 + 0.02)
            r = Rect((float(c[0]), float(c[1])), edge_angle_rad(lay, k), sx, sy)
            if self._inside(r) and self.placed.fits(r):
                self.wall_used[k].append((s - sy / 2 - 0.05, s + sy / 2 + 0.05))
                self.add(item, r, sz)
                return r, k, s, sz
        return None

    def beside(self, item: Item, k: int, s_m: float, half_w: float, sign: float) -> bool:
        """Place ``item`` against wall ``k`` right beside a piece centred at ``s_m``."""
        sx, sy, sz = self._size(item)
        s = s_m + sign * (half_w + 0.05 + sy / 2)
        c = self.lay.point(k, s, self.lay.half_t + sx / 2 + 0.02)
        r = Rect((float(c[0]), float(c[1])), edge_angle_rad(self.lay, k), sx, sy)
        if not (self._inside(r) and self.placed.fits(r)):
            return False
        self.wall_used[k].append((s - sy / 2 - 0.05, s + sy / 2 + 0.05))
        self.add(item, r, sz)
        return True

    def in_front(self, item: Item, of: Rect, gap_m: float, facing_back: bool) -> bool:
        """Place ``item`` in front of ``of`` (along its local +X), ``gap_m`` away (negative:
        tucked under it); ``facing_back`` turns it to face ``of`` (a chair at a desk)."""
        sx, sy, sz = self._size(item)
        ax = of.axes()[0]
        c = np.asarray(of.center) + ax * (of.sx_m / 2 + gap_m + sx / 2)
        yaw = of.yaw_rad + (math.pi if facing_back else 0.0)
        r = Rect((float(c[0]), float(c[1])), _wrap(yaw), sx, sy)
        if not (self._inside(r) and self.placed.fits(r, ignore=(of,) if gap_m < 0.05 else ())):
            return False
        self.add(item, r, sz)
        return True

    def loose(self, item: Item, margin_m: float = 0.3, tries: int = 16) -> Rect | None:
        """Place ``item`` anywhere on the floor, ``margin_m`` from the walls, random yaw."""
        lay = self.lay
        sx, sy, sz = self._size(item)
        for _ in range(tries):
            m = lay.half_t + margin_m + max(sx, sy) / 2
            if lay.width_m < 2 * m or lay.depth_m < 2 * m:
                return None
            x = float(self.rng.uniform(m, lay.width_m - m))
            y = float(self.rng.uniform(m, lay.depth_m - m))
            r = Rect((x, y), float(self.rng.uniform(-math.pi, math.pi)), sx, sy)
            if self.placed.fits(r, gap_m=0.1):
                self.add(item, r, sz)
                return r
        return None

    def clutter(self, n: int) -> None:
        """Up to ``n`` pieces of floor clutter: along walls (60%) or loose on the floor."""
        for _ in range(n):
            item = CLUTTER[int(self.rng.integers(len(CLUTTER)))]
            if self.rng.uniform() < 0.6:
                self.against_wall(item, tries=6)
            else:
                self.loose(item, margin_m=0.2, tries=6)


def _wrap(a: float) -> float:
    return (a + math.pi) % (2 * math.pi) - math.pi


# ---- room types ---------------------------------------------------------------------------------


def _bedroom(f: Furnisher) -> None:
    bed = f.against_wall(BED)
    if bed is not None:
        r, k, s, _ = bed
        # nightstands at the head of the bed: beside it along the same wall
        for sign in (-1.0, 1.0) if f.rng.uniform() < 0.6 else (float(f.rng.choice([-1, 1])),):
            f.beside(NIGHTSTAND, k, s, r.sy_m / 2, sign)
    f.against_wall(WARDROBE)
    if f.rng.uniform() < 0.5:
        desk = f.against_wall(DESK)
        if desk is not None:
            f.in_front(CHAIR, desk[0], -0.12, facing_back=True)
    if f.rng.uniform() < 0.5:
        f.against_wall(SHELF)


def _office(f: Furnisher) -> None:
    desk = f.against_wall(DESK)
    if desk is not None:
        f.in_front(CHAIR, desk[0], -0.12, facing_back=True)
    for _ in range(int(f.rng.integers(1, 3))):
        f.against_wall(SHELF)
    if f.rng.uniform() < 0.6:
        f.against_wall(CABINET)
    if f.rng.uniform() < 0.4:
        f.against_wall(SOFA)


def _living_room(f: Furnisher) -> None:
    sofa = f.against_wall(SOFA)
    if sofa is not None:
        f.in_front(COFFEE, sofa[0], float(f.rng.uniform(0.4, 0.55)), facing_back=False)
        opposite = (sofa[1] + 2) % 4
        f.against_wall(TV, edges=(opposite,)) or f.against_wall(TV)
    else:
        f.against_wall(TV)
    if f.rng.uniform() < 0.7:
        f.against_wall(ARMCHAIR)
    if f.rng.uniform() < 0.6:
        f.against_wall(SHELF)


def _kitchen(f: Furnisher) -> None:
    first = f.against_wall(COUNTER)
    if first is not None:
        f.against_wall(COUNTER, edges=(first[1], (first[1] + 1) % 4, (first[1] + 3) % 4))
    if f.rng.uniform() < 0.7:
        f.against_wall(FRIDGE)
    table = f.loose(TABLE, margin_m=0.9)
    if table is not None:
        for sign in (1.0, -1.0)[: int(f.rng.integers(1, 3))]:
            side = Rect(
                table.center,
                _wrap(table.yaw_rad + (0 if sign > 0 else math.pi)),
                table.sx_m,
                table.sy_m,
            )
            f.in_front(CHAIR, side, -0.1, facing_back=True)
    if f.rng.uniform() < 0.5:
        f.against_wall(SHELF)


ROOM_FURNITURE: dict[RoomType, Callable[[Furnisher], None]] = {
    "bedroom": _bedroom,
    "office": _office,
    "living_room": _living_room,
    "kitchen": _kitchen,
}
"""The core furniture of each room type."""


def furnish(
    lay: Layout, room_type: RoomType, n_objects: int, rng: np.random.Generator
) -> Furnisher:
    """Furnish the start room with its room type's core pieces, then clutter up to
    ``n_objects`` objects (fewer if the room is full; the validator checks the count)."""
    f = Furnisher(lay, rng)
    ROOM_FURNITURE[room_type](f)
    while len(f.objects) > n_objects:
        f.objects.pop()
        f.placed.rects.pop()
    f.clutter(max(0, n_objects - len(f.objects)))
    return f


def furnish_attached(lay: Layout, rng: np.random.Generator) -> list[ObjectSpec]:
    """A vanity and a bin in each bathroom, a plant on each balcony (against the far wall)."""
    out: list[ObjectSpec] = []
    for room, (p0, p1, n_out, depth) in lay.attached.items():
        kind = "bathroom" if "_bathroom_" in room else "balcony" if "_balcony_" in room else ""
        if not kind:
            continue
        d = (p1 - p0) / np.linalg.norm(p1 - p0)
        span = float(np.linalg.norm(p1 - p0))
        far = depth - lay.half_t
        yaw = math.atan2(-n_out[1], -n_out[0])
        items = (
            [
                ("counter", "vanity", (0.5, 0.9, 0.85), 0.3),
                ("bin", "trash bin", (0.3, 0.3, 0.45), 0.8),
            ]
            if kind == "bathroom"
            else [("plant", "potted plant", (0.45, 0.45, 1.0), float(rng.uniform(0.2, 0.8)))]
        )
        for i, (k, label, size, frac) in enumerate(items):
            s = (
                lay.thickness_m
                + size[1] / 2
                + 0.05
                + frac * (span - 2 * lay.thickness_m - size[1] - 0.1)
            )
            c = p0 + d * s + n_out * (far - size[0] / 2 - 0.02)
            out.append(
                ObjectSpec(
                    name=f"{room}_{k}_{i}",
                    kind=k,  # type: ignore[arg-type]
                    label=label,
                    position=(float(c[0]), float(c[1])),
                    yaw_deg=math.degrees(yaw),
                    size=size,
                    color=(0.85, 0.85, 0.85) if k != "plant" else (0.55, 0.35, 0.25),
                )
            )
    return out
