"""The ``house24`` suite (24 home recipes, 4 per paper category, 10 seeds each) and
``house-smoke`` (6 small recipes, one per category).

Every seed draws a new home from its recipe (layout, which wall holds the way out, furniture,
distractors, start pose); :mod:`~optisight.scenarios.homes.validate` guarantees the category's
property. The suite is meant to run with the ``realistic`` sensor profile
(:data:`DEFAULT_SENSORS`), which the evaluation configuration selects.

>>> [s.id for s in house_smoke()][:2]
['house-smoke-single-obstacle-v1', 'house-smoke-two-obstacles-v1']
>>> len(house24()), sorted({s.category.value for s in house24()})[0]
(24, 'extreme-viewpoint')
"""

from __future__ import annotations

from optisight.scenarios.file_format import HomeScene
from optisight.scenarios.homes.recipe import HomeRecipe
from optisight.scenarios.scenario import Category, Scenario
from optisight.types import Pose

DEFAULT_SENSORS = "realistic"
"""The sensor profile the house suites are meant for (issue 11, section 4)."""

_R = HomeRecipe

HOUSE24_RECIPES: tuple[HomeRecipe, ...] = (
    # ---- single obstacle: one object on the straight line to the way out ----
    _R(
        name="single-obstacle-01",
        category="single-obstacle",
        room_type="bedroom",
        obstacles="single",
        objects=(5, 9),
        description="A bedroom; one obstacle stands on the straight line to the way out.",
    ),
    _R(
        name="single-obstacle-02",
        category="single-obstacle",
        room_type="office",
        obstacles="single",
        objects=(5, 10),
        doorways=(2, 3),
        description="An office; one obstacle in the way, a closet or closed door beside.",
    ),
    _R(
        name="single-obstacle-03",
        category="single-obstacle",
        room_type="living_room",
        obstacles="single",
        objects=(6, 11),
        doorways=(2, 4),
        room_width_m=(4.5, 6.0),
        description="A living room with up to four doorways; one obstacle in the way.",
    ),
    _R(
        name="single-obstacle-04",
        category="single-obstacle",
        room_type="kitchen",
        obstacles="single",
        objects=(6, 11),
        description="A kitchen with a table and chairs; one obstacle in the way.",
    ),
    # ---- two obstacles: staggered in a row, or side by side with a 0.8-1.0 m gap ----
    _R(
        name="two-obstacles-01",
        category="two-obstacles",
        room_type="bedroom",
        obstacles="staggered",
        objects=(6, 10),
        room_width_m=(4.5, 6.0),
        description="A bedroom; two obstacles in a row on the line to the way out.",
    ),
    _R(
        name="two-obstacles-02",
        category="two-obstacles",
        room_type="office",
        obstacles="gap",
        objects=(6, 10),
        room_width_m=(4.5, 6.0),
        description="An office; two obstacles side by side leave a 0.8-1.0 m gap on the line.",
    ),
    _R(
        name="two-obstacles-03",
        category="two-obstacles",
        room_type="living_room",
        obstacles="staggered",
        objects=(7, 12),
        room_width_m=(5.0, 6.5),
        description="A living room; two staggered obstacles between the start and the way out.",
    ),
    _R(
        name="two-obstacles-04",
        category="two-obstacles",
        room_type="kitchen",
        obstacles="gap",
        objects=(7, 12),
        room_width_m=(4.5, 6.0),
        description="A kitchen; two obstacles leave a 0.8-1.0 m passage on the line.",
    ),
    # ---- semantic disambiguation: several open doorways, only one the way out ----
    # Each has two or more open dead ends the robot can drive into, so picking one of the open
    # doorways at random finds the way out at most one time in three (glass and closed doors
    # reject themselves by contact or depth and only add retries).
    _R(
        name="semantic-disambiguation-01",
        category="semantic-disambiguation",
        room_type="bedroom",
        doorways=(3, 4),
        required_dead_ends=("closet", "bathroom"),
        min_open_dead_ends=2,
        objects=(5, 10),
        room_width_m=(4.5, 6.0),
        description="A bedroom with an open closet and an ensuite bathroom beside the way out.",
    ),
    _R(
        name="semantic-disambiguation-02",
        category="semantic-disambiguation",
        room_type="office",
        doorways=(4, 4),
        required_dead_ends=("closet", "closed_door"),
        min_open_dead_ends=2,
        door_paintings=(1, 1),
        objects=(5, 9),
        description="An office: two open closets, a closed door and a painting of a door.",
    ),
    _R(
        name="semantic-disambiguation-03",
        category="semantic-disambiguation",
        room_type="living_room",
        doorways=(4, 4),
        required_dead_ends=("closet", "balcony"),
        min_open_dead_ends=2,
        objects=(6, 11),
        room_width_m=(5.0, 6.5),
        description="A living room: two open closets and a glass balcony door beside the way out.",
    ),
    _R(
        name="semantic-disambiguation-04",
        category="semantic-disambiguation",
        room_type="kitchen",
        doorways=(4, 4),
        required_dead_ends=("closet", "closed_door"),
        min_open_dead_ends=2,
        door_paintings=(0, 1),
        objects=(6, 10),
        description="A kitchen: an open pantry, a second open closet and a closed door.",
    ),
    # ---- partial observability: the way out is not visible from the start ----
    _R(
        name="partial-observability-01",
        category="partial-observability",
        room_type="bedroom",
        start_view="exit_hidden",
        objects=(5, 10),
        description="A bedroom; the way out is behind the robot or hidden by a wardrobe.",
    ),
    _R(
        name="partial-observability-02",
        category="partial-observability",
        room_type="office",
        start_view="exit_hidden",
        required_dead_ends=("closet",),
        min_open_dead_ends=1,
        objects=(5, 10),
        description="An office; the way out is out of view and an open closet is in view.",
    ),
    _R(
        name="partial-observability-03",
        category="partial-observability",
        room_type="living_room",
        start_view="exit_hidden",
        doorways=(3, 4),
        objects=(6, 12),
        room_width_m=(5.0, 6.5),
        description="A living room with three or four doorways; the way out is out of view.",
    ),
    _R(
        name="partial-observability-04",
        category="partial-observability",
        room_type="kitchen",
        start_view="exit_hidden",
        objects=(6, 11),
        description="A kitchen; the way out is out of view at the start.",
    ),
    # ---- extreme viewpoint: a wall at 0.3 m, a grazing view, a far way out, a tilted camera --
    _R(
        name="extreme-viewpoint-01",
        category="extreme-viewpoint",
        room_type="bedroom",
        viewpoint="wall_close",
        objects=(5, 9),
        description="A bedroom; the robot starts facing a wall 0.3 m away.",
    ),
    _R(
        name="extreme-viewpoint-02",
        category="extreme-viewpoint",
        room_type="office",
        viewpoint="grazing",
        objects=(4, 8),
        room_width_m=(5.0, 6.5),
        description="An office; the way out is seen at a grazing angle along its wall.",
    ),
    _R(
        name="extreme-viewpoint-03",
        category="extreme-viewpoint",
        room_type="living_room",
        viewpoint="far",
        objects=(6, 12),
        description="A long living room; the way out is 7 m or more away.",
    ),
    _R(
        name="extreme-viewpoint-04",
        category="extreme-viewpoint",
        room_type="kitchen",
        viewpoint="tilted",
        tilt_deg=-35.0,
        objects=(6, 11),
        description="A kitchen; the camera starts tilted 35 deg down.",
    ),
    # ---- reflective surfaces: mirrors that show a doorway, glass invisible to depth ----
    _R(
        name="reflective-surface-01",
        category="reflective-surface",
        room_type="bedroom",
        start_view="mirror",
        required_dead_ends=("closet",),
        objects=(5, 9),
        description="A bedroom; a full-length mirror in view reflects a doorway.",
    ),
    _R(
        name="reflective-surface-02",
        category="reflective-surface",
        room_type="living_room",
        start_view="glass",
        required_dead_ends=("balcony",),
        objects=(5, 10),
        room_width_m=(4.5, 6.0),
        description="A living room; a glass balcony door is in view at the start.",
    ),
    _R(
        name="reflective-surface-03",
        category="reflective-surface",
        room_type="office",
        start_view="glass",
        glass_partition=True,
        objects=(4, 9),
        room_width_m=(4.5, 6.0),
        description="An office; a glass partition stands across the line to the way out.",
    ),
    _R(
        name="reflective-surface-04",
        category="reflective-surface",
        room_type="kitchen",
        start_view="mirror",
        required_dead_ends=("balcony",),
        objects=(5, 10),
        room_width_m=(4.5, 6.0),
        description="A kitchen with a glass balcony door; a mirror in view reflects a doorway.",
    ),
)

HOUSE_SMOKE_RECIPES: tuple[HomeRecipe, ...] = (
    _R(
        name="smoke-single-obstacle",
        category="single-obstacle",
        room_type="bedroom",
        obstacles="single",
        objects=(4, 6),
        description="A small bedroom, one obstacle.",
    ),
    _R(
        name="smoke-two-obstacles",
        category="two-obstacles",
        room_type="office",
        obstacles="gap",
        objects=(4, 7),
        room_width_m=(4.5, 5.5),
        description="An office, a 0.8-1.0 m gap between two obstacles.",
    ),
    _R(
        name="smoke-semantic-disambiguation",
        category="semantic-disambiguation",
        room_type="bedroom",
        doorways=(3, 3),
        required_dead_ends=("closet",),
        min_open_dead_ends=1,
        objects=(4, 7),
        description="A bedroom with an open closet.",
    ),
    _R(
        name="smoke-partial-observability",
        category="partial-observability",
        room_type="office",
        start_view="exit_hidden",
        objects=(4, 7),
        description="An office; the way out is out of view.",
    ),
    _R(
        name="smoke-extreme-viewpoint",
        category="extreme-viewpoint",
        room_type="kitchen",
        viewpoint="wall_close",
        objects=(4, 7),
        description="A kitchen; a wall 0.3 m ahead.",
    ),
    _R(
        name="smoke-reflective-surface",
        category="reflective-surface",
        room_type="living_room",
        start_view="mirror",
        objects=(4, 7),
        room_width_m=(4.5, 5.5),
        description="A living room; a mirror in view reflects a doorway.",
    ),
)


def home_scenario(recipe: HomeRecipe, scenario_id: str, step_budget: int = 600) -> Scenario:
    """The scenario of a recipe: start pose and scene drawn per seed."""
    return Scenario(
        id=scenario_id,
        category=Category(recipe.category),
        title=f"{recipe.room_type.replace('_', ' ')}: {recipe.description}"[:80],
        scene_source=HomeScene(recipe=recipe),
        start=Pose(0.0, 0.0, 0.0),
        start_jitter_m=0.0,
        start_jitter_deg=0.0,
        start_tilt_deg=recipe.tilt_deg,
        step_budget=step_budget,
        description=recipe.description,
        start_from_scene=True,
        default_sensors=DEFAULT_SENSORS,
    )


RECIPE_VERSIONS = {
    "semantic-disambiguation-02": 2,
    "semantic-disambiguation-03": 2,
    "semantic-disambiguation-04": 2,
    "smoke-semantic-disambiguation": 2,
}
"""Recipes whose instances changed since their first form, with the version their scenario id
ends in (``-vN``; 1 when absent). Version 2 of the three house24 recipes has two open dead ends
instead of one: with one, a random choice between the way out and the dead end succeeds half the
time, the bound itself. In version 2 of all four, an open dead end counts only if the robot can
drive :data:`~optisight.scenarios.homes.validate.CLAIM_MARGIN_M` into it."""


def _scenario_id(recipe: HomeRecipe) -> str:
    return f"house-{recipe.name}-v{RECIPE_VERSIONS.get(recipe.name, 1)}"


def house24() -> list[Scenario]:
    """The 24 home scenarios, 4 per category."""
    return [
        home_scenario(r, _scenario_id(r), 800 if r.viewpoint == "far" else 600)
        for r in HOUSE24_RECIPES
    ]


def house_smoke() -> list[Scenario]:
    """Six small home scenarios, one per category."""
    return [home_scenario(r, _scenario_id(r), 400) for r in HOUSE_SMOKE_RECIPES]


HOUSE_SUITES = {"house24": house24, "house-smoke": house_smoke}
"""The home suites by name (merged into :data:`optisight.scenarios.suites.SUITES`)."""
