"""Malformed or oversized scene descriptions end in one SceneSpecError naming the field,
before anything is built or allocated (mutations of a real built-in scene)."""

from __future__ import annotations

import copy
import json
from pathlib import Path

import pytest

from optisight.errors import SceneSpecError
from optisight.scenarios.spec import load_scene, scene_from_dict
from optisight.scenarios.spec_limits import MAX_COORDINATE_M, MAX_ITEMS
from optisight.scenarios.suites import get_scenario


@pytest.fixture(scope="module")
def scene() -> dict:
    return get_scenario("smoke-turn-around-v1").scene(0).to_dict()


def _wall_with_opening(data: dict) -> tuple[int, dict]:
    return next((i, w) for i, w in enumerate(data["walls"]) if w["openings"])


def _bad(data: dict, mutate) -> str:
    d = copy.deepcopy(data)
    mutate(d)
    with pytest.raises(SceneSpecError) as info:
        scene_from_dict(d)
    return str(info.value)


def test_two_openings_at_the_same_spot_name_both(scene) -> None:
    i, wall = _wall_with_opening(scene)
    twin = {**wall["openings"][0], "name": "twin", "is_exit": False}

    msg = _bad(scene, lambda d: d["walls"][i]["openings"].append(twin))
    assert f"walls.{i}" in msg and "'twin'" in msg and "overlaps opening" in msg


@pytest.mark.parametrize("bad", [float("nan"), float("inf"), -float("inf")])
def test_non_finite_numbers_are_refused_where_they_are(scene, bad: float) -> None:
    msg = _bad(scene, lambda d: d["rooms"][0]["polygon"][1].__setitem__(0, bad))
    assert "rooms.0.polygon.1.0" in msg and "finite" in msg
    msg = _bad(scene, lambda d: d["walls"][0].update(height_m=bad))
    assert "walls.0.height_m" in msg


def test_nan_in_a_json_file_is_refused(scene, tmp_path: Path) -> None:
    d = copy.deepcopy(scene)
    d["objects"] = [
        {"name": "o", "kind": "box", "label": "box", "position": [0, 0], "size": [1, 1, 1]}
    ]
    text = json.dumps(d).replace('"position": [0, 0]', '"position": [NaN, 0]')
    path = tmp_path / "nan.json"
    path.write_text(text)
    with pytest.raises(SceneSpecError, match=r"objects\.0\.position\.0"):
        load_scene(path)


def test_a_huge_scene_and_a_far_room_are_refused_by_the_limits(scene) -> None:
    def scale(d: dict, k: float) -> None:
        for r in d["rooms"]:
            r["polygon"] = [[x * k, y * k] for x, y in r["polygon"]]
        for w in d["walls"]:
            w["start"] = [v * k for v in w["start"]]
            w["end"] = [v * k for v in w["end"]]

    msg = _bad(scene, lambda d: scale(d, 1e8))  # a 1e9 m scene
    assert "rooms.0.polygon" in msg and f"{MAX_COORDINATE_M:g}" in msg

    def far_room(d: dict) -> None:
        d["rooms"].append({"name": "far", "polygon": [[1000, 0], [1004, 0], [1004, 4]]})

    msg = _bad(scene, far_room)
    assert f"rooms.{len(scene['rooms'])}.polygon.0.0" in msg


def test_a_wide_scene_inside_the_coordinate_box_is_refused_by_the_span(scene) -> None:
    def wide(d: dict) -> None:
        d["rooms"].append({"name": "w", "polygon": [[-150, -150], [150, -150], [150, 150]]})

    assert "MAX_SCENE_SPAN_M" in _bad(scene, wide)


def test_too_many_objects_are_refused_and_duplicates_found_in_one_pass(scene) -> None:
    obj = {"kind": "box", "label": "box", "position": [0, 0], "size": [0.1, 0.1, 0.1]}
    many = [{**obj, "name": f"o{i}"} for i in range(MAX_ITEMS + 1)]
    assert "objects" in _bad(scene, lambda d: d.update(objects=many))
    dup = [{**obj, "name": f"o{i % 2000}"} for i in range(4000)]
    msg = _bad(scene, lambda d: d.update(objects=dup))
    assert "names must be unique" in msg and "'o0'" in msg


def test_a_non_utf8_scene_file_is_one_clear_error(tmp_path: Path, scene) -> None:
    path = tmp_path / "latin1.json"
    path.write_bytes(
        json.dumps({**scene, "name": "caf\u00e9"}, ensure_ascii=False).encode("latin-1")
    )
    with pytest.raises(SceneSpecError, match=r"not UTF-8 text \(byte 0xe9 at offset \d+\)"):
        load_scene(path)
