"""The built-in suites: ids, categories, every seed solvable; the scenarios and info CLIs."""

from __future__ import annotations

import json
import math
from collections import Counter
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from optisight.cli.main import main
from optisight.errors import ConfigError
from optisight.scenarios.footprint import points_in_polygon
from optisight.scenarios.scenario import SCENARIO_ID_RE, Category
from optisight.scenarios.suites import SUITES, all_scenarios, get_scenario, get_suite
from optisight.sim.oracle import Oracle

PAPER24 = get_suite("paper24")
SOLVABLE = PAPER24 + get_suite("smoke")


def test_paper24_has_four_unique_versioned_scenarios_per_category() -> None:
    ids = [s.id for s in PAPER24]
    assert len(ids) == 24 and len(set(ids)) == 24
    assert all(SCENARIO_ID_RE.match(i) and i.endswith("-v1") for i in ids)
    assert Counter(s.category for s in PAPER24) == {c: 4 for c in Category}
    for s in PAPER24:
        assert s.id.startswith(f"exit-{s.category.value}-")
        assert "\n" not in s.title and len(s.title) <= 80
        assert len(s.description) > 40
        assert s.seeds == tuple(range(10))
    assert len(set(all_scenarios())) == sum(len(get_suite(name)) for name in SUITES)


def test_suite_specs_stay_in_the_designed_ranges() -> None:
    for s in PAPER24 + get_suite("smoke"):
        spec = s.scene(0)
        wall, door = spec.exit
        assert 0.8 <= door.width_m <= 1.2 and 2.0 <= door.height_m <= 2.2, s.id
        poly = np.asarray(spec.start_room.polygon)
        w, d = poly.max(axis=0) - poly.min(axis=0)
        assert min(w, d) >= 3.0 and max(w, d) <= 8.0, s.id
        corridor = next(r for r in spec.rooms if not r.is_start)
        cp = np.asarray(corridor.polygon)
        extent = cp.max(axis=0) - cp.min(axis=0)
        # clear corridor: at least 1.4 m wide and 1.5 m deep (centreline minus a wall)
        assert min(extent) - wall.thickness_m >= 1.4 and max(extent) >= 1.5, s.id


def test_extreme_viewpoint_starts() -> None:
    facing = get_scenario("exit-extreme-viewpoint-01-v1")
    oracle = Oracle(facing.scene(0))
    assert oracle.clearance_m(facing.start.xy) == pytest.approx(0.4, abs=1e-6)
    far = get_scenario("exit-extreme-viewpoint-03-v1")
    centre, _, _ = far.scene(0).exit_threshold()
    assert 7.0 <= float(np.linalg.norm(centre - far.start.xy)) <= 8.0
    assert get_scenario("exit-extreme-viewpoint-04-v1").start_tilt_deg < 0


@pytest.mark.parametrize("scenario", SOLVABLE, ids=[s.id for s in SOLVABLE])
def test_every_seed_is_collision_free_and_solvable_only_through_the_exit(scenario) -> None:
    for seed in scenario.seeds:
        spec = scenario.scene(seed)
        oracle = Oracle(spec, success_margin_m=scenario.success_margin_m)
        pose = scenario.start_pose(seed)
        assert oracle.clearance_m(pose.xy) >= oracle.robot_radius_m, (seed, pose)
        assert points_in_polygon([pose.xy], spec.start_room.polygon)[0]
        assert oracle.clearance_m(scenario.start.xy) >= 0.3  # nominal start off the walls
        assert math.isfinite(oracle.geodesic_distance_m(pose.xy)), (seed, pose)
        assert not oracle.reachable(pose.xy, seal_exit=True), (seed, pose)
        # the agent keeps 0.5 m from furniture and ~0.07 m from walls: a route must remain
        assert oracle.reachable(pose.xy, object_margin_m=0.5, structure_margin_m=0.07), seed
    poses = {scenario.start_pose(s) for s in scenario.seeds}
    assert len(poses) == len(scenario.seeds)  # each seed perturbs the start differently


def test_scenes_are_reproducible_from_id_and_seed() -> None:
    from optisight.scenarios.generators import build_scene
    from optisight.scenarios.scenario import episode_rng

    s = get_scenario("exit-two-obstacles-01-v1")
    fresh = build_scene(s.scene_source.plan, episode_rng(s.id, 4, "scene"))  # no scene cache
    assert fresh == s.scene(4)
    positions = {s.scene(seed).objects[0].position for seed in s.seeds}
    assert len(positions) == len(s.seeds)  # the furniture jitter differs per seed


def test_unknown_names_list_the_valid_ones() -> None:
    with pytest.raises(ConfigError, match="paper24"):
        get_suite("paper25")
    with pytest.raises(ConfigError, match="exit-single-obstacle-01-v1"):
        get_scenario("exit-single-obstacle-01-v2")
    assert set(SUITES) == {"paper24", "smoke", "house24", "house-smoke"}


def test_cli_list_json(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["scenarios", "list", "--suite", "paper24", "--format", "json"]) == 0
    rows = json.loads(capsys.readouterr().out)
    assert [r["id"] for r in rows] == [s.id for s in PAPER24]
    assert {"id", "category", "title", "seeds"} <= set(rows[0])
    assert rows[0]["seeds"] == list(range(10))
    assert main(["scenarios", "list", "--suite", "smoke"]) == 0
    assert "smoke-turn-around-v1" in capsys.readouterr().out
    assert main(["scenarios", "list", "--suite", "nope"]) == 2


def _image(path: Path) -> np.ndarray:
    return np.asarray(Image.open(path).convert("RGB"))


def test_cli_render_writes_real_images(tmp_path: Path) -> None:
    out = tmp_path / "r"
    code = main(
        [
            "scenarios",
            "render",
            "smoke-closet-door-v1",
            "--seed",
            "3",
            "--out",
            str(out),
            "--width",
            "96",
            "--height",
            "72",
        ]
    )
    assert code == 0
    rgb = _image(out / "rgb.png")
    assert rgb.shape == (72, 96, 3) and rgb.std() > 5
    for name in ("depth.png", "semantic.png", "topdown.png"):
        img = _image(out / name)
        assert img.shape[0] >= 72 and img.shape[1] >= 96 and img.std() > 5, name
    meta = json.loads((out / "scenario.json").read_text())
    assert meta["scenario_id"] == "smoke-closet-door-v1" and meta["seed"] == 3
    assert meta["config"]["width"] == 96 and meta["config"]["height"] == 72
    expected = get_scenario("smoke-closet-door-v1").start_pose(3)
    assert meta["start_pose"] == pytest.approx(expected.to_dict())


def test_cli_render_suite_topdown_only(tmp_path: Path) -> None:
    assert (
        main(["scenarios", "render", "--suite", "smoke", "--out", str(tmp_path), "--no-sim"]) == 0
    )
    for s in get_suite("smoke"):
        assert _image(tmp_path / s.id / "topdown.png").std() > 5
        assert not (tmp_path / s.id / "rgb.png").exists()
    assert main(["scenarios", "render", "--out", str(tmp_path)]) == 2  # neither ID nor --suite


def test_cli_info_json(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["info", "--format", "json"]) == 0
    info = json.loads(capsys.readouterr().out)
    import mujoco

    assert info["mujoco"] == mujoco.__version__ and info["optisight"]
    assert set(info["extras"]) == {"server", "ray", "habitat", "gym", "viz"}
    assert info["modules"]["habitat_sim"]["installed"] in (True, False)
    assert info["renderer"]["ok"] in (True, False)
