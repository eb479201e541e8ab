"""External Habitat scenario files: validation, path resolution and clear errors."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import pytest

from optisight.errors import SceneSpecError
from optisight.scenarios.scenario import Category
from optisight.sim.habitat.external import (
    load_scenario_file,
    scenario_from_dict,
    semantic_class_for_label,
)
from optisight.types import Pose, SemanticClass


def _data(**overrides: Any) -> dict[str, Any]:
    data: dict[str, Any] = {
        "id": "apartment-exit-01-v1",
        "category": "partial-observability",
        "title": "Leave the bedroom",
        "habitat": {"scene": "scenes/apartment_1.glb"},
        "start": {"x_m": 1.0, "y_m": -2.0, "yaw_rad": 0.5},
        "exit_region": [[3.0, -1.0], [4.0, -1.0], [4.0, 0.0], [3.0, 0.0]],
        "step_budget": 300,
    }
    data.update(overrides)
    return data


def _write(tmp_path: Path, data: Any, name: str = "scenario.json") -> Path:
    (tmp_path / "scenes").mkdir(exist_ok=True)
    (tmp_path / "scenes" / "apartment_1.glb").write_bytes(b"glTF")
    p = tmp_path / name
    p.write_text(json.dumps(data) if name.endswith(".json") else data)
    return p


def test_a_valid_file_loads_with_paths_resolved(tmp_path: Path) -> None:
    s = load_scenario_file(_write(tmp_path, _data()))
    assert s.id == "apartment-exit-01-v1" and s.category is Category.PARTIAL_OBSERVABILITY
    assert s.external is not None
    assert Path(s.external.scene) == (tmp_path / "scenes" / "apartment_1.glb").resolve()
    assert s.start == Pose(1.0, -2.0, 0.5) and s.start_pose(7) == s.start
    assert s.step_budget == 300 and s.instruction == "Get out of the room"
    assert s.is_success((3.5, -0.5)) and not s.is_success((1.0, -2.0))
    assert s.source == (tmp_path / "scenario.json").resolve()
    assert s.summary()["habitat_scene"] == s.external.scene
    with pytest.raises(SceneSpecError, match="no SceneSpec"):
        s.scene(0)


def test_yaml_files_load_too(tmp_path: Path) -> None:
    text = (
        "id: apartment-exit-02-v1\ncategory: single-obstacle\ntitle: t\n"
        "habitat: {scene: scenes/apartment_1.glb, floor_height_m: 0.1}\n"
        "start: {x_m: 0, y_m: 0}\nexit_region: [[0, 1], [1, 1], [1, 2]]\n"
    )
    s = load_scenario_file(_write(tmp_path, text, "scenario.yaml"))
    assert s.external.floor_height_m == pytest.approx(0.1) and s.start.yaw_rad == 0.0


def test_built_in_scenarios_say_they_are_not_external() -> None:
    from optisight.scenarios.suites import get_scenario

    assert get_scenario("smoke-turn-around-v1").external is None


@pytest.mark.parametrize(
    ("change", "field"),
    [
        ({"start": {"x_m": "left", "y_m": 0.0}}, "start.x_m"),
        ({"step_budget": "many"}, "step_budget"),
        ({"category": "cooking"}, "category"),
        ({"start": None}, "start"),
        ({"speed": 3}, "speed"),
        ({"habitat": {"scene": "scenes/apartment_1.glb", "up": [0, 1, 0]}}, "habitat.up"),
        ({"exit_region": [[0, 0], [1, 1]]}, "exit_region"),
        ({"exit_region": [[0, 0], [1, 1], [2, 2]]}, "exit_region"),
        ({"id": "Apartment_Exit"}, "id"),
    ],
)
def test_malformed_fields_are_named(tmp_path: Path, change: dict[str, Any], field: str) -> None:
    with pytest.raises(SceneSpecError) as err:
        load_scenario_file(_write(tmp_path, _data(**change)))
    assert f"  {field}:" in str(err.value)


def test_missing_start_is_named(tmp_path: Path) -> None:
    data = _data()
    del data["start"]
    with pytest.raises(SceneSpecError, match=r"start: Field required"):
        load_scenario_file(_write(tmp_path, data))


def test_missing_scene_file_names_the_resolved_path(tmp_path: Path) -> None:
    p = _write(tmp_path, _data(habitat={"scene": "scenes/van-gogh-room.glb"}))
    with pytest.raises(SceneSpecError) as err:
        load_scenario_file(p)
    msg = str(err.value)
    assert "\n  habitat.scene: scene file not found" in msg
    assert str(tmp_path / "scenes" / "van-gogh-room.glb") in msg


def test_missing_navmesh_and_dataset_config_are_reported(tmp_path: Path) -> None:
    p = _write(tmp_path, _data(habitat={"scene": "scenes/apartment_1.glb", "navmesh": "x.navmesh"}))
    with pytest.raises(SceneSpecError, match=r"\n  habitat\.navmesh: navmesh not found"):
        load_scenario_file(p)
    p = _write(tmp_path, _data(habitat={"scene": "102343992", "scene_dataset_config": "d.json"}))
    with pytest.raises(SceneSpecError, match=r"\n  habitat\.scene_dataset_config: .* not found"):
        load_scenario_file(p)


def test_a_dataset_scene_handle_needs_no_file(tmp_path: Path) -> None:
    (tmp_path / "hssd.scene_dataset_config.json").write_text("{}")
    habitat = {"scene": "102343992", "scene_dataset_config": "hssd.scene_dataset_config.json"}
    s = scenario_from_dict(_data(habitat=habitat), tmp_path)
    assert s.external.scene == "102343992"
    assert s.external.scene_dataset_config == str(tmp_path / "hssd.scene_dataset_config.json")
    with pytest.raises(SceneSpecError, match=r"habitat\.scene: scene file not found"):
        scenario_from_dict(_data(habitat={"scene": "102343992"}), tmp_path)


def test_unreadable_and_unparsable_files(tmp_path: Path) -> None:
    with pytest.raises(SceneSpecError, match="cannot read scenario file"):
        load_scenario_file(tmp_path / "nope.json")
    bad = tmp_path / "bad.json"
    bad.write_text("{not json")
    with pytest.raises(SceneSpecError, match="not valid json"):
        load_scenario_file(bad)
    with pytest.raises(SceneSpecError, match=r"\(top level\)"):
        load_scenario_file(_write(tmp_path, [1, 2, 3]))


@pytest.mark.parametrize(
    ("label", "cls"),
    [
        ("door frame", SemanticClass.DOORWAY),
        ("window", SemanticClass.WINDOW),
        ("wall", SemanticClass.WALL),
        ("floor lamp", SemanticClass.LIGHT),
        ("rug", SemanticClass.FLOOR),
        ("picture", SemanticClass.PAINTING),
        ("mirror", SemanticClass.MIRROR),
        ("mattress", SemanticClass.FURNITURE),
        ("Unknown", SemanticClass.OTHER),
    ],
)
def test_dataset_labels_map_to_coarse_classes(label: str, cls: SemanticClass) -> None:
    assert semantic_class_for_label(label) is cls
