"""The depth-geometry grounder on exact ray-cast scenes (no ground truth is passed to it)."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from optisight.errors import ConfigError
from optisight.perception.base import DOOR_PROMPTS, OBSTACLE_PROMPTS, make_grounder
from optisight.perception.depth_geometry import DepthGeometryGrounder
from optisight.types import Pose

VIEWS = [
    (Pose(0.0, 0.0, math.pi / 2), 0.0),  # level, square on
    (Pose(0.5, 0.3, math.pi / 2 + 0.3), 0.0),  # oblique
    (Pose(-0.3, 0.8, math.pi / 2), 0.0),
    (Pose(0.0, 1.0, math.pi / 2), -40.0),  # the Scan tilt
]


def blind(obs):
    """The observation without ground truth: depth-geometry must not need it."""
    return dataclasses.replace(obs, ground_truth=None)


@pytest.mark.parametrize(("pose", "tilt"), VIEWS)
def test_finds_the_doorway(synth, pose, tilt) -> None:
    obs = blind(synth.observe(synth.doorway(), pose, tilt))
    dets = DepthGeometryGrounder().detect(obs, DOOR_PROMPTS)
    assert len(dets) == 1
    d = dets[0]
    assert d.label == "doorway" and d.source == "depth-geometry"
    assert d.attributes["oracle"] is False
    assert abs(d.attributes["width_m"] - 0.9) < 0.1
    cx, cy = d.attributes["floor_center"]
    assert abs(cx) < 0.05 and abs(cy - synth.WALL_Y) < 0.05  # on the near face of the wall
    normal = np.asarray(d.attributes["plane_normal"])
    assert normal[1] < -0.99  # horizontal, facing the robot (-y)
    # the mask covers the opening: its pixels mostly see far beyond the wall
    assert d.mask is not None and d.mask.sum() > 200
    assert np.mean(~np.isfinite(obs.depth_m[d.mask]) | (obs.depth_m[d.mask] > 1.0)) > 0.5
    assert d.attributes["height_verified"] is (tilt == 0.0)


@pytest.mark.parametrize("kind", ["window", "closet_door", "door_painting", "mirror"])
@pytest.mark.parametrize(("pose", "tilt"), VIEWS)
def test_rejects_door_lookalikes(synth, kind, pose, tilt) -> None:
    scene = (
        synth.window()
        if kind == "window"
        else synth.panel(kind, {"closet_door": 0.02, "door_painting": 0.01, "mirror": 0.015}[kind])
    )
    obs = blind(synth.observe(scene, pose, tilt))
    assert DepthGeometryGrounder().detect(obs, DOOR_PROMPTS) == []


def test_a_narrow_gap_is_not_a_doorway(synth) -> None:
    obs = blind(synth.observe(synth.doorway(-0.2, 0.2), Pose(0.0, 0.0, math.pi / 2)))
    assert DepthGeometryGrounder().detect(obs, DOOR_PROMPTS) == []
    wide = DepthGeometryGrounder(min_width_m=0.3).detect(obs, DOOR_PROMPTS)
    assert len(wide) == 1 and abs(wide[0].attributes["width_m"] - 0.4) < 0.08


def test_obstacles_are_clustered_footprints(synth) -> None:
    scene = synth.doorway()
    scene.add((-0.9, 1.6, 0.0), (-0.5, 2.0, 0.5), 20)  # a box
    scene.add((0.6, 1.2, 0.0), (1.0, 1.5, 0.8), 21)  # another
    obs = blind(synth.observe(scene, Pose(0.0, 0.0, math.pi / 2), -40.0))
    dets = DepthGeometryGrounder().detect(obs, OBSTACLE_PROMPTS)
    assert all(d.label == "obstacle" for d in dets)
    centroids = sorted(tuple(d.attributes["centroid_xy"]) for d in dets)
    assert len(centroids) == 2
    assert np.allclose(centroids[0], (-0.7, 1.7), atol=0.15)  # the visible faces of box 1
    assert np.allclose(centroids[1], (0.8, 1.25), atol=0.15)
    for d in dets:
        assert d.mask is not None and d.mask.any()
    assert DepthGeometryGrounder().detect(obs, ["painting"]) == []


def test_registry_and_config(synth) -> None:
    g = make_grounder("depth-geometry", stride=1)
    assert not g.is_oracle and g.config.stride == 1
    with pytest.raises(ConfigError, match="valid options"):
        DepthGeometryGrounder(bogus=1)
    with pytest.raises(ConfigError):
        DepthGeometryGrounder(min_width_m=2.0)
