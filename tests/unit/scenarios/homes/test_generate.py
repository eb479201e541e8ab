"""Home instances: deterministic per seed, different across seeds, in the issue's ranges, and
the validators reject instances that break a property."""

from __future__ import annotations

import math

import numpy as np
import pytest

from optisight.errors import SceneSpecError
from optisight.scenarios.homes import generate_home
from optisight.scenarios.homes.reach import FreeSpace
from optisight.scenarios.homes.suite import HOUSE24_RECIPES, home_scenario
from optisight.scenarios.homes.validate import (
    CLAIM_MARGIN_M,
    ROBOT_RADIUS_M,
    check_home,
    open_dead_ends,
    start_room_objects,
    start_room_openings,
)
from optisight.scenarios.scenario import episode_rng
from optisight.scenarios.spec import ObjectSpec, StartSpec, scene_from_dict

RECIPES = {r.name: r for r in HOUSE24_RECIPES}


def _home(name: str, seed: int):
    return generate_home(RECIPES[name], episode_rng(name, seed, "scene"))


def test_same_seed_same_home_other_seeds_other_homes() -> None:
    name = "single-obstacle-02"
    a, b = _home(name, 3), _home(name, 3)
    assert a.to_dict() == b.to_dict()
    homes = [_home(name, s) for s in range(10)]
    exit_walls = {spec.exit[0].name.rsplit("_", 1)[1] for spec in homes}
    sizes = {tuple(np.round(np.ptp(np.asarray(h.start_room.polygon), axis=0), 3)) for h in homes}
    starts = {h.start.position for h in homes if h.start is not None}
    assert len(exit_walls) >= 3 and len(sizes) == 10 and len(starts) == 10


@pytest.mark.parametrize(
    "name",
    [
        "single-obstacle-03",
        "semantic-disambiguation-03",
        "extreme-viewpoint-03",
        "reflective-surface-04",
    ],
)
def test_instances_stay_in_the_issue_ranges(name: str) -> None:
    for seed in range(2):
        spec = _home(name, seed)
        openings = start_room_openings(spec)
        assert 2 <= len(openings) <= 4
        assert sum(o.is_exit for w in spec.walls for o in w.openings) == 1
        assert 4 <= len(start_room_objects(spec)) <= 15
        for w in spec.walls:
            assert 0.08 <= w.thickness_m <= 0.25 and 2.4 <= w.height_m <= 3.0
            for o in w.openings:
                if o.kind in ("doorway", "closet_door") and not o.name.endswith("home_opening"):
                    assert 0.7 <= o.width_m <= 1.1 and 2.0 <= o.height_m <= 2.4, o.name
        room_lights = [lt for lt in spec.lights if spec.start_room.contains(lt.position[:2])]
        assert len(room_lights) >= 2
        styles = {
            (o.frame_material, o.height_m)
            for w in spec.walls
            for o in w.openings
            if o.kind in ("doorway", "closet_door") and "home_opening" not in o.name
        }
        assert len(styles) == 1  # every door of the home has the way out's style


def test_closets_are_half_to_one_and_a_half_metres_deep() -> None:
    depths = []
    for seed in range(6):
        spec = _home("semantic-disambiguation-01", seed)
        t = spec.walls[0].thickness_m
        for room in spec.rooms:
            if "_closet_room_" in room.name:
                ext = np.ptp(np.asarray(room.polygon), axis=0)
                depths.append(float(ext.min()) - t)
    assert depths and min(depths) >= 0.5 - 1e-6 and max(depths) <= 1.5 + 1e-6


def test_validator_rejects_broken_instances() -> None:
    hidden = _home("partial-observability-01", 0)
    assert check_home(hidden, RECIPES["partial-observability-01"]) == []
    wall, door = hidden.exit
    c = wall.point_at(door.center_m)
    assert hidden.start is not None
    x, y = hidden.start.position
    facing = math.degrees(math.atan2(c[1] - y, c[0] - x))
    seen = hidden.model_copy(update={"start": StartSpec(position=(x, y), yaw_deg=facing)})
    assert check_home(seen, RECIPES["partial-observability-01"]) == [
        "the way out is visible from the start"
    ]
    blocked = _home("single-obstacle-01", 0)
    cleared = blocked.model_copy(
        update={"objects": [o for o in blocked.objects if "_obstacle_" not in o.name]}
    )
    problems = check_home(cleared, RECIPES["single-obstacle-01"])
    assert problems and ("obstacles block" in problems[0] or "objects" in problems[0])
    in_wall = blocked.model_copy(update={"start": StartSpec(position=(0.0, 0.0))})
    assert check_home(in_wall, RECIPES["single-obstacle-01"])[0] == "start too close to an obstacle"


def test_an_open_dead_end_counts_only_if_the_robot_can_drive_into_it() -> None:
    name = "semantic-disambiguation-02"
    home = _home(name, 0)
    assert check_home(home, RECIPES[name]) == []
    assert home_scenario(RECIPES[name], "house-x-v1").success_margin_m == CLAIM_MARGIN_M
    space = FreeSpace(home, ROBOT_RADIUS_M)
    dead_ends = open_dead_ends(home, space)
    assert len(dead_ends) == 2 and home.exit[1].name not in dead_ends
    # a box a robot radius past the threshold, as wide as the doorway: the robot cannot get
    # CLAIM_MARGIN_M into that dead end any more, though the doorway stays open
    centre, normal, width = home.opening_threshold(dead_ends[0])
    box = ObjectSpec(
        name="box_in_the_doorway",
        kind="box",
        label="box",
        position=tuple(centre + normal * (ROBOT_RADIUS_M + 0.15)),
        yaw_deg=math.degrees(math.atan2(normal[1], normal[0])),
        size=(0.2, width + 0.4, 0.5),
    )
    blocked = home.model_copy(update={"objects": [*home.objects, box]})
    assert open_dead_ends(blocked, FreeSpace(blocked, ROBOT_RADIUS_M)) == dead_ends[1:]
    assert check_home(blocked, RECIPES[name]) == [
        "1 open dead ends the robot can drive into, recipe wants 2"
    ]


def test_a_start_in_a_doorway_is_rejected() -> None:
    home = _home("single-obstacle-04", 1)
    assert check_home(home, RECIPES["single-obstacle-04"]) == []
    wall, door = home.exit
    c = np.asarray(wall.point_at(door.center_m), dtype=float)
    inside = np.asarray(home.start_room.polygon, dtype=float).mean(axis=0)
    in_doorway = c + 0.02 * (inside - c) / np.linalg.norm(inside - c)
    moved = home.model_copy(update={"start": StartSpec(position=tuple(in_doorway))})
    assert check_home(moved, RECIPES["single-obstacle-04"]) == [
        "start in a wall's thickness (a doorway), not inside the room"
    ]


def test_a_second_doorway_into_the_hallway_is_caught() -> None:
    door = {"kind": "doorway", "width_m": 0.9, "height_m": 2.1}
    boxes = [
        {"name": f"box{i}", "kind": "box", "label": "box", "position": p, "size": [0.4, 0.4, 0.5]}
        for i, p in enumerate([(0.4, 0.4), (0.4, 2.6), (2.0, 0.4), (2.0, 2.6)])
    ]
    spec = scene_from_dict(
        {
            "name": "two-ways",
            "rooms": [
                {"name": "two_room", "polygon": [[0, 0], [4, 0], [4, 3], [0, 3]], "is_start": True},
                {"name": "two_hallway", "polygon": [[4, 0], [6, 0], [6, 3], [4, 3]]},
            ],
            "walls": [
                {"name": "s", "start": [0, 0], "end": [6, 0]},
                {
                    "name": "e_in",
                    "start": [4, 0],
                    "end": [4, 3],
                    "openings": [
                        {**door, "name": "exit", "center_m": 0.8, "is_exit": True},
                        {**door, "name": "other", "center_m": 2.2},
                    ],
                },
                {"name": "n", "start": [6, 3], "end": [0, 3]},
                {"name": "w", "start": [0, 3], "end": [0, 0]},
                {"name": "e", "start": [6, 0], "end": [6, 3]},
            ],
            "objects": boxes,
            "start": {"position": [1.2, 1.5], "yaw_deg": 0.0},
        }
    )
    recipe = RECIPES["single-obstacle-01"].model_copy(update={"objects": (4, 6)})
    assert check_home(spec, recipe) == ["the hallway is reachable without the way out"]
    closed = spec.model_copy(
        update={
            "walls": [
                w
                if w.name != "e_in"
                else w.model_copy(
                    update={
                        "openings": [
                            w.openings[0],
                            w.openings[1].model_copy(update={"kind": "closet_door"}),
                        ]
                    }
                )
                for w in spec.walls
            ]
        }
    )
    # with the second doorway closed, the check moves on to the category: nothing in the way
    assert check_home(closed, recipe) == ["0 obstacles block the straight line, want 1"]


def test_scenario_takes_the_start_from_the_scene() -> None:
    recipe = RECIPES["extreme-viewpoint-04"]
    scenario = home_scenario(recipe, "house-test-tilt-v1")
    for seed in (0, 1):
        spec = scenario.scene(seed)
        pose = scenario.start_pose(seed)
        assert spec.start is not None
        assert (pose.x_m, pose.y_m) == spec.start.position
        assert math.degrees(pose.yaw_rad) == pytest.approx(
            (spec.start.yaw_deg + 180.0) % 360.0 - 180.0
        )
    assert scenario.start_tilt_deg == -35.0


def test_impossible_recipe_fails_with_a_clear_message() -> None:
    tight = RECIPES["semantic-disambiguation-01"].model_copy(
        update={"room_width_m": (2.6, 2.6), "room_depth_m": (2.6, 2.6), "objects": (15, 15)}
    )
    with pytest.raises(SceneSpecError, match=r"no valid home in 5 draws.*relax the recipe"):
        generate_home(tight, np.random.default_rng(0), max_attempts=5)
