"""End to end on the MuJoCo backend: a furnished scene, seeded starts, driving out the exit."""

from __future__ import annotations

import math
import os

import numpy as np

os.environ.setdefault("MUJOCO_GL", "egl")

from optisight.geometry.camera import bearing_in_base
from optisight.scenarios.file_format import InlineScene
from optisight.scenarios.scenario import Category, Scenario
from optisight.scenarios.spec import SceneSpec, scene_from_dict
from optisight.sim.base import SimConfig
from optisight.sim.check import check_simulator
from optisight.sim.registry import make_simulator
from optisight.types import Action, Pose


def _scene(rng: np.random.Generator) -> SceneSpec:
    """A 5 x 4 m room (exit east into a hall), a seeded box, a table, a mirror, a window."""
    box_y = 1.0 + float(rng.uniform(-0.05, 0.05))
    return scene_from_dict(
        {
            "name": "integration-room",
            "rooms": [
                {"name": "room", "polygon": [[0, 0], [5, 0], [5, 4], [0, 4]], "is_start": True},
                {
                    "name": "hall",
                    "polygon": [[5, 0], [7, 0], [7, 4], [5, 4]],
                    "floor_material": "tile_floor",
                },
            ],
            "walls": [
                {
                    "name": "south",
                    "start": [0, 0],
                    "end": [7, 0],
                    "openings": [
                        {
                            "name": "win",
                            "kind": "window",
                            "center_m": 2.5,
                            "width_m": 1.2,
                            "height_m": 1.0,
                            "sill_m": 0.9,
                        }
                    ],
                },
                {
                    "name": "east_in",
                    "start": [5, 0],
                    "end": [5, 4],
                    "openings": [
                        {
                            "name": "exit",
                            "kind": "doorway",
                            "center_m": 2.0,
                            "width_m": 1.0,
                            "height_m": 2.1,
                            "is_exit": True,
                            "leaf": "open_right",
                            "leaf_side": "left",
                            "leaf_angle_deg": 90,
                        }
                    ],
                },
                {
                    "name": "north",
                    "start": [7, 4],
                    "end": [0, 4],
                    "openings": [
                        {
                            "name": "closet",
                            "kind": "closet_door",
                            "center_m": 4.5,
                            "width_m": 0.8,
                            "height_m": 2.0,
                        }
                    ],
                },
                {"name": "west", "start": [0, 4], "end": [0, 0], "material": "paint_green"},
                {"name": "east", "start": [7, 0], "end": [7, 4]},
            ],
            "objects": [
                {
                    "name": "table_1",
                    "kind": "table",
                    "label": "table",
                    "position": [2.5, 3.0],
                    "size": [1.2, 0.7, 0.75],
                },
                {
                    "name": "box_1",
                    "kind": "box",
                    "label": "box",
                    "position": [2.5, box_y],
                    "size": [0.5, 0.5, 0.6],
                },
            ],
            "decor": [
                {
                    "name": "mirror_1",
                    "kind": "mirror",
                    "wall": "west",
                    "side": "left",
                    "center_m": 2.0,
                    "bottom_m": 0.4,
                    "width_m": 1.0,
                    "height_m": 1.6,
                },
            ],
        }
    )


SCENARIO = Scenario(
    id="integration-room-v1",
    category=Category.SINGLE_OBSTACLE,
    title="integration room",
    scene_source=InlineScene(spec=_scene(np.random.default_rng(0))),
    start=Pose(1.0, 2.0, 0.0),
    start_jitter_m=0.15,
    start_jitter_deg=10.0,
)
CONFIG = SimConfig(width=160, height=120)


def test_check_simulator_passes_on_a_furnished_scene() -> None:
    check_simulator(make_simulator("mujoco", SCENARIO, CONFIG), seed=3)


def test_seeded_start_and_a_scripted_drive_out_of_the_exit() -> None:
    sim = make_simulator("mujoco", SCENARIO, CONFIG)
    try:
        obs, info = sim.reset(seed=1)
        start = Pose.from_dict(info["start_pose"])
        assert start == SCENARIO.start_pose(1, CONFIG.robot_radius_m) and start != SCENARIO.start
        spec = SCENARIO.scene(1)
        centre, normal, _ = spec.exit_threshold()
        # Steer to the doorway centre (1 m short of it), then straight through it.
        for goal in (centre - normal * 1.0, centre + normal * 1.0):
            for _ in range(60):
                pose = sim.pose
                to_goal = goal - pose.xy
                if np.linalg.norm(to_goal) < 0.05:
                    break
                turn = math.degrees(float(bearing_in_base(pose, goal)))
                if abs(turn) > 1e-6:
                    sim.step(Action.turn(turn))
                res = sim.step(Action.forward(min(0.25, float(np.linalg.norm(to_goal)))))
                assert not res.collided, res.info
        assert sim.collision_count == 0
        assert float(np.dot(sim.pose.xy - centre, normal)) > 0.9  # past the threshold
        obs = sim.step(Action.tilt(-40.0)).observation  # look down at the hall floor
        hall = [i for i, v in obs.ground_truth.instances.items() if v.name == "hall_floor"]
        assert hall and np.isin(obs.ground_truth.instance_ids, hall).any()
    finally:
        sim.close()
