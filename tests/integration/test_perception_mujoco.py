"""Grounders and door localization on real MuJoCo renders.

Tiny scenes are SceneSpec literals: a 4 x 4 m room whose north wall (y = 4) holds the thing
under test, seen from 3 m; the exit doorway is either that thing or sits in the south wall
behind the robot. Plus real paper24 scenarios and the ``optisight perceive`` command.
"""

from __future__ import annotations

import json
import math
import os

import numpy as np
import pytest

os.environ.setdefault("MUJOCO_GL", "egl")

from optisight.cli.main import main
from optisight.perception.base import DOOR_PROMPTS
from optisight.perception.depth_geometry import DepthGeometryGrounder
from optisight.perception.localization import localize_door
from optisight.perception.sim_semantic import (
    SimSemanticGrounder,
    opening_visibility,
)
from optisight.scenarios.file_format import InlineScene
from optisight.scenarios.scenario import Category, Scenario
from optisight.scenarios.spec import scene_from_dict
from optisight.sim.base import SimConfig
from optisight.types import Action, Observation, Pose

mujoco_sim = pytest.importorskip("optisight.sim.mujoco.simulator")

START = Pose(2.0, 1.0, math.pi / 2)
CONFIG = SimConfig(width=320, height=240)


def _scene(feature: str) -> dict:
    exit_north = feature == "doorway"
    north_openings = []
    if exit_north:
        north_openings.append(
            {
                "name": "exit",
                "kind": "doorway",
                "center_m": 2.0,
                "width_m": 0.9,
                "height_m": 2.1,
                "is_exit": True,
            }
        )
    elif feature == "window":
        north_openings.append(
            {
                "name": "win",
                "kind": "window",
                "center_m": 2.0,
                "width_m": 1.0,
                "height_m": 1.1,
                "sill_m": 0.9,
            }
        )
    elif feature == "closet_door":
        north_openings.append(
            {
                "name": "closet",
                "kind": "closet_door",
                "center_m": 2.0,
                "width_m": 0.9,
                "height_m": 2.05,
            }
        )
    south_openings = (
        []
        if exit_north
        else [
            {
                "name": "exit",
                "kind": "doorway",
                "center_m": 2.0,
                "width_m": 0.9,
                "height_m": 2.1,
                "is_exit": True,
            }
        ]
    )
    decor = []
    if feature in ("door_painting", "mirror"):
        decor.append(
            {
                "name": feature,
                "kind": feature,
                "wall": "north",
                "side": "left",
                "center_m": 2.0,
                "bottom_m": 0.0 if feature == "door_painting" else 0.2,
                "width_m": 0.9,
                "height_m": 2.05 if feature == "door_painting" else 1.8,
            }
        )
    y_out = 5.6 if exit_north else -1.6
    lo, hi = (4.0, y_out) if exit_north else (y_out, 0.0)
    return {
        "name": f"tiny-{feature}",
        "rooms": [
            {"name": "room", "polygon": [[0, 0], [4, 0], [4, 4], [0, 4]], "is_start": True},
            {"name": "hall", "polygon": [[0, lo], [4, lo], [4, hi], [0, hi]]},
        ],
        "walls": [
            {"name": "north", "start": [4, 4], "end": [0, 4], "openings": north_openings},
            {"name": "south", "start": [0, 0], "end": [4, 0], "openings": south_openings},
            {"name": "west", "start": [0, min(0, y_out)], "end": [0, max(4, y_out)]},
            {"name": "east", "start": [4, min(0, y_out)], "end": [4, max(4, y_out)]},
            {"name": "hall_end", "start": [0, y_out], "end": [4, y_out]},
        ],
        "decor": decor,
    }


def _observe_views(feature: str, views: list[tuple[Pose, float]]) -> list[Observation]:
    """Render the tiny scene from each ``(pose, tilt_deg)`` with one simulator."""
    spec = scene_from_dict(_scene(feature))
    scenario = Scenario(
        id=f"test-tiny-{feature.replace('_', '-')}-v1",
        category=Category.SEMANTIC_DISAMBIGUATION,
        title=feature,
        scene_source=InlineScene(spec=spec),
        start=START,
    )
    out = []
    with mujoco_sim.MujocoSimulator(scenario, CONFIG) as sim:
        for pose, tilt_deg in views:
            sim.reset(seed=0, options={"start_pose": pose})
            out.append(sim.step(Action.tilt(tilt_deg)).observation)
    return out


def _observe(feature: str, pose: Pose = START, tilt_deg: float = 0.0) -> Observation:
    return _observe_views(feature, [(pose, tilt_deg)])[0]


EXIT_CENTRE = np.array([2.0, 4.0])  # the north wall's centreline


def test_sim_semantic_finds_the_exit_with_a_correct_mask() -> None:
    obs = _observe("doorway")
    dets = SimSemanticGrounder().detect(obs, DOOR_PROMPTS)
    assert len(dets) == 1
    det = dets[0]
    gt = obs.ground_truth
    assert gt is not None and gt.instances[det.attributes["instance_id"]].is_exit
    exit_truth = next(o for o in gt.openings if o.is_exit)
    inside, visible = opening_visibility(exit_truth, obs)
    frame = gt.instance_ids == exit_truth.instance_id
    assert det.mask[visible].mean() > 0.99 and det.mask[frame].all()
    assert not (det.mask & ~inside & ~frame).any()  # nothing outside the opening and frame
    target = localize_door(det, obs)
    assert target is not None
    assert np.linalg.norm(target.center_xy - EXIT_CENTRE) <= 0.05
    assert abs(target.width_m - 0.9) <= 0.05
    assert target.normal_xy[1] > 0.99


@pytest.mark.parametrize(
    ("pose", "tilt"),
    [(START, 0.0), (Pose(1.2, 0.8, math.pi / 2 - 0.3), 0.0), (Pose(2.3, 2.0, math.pi / 2), -40.0)],
)
def test_depth_geometry_finds_and_localizes_the_doorway(pose: Pose, tilt: float) -> None:
    obs = _observe("doorway", pose, tilt)
    blind = Observation(
        obs.rgb,
        obs.depth_m,
        obs.intrinsics,
        obs.T_world_camera,
        obs.pose,
        obs.camera_tilt_rad,
        obs.camera_height_m,
        obs.time_s,
        obs.step,
    )
    dets = DepthGeometryGrounder().detect(blind, DOOR_PROMPTS)
    assert len(dets) == 1
    target = localize_door(dets[0], blind)
    assert target is not None
    assert np.linalg.norm(target.center_xy - EXIT_CENTRE) <= 0.10
    assert abs(target.width_m - 0.9) <= 0.10


@pytest.mark.parametrize("feature", ["window", "closet_door", "door_painting", "mirror"])
def test_depth_geometry_rejects_lookalikes_and_the_oracle_names_them(feature: str) -> None:
    views = [
        (START, 0.0),
        (Pose(1.6, 1.6, math.pi / 2 + 0.2), 0.0),
        (Pose(2.0, 2.2, math.pi / 2), -40.0),
    ]
    for (pose, tilt), obs in zip(views, _observe_views(feature, views), strict=True):
        assert DepthGeometryGrounder().detect(obs, DOOR_PROMPTS) == [], (feature, pose, tilt)
        assert SimSemanticGrounder().detect(obs, DOOR_PROMPTS) == []
    prompt = {
        "window": "window",
        "closet_door": "closet door",
        "door_painting": "painting",
        "mirror": "mirror",
    }[feature]
    named = SimSemanticGrounder().detect(obs, [prompt])
    assert len(named) == 1 and named[0].attributes["oracle"] is True


@pytest.mark.parametrize("grounder", [SimSemanticGrounder(), DepthGeometryGrounder()])
def test_paper24_scenario_exit_is_chosen(grounder) -> None:
    from optisight.scenarios.suites import get_scenario

    scenario = get_scenario("exit-semantic-disambiguation-01-v1")
    with mujoco_sim.MujocoSimulator(scenario, CONFIG) as sim:
        obs, _ = sim.reset(seed=0)
    targets = [localize_door(d, obs) for d in grounder.detect(obs, DOOR_PROMPTS)]
    best = max((t for t in targets if t is not None), key=lambda t: t.confidence)
    centre, normal, width = scenario.scene(0).exit_threshold()
    limit = 0.05 if grounder.is_oracle else 0.10
    assert np.linalg.norm(best.center_xy - centre) <= limit
    assert best.normal_xy @ normal > 0.99
    assert abs(best.width_m - width) <= 0.1


def test_perceive_command_writes_its_outputs(tmp_path) -> None:
    out = tmp_path / "p"
    rc = main(
        [
            "perceive",
            "--scenario",
            "exit-semantic-disambiguation-01-v1",
            "--grounder",
            "sim-semantic",
            "--width",
            "160",
            "--height",
            "120",
            "--out",
            str(out),
        ]
    )
    assert rc == 0
    for name in ("overlay.png", "overlay_scan.png", "topdown.png"):
        assert (out / name).stat().st_size > 1000
    data = json.loads((out / "detections.json").read_text())
    assert data["oracle"] is True and data["scenario"] == "exit-semantic-disambiguation-01-v1"
    assert data["target"] is not None and data["evaluation"]["target_center_error_m"] < 0.15
    assert any(d["role"] == "door" for d in data["detections"])
    from PIL import Image

    overlay = np.asarray(Image.open(out / "overlay.png"))
    assert overlay.shape == (120, 160, 3) and overlay.std() > 10
