"""Scene builders: polygons, walls and corridors, seeded jitter, materials, errors."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from optisight.errors import SceneSpecError
from optisight.scenarios.footprint import clearance_m
from optisight.scenarios.generators import (
    ExitPlan,
    Furniture,
    RoomPlan,
    WallFeature,
    build_scene,
    l_polygon,
    rect_polygon,
)
from optisight.scenarios.materials import MATERIALS
from optisight.scenarios.spec import load_scene, polygon_area


def _plan(**kw: object) -> RoomPlan:
    base: dict = {
        "name": "g",
        "polygon": rect_polygon(5.0, 4.0),
        "exit": ExitPlan(at=(5.0, 2.0), leaf="open_right"),
        "features": (
            WallFeature("closet_door", (1.5, 4.0), 0.8, 2.1),
            WallFeature("window", (3.5, 4.0), 1.0, 1.2, bottom_m=0.9),
            WallFeature("mirror", (0.0, 2.0), 1.2, 1.6, bottom_m=0.4),
        ),
        "furniture": (Furniture("table", (2.0, 2.0)), Furniture("plant", (3.8, 1.0))),
    }
    base.update(kw)
    return RoomPlan(**base)  # type: ignore[arg-type]


def test_polygons_are_ccw_with_the_right_area() -> None:
    assert polygon_area(rect_polygon(3.0, 2.0)) == pytest.approx(6.0)
    assert polygon_area(l_polygon(6.0, 5.0, 3.0, 2.0)) == pytest.approx(30.0 - 6.0)
    with pytest.raises(SceneSpecError):
        l_polygon(3.0, 3.0, 3.0, 1.0)


def test_features_land_on_the_nearest_wall_at_the_given_point() -> None:
    spec = build_scene(_plan(), np.random.default_rng(0))
    wall, door = spec.exit
    np.testing.assert_allclose(wall.point_at(door.center_m), [5.0, 2.0], atol=1e-9)
    _, normal, width = spec.exit_threshold()
    np.testing.assert_allclose(normal, [1.0, 0.0], atol=1e-9)
    assert width == 0.9
    kinds = {o.kind: (w, o) for w in spec.walls for o in w.openings}
    w, closet = kinds["closet_door"]
    np.testing.assert_allclose(w.point_at(closet.center_m), [1.5, 4.0], atol=1e-9)
    mirror = spec.decor[0]
    w = next(x for x in spec.walls if x.name == mirror.wall)
    np.testing.assert_allclose(w.point_at(mirror.center_m), [0.0, 2.0], atol=1e-9)
    # decor faces the room: the wall's left side points into the start room
    assert mirror.side == "left" and spec.start_room.contains(
        w.point_at(mirror.center_m) + 0.3 * w.left_normal
    )


def test_the_corridor_is_a_closed_room_beyond_the_exit() -> None:
    spec = build_scene(_plan(), np.random.default_rng(0))
    corridor = next(r for r in spec.rooms if not r.is_start)
    xs = [p[0] for p in corridor.polygon]
    assert min(xs) == pytest.approx(5.0) and max(xs) == pytest.approx(7.0)
    assert corridor.contains((6.0, 2.0)) and not spec.start_room.contains((6.0, 2.0))
    # its far wall is solid, the doorway between the rooms is open
    assert clearance_m(spec, (7.0, 2.0)) < 0
    assert clearance_m(spec, (5.0, 2.0)) > 0.18


def test_corners_are_closed_without_overlap() -> None:
    spec = build_scene(_plan(polygon=l_polygon(6.0, 5.0, 3.0, 2.0)), np.random.default_rng(0))
    for corner in [(0, 0), (6, 0), (6, 3), (3, 3), (3, 5), (0, 5)]:
        for dx in (-0.05, 0.05):
            for dy in (-0.05, 0.05):
                assert clearance_m(spec, (corner[0] + dx, corner[1] + dy)) < 0, corner


def test_seeded_jitter_is_small_deterministic_and_varies() -> None:
    plan = _plan()
    a = build_scene(plan, np.random.default_rng(7))
    b = build_scene(plan, np.random.default_rng(7))
    c = build_scene(plan, np.random.default_rng(8))
    assert a == b and a != c
    for obj, f in zip(c.objects, plan.furniture, strict=True):
        assert np.abs(np.subtract(obj.position, f.position)).max() <= 0.05 + 1e-12
        assert abs(obj.yaw_deg - f.yaw_deg) <= 10.0 + 1e-12
    fixed = build_scene(
        _plan(furniture=(Furniture("box", (2.0, 2.0), jitter=False),)), np.random.default_rng(3)
    )
    assert fixed.objects[0].position == (2.0, 2.0) and fixed.objects[0].label == "box"


def test_every_material_used_exists() -> None:
    spec = build_scene(_plan(), np.random.default_rng(0))
    names = {w.material for w in spec.walls} | {r.floor_material for r in spec.rooms}
    names |= {d.material for d in spec.decor}
    names |= {o.frame_material for w in spec.walls for o in w.openings}
    names |= {o.panel_material for w in spec.walls for o in w.openings}
    assert names <= set(MATERIALS)


def test_an_impossible_plan_names_the_problem() -> None:
    too_wide = _plan(exit=ExitPlan(at=(5.0, 2.0), width_m=3.95))
    with pytest.raises(SceneSpecError, match=r"corridor|opening"):
        build_scene(too_wide, np.random.default_rng(0))
    clash = _plan(features=(WallFeature("closet_door", (5.0, 2.2), 0.8, 2.0),))
    with pytest.raises(SceneSpecError, match="overlaps"):
        build_scene(clash, np.random.default_rng(0))


def test_scene_round_trips_through_a_json_file(tmp_path: Path) -> None:
    spec = build_scene(_plan(), np.random.default_rng(0))
    path = tmp_path / "scene.json"
    path.write_text(json.dumps(spec.to_dict()))
    assert load_scene(path) == spec


@pytest.mark.parametrize(
    ("mutate", "field"),
    [
        (lambda d: d["walls"][2]["openings"][0].update(width_m=-1.0), "walls.2.openings.0.width_m"),
        (lambda d: d["objects"][0].update(size=[0.5, 0.0, 0.5]), "objects.0.size"),
        (lambda d: d["rooms"][0].pop("polygon"), "rooms.0.polygon"),
        (lambda d: d["objects"][0].update(kind="piano"), "objects.0.kind"),
    ],
)
def test_malformed_scene_files_name_the_field(tmp_path: Path, mutate, field: str) -> None:
    spec = build_scene(
        _plan(features=(WallFeature("closet_door", (1.5, 4.0), 0.8, 2.1),)),
        np.random.default_rng(0),
    )
    data = spec.to_dict()
    assert data["walls"][2]["openings"], "the north wall (index 2) holds the closet door"
    mutate(data)
    path = tmp_path / "bad.json"
    path.write_text(json.dumps(data))
    with pytest.raises(SceneSpecError, match=field.replace(".", r"\.")):
        load_scene(path)


def test_a_file_that_is_not_json_says_so(tmp_path: Path) -> None:
    path = tmp_path / "broken.json"
    path.write_text("{rooms: [")
    with pytest.raises(SceneSpecError, match=r"(?i)not valid json"):
        load_scene(path)
