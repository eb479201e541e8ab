"""The Habitat-Sim backend itself (needs habitat_sim and a headless GL context)."""

from __future__ import annotations

import json
import math
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from optisight.scenarios.spec import SceneSpec
from optisight.sim.base import SimConfig
from optisight.types import Action, Pose

pytestmark = pytest.mark.habitat

SMALL = SimConfig(width=160, height=120)


@pytest.fixture
def habitat_sim() -> Any:
    return pytest.importorskip(
        "habitat_sim", reason="habitat_sim is not installed (conda only; see docs/habitat.md)"
    )


@pytest.fixture
def make_sim(
    habitat_sim: Any,
    tmp_path: Path,
    make_spec: Callable[..., SceneSpec],
    make_scenario: Callable[..., Any],
) -> Any:
    from optisight.sim.habitat import HabitatConfig, HabitatSimulator

    made: list[Any] = []

    def make(scenario: Any = None, config: SimConfig = SMALL) -> Any:
        sim = HabitatSimulator(
            scenario or make_scenario(make_spec()),
            config,
            HabitatConfig(cache_dir=str(tmp_path / "cache")),
        )
        made.append(sim)
        return sim

    yield make
    for sim in made:
        sim.close()


def test_check_simulator_passes(make_sim: Any) -> None:
    from optisight.sim.check import check_simulator

    check_simulator(make_sim())


def test_frames_depth_and_semantics_agree_with_the_scene(
    make_sim: Any, make_spec: Callable[..., SceneSpec], make_scenario: Callable[..., Any]
) -> None:
    # facing +x from (1.5, 2.2): the optical axis hits the wall at x = 4 (face at 3.94 m). The
    # camera is 1.25 m up and the vertical FOV 63.4 deg, so the lowest image row meets the floor
    # 1.25 / tan(31.7 deg) = 2.02 m ahead: the wall is 2.44 m away, so the floor shows below it.
    sim = make_sim(make_scenario(make_spec(), Pose(1.5, 2.2, 0.0)))
    obs, _ = sim.reset(seed=0)
    h, w = obs.depth_m.shape
    assert obs.depth_m[h // 2, w // 2] == pytest.approx(3.94 - 1.5, abs=0.02)
    gt = obs.ground_truth
    assert gt is not None
    centre = int(gt.instance_ids[h // 2, w // 2])
    assert gt.instances[centre].name == "mid"
    floor_ids = {i for i, info in gt.instances.items() if info.label == "floor"}
    assert set(np.unique(gt.instance_ids[-3:, :]).tolist()) & floor_ids  # floor at the bottom
    assert any(o.is_exit for o in gt.openings)
    # Scan tilt: the floor fills more of the view, the axis points 40 deg down
    res = sim.step(Action.tilt(-40.0))
    assert res.observation.T_world_camera[2, 2] == pytest.approx(-math.sin(math.radians(40)))
    down = res.observation.ground_truth.instance_ids
    assert np.isin(down, list(floor_ids)).mean() > np.isin(gt.instance_ids, list(floor_ids)).mean()


def test_walking_into_a_wall_collides(
    make_sim: Any, make_spec: Callable[..., SceneSpec], make_scenario: Callable[..., Any]
) -> None:
    sim = make_sim(make_scenario(make_spec(), Pose(0.5, 2.0, math.pi)))
    sim.reset(seed=0)
    collided = [sim.step(Action.forward(0.25)).collided for _ in range(4)]
    assert collided[-1] and sim.collision_count >= 1
    assert sim.pose.x_m >= 0.06 + 0.18 - 0.02  # stayed out of the west wall


def test_navmesh_oracle_on_an_exported_scene_used_as_external(
    make_sim: Any, tmp_path: Path, make_spec: Callable[..., SceneSpec]
) -> None:
    from optisight.sim.habitat.export import export_scene
    from optisight.sim.habitat.external import load_scenario_file

    exp = export_scene(make_spec(), tmp_path / "scene")
    path = tmp_path / "external.json"
    path.write_text(
        json.dumps(
            {
                "id": "exported-as-external-v1",
                "category": "single-obstacle",
                "title": "t",
                "habitat": {"scene": f"scene/{exp.glb.name}", "floor_height_m": 0.0},
                "start": {"x_m": 3.0, "y_m": 2.0, "yaw_rad": 0.0},
                "exit_region": [[4.5, 1.0], [5.0, 1.0], [5.0, 2.0], [4.5, 2.0]],
            }
        )
    )
    sim = make_sim(load_scenario_file(path))
    obs, _ = sim.reset(seed=0)
    assert obs.pose == Pose(3.0, 2.0, 0.0)
    oracle = sim.navmesh_oracle()
    d = oracle.geodesic_distance_m((3.0, 2.0))
    assert 1.5 - 1e-6 <= d < 4.0
    assert oracle.is_success((4.7, 1.5)) and oracle.geodesic_distance_m((4.7, 1.5)) == 0.0
    path_xy = oracle.shortest_path((3.0, 2.0))
    assert len(path_xy) >= 2 and oracle.is_success(path_xy[-1])
    # (2.8, 2.2) is inside the navmesh eroded by the 0.18 m robot radius; its nearest obstacle
    # is the table's corner (2.6, 1.85). The navmesh is voxelised at 0.05 m.
    assert oracle.clearance_m((2.8, 2.2)) == pytest.approx(math.hypot(0.2, 0.35), abs=0.06)
    # the open leaf's tip passes 0.22 m from the start: off the eroded navmesh, no clearance
    assert oracle.clearance_m((3.0, 2.0)) == 0.0


def test_rgb_shows_the_textures_at_mujoco_like_brightness(
    make_sim: Any, make_spec: Callable[..., SceneSpec], make_scenario: Callable[..., Any]
) -> None:
    from optisight.scenarios.materials import texture
    from optisight.sim.habitat.primitives import BAKED_LIGHT

    sim = make_sim(make_scenario(make_spec(), Pose(1.5, 2.2, 0.0)))
    obs, _ = sim.reset(seed=0)
    gt = obs.ground_truth
    assert gt is not None
    ids = {info.name: i for i, info in gt.instances.items()}
    wall = obs.rgb[gt.instance_ids == ids["mid"]].astype(float)
    floor = obs.rgb[gt.instance_ids == ids["start_floor"]].astype(float)
    assert len(wall) > 500 and len(floor) > 200
    # unlit: the texture's colours times the baked brightness of walls / floors (not ~10 %)
    for pixels, material, facing in ((wall, "paint_beige", "side"), (floor, "wood_floor", "up")):
        expected = texture(material).reshape(-1, 3).mean(axis=0) * BAKED_LIGHT[facing]
        assert np.allclose(pixels.mean(axis=0), expected, rtol=0.12), material
    # textured, not flat: the wood planks vary far more than the matte paint
    assert floor.std(axis=0).mean() > 3 * wall.std(axis=0).mean() > 0


def test_the_renderer_probe_is_remembered_for_workers(make_sim: Any) -> None:
    import os

    from optisight.sim.habitat.renderer import PROBED_ENV

    make_sim().reset(seed=0)  # default device: -1 (no CUDA device needed)
    assert "-1" in os.environ[PROBED_ENV].split(",")


def test_habitat_version_is_the_installed_one(habitat_sim: Any) -> None:
    from optisight.sim.habitat import habitat_version

    assert habitat_version() == habitat_sim.__version__
