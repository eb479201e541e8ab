"""The depth-geometry grounder on real MuJoCo renders through the ``realistic`` depth model.

At 2 to 3 m the disparity quantization of a consumer depth camera puts stripes of a wall seen
obliquely a centimetre or two behind its plane, and noise adds speckle. They must not widen
the opening (that pulls wall into it, and the doorway is taken for one too low for a door).
"""

from __future__ import annotations

import math
import os
from dataclasses import replace

import numpy as np
import pytest

os.environ.setdefault("MUJOCO_GL", "egl")

from optisight.evaluation.config import EVAL_SIM_CONFIG
from optisight.perception.base import DOOR_PROMPTS
from optisight.perception.depth_geometry import DepthGeometryGrounder
from optisight.scenarios.suites import get_scenario
from optisight.sim.mujoco import MujocoSimulator
from optisight.types import Pose

# paper24 scenes whose exit the grounder missed through noisy depth
SCENES = ["exit-semantic-disambiguation-04-v1", "exit-partial-observability-03-v1"]


@pytest.mark.parametrize("scenario_id", SCENES)
def test_the_exit_is_found_through_noisy_quantized_depth(scenario_id: str) -> None:
    cfg = replace(EVAL_SIM_CONFIG, sensors="realistic", render_segmentation=True)
    with MujocoSimulator(get_scenario(scenario_id), cfg) as sim:
        obs, _ = sim.reset(seed=0)
        (exit_,) = [o for o in obs.ground_truth.openings if o.kind == "doorway"]
        corners = np.asarray(exit_.corners_world)
        centre = corners.mean(axis=0)[:2]
        width = float(np.linalg.norm(corners[1, :2] - corners[0, :2]))
        away = np.asarray(obs.pose.xy) - centre
        away /= np.linalg.norm(away)
        for distance_m in (3.0, 2.0):
            xy = centre + distance_m * away
            pose = Pose(float(xy[0]), float(xy[1]), math.atan2(-away[1], -away[0]))
            obs, _ = sim.reset(seed=0, options={"start_pose": pose})
            blind = replace(obs, ground_truth=None)
            dets = DepthGeometryGrounder().detect(blind, DOOR_PROMPTS)
            assert [d.label for d in dets] == ["doorway"], distance_m
            assert abs(dets[0].attributes["width_m"] - width) < 0.12
            floor_centre = np.asarray(dets[0].attributes["floor_center"])
            assert np.linalg.norm(floor_centre - centre) < 0.15
