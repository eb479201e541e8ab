"""Checks every home instance must pass; :func:`check_home` returns what is wrong (empty = ok).

Thresholds come from the robot and the camera (radius 0.18 m, horizontal field of view 79 deg,
the defaults of :class:`optisight.sim.base.SimConfig`), not from the generator's constants:

* the start is inside the start room with 2 cm to spare around the robot, and the robot stands
  wholly inside the walls' inner faces (not in a doorway's wall thickness);
* 2-4 door-like openings in the start room, exactly one of them the way out, and 4-15 objects;
* the hallway beyond the way out is reachable for the robot, and unreachable once the way out
  is sealed (every other doorway is a dead end);
* the recipe's category property (see :func:`category_problem`).
"""

from __future__ import annotations

import math

import numpy as np

from optisight.scenarios.footprint import footprint_shapes, signed_distance_field
from optisight.scenarios.homes.reach import FreeSpace
from optisight.scenarios.homes.recipe import HomeRecipe
from optisight.scenarios.homes.views import (
    in_fov,
    line_of_sight,
    occluders,
    opening_points,
    visible,
)
from optisight.scenarios.spec import SceneSpec

ROBOT_RADIUS_M = 0.18
"""The robot footprint radius (``SimConfig.robot_radius_m``; a test keeps them equal)."""
HFOV_DEG = 79.0
"""The head camera's horizontal field of view (``SimConfig.hfov_deg``; a test keeps them equal)."""
WALL_CLOSE_M = 0.3
"""A "wall at 0.3 m": the robot centre this far from the wall face it looks at (+2 cm)."""
GRAZING_MAX_DEG = 20.0
"""The sight line to the way out makes at most this angle with its wall."""
FAR_MIN_M = 7.0
"""Geodesic distance to the way out of a far start."""
CLAIM_MARGIN_M = 0.5
"""How far past a threshold success is scored (``ExitMarginSuccess.margin_m``, a scenario's
default; a test keeps them equal); an open dead end counts only if the robot can get this far
into it."""


def start_room_openings(spec: SceneSpec) -> list[tuple[str, str]]:
    """``(name, kind)`` of the door-like openings (doorways, closed doors) of the start room."""
    room = spec.start_room
    out: list[tuple[str, str]] = []
    for wall in spec.walls:
        for o in wall.openings:
            if o.kind == "window":
                continue
            c = wall.point_at(o.center_m)
            n = wall.left_normal * (wall.thickness_m / 2 + 0.05)
            if room.contains(c + n) or room.contains(c - n):
                out.append((o.name, o.kind))
    return out


def start_room_objects(spec: SceneSpec) -> list[str]:
    """Names of the objects standing in the start room."""
    return [o.name for o in spec.objects if spec.start_room.contains(o.position)]


def _to_centrelines_m(polygon: list[tuple[float, float]], xy: np.ndarray) -> float:
    """Distance from ``xy`` to the nearest edge of ``polygon`` (the walls' centrelines)."""
    a = np.asarray(polygon, dtype=float)
    b = np.roll(a, -1, axis=0)
    ab = b - a
    t = np.clip(np.einsum("ij,ij->i", xy - a, ab) / np.einsum("ij,ij->i", ab, ab), 0.0, 1.0)
    return float(np.min(np.linalg.norm(a + t[:, None] * ab - xy, axis=1)))


def _half_wall_m(spec: SceneSpec) -> float:
    """Half the thickness of the home's thickest wall."""
    return 0.5 * max((w.thickness_m for w in spec.walls), default=0.0)


def check_home(spec: SceneSpec, recipe: HomeRecipe) -> list[str]:
    """Everything wrong with a home instance (an empty list when it is valid)."""
    if spec.start is None:
        return ["the scene has no start pose"]
    xy = np.asarray(spec.start.position, dtype=float)
    problems: list[str] = []
    shapes = footprint_shapes(spec)
    if not spec.start_room.contains(xy):
        problems.append("start outside the start room")
    elif float(signed_distance_field(shapes, xy)[0]) < ROBOT_RADIUS_M + 0.02:
        problems.append("start too close to an obstacle")
    elif _to_centrelines_m(spec.start_room.polygon, xy) < _half_wall_m(spec) + ROBOT_RADIUS_M:
        problems.append("start in a wall's thickness (a doorway), not inside the room")
    openings = start_room_openings(spec)
    lo, hi = recipe.doorways
    if not lo <= len(openings) <= hi:
        problems.append(f"{len(openings)} door-like openings, recipe wants {lo}-{hi}")
    n_obj = len(start_room_objects(spec))
    if not max(4, recipe.objects[0]) <= n_obj <= min(15, recipe.objects[1]):
        problems.append(f"{n_obj} objects in the start room, recipe wants {recipe.objects}")
    if problems:
        return problems
    space = FreeSpace(spec, ROBOT_RADIUS_M)
    hall = _hallway_mask(spec, space)
    if not np.any(space.component(xy) & hall):
        return ["the way out is not reachable for the robot"]
    if np.any(space.component(xy, sealed=(spec.exit[1].name,)) & hall):
        return ["the hallway is reachable without the way out"]
    why = category_problem(spec, recipe, space, hall)
    return [why] if why else []


def _hallway_mask(spec: SceneSpec, space: FreeSpace) -> np.ndarray:
    """Cells of the rooms beyond the way out (the hallway and the home behind it) at least
    ``ROBOT_RADIUS_M`` past the exit threshold."""
    centre, normal, _ = spec.exit_threshold()
    past = ((space.centres - centre) @ normal >= ROBOT_RADIUS_M).reshape(space.shape)
    mask = np.zeros(space.shape, dtype=bool)
    for room in spec.rooms:
        if room.name.endswith("_hallway") or room.name.endswith("_home"):
            mask |= space.room_mask(room.name)
    return mask & past


def _yaw(spec: SceneSpec) -> float:
    assert spec.start is not None
    return math.radians(spec.start.yaw_deg)


def category_problem(
    spec: SceneSpec, recipe: HomeRecipe, space: FreeSpace, hall: np.ndarray
) -> str:
    """Why the instance does not test its recipe's category ("" when it does)."""
    assert spec.start is not None
    xy = np.asarray(spec.start.position, dtype=float)
    yaw = _yaw(spec)
    exit_name = spec.exit[1].name
    exit_pts = opening_points(spec, exit_name)
    shapes = occluders(spec)
    if recipe.obstacles != "none":
        why = _obstacle_problem(spec, recipe.obstacles, xy, exit_pts.mean(axis=0))
        if why:
            return why
    passable = open_dead_ends(spec, space)
    if len(passable) < recipe.min_open_dead_ends:
        return (
            f"{len(passable)} open dead ends the robot can drive into, recipe wants "
            f"{recipe.min_open_dead_ends}"
        )
    if recipe.category == "semantic-disambiguation":
        seen = [
            n
            for n in passable
            if visible(spec, xy, yaw, HFOV_DEG, opening_points(spec, n), shapes).any()
        ]
        if not seen:
            return "no open dead-end doorway visible from the start"
    if (
        recipe.start_view == "exit_hidden"
        and visible(spec, xy, yaw, HFOV_DEG, exit_pts, shapes).any()
    ):
        return "the way out is visible from the start"
    if recipe.viewpoint == "wall_close":
        ahead = xy + (WALL_CLOSE_M + 0.05) * np.array([math.cos(yaw), math.sin(yaw)])
        wall_d = float(signed_distance_field([s for s in space.shapes if s.kind == "wall"], xy)[0])
        if (
            wall_d > WALL_CLOSE_M + 0.02
            or float(signed_distance_field([s for s in space.shapes if s.kind == "wall"], ahead)[0])
            > 0.0
        ):
            return "no wall 0.3 m in front of the start"
    if recipe.viewpoint == "grazing":
        wall, o = spec.exit
        c = wall.point_at(o.center_m)
        v = c - xy
        ang = math.degrees(
            math.asin(min(1.0, abs(float(v @ wall.left_normal)) / float(np.linalg.norm(v))))
        )
        if ang > GRAZING_MAX_DEG or not visible(spec, xy, yaw, HFOV_DEG, exit_pts, shapes).any():
            return f"the way out is not seen at a grazing angle ({ang:.0f} deg)"
    if recipe.viewpoint == "far" and space.geodesic_m(xy, hall) < FAR_MIN_M:
        return f"the way out is closer than {FAR_MIN_M} m"
    if recipe.start_view == "mirror":
        why = _mirror_problem(spec, xy, yaw, shapes)
        if why:
            return why
    if recipe.start_view == "glass":
        mids = np.array([np.mean([g.start, g.end], axis=0) for g in spec.glass])
        if len(mids) == 0 or not visible(spec, xy, yaw, HFOV_DEG, mids, shapes).any():
            return "no glass pane in view at the start"
    return ""


def open_dead_ends(spec: SceneSpec, space: FreeSpace) -> list[str]:
    """Dead-end doorways of the start room that are open (no door, no glass) and deep enough
    for the robot centre to get :data:`CLAIM_MARGIN_M` past their threshold, reached through
    that doorway alone: a doorway an agent could drive into and wrongly take for the way out."""
    assert spec.start is not None
    xy = np.asarray(spec.start.position, dtype=float)
    exit_name = spec.exit[1].name
    openings = start_room_openings(spec)
    out: list[str] = []
    for name, kind in openings:
        if kind != "doorway" or name == exit_name or _glazed(spec, name):
            continue
        centre, normal, _ = spec.opening_threshold(name)
        beyond = ((space.centres - centre) @ normal >= CLAIM_MARGIN_M).reshape(space.shape)
        alone = space.component(xy, sealed=tuple(n for n, _ in openings if n != name))
        if np.any(alone & beyond):
            out.append(name)
    return out


def _glazed(spec: SceneSpec, opening: str) -> bool:
    """True if a glass pane closes the doorway (a glass door)."""
    return any(g.name == f"{opening}_glass" for g in spec.glass)


def _obstacle_problem(spec: SceneSpec, layout: str, xy: np.ndarray, goal: np.ndarray) -> str:
    obstacles = [s for s in footprint_shapes(spec) if s.kind == "object" and "_obstacle_" in s.name]
    n = int(np.linalg.norm(goal - xy) / 0.02) + 2
    line = xy + np.linspace(0.0, 1.0, n)[:, None] * (goal - xy)
    on_line = [s for s in obstacles if float(s.signed_distance(line).min()) < ROBOT_RADIUS_M]
    if layout in ("single", "staggered"):
        want = 1 if layout == "single" else 2
        if len(on_line) < want:
            return f"{len(on_line)} obstacles block the straight line, want {want}"
        return ""
    if len(obstacles) != 2:
        return "the gap needs two obstacles"
    a, b = obstacles
    gap = min(
        float(a.signed_distance(b.corners()).min()), float(b.signed_distance(a.corners()).min())
    )
    crossing = all(float(s.signed_distance(line).min()) >= ROBOT_RADIUS_M for s in obstacles)
    if not (0.78 <= gap <= 1.02 and crossing):
        return f"no 0.8-1.0 m gap on the line (gap {gap:.2f} m)"
    return ""


def _mirror_problem(spec: SceneSpec, xy: np.ndarray, yaw: float, shapes: list) -> str:
    """The start sees a mirror, and the mirror reflects a doorway of the start room."""
    walls = {w.name: w for w in spec.walls}
    for d in spec.decor:
        if d.kind != "mirror":
            continue
        w = walls[d.wall]
        n_in = w.left_normal if d.side == "left" else -w.left_normal
        face = w.point_at(d.center_m) + n_in * (w.thickness_m / 2)
        if not (
            in_fov(xy, yaw, HFOV_DEG, face[None])[0]
            and line_of_sight(shapes, xy, face + n_in * 0.05)
        ):
            continue
        image = xy - 2 * float((xy - face) @ n_in) * n_in
        for name, kind in start_room_openings(spec):
            if kind != "doorway":
                continue
            t = opening_points(spec, name).mean(axis=0)
            h_img, h_t = float((image - face) @ n_in), float((t - face) @ n_in)
            if h_img >= 0 or h_t <= 0:
                continue
            x = image + (t - image) * (-h_img / (h_t - h_img))
            if abs(float((x - face) @ w.direction)) <= d.width_m / 2:
                return ""
    return "no mirror in view reflects a doorway"
