"""Phantom obstacles left by each flying-pixel test of the obstacle map.

    python benchmarks/flying_pixel_filters.py [--episode ID:SEED ...]

For each episode (default: four homes without glass or mirrors, where the two depths differ by
design, and one paper24 scene) the robot turns a full circle in 12 x 30 deg steps at its start,
once with ideal depth and once with the realistic depth model (exact actuation, so every map
sees the same views). The realistic frames are mapped with the
flying-pixel tests added one at a time (``between``: the nearer/farther test alone;
``support``: plus the 5 x 5 support test; ``surface``: plus the off-surface test beside an
edge, the default). Prints one JSON object: per episode and test, the occupied cells farther
than 0.15 m from anything the ideal map shows (phantoms) and those within it (kept).
"""

from __future__ import annotations

import argparse
import json
import os
from dataclasses import replace

os.environ.setdefault("MUJOCO_GL", "egl")

import numpy as np

from optisight.evaluation.config import EVAL_SIM_CONFIG
from optisight.mapping import ObstacleMap
from optisight.mapping.config import ObstacleMapConfig
from optisight.mapping.layers import grow_square
from optisight.scenarios.suites import get_scenario
from optisight.sim.mujoco.simulator import MujocoSimulator
from optisight.sim.sensors.config import SensorConfig
from optisight.types import Action

EPISODES = (
    "house-single-obstacle-04-v1:5",
    "house-two-obstacles-02-v1:1",
    "house-semantic-disambiguation-01-v1:0",
    "house-partial-observability-01-v1:3",
    "exit-extreme-viewpoint-02-v1:4",
)
_BASE = ObstacleMapConfig(flying_pixel_surface_rel=0.0)
TESTS = {
    "between": replace(_BASE, flying_pixel_min_support=0),
    "support": _BASE,
    "surface": ObstacleMapConfig(),
}


def _look_around(scenario_id: str, seed: int, sensors: object, configs: list[ObstacleMapConfig]):
    maps = [ObstacleMap(c) for c in configs]
    sim_cfg = replace(EVAL_SIM_CONFIG, sensors=sensors)
    with MujocoSimulator(get_scenario(scenario_id), sim_cfg) as sim:
        obs, _ = sim.reset(seed=seed)
        for _ in range(12):
            for m in maps:
                m.integrate(obs)
            obs = sim.step(Action.turn(30.0)).observation
    return maps


def measure(episode: str) -> dict[str, dict[str, int]]:
    """Phantom and kept cells of each test on one episode's look-around."""
    scenario_id, seed = episode.rsplit(":", 1)
    (ideal,) = _look_around(scenario_id, int(seed), "ideal", [ObstacleMapConfig()])
    depth_only = SensorConfig.profile("realistic", motion={"enabled": False})
    maps = _look_around(scenario_id, int(seed), depth_only, list(TESTS.values()))
    near = grow_square(ideal.occupied, 3)
    return {
        name: {
            "phantom_cells": int(np.sum(m.occupied & ~near)),
            "kept_cells": int(np.sum(m.occupied & near)),
        }
        for name, m in zip(TESTS, maps, strict=True)
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--episode", action="append", help="ID:SEED (repeatable)")
    args = parser.parse_args()
    episodes = args.episode or list(EPISODES)
    per = {e: measure(e) for e in episodes}
    total = {
        name: {k: sum(per[e][name][k] for e in episodes) for k in ("phantom_cells", "kept_cells")}
        for name in TESTS
    }
    print(json.dumps({"episodes": per, "total": total}, indent=2))


if __name__ == "__main__":
    main()
