"""Door localization (RANSAC plane on frame pixels) and multi-view fusion."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from optisight.errors import PerceptionError
from optisight.perception.base import DOOR_PROMPTS
from optisight.perception.depth_geometry import DepthGeometryGrounder
from optisight.perception.localization import (
    DoorTarget,
    LocalizationConfig,
    fit_wall_line,
    fuse_door_targets,
    localize_door,
)
from optisight.perception.sim_semantic import SimSemanticGrounder
from optisight.types import Detection, Pose

VIEWS = [
    (Pose(0.0, 0.0, math.pi / 2), 0.0),
    (Pose(0.6, 0.2, math.pi / 2 + 0.35), 0.0),
    (Pose(-0.5, 0.9, math.pi / 2 - 0.2), 0.0),
    (Pose(0.0, 1.0, math.pi / 2), -40.0),
]


def true_centre(synth) -> np.ndarray:
    """The threshold centre: middle of the clear opening, in the wall's mid-plane."""
    return np.array([0.0, synth.WALL_Y + synth.WALL_T / 2])


@pytest.mark.parametrize(("pose", "tilt"), VIEWS)
def test_sim_semantic_detection_localizes_within_5cm(synth, pose, tilt) -> None:
    obs = synth.observe(synth.doorway(), pose, tilt)
    det = SimSemanticGrounder().detect(obs, DOOR_PROMPTS)[0]
    target = localize_door(det, obs)
    assert target is not None
    assert np.linalg.norm(target.center_xy - true_centre(synth)) <= 0.05
    assert np.allclose(target.normal_xy, [0.0, 1.0], atol=0.02)  # through, away from robot
    assert np.allclose(target.goal_xy, target.center_xy + 0.5 * target.normal_xy)
    assert abs(target.width_m - 0.9) < 0.05
    assert not target.partial


@pytest.mark.parametrize(("pose", "tilt"), VIEWS)
def test_depth_geometry_detection_localizes_within_10cm(synth, pose, tilt) -> None:
    obs = dataclasses.replace(synth.observe(synth.doorway(), pose, tilt), ground_truth=None)
    det = DepthGeometryGrounder().detect(obs, DOOR_PROMPTS)[0]
    target = localize_door(det, obs)
    assert target is not None
    assert np.linalg.norm(target.center_xy - true_centre(synth)) <= 0.10
    assert target.normal_xy[1] > 0.99


def test_box_only_detection_and_offset_door(synth) -> None:
    obs = synth.observe(synth.doorway(0.3, 1.4), Pose(0.4, 0.2, math.pi / 2 + 0.1))
    det = SimSemanticGrounder().detect(obs, DOOR_PROMPTS)[0]
    boxed = dataclasses.replace(det, mask=None)
    target = localize_door(boxed, obs)
    assert target is not None
    assert np.linalg.norm(target.center_xy - [0.85, synth.WALL_Y + synth.WALL_T / 2]) <= 0.05
    assert abs(target.width_m - 1.1) < 0.06


@pytest.mark.parametrize("kind", ["closet_door", "door_painting", "mirror", "window"])
def test_flat_or_raised_masks_give_no_target(synth, kind) -> None:
    scene = synth.window() if kind == "window" else synth.panel(kind)
    obs = synth.observe(scene, Pose(0.0, 0.0, math.pi / 2))
    mask = obs.ground_truth.instance_ids == synth.OPENING_ID
    rows, cols = np.nonzero(mask)
    det = Detection(
        "doorway", 0.9, (cols.min(), rows.min(), cols.max() + 1, rows.max() + 1), mask, "test"
    )
    if kind == "window":  # the window's see-through pixels join its frame
        det = SimSemanticGrounder().detect(obs, ["window"])[0]
    assert localize_door(det, obs) is None


def test_plane_fit_ignores_outliers() -> None:
    rng = np.random.default_rng(0)
    s = rng.uniform(-2, 2, 400)
    wall = np.c_[s, 3.0 + rng.normal(0, 0.005, 400)]
    junk = rng.uniform([-2, 0], [2, 6], (250, 2))
    fit = fit_wall_line(
        np.vstack([wall, junk]), np.array([0.0, 0.0]), 0.03, 200, np.random.default_rng(1)
    )
    assert fit is not None
    line, inliers = fit
    assert abs(abs(line.normal_xy[1]) - 1.0) < 1e-3 and line.normal_xy[1] < 0  # toward camera
    assert abs(line.point_xy[1] - 3.0) < 0.01
    assert inliers[:400].mean() > 0.99


def _target(x: float, y: float, nx: float, ny: float, conf: float = 0.8) -> DoorTarget:
    c, n = np.array([x, y]), np.array([nx, ny]) / math.hypot(nx, ny)
    return DoorTarget(c, n, 0.9, 2.0, c + 0.5 * n, conf, 100, "test")


def test_fusion_rejects_an_outlier_and_aligns_normals() -> None:
    fused = fuse_door_targets(
        [_target(1.0, 3.0, 0, 1), _target(1.04, 3.02, 0.05, -1), _target(2.5, 3.0, 0, 1, 0.95)]
    )
    assert fused.attributes["rejected"] == [2]
    assert fused.source == "fused:2/3"
    assert np.linalg.norm(fused.center_xy - [1.02, 3.01]) < 0.01
    assert fused.normal_xy[1] > 0.99  # the flipped normal was aligned, not cancelled
    assert np.allclose(fused.goal_xy, fused.center_xy + 0.5 * fused.normal_xy)
    assert fused.confidence < 0.8 * 2 / 3 + 1e-9
    agree = fuse_door_targets([_target(1.0, 3.0, 0, 1), _target(1.0, 3.0, 0, 1)])
    assert agree.confidence == pytest.approx(0.8)


def test_fusion_of_two_disagreeing_keeps_the_confident_one() -> None:
    fused = fuse_door_targets([_target(0.0, 0.0, 1, 0, 0.4), _target(3.0, 0.0, 1, 0, 0.9)])
    assert np.allclose(fused.center_xy, [3.0, 0.0])
    assert fused.confidence == pytest.approx(0.45)
    with pytest.raises(PerceptionError):
        fuse_door_targets([])


def test_fusion_over_three_views_of_a_real_detection(synth) -> None:
    targets = []
    for dyaw in (-0.06, 0.0, 0.06):  # a few degrees of pan, as the agent does
        obs = synth.observe(synth.doorway(), Pose(0.3, 0.5, math.pi / 2 + dyaw))
        det = DepthGeometryGrounder().detect(
            dataclasses.replace(obs, ground_truth=None), DOOR_PROMPTS
        )[0]
        targets.append(localize_door(det, obs, LocalizationConfig()))
    fused = fuse_door_targets(targets)
    assert fused.source == "fused:3/3"
    assert np.linalg.norm(fused.center_xy - true_centre(synth)) <= 0.10
    assert fused.to_dict()["center_xy"] == [float(v) for v in fused.center_xy]
