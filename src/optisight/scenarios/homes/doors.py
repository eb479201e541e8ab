"""Drawing a floor plan: room size, wall and door dimensions, the way out with its hallway and
the home beyond, then the dead ends (closets, ensuite bathroom, glass balcony door, closed doors)
on free stretches of the start-room walls. See :mod:`~optisight.scenarios.homes.layout` for the
conventions."""

from __future__ import annotations

import numpy as np

from optisight.scenarios.homes.layout import (
    CEILING_HEIGHT_M,
    CLOSET_DEPTH_M,
    DOOR_HEIGHT_M,
    EXIT_WIDTH_M,
    FLOORS,
    FRAMES,
    WALL_PAINTS,
    WALL_THICKNESS_M,
    Door,
    Layout,
    LayoutError,
    round_xy,
)
from optisight.scenarios.homes.recipe import DeadEnd, HomeRecipe
from optisight.scenarios.spec import GlassSpec, LightSpec, OpeningSpec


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


def _door_opening(
    lay: Layout, name: str, kind: str, s_m: float, width_m: float, **kw: object
) -> OpeningSpec:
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
    lay.add_opening(
        k,
        _door_opening(
            lay,
            f"{lay.name}_exit",
            "doorway",
            s_door,
            w,
            is_exit=True,
            leaf=leaf,
            leaf_side="right",
            leaf_angle_deg=float(rng.uniform(75.0, 100.0)),
        ),
    )
    lay.outside[k].append((lo - lay.thickness_m, hi + lay.thickness_m))
    lay.doors.append(Door(f"{lay.name}_exit", "exit", k, s_door, w, True, f"{lay.name}_hallway"))
    n_out = -lay.inward(k)
    hall_depth = float(rng.uniform(1.3, 1.8)) + w * 0.3 + lay.thickness_m
    p0, p1 = a + d * lo, a + d * hi
    home_w = float(rng.uniform(1.0, min(1.4, span_len - 0.5)))
    # the far wall starts flush with one side wall; the other side wall covers its last 2 ht
    c_home = float(rng.uniform(0.1 + home_w / 2, span_len - lay.thickness_m - 0.1 - home_w / 2))
    hall_mat = str(rng.choice(WALL_PAINTS))
    home_open = OpeningSpec(
        name=f"{lay.name}_home_opening",
        kind="doorway",
        center_m=c_home,
        width_m=home_w,
        height_m=lay.door_height_m,
        frame_material=lay.frame_material,
    )
    q0, q1 = lay.attach_room(
        f"{lay.name}_hallway", p0, p1, n_out, hall_depth, hall_mat, "tile_floor", (home_open,)
    )
    lay.attach_room(
        f"{lay.name}_home",
        q0,
        q1,
        n_out,
        float(rng.uniform(2.5, 3.5)),
        str(rng.choice(WALL_PAINTS)),
        "wood_floor",
    )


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
        lay.add_opening(
            k, _door_opening(lay, name, "closet_door", s_door, w, panel_material="door_panel")
        )
        lay.outside[k].append((lo, hi))
        lay.doors.append(Door(name, kind, k, s_door, w, False, room))
        return
    leaf = "none"
    if kind == "bathroom" and rng.uniform() < 0.6:
        leaf = str(rng.choice(["open_left", "open_right"]))
    lay.add_opening(
        k,
        _door_opening(
            lay,
            name,
            "doorway",
            s_door,
            w,
            leaf=leaf,
            leaf_side="right",
            leaf_angle_deg=float(rng.uniform(80, 95)),
        ),
    )
    lay.outside[k].append((lo - lay.thickness_m, hi + lay.thickness_m))
    lay.doors.append(Door(name, kind, k, s_door, w, kind != "balcony", room))
    a, d, _ = lay.edge(k)
    clear = float(rng.uniform(c_lo, c_hi))
    if kind == "bathroom" and leaf != "none":
        clear = max(clear, w + 0.45)
    floor = {"closet": lay.floor_material, "bathroom": "tile_floor", "balcony": "tile_floor"}
    lay.attach_room(
        room,
        a + d * lo,
        a + d * hi,
        -lay.inward(k),
        clear + lay.thickness_m,
        "paint_white" if kind == "bathroom" else lay.wall_material,
        floor[kind],
    )
    if kind == "balcony":
        c = lay.point(k, s_door)
        lay.glass.append(
            GlassSpec(
                name=f"{name}_glass",
                start=round_xy(c - d * w / 2),
                end=round_xy(c + d * w / 2),
                height_m=lay.door_height_m,
                thickness_m=0.02,
            )
        )


def _start_room_lights(lay: Layout, rng: np.random.Generator) -> None:
    n = 2 if lay.width_m * lay.depth_m < 24 else 3
    for j in range(n):
        f = (j + 0.5) / n
        along_x = lay.width_m >= lay.depth_m
        x = lay.width_m * (f if along_x else 0.5) + float(rng.uniform(-0.3, 0.3))
        y = lay.depth_m * (0.5 if along_x else f) + float(rng.uniform(-0.3, 0.3))
        g = float(rng.uniform(0.4, 0.6))
        lay.lights.append(
            LightSpec(
                name=f"{lay.name}_room_light_{j}",
                position=(x, y, lay.wall_height_m - 0.05),
                diffuse=(g, g, g * float(rng.uniform(0.9, 1.0))),
            )
        )
