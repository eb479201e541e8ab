"""The scenario file format: built-in scenarios unchanged, round trips, errors with field paths."""

from __future__ import annotations

import hashlib
import json
import math
import pickle
from pathlib import Path
from typing import Any

import pytest

from optisight.errors import ConfigError, SceneSpecError
from optisight.scenarios.file_format import InlineScene, PlanScene, ScenarioFile, StartPose
from optisight.scenarios.loading import (
    ScenarioFileError,
    dump_scenario,
    export_scenarios,
    load_scenario_dir,
    load_scenario_file,
    resolve_scenario,
    scenario_document,
    scenario_problems,
)
from optisight.scenarios.scenario import Scenario, scenario_from_file
from optisight.scenarios.suites import get_scenario, get_suite
from optisight.types import Pose

GOLDEN = Path(__file__).parent / "data" / "scenario_golden.json"
"""Captured from the closure-based scenarios before they became data: per (id, seed) the sha256
of ``scene(seed).model_dump_json()``, the exact start pose and the summary; two full scenes."""

ALL = get_suite("paper24") + get_suite("smoke")


def _sha(text: str) -> str:
    return hashlib.sha256(text.encode()).hexdigest()


ADDED_SINCE_CAPTURE = {"start"}
"""SceneSpec fields added after the capture; the built-in scenes leave them unset."""


def _scene_json(s: Scenario, seed: int) -> str:
    spec = s.scene(seed)
    assert all(getattr(spec, name) is None for name in ADDED_SINCE_CAPTURE)
    return spec.model_dump_json(exclude=ADDED_SINCE_CAPTURE)


def _fingerprint(s: Scenario, seed: int) -> dict[str, Any]:
    p = s.start_pose(seed)
    return {
        "scene_sha256": _sha(_scene_json(s, seed)),
        "start_pose": [repr(p.x_m), repr(p.y_m), repr(p.yaw_rad)],
        "summary_sha256": _sha(json.dumps(s.summary(), sort_keys=True)),
    }


def test_every_built_in_scene_and_start_is_bit_identical_to_before() -> None:
    golden = json.loads(GOLDEN.read_text(encoding="utf-8"))
    got = {f"{s.id}/{seed}": _fingerprint(s, seed) for s in ALL for seed in s.seeds}
    assert len(got) == 270
    assert got == golden["scenes"]
    for key, scene in golden["full_scenes"].items():
        sid, seed = key.split("/")
        assert json.loads(_scene_json(get_scenario(sid), int(seed))) == scene


@pytest.mark.parametrize("fmt", ["json", "yaml"])
def test_exported_files_load_back_to_equal_scenarios(tmp_path: Path, fmt: str) -> None:
    paths = export_scenarios(ALL, tmp_path, fmt)
    assert [p.name for p in paths] == [f"{s.id}.{fmt}" for s in ALL]
    for s, p in zip(ALL, paths, strict=True):
        back = load_scenario_file(p)
        assert back == s and back.source == p.resolve()
        assert back.start == s.start  # exact radians, also where degrees are written
    back = load_scenario_file(tmp_path / f"exit-two-obstacles-04-v1.{fmt}")
    assert _fingerprint(back, 3) == _fingerprint(get_scenario("exit-two-obstacles-04-v1"), 3)


def test_scenarios_pickle_and_keep_their_scenes() -> None:
    for s in ALL:
        back = pickle.loads(pickle.dumps(s))
        assert back == s
        assert back.scene(7).model_dump_json() == s.scene(7).model_dump_json()
        assert back.start_pose(7) == s.start_pose(7)


def test_start_headings_are_written_in_degrees_only_when_exact() -> None:
    assert StartPose.from_pose(Pose(1.0, 2.0, math.radians(113.6))).yaw_deg == 113.6
    odd = Pose(0.0, 0.0, 0.123456789012345678)
    data = StartPose.from_pose(odd)
    assert data.pose() == odd
    with pytest.raises(ValueError, match="not both"):
        StartPose(x_m=0.0, y_m=0.0, yaw_deg=1.0, yaw_rad=1.0)


def test_an_inline_scene_runs_the_same_spec_for_every_seed(tmp_path: Path) -> None:
    base = get_scenario("smoke-single-obstacle-v1")
    data = base.to_file().model_copy(
        update={"id": "inline-box-v1", "scene": InlineScene(spec=base.scene(4))}
    )
    path = tmp_path / "inline.json"
    path.write_text(data.model_dump_json(), encoding="utf-8")
    s = load_scenario_file(path)
    assert isinstance(s.scene_source, InlineScene)
    assert s.scene(0) == s.scene(9) == base.scene(4)
    assert s.scene(0).start_room.contains(s.start_pose(2).xy)
    assert scenario_problems(path) == []


def _write(tmp_path: Path, data: Any, name: str = "s.json") -> Path:
    p = tmp_path / name
    p.write_text(json.dumps(data), encoding="utf-8")
    return p


def _doc(**changes: Any) -> dict[str, Any]:
    doc = scenario_document(get_scenario("smoke-closet-door-v1"))
    doc.update(changes)
    return doc


@pytest.mark.parametrize(
    ("changes", "problem"),
    [
        ({"format_version": 2}, "format_version: Input should be 1"),
        ({"category": "cooking"}, "category: Input should be"),
        ({"scene": {"kind": "drawing"}}, "scene: Input tag 'drawing' found using 'kind'"),
        ({"start": {"x_m": 1.0, "y_m": 1.0, "yaw_deg": 1.0, "yaw_rad": 1.0}}, "start: Value error"),
        ({"success": {"kind": "region", "polygon": [[0, 0], [1, 0]]}}, "success.polygon:"),
        ({"seeds": [1, 1]}, "seeds: Value error, seeds must be unique"),
        ({"step_budget": 0}, "step_budget: Input should be greater than 0"),
        ({"speed_m_s": 3}, "speed_m_s: Extra inputs are not permitted"),
    ],
)
def test_validation_problems_name_the_field(
    tmp_path: Path, changes: dict[str, Any], problem: str
) -> None:
    path = _write(tmp_path, _doc(**changes))
    problems = scenario_problems(path)
    assert any(p.startswith(problem) for p in problems), problems
    with pytest.raises(ScenarioFileError) as err:
        load_scenario_file(path)
    assert str(path) in str(err.value) and isinstance(err.value, ConfigError)


def test_plan_fields_are_checked_to_the_leaf(tmp_path: Path) -> None:
    doc = _doc()
    doc["scene"]["plan"]["furniture"] = [{"kind": "lamp", "position": [1, 1]}]
    doc["scene"]["plan"]["exit"]["leaf"] = "ajar"
    problems = scenario_problems(_write(tmp_path, doc))
    assert any(p.startswith("scene.plan.furniture.0.kind: Input should be") for p in problems)
    assert any(p.startswith("scene.plan.exit.leaf: Input should be") for p in problems)


def test_a_plan_that_builds_no_scene_is_a_problem(tmp_path: Path) -> None:
    doc = _doc()
    doc["scene"]["plan"]["polygon"] = [[0, 0], [1, 0], [1, 1]]
    (problem,) = scenario_problems(_write(tmp_path, doc))
    assert problem.startswith("scene.plan:") and "too short for a corridor" in problem


def test_a_file_without_format_version_is_told_to_add_it(tmp_path: Path) -> None:
    doc = _doc()
    del doc["format_version"]
    assert any("add 'format_version: 1'" in p for p in scenario_problems(_write(tmp_path, doc)))


def test_unreadable_files_give_one_clear_error(tmp_path: Path) -> None:
    latin = tmp_path / "latin.yaml"
    latin.write_bytes("title: caf\xe9\n".encode("latin-1"))
    bad_yaml = tmp_path / "bad.yaml"
    bad_yaml.write_text("id: [unclosed\n", encoding="utf-8")
    bad_json = tmp_path / "bad.json"
    bad_json.write_text("{not json", encoding="utf-8")
    cases = [
        (latin, "(file): not UTF-8 text (byte 10)"),
        (bad_yaml, "(file): not valid yaml"),
        (bad_json, "(file): not valid json"),
        (tmp_path / "missing.json", "(file): cannot read scenario file"),
        (_write(tmp_path, [1, 2]), "(top level): Input should be a valid dictionary"),
    ]
    for path, problem in cases:
        with pytest.raises(ScenarioFileError) as err:
            load_scenario_file(path)
        (got,) = err.value.problems
        assert got.startswith(problem), got
        assert str(err.value).startswith(f"invalid scenario file {path}:")


def _habitat_doc(scene: str, **extra: Any) -> dict[str, Any]:
    return {
        "format_version": 1,
        "id": "apartment-exit-03-v1",
        "category": "partial-observability",
        "title": "Leave the bedroom",
        "start": {"x_m": 1.0, "y_m": -2.0},
        "success": {"kind": "region", "polygon": [[3, -1], [4, -1], [4, 0], [3, 0]]},
        "scene": {"kind": "habitat", "scene": scene, **extra},
    }


def test_referenced_paths_stay_in_the_files_folder_unless_allowed(tmp_path: Path) -> None:
    outside = tmp_path / "elsewhere" / "apartment.glb"
    outside.parent.mkdir()
    outside.write_bytes(b"glTF")
    inside = tmp_path / "scenarios"
    (inside / "data").mkdir(parents=True)
    (inside / "data" / "apartment.glb").write_bytes(b"glTF")

    ok = _write(inside, _habitat_doc("data/apartment.glb"), "ok.json")
    s = load_scenario_file(ok)
    assert s.external is not None and s.external.scene == str(inside / "data" / "apartment.glb")
    assert s.start_pose(3) == s.start and s.success_margin_m == 0.0
    with pytest.raises(SceneSpecError, match="no SceneSpec"):
        s.scene(0)

    for ref in ("../elsewhere/apartment.glb", str(outside)):
        path = _write(inside, _habitat_doc(ref), "out.json")
        (problem,) = scenario_problems(path)
        assert problem.startswith("scene.scene: ") and "outside the allowed folder" in problem
        assert "--allow-any-path" in problem
        allowed = load_scenario_file(path, allow_outside_root=True)
        assert allowed.external is not None and allowed.external.scene == str(outside)


def test_habitat_scenes_need_a_success_region_and_no_jitter(tmp_path: Path) -> None:
    doc = _habitat_doc("a.glb")
    doc["success"] = {"kind": "exit_margin", "margin_m": 0.5}
    assert any("give success: {kind: region" in p for p in scenario_problems(_write(tmp_path, doc)))
    doc = _habitat_doc("a.glb", navmesh="a.navmesh")
    doc["start_jitter_m"] = 0.2
    assert any("must be 0" in p for p in scenario_problems(_write(tmp_path, doc)))


def test_a_folder_is_a_suite(tmp_path: Path) -> None:
    export_scenarios(get_suite("smoke"), tmp_path / "suite", "yaml")
    assert load_scenario_dir(tmp_path / "suite") == sorted(get_suite("smoke"), key=lambda s: s.id)
    dump_scenario(get_scenario("smoke-turn-around-v1"), tmp_path / "suite" / "copy.json")
    with pytest.raises(ScenarioFileError, match="'smoke-turn-around-v1' is in both"):
        load_scenario_dir(tmp_path / "suite")
    (tmp_path / "empty").mkdir()
    with pytest.raises(ScenarioFileError, match="no scenario files"):
        load_scenario_dir(tmp_path / "empty")


def test_resolve_takes_an_id_or_a_file(tmp_path: Path) -> None:
    s = get_scenario("smoke-turn-around-v1")
    assert resolve_scenario("smoke-turn-around-v1") is s
    path = dump_scenario(s, tmp_path / "turn.yaml")
    assert resolve_scenario(str(path)) == s
    with pytest.raises(ConfigError, match="did you mean: smoke-turn-around-v1"):
        resolve_scenario("smoke-turn-arround-v1")
    with pytest.raises(ScenarioFileError, match="cannot read scenario file"):
        resolve_scenario(str(tmp_path / "nope.json"))


def test_file_data_and_values_convert_both_ways() -> None:
    s = get_scenario("exit-extreme-viewpoint-04-v1")
    data = s.to_file()
    assert isinstance(data, ScenarioFile) and isinstance(data.scene, PlanScene)
    assert data.start_tilt_deg == -40.0 and data.start.yaw_deg == 80.0
    assert scenario_from_file(ScenarioFile.model_validate_json(data.model_dump_json())) == s


def test_home_scenarios_are_files_too(tmp_path: Path) -> None:
    home = get_suite("house-smoke")[0]
    back = load_scenario_file(dump_scenario(home, tmp_path / "home.json"))
    assert back == home and back.start_from_scene
    assert back.scene(3) == home.scene(3) and back.start_pose(3) == home.start_pose(3)
    assert back.scene(3) != back.scene(4)  # a new instance per seed
