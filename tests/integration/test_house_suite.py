"""The house suites: every house24 seed is a valid, varied home; MuJoCo compiles and renders
them (real rendering), and ``optisight scenarios render`` draws a multi-room instance."""

from __future__ import annotations

import os
from collections import Counter
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

os.environ.setdefault("MUJOCO_GL", "egl")

from optisight.cli.main import main
from optisight.scenarios.file_format import HomeScene
from optisight.scenarios.homes.recipe import HomeRecipe
from optisight.scenarios.homes.suite import HOUSE24_RECIPES
from optisight.scenarios.homes.validate import check_home
from optisight.scenarios.scenario import SCENARIO_ID_RE, Category
from optisight.scenarios.suites import get_suite
from optisight.sim.base import SimConfig
from optisight.sim.oracle import Oracle
from optisight.types import SemanticClass

HOUSE24 = get_suite("house24")


def _recipe(scenario) -> HomeRecipe:
    assert isinstance(scenario.scene_source, HomeScene)
    return scenario.scene_source.recipe


RECIPE = {s.id: _recipe(s) for s in HOUSE24 + get_suite("house-smoke")}


def test_validator_thresholds_are_the_robot_and_camera_of_the_simulator() -> None:
    from optisight.scenarios.homes import validate

    config = SimConfig()
    assert config.robot_radius_m == pytest.approx(validate.ROBOT_RADIUS_M)
    assert config.hfov_deg == pytest.approx(validate.HFOV_DEG)


def test_house24_and_smoke_have_versioned_ids_and_cover_every_category() -> None:
    ids = [s.id for s in HOUSE24]
    assert len(set(ids)) == 24 and all(SCENARIO_ID_RE.match(i) for i in ids)
    assert Counter(s.category for s in HOUSE24) == {c: 4 for c in Category}
    smoke = get_suite("house-smoke")
    assert Counter(s.category for s in smoke) == {c: 1 for c in Category}
    rooms = Counter((r.category, r.room_type) for r in HOUSE24_RECIPES)
    assert all(n == 1 for n in rooms.values())  # four room types per category


@pytest.mark.slow
@pytest.mark.parametrize("scenario", HOUSE24, ids=[s.id for s in HOUSE24])
def test_every_seed_is_a_valid_home_and_seeds_differ(scenario) -> None:
    recipe = RECIPE[scenario.id]
    layouts = set()
    for seed in scenario.seeds:
        spec = scenario.scene(seed)
        assert check_home(spec, recipe) == [], seed
        oracle = Oracle(spec, success_margin_m=scenario.success_margin_m)
        pose = scenario.start_pose(seed)
        assert oracle.clearance_m(pose.xy) >= oracle.robot_radius_m + 0.02, seed
        assert spec.start_room.contains(pose.xy), seed
        assert np.isfinite(oracle.geodesic_distance_m(pose.xy)), seed
        wall, _ = spec.exit
        size = tuple(np.round(np.ptp(np.asarray(spec.start_room.polygon), axis=0), 2))
        layouts.add((wall.name, size))
    assert len(layouts) == len(scenario.seeds)  # a new layout for every seed
    assert len({w for w, _ in layouts}) >= 2  # the way out moves between walls


def _one_per_category() -> list:
    return [next(s for s in HOUSE24 if s.category == c) for c in Category]


@pytest.mark.parametrize("scenario", _one_per_category(), ids=lambda s: s.id)
def test_mujoco_compiles_and_renders_the_first_view(scenario) -> None:
    from optisight.sim.mujoco import MujocoSimulator

    sim = MujocoSimulator(scenario, SimConfig(width=160, height=120))
    try:
        obs, _ = sim.reset(seed=2)
    finally:
        sim.close()
    assert obs.rgb.shape == (120, 160, 3) and obs.rgb.std() > 5.0
    finite = np.isfinite(obs.depth_m) & (obs.depth_m > 0)
    assert finite.mean() > 0.95 and float(obs.depth_m[finite].max()) < 15.0
    gt = obs.ground_truth
    assert gt is not None
    seen = {gt.instances[i].semantic_class for i in np.unique(gt.instance_ids) if i >= 0}
    assert any(i.is_exit for i in gt.instances.values())
    classes = {i.semantic_class for i in gt.instances.values()}
    assert SemanticClass.FURNITURE in classes
    recipe = RECIPE[scenario.id]
    if recipe.viewpoint == "wall_close":  # the wall (or a painting on it) fills the view
        centre = obs.depth_m[40:80, 50:110]
        assert float(np.median(centre)) < 0.6
    else:
        assert SemanticClass.WALL in seen
    if recipe.start_view == "mirror":
        assert SemanticClass.MIRROR in seen
    if recipe.category == "semantic-disambiguation":
        assert SemanticClass.DOORWAY in seen


def test_glass_door_and_partition_are_in_view_and_solid() -> None:
    from optisight.sim.mujoco import MujocoSimulator

    for sid in ("house-reflective-surface-02-v1", "house-reflective-surface-03-v1"):
        scenario = next(s for s in HOUSE24 if s.id == sid)
        spec = scenario.scene(0)
        assert spec.glass
        sim = MujocoSimulator(scenario, SimConfig(width=160, height=120))
        try:
            obs, _ = sim.reset(seed=0)
        finally:
            sim.close()
        gt = obs.ground_truth
        assert gt is not None
        seen = {gt.instances[i].semantic_class for i in np.unique(gt.instance_ids) if i >= 0}
        assert SemanticClass.GLASS in seen, sid
        oracle = Oracle(spec)
        mid = np.mean([spec.glass[-1].start, spec.glass[-1].end], axis=0)
        assert not oracle.is_free(mid)  # glass blocks the robot


def test_cli_renders_a_multi_room_home(tmp_path: Path) -> None:
    out = tmp_path / "render"
    sid = "house-semantic-disambiguation-01-v1"
    assert (
        main(
            [
                "scenarios",
                "render",
                sid,
                "--seed",
                "1",
                "--out",
                str(out),
                "--width",
                "160",
                "--height",
                "120",
            ]
        )
        == 0
    )
    for name in ("topdown.png", "rgb.png", "depth.png"):
        img = np.asarray(Image.open(out / name))
        assert img.size > 0 and img.std() > 1.0, name
