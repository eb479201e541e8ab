"""The sim-semantic ORACLE grounder on exact ray-cast scenes."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from matplotlib.path import Path

from optisight.errors import ConfigError, PerceptionError
from optisight.geometry.camera import world_to_pixel
from optisight.perception.base import DOOR_PROMPTS, make_grounder
from optisight.perception.sim_semantic import SimSemanticConfig, SimSemanticGrounder
from optisight.types import InstanceInfo, Pose, SemanticClass

POSE = Pose(0.2, 0.4, math.pi / 2 + 0.1)


def expected_opening_pixels(obs, corners) -> np.ndarray:
    """Pixels inside the projected quad whose depth reaches the quad plane (independent check)."""
    k = obs.intrinsics
    uv, behind = world_to_pixel(k, obs.T_world_camera, corners)
    assert not behind.any()
    vs, us = np.mgrid[0 : k.height, 0 : k.width]
    inside = Path(uv).contains_points(np.c_[us.ravel(), vs.ravel()]).reshape(us.shape)
    # z-depth of the quad plane (y = const) along each pixel ray
    y_plane = corners[0, 1]
    d = np.stack([(us - k.cx) / k.fx, (vs - k.cy) / k.fy, np.ones_like(us, float)], -1)
    d = d @ obs.T_world_camera[:3, :3].T
    t = (y_plane - obs.T_world_camera[1, 3]) / d[..., 1]
    return inside & (obs.depth_m >= t - 0.05)


def test_noise_free_oracle_finds_the_exit_with_the_right_mask(synth) -> None:
    scene = synth.doorway()
    obs = synth.observe(scene, POSE)
    dets = SimSemanticGrounder().detect(obs, DOOR_PROMPTS)
    assert len(dets) == 1
    det = dets[0]
    assert det.label == "doorway"
    assert det.attributes["oracle"] is True and "oracle" in det.source
    assert det.attributes["instance_id"] == synth.OPENING_ID
    frame = obs.ground_truth.instance_ids == synth.OPENING_ID
    opening = expected_opening_pixels(obs, scene.openings[0].corners_world)
    expected = frame | opening
    iou = (det.mask & expected).sum() / (det.mask | expected).sum()
    assert iou > 0.97
    # the mask sees through the opening: most of its pixels are far beyond the wall
    assert np.mean(obs.depth_m[det.mask & ~frame] > 3.5) > 0.8
    x0, y0, x1, y1 = det.box_xyxy
    rows, cols = np.nonzero(det.mask)
    assert (x0, y0, x1, y1) == (cols.min(), rows.min(), cols.max() + 1, rows.max() + 1)


def test_prompts_map_to_classes_and_labels(synth) -> None:
    scene = synth.doorway()
    scene.add((-1.2, 1.8, 0.0), (-0.8, 2.2, 0.45), 10)
    scene.instances[10] = InstanceInfo(10, "chair_1", "chair", SemanticClass.FURNITURE)
    scene.add((0.8, 1.6, 0.0), (1.6, 2.2, 0.75), 11)
    scene.instances[11] = InstanceInfo(11, "table_1", "coffee table", SemanticClass.FURNITURE)
    obs = synth.observe(scene, Pose(0.0, 0.0, math.pi / 2))
    g = SimSemanticGrounder()
    assert [d.attributes["instance_name"] for d in g.detect(obs, ["chair"])] == ["chair_1"]
    assert [d.attributes["instance_name"] for d in g.detect(obs, ["table"])] == ["table_1"]
    names = {d.attributes["instance_name"] for d in g.detect(obs, ["obstacle"])}
    assert names == {"chair_1", "table_1"}
    assert g.detect(obs, ["window", "mirror"]) == []
    both = g.detect(obs, ["exit", "furniture"])
    assert {d.label for d in both} == {"exit", "furniture"}


def test_a_closet_door_is_not_a_doorway_unless_confused(synth) -> None:
    obs = synth.observe(synth.panel("closet_door"), POSE)
    assert SimSemanticGrounder().detect(obs, DOOR_PROMPTS) == []
    closet = SimSemanticGrounder().detect(obs, ["closet door"])
    assert len(closet) == 1 and closet[0].attributes["semantic_class"] == "closet_door"
    confused = SimSemanticGrounder(closet_confusion_rate=1.0).detect(obs, DOOR_PROMPTS)
    assert len(confused) == 1
    assert confused[0].attributes["noise"] == ["closet_confusion"]
    assert confused[0].attributes["semantic_class"] == "doorway"


def test_noise_is_seeded_and_reproducible(synth) -> None:
    obs = synth.observe(synth.doorway(), POSE)
    cfg = SimSemanticConfig(
        miss_rate=0.3, false_positive_rate=0.5, mask_erode_dilate_px=3, score_jitter=0.1, seed=7
    )

    def run(config: SimSemanticConfig) -> list[tuple]:
        g = SimSemanticGrounder(config)
        return [
            tuple(
                (d.attributes["instance_id"], d.score, d.box_xyxy, int(d.mask.sum()))
                for d in g.detect(obs, DOOR_PROMPTS)
            )
            for _ in range(12)
        ]

    a, b = run(cfg), run(cfg)
    assert a == b
    assert a != run(dataclasses.replace(cfg, seed=8))
    door_sizes = {n for call in a for (iid, _, _, n) in call if iid == synth.OPENING_ID}
    assert len(door_sizes) > 2  # masks eroded and dilated by different amounts
    assert any(all(iid != synth.OPENING_ID for iid, *_ in call) for call in a)  # misses
    assert any(iid == -1 for call in a for iid, *_ in call)  # false positives


def test_noise_extremes(synth) -> None:
    obs = synth.observe(synth.doorway(), POSE)
    assert SimSemanticGrounder(miss_rate=1.0).detect(obs, DOOR_PROMPTS) == []
    fp = SimSemanticGrounder(miss_rate=1.0, false_positive_rate=1.0).detect(obs, ["exit"])
    assert len(fp) == 1 and fp[0].attributes["noise"] == ["false_positive"]
    assert fp[0].label == "exit" and fp[0].mask.sum() > 0
    g = SimSemanticGrounder(seed=3)
    g.detect(obs, DOOR_PROMPTS)
    g.reset()
    assert (
        g.detect(obs, DOOR_PROMPTS)[0].score
        == SimSemanticGrounder(seed=3).detect(obs, DOOR_PROMPTS)[0].score
    )


def test_needs_ground_truth_and_validates_config(synth) -> None:
    obs = dataclasses.replace(synth.observe(synth.doorway(), POSE), ground_truth=None)
    with pytest.raises(PerceptionError, match="ground_truth"):
        SimSemanticGrounder().detect(obs, DOOR_PROMPTS)
    with pytest.raises(ConfigError, match="miss_rate"):
        SimSemanticGrounder(miss_rate=1.5)
    with pytest.raises(ConfigError, match="valid options"):
        SimSemanticGrounder(no_such_option=1)
    g = make_grounder("sim-semantic", seed=2)
    assert g.is_oracle and g.name == "sim-semantic"
