"""Things that look like a way out but are not, and obstacles in the way.

* door-like paintings and windows on free stretches of the start-room walls;
* a mirror on a start-room wall placed so that, from the start, it reflects a doorway (the
  mirror point is where the line from the camera's mirror image to the doorway meets the wall);
* a free-standing glass partition across the straight line to the way out;
* obstacles on that line: one, two staggered, or two side by side leaving a 0.8-1.0 m gap.
"""

from __future__ import annotations

import math

import numpy as np

from optisight.scenarios.footprint import Shape
from optisight.scenarios.homes.furnish import BIN, BOX, CHAIR, PLANT, TABLE, Furnisher, Item
from optisight.scenarios.homes.layout import Layout
from optisight.scenarios.homes.placement import Rect
from optisight.scenarios.homes.views import line_of_sight
from optisight.scenarios.spec import DecorSpec, GlassSpec, OpeningSpec

GAP_M = (0.8, 1.0)
"""Clear gap between two side-by-side obstacles (robot diameter 0.36 m plus 0.22-0.32 m each
side: a narrow but passable passage)."""

OBSTACLES = (BOX, PLANT, CHAIR, TABLE, BIN)


def door_paintings(lay: Layout, n: int, rng: np.random.Generator) -> list[DecorSpec]:
    """``n`` door-like paintings (door-sized, hung near the floor) on free wall stretches."""
    out = []
    for i in range(n):
        w = float(rng.uniform(0.75, 1.0))
        for k in (int(e) for e in rng.permutation(4)):
            span = lay.draw_span(k, w + 0.2, rng, lay.reserved[k])
            if span is None:
                continue
            s = (span[0] + span[1]) / 2
            lay.reserved[k].append(span)
            out.append(
                DecorSpec(
                    name=f"{lay.name}_door_painting_{i}",
                    kind="door_painting",
                    wall=f"{lay.name}_wall_{k}",
                    side="left",
                    center_m=s - lay.half_t,
                    bottom_m=0.02,
                    width_m=w,
                    height_m=min(lay.door_height_m, lay.wall_height_m - 0.1),
                    material="door_painting",
                )
            )
            break
    return out


def windows(lay: Layout, rng: np.random.Generator) -> None:
    """Zero to two windows on exterior stretches (no attached room behind them)."""
    for _ in range(int(rng.integers(0, 3))):
        k = int(rng.integers(4))
        w = float(rng.uniform(0.9, 1.6))
        span = lay.draw_span(k, w + 0.2, rng, lay.outside[k] + lay.reserved[k])
        if span is None:
            continue
        sill = float(rng.uniform(0.8, 1.0))
        h = min(float(rng.uniform(1.1, 1.4)), lay.wall_height_m - sill - 0.2)
        s = (span[0] + span[1]) / 2
        lay.add_opening(
            k,
            OpeningSpec(
                name=f"{lay.name}_window_{len(lay.openings[k])}_{k}",
                kind="window",
                center_m=s - lay.half_t,
                width_m=w,
                height_m=h,
                sill_m=sill,
                frame_material=lay.frame_material,
            ),
        )
        lay.outside[k].append(span)


def place_mirror(
    lay: Layout,
    f: Furnisher,
    cam_xy: np.ndarray,
    target_xy: np.ndarray,
    target_edge: int,
    occluders: list[Shape],
    rng: np.random.Generator,
) -> DecorSpec | None:
    """A full-length wall mirror that shows ``target_xy`` to a camera at ``cam_xy``.

    Tries every other start-room wall: the mirror is centred where the sight line to the
    target's mirror image crosses the wall face, if that stretch is free and both legs of the
    reflected path are clear.
    """
    w = float(rng.uniform(0.7, 1.1))
    for k in (int(e) for e in rng.permutation(4)):
        if k == target_edge:
            continue
        n_in = lay.inward(k)
        face0 = lay.point(k, 0.0, lay.half_t)
        a, d, _ = lay.edge(k)
        # reflect the camera across the face line, intersect image->target with the face
        h_cam = float((cam_xy - face0) @ n_in)
        h_tgt = float((target_xy - face0) @ n_in)
        if h_cam <= 0.2 or h_tgt <= 0.0:
            continue
        image = cam_xy - 2 * h_cam * n_in
        t = h_cam / (h_cam + h_tgt)  # fraction from the image to the target at the face
        x = image + t * (target_xy - image)
        s = float((x - a) @ d)
        taken = f.wall_used[k]
        if not any(
            lo <= s - w / 2 - 0.05 and s + w / 2 + 0.05 <= hi for lo, hi in lay.free_spans(k, taken)
        ):
            continue
        x_in = x + n_in * 0.05
        if not (
            line_of_sight(occluders, cam_xy, x_in) and line_of_sight(occluders, x_in, target_xy)
        ):
            continue
        f.wall_used[k].append((s - w / 2 - 0.05, s + w / 2 + 0.05))
        bottom = float(rng.uniform(0.15, 0.35))
        return DecorSpec(
            name=f"{lay.name}_mirror",
            kind="mirror",
            wall=f"{lay.name}_wall_{k}",
            side="left",
            center_m=s - lay.half_t,
            bottom_m=bottom,
            width_m=w,
            height_m=min(float(rng.uniform(1.5, 1.8)), lay.wall_height_m - bottom - 0.1),
        )
    return None


def _line(start: np.ndarray, goal: np.ndarray) -> tuple[np.ndarray, np.ndarray, float]:
    v = goal - start
    length = float(np.linalg.norm(v))
    u = v / length
    return u, np.array([-u[1], u[0]]), length


def glass_partition(
    lay: Layout, f: Furnisher, start: np.ndarray, goal: np.ndarray, rng: np.random.Generator
) -> GlassSpec | None:
    """A glass pane 1.2-1.8 m long across the straight line to the way out (half way)."""
    u, perp, length = _line(start, goal)
    if length < 2.0:
        return None
    for _ in range(12):
        p = start + u * length * float(rng.uniform(0.4, 0.6))
        half = float(rng.uniform(0.6, 0.9))
        c = p + perp * float(rng.uniform(-0.3, 0.3))
        r = Rect((float(c[0]), float(c[1])), math.atan2(u[1], u[0]), 0.05, 2 * half)
        if f._inside(r) and f.placed.fits(r, gap_m=0.45):
            f.placed.rects.append(r)
            a, b = c - perp * half, c + perp * half
            return GlassSpec(
                name=f"{lay.name}_glass_partition",
                start=(float(a[0]), float(a[1])),
                end=(float(b[0]), float(b[1])),
                height_m=min(2.0, lay.wall_height_m - 0.05),
                thickness_m=0.02,
            )
    return None


def _obstacle_at(
    f: Furnisher, item: Item, c: np.ndarray, yaw: float, width_m: float | None = None
) -> bool:
    sx, sy, sz = f._size(item)
    if width_m is not None:
        sy = width_m
    r = Rect((float(c[0]), float(c[1])), yaw, sx, sy)
    if not (f._inside(r) and f.placed.fits(r, gap_m=0.1)):
        return False
    f.add(item, r, sz, tag="obstacle")
    return True


def place_obstacles(
    f: Furnisher, layout: str, start: np.ndarray, goal: np.ndarray, rng: np.random.Generator
) -> int:
    """Obstacles on the line ``start -> goal``; returns how many were placed."""
    u, perp, length = _line(start, goal)
    yaw_line = math.atan2(u[1], u[0])
    placed = 0
    for _ in range(16):
        if layout == "single":
            c = start + u * length * rng.uniform(0.4, 0.6) + perp * rng.uniform(-0.12, 0.12)
            item = OBSTACLES[int(rng.integers(len(OBSTACLES)))]
            placed += _obstacle_at(
                f, item, c, float(rng.uniform(-math.pi, math.pi)), width_m=_width(item, rng)
            )
            if placed == 1:
                return 1
        elif layout == "staggered":
            if length < 3.0:
                return 0
            side = float(rng.choice([-1.0, 1.0]))
            c1 = start + u * length * 0.33 + perp * side * rng.uniform(0.0, 0.15)
            c2 = start + u * length * 0.68 - perp * side * rng.uniform(0.0, 0.15)
            n0 = len(f.objects)
            ok = _obstacle_at(f, BOX, c1, yaw_line, width_m=float(rng.uniform(0.6, 0.9)))
            second = OBSTACLES[int(rng.integers(len(OBSTACLES)))]
            if ok and _obstacle_at(
                f, second, c2, float(rng.uniform(-math.pi, math.pi)), width_m=_width(second, rng)
            ):
                return 2
            _rollback(f, n0)
        else:  # gap: two obstacles side by side, the line through their gap
            gap = float(rng.uniform(*GAP_M))
            p = start + u * length * rng.uniform(0.4, 0.6) + perp * rng.uniform(-0.1, 0.1)
            n0 = len(f.objects)
            ok = True
            for sign in (1.0, -1.0):
                item = (BOX, TABLE)[int(rng.integers(2))]
                width = float(rng.uniform(0.6, 1.0))
                c = p + perp * sign * (gap / 2 + width / 2)
                ok = ok and _gap_piece(f, item, c, yaw_line, width)
            if ok:
                return 2
            _rollback(f, n0)
    return placed


def _width(item: Item, rng: np.random.Generator) -> float | None:
    """A blocking width for boxes and tables (0.55-0.9 m); other items keep their own size."""
    return float(rng.uniform(0.55, 0.9)) if item in (BOX, TABLE) else None


def _gap_piece(f: Furnisher, item: Item, c: np.ndarray, yaw_line: float, width_m: float) -> bool:
    """One side of a gap: a piece whose width runs across the line (local Y across)."""
    sx, _, sz = f._size(item)
    r = Rect((float(c[0]), float(c[1])), yaw_line, min(sx, 0.7), width_m)
    if not (f._inside(r) and f.placed.fits(r, gap_m=0.1)):
        return False
    f.add(item, r, sz, tag="obstacle")
    return True


def _rollback(f: Furnisher, n: int) -> None:
    while len(f.objects) > n:
        f.objects.pop()
        f.placed.rects.pop()
