"""Draw a home from a recipe: layout, furniture, distractors, start pose; validate; redraw.

:func:`generate_home` is deterministic in its generator: the same recipe and the same
``numpy.random.Generator`` state give the same :class:`~optisight.scenarios.spec.SceneSpec`.
Each attempt continues the generator's stream, so a redraw is a new, equally reproducible draw.
"""

from __future__ import annotations

import collections
import logging
import math

import numpy as np

from optisight.errors import SceneSpecError
from optisight.scenarios.footprint import clearance_m, points_in_polygon
from optisight.scenarios.homes.distractors import (
    door_paintings,
    glass_partition,
    place_mirror,
    place_obstacles,
    windows,
)
from optisight.scenarios.homes.doors import draw_layout
from optisight.scenarios.homes.furnish import Furnisher, furnish, furnish_attached
from optisight.scenarios.homes.layout import Layout, LayoutError, start_room
from optisight.scenarios.homes.reach import FreeSpace
from optisight.scenarios.homes.recipe import HomeRecipe
from optisight.scenarios.homes.validate import HFOV_DEG, ROBOT_RADIUS_M, check_home
from optisight.scenarios.homes.views import occluders, opening_points, visible
from optisight.scenarios.spec import DecorSpec, GlassSpec, ObjectSpec, SceneSpec, StartSpec

log = logging.getLogger(__name__)

MAX_ATTEMPTS = 60
"""Draws before :func:`generate_home` gives up on a recipe."""

_N_OBSTACLES = {"none": 0, "single": 1, "staggered": 2, "gap": 2}


def generate_home(
    recipe: HomeRecipe, rng: np.random.Generator, max_attempts: int = MAX_ATTEMPTS
) -> SceneSpec:
    """A validated home instance drawn from ``recipe``.

    Args:
        recipe: The constraints.
        rng: Source of every random choice.
        max_attempts: Draws before giving up.

    Returns:
        A scene whose ``start`` field holds the drawn start pose.

    Raises:
        SceneSpecError: No draw passed validation; the message lists the commonest failures.
    """
    return draw_home(recipe, rng, max_attempts)[0]


def draw_home(
    recipe: HomeRecipe, rng: np.random.Generator, max_attempts: int = MAX_ATTEMPTS
) -> tuple[SceneSpec, int]:
    """Like :func:`generate_home`, also returning how many draws it took (1 = no redraw)."""
    failures: collections.Counter[str] = collections.Counter()
    for attempt in range(max_attempts):
        try:
            spec = _draw(recipe, rng)
        except (LayoutError, ValueError) as exc:
            failures[_first_line(exc)] += 1
            continue
        problems = check_home(spec, recipe)
        if not problems:
            log.debug("recipe %s: valid home after %d draws", recipe.name, attempt + 1)
            return spec, attempt + 1
        failures[problems[0]] += 1
    common = "; ".join(f"{n} x {why}" for why, n in failures.most_common(3))
    raise SceneSpecError(
        f"recipe {recipe.name!r}: no valid home in {max_attempts} draws ({common}); relax the "
        f"recipe (wider room_width_m/room_depth_m, fewer objects or dead ends)"
    )


def _first_line(exc: Exception) -> str:
    return str(exc).splitlines()[0][:120]


def _assemble(
    lay: Layout,
    objects: list[ObjectSpec],
    decor: list[DecorSpec],
    glass: list[GlassSpec],
    start: StartSpec | None,
) -> SceneSpec:
    return SceneSpec(
        name=lay.name,
        rooms=[start_room(lay), *lay.rooms],
        walls=lay.start_walls() + lay.walls,
        objects=objects,
        decor=decor,
        glass=glass,
        lights=lay.lights,
        start=start,
    )


def _draw(recipe: HomeRecipe, rng: np.random.Generator) -> SceneSpec:
    lay = draw_layout(recipe, recipe.name.replace("-", "_"), rng)
    windows(lay, rng)
    decor = door_paintings(
        lay, int(rng.integers(recipe.door_paintings[0], recipe.door_paintings[1] + 1)), rng
    )
    n_obj = int(rng.integers(recipe.objects[0], recipe.objects[1] + 1))
    f = furnish(lay, recipe.room_type, max(n_obj - _N_OBSTACLES[recipe.obstacles], 2), rng)
    extra = furnish_attached(lay, rng)
    spec0 = _assemble(lay, f.objects + extra, decor, lay.glass, None)
    space = FreeSpace(spec0, ROBOT_RADIUS_M)
    xy = _start_position(recipe, lay, spec0, space, rng)
    goal = _exit_inner_point(lay)
    glass = list(lay.glass)
    n_need = _N_OBSTACLES[recipe.obstacles]
    if n_need and place_obstacles(f, recipe.obstacles, xy, goal, rng) < n_need:
        raise LayoutError("no room for the obstacles on the line to the way out")
    if recipe.glass_partition:
        pane = glass_partition(lay, f, xy, goal, rng)
        if pane is None:
            raise LayoutError("no room for the glass partition")
        glass.append(pane)
    spec1 = _assemble(lay, f.objects + extra, decor, glass, None)
    aim = None
    if recipe.start_view == "mirror":
        mirror, aim = _mirror(lay, f, spec1, xy, rng)
        decor.append(mirror)
        spec1 = _assemble(lay, f.objects + extra, decor, glass, None)
    yaw = _start_yaw(recipe, lay, spec1, xy, goal, aim, rng)
    return _assemble(
        lay,
        f.objects + extra,
        decor,
        glass,
        StartSpec(
            position=(round(float(xy[0]), 6), round(float(xy[1]), 6)),
            yaw_deg=round(math.degrees(yaw), 6),
        ),
    )


def _exit_inner_point(lay: Layout) -> np.ndarray:
    door = next(d for d in lay.doors if d.kind == "exit")
    return lay.point(door.edge, door.s_m, lay.half_t + 0.3)


def _start_position(
    recipe: HomeRecipe, lay: Layout, spec: SceneSpec, space: FreeSpace, rng: np.random.Generator
) -> np.ndarray:
    r = ROBOT_RADIUS_M
    exit_door = next(d for d in lay.doors if d.kind == "exit")
    for _ in range(40):
        if recipe.viewpoint == "wall_close":
            k = int(rng.choice([e for e in range(4) if e != lay.exit_edge]))
            _, _, length = lay.edge(k)
            xy = lay.point(k, float(rng.uniform(0.6, length - 0.6)), lay.half_t + 0.3)
            need = 0.29
        elif recipe.viewpoint == "grazing":
            _, _, length = lay.edge(exit_door.edge)
            dist = float(rng.uniform(2.2, 3.5)) * float(rng.choice([-1.0, 1.0]))
            s = exit_door.s_m + dist
            if not 0.5 < s < length - 0.5:
                continue
            xy = lay.point(exit_door.edge, s, lay.half_t + float(rng.uniform(0.4, 0.7)))
            need = r + 0.05
        elif recipe.viewpoint == "far":
            k = (lay.exit_edge + 2) % 4
            _, _, length = lay.edge(k)
            xy = lay.point(
                k, float(rng.uniform(0.5, length - 0.5)), lay.half_t + float(rng.uniform(0.4, 1.0))
            )
            need = r + 0.1
        else:
            return _free_cell(lay, spec, space, rng)
        if clearance_m(spec, xy) >= need and spec.start_room.contains(xy):
            return xy
    raise LayoutError(f"no free start for viewpoint {recipe.viewpoint!r}")


def _free_cell(
    lay: Layout, spec: SceneSpec, space: FreeSpace, rng: np.random.Generator
) -> np.ndarray:
    """A uniformly drawn cell centre of the start room with 15 cm to spare around the robot,
    at least 2 m from the way out, with the whole robot inside the walls' inner faces.

    The room polygon runs on the wall centrelines, so the first draw may land in a doorway's
    wall thickness; only then is the cell drawn again, among the interior ones (so the draws of
    every other instance stay as they were).
    """
    ok = (space.clearance_m >= ROBOT_RADIUS_M + 0.15).ravel()
    centres = space.centres[ok]
    inside = points_in_polygon(centres, spec.start_room.polygon)
    far = np.linalg.norm(centres - _exit_inner_point(lay), axis=1) >= 2.0
    pool = centres[inside & far]
    inset = lay.half_t + ROBOT_RADIUS_M
    far_corner = np.array([lay.width_m, lay.depth_m]) - inset
    interior = pool[np.all((pool >= inset) & (pool <= far_corner), axis=1)]
    if len(interior) == 0:
        raise LayoutError("the start room has no free cell 2 m from the way out")
    xy = pool[int(rng.integers(len(pool)))]
    if not any(np.array_equal(xy, c) for c in interior):
        xy = interior[int(rng.integers(len(interior)))]
    return xy


def _mirror(
    lay: Layout, f: Furnisher, spec: SceneSpec, xy: np.ndarray, rng: np.random.Generator
) -> tuple[DecorSpec, np.ndarray]:
    shapes = occluders(spec)
    doors = [d for d in lay.doors if d.passable]
    for j in (int(e) for e in rng.permutation(len(doors))):
        door = doors[j]
        target = lay.point(door.edge, door.s_m, lay.half_t + 0.03)
        mirror = place_mirror(lay, f, xy, target, door.edge, shapes, rng)
        if mirror is not None:
            k = int(mirror.wall.rsplit("_", 1)[1])
            centre = lay.point(k, mirror.center_m + lay.half_t, lay.half_t)
            return mirror, centre
    raise LayoutError("no wall stretch where a mirror would show a doorway")


def _start_yaw(
    recipe: HomeRecipe,
    lay: Layout,
    spec: SceneSpec,
    xy: np.ndarray,
    goal: np.ndarray,
    aim: np.ndarray | None,
    rng: np.random.Generator,
) -> float:
    def toward(p: np.ndarray, spread_deg: float) -> float:
        v = p - xy
        return math.atan2(v[1], v[0]) + math.radians(float(rng.uniform(-spread_deg, spread_deg)))

    if aim is not None:
        return toward(aim, 12.0)
    if recipe.viewpoint == "wall_close":
        n = lay.inward(int(_nearest_edge(lay, xy)))
        return math.atan2(-n[1], -n[0]) + math.radians(float(rng.uniform(-15.0, 15.0)))
    if recipe.viewpoint == "grazing":
        door = next(d for d in lay.doors if d.kind == "exit")
        return toward(lay.point(door.edge, door.s_m, lay.half_t), 8.0)
    if recipe.start_view == "glass":
        pane = spec.glass[-1]
        return toward(np.mean([pane.start, pane.end], axis=0), 20.0)
    if recipe.start_view == "exit_hidden":
        shapes = occluders(spec)
        pts = opening_points(spec, f"{lay.name}_exit")
        for _ in range(24):
            yaw = float(rng.uniform(-math.pi, math.pi))
            if not visible(spec, xy, yaw, HFOV_DEG, pts, shapes).any():
                return yaw
        raise LayoutError("every heading sees the way out")
    if recipe.category == "semantic-disambiguation":
        dead = [d for d in lay.doors if d.passable and d.kind != "exit"]
        if dead:
            d = dead[int(rng.integers(len(dead)))]
            mid = (lay.point(d.edge, d.s_m, lay.half_t) + goal) / 2
            return toward(mid, 20.0)
    if recipe.obstacles != "none":
        return toward(goal, 25.0)
    return float(rng.uniform(-math.pi, math.pi))


def _nearest_edge(lay: Layout, xy: np.ndarray) -> int:
    dists = [abs(float((xy - lay.point(k, 0.0)) @ lay.inward(k))) for k in range(4)]
    return int(np.argmin(dists))
