"""Cost of the sensor models per observation: ideal vs realistic, and each model alone.

    python benchmarks/sensor_cost.py [--frames 20] [--scenario ID]

Renders ``--frames`` observations while turning in place in one paper24 scenario (default: the
mirror scene ``exit-reflective-surface-01-v1``) at the evaluation resolution (320x240), once
with the ``ideal`` and once with the ``realistic`` profile, and times the numpy models on the
last rendered depth/RGB. Prints one JSON object (milliseconds per frame, medians).
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import time

os.environ.setdefault("MUJOCO_GL", "egl")

import numpy as np

from optisight.evaluation.config import EVAL_SIM_CONFIG
from optisight.scenarios.suites import get_scenario
from optisight.sim.mujoco.simulator import MujocoSimulator
from optisight.sim.sensors.config import SensorConfig
from optisight.sim.sensors.depth import apply_depth_model
from optisight.sim.sensors.rgb import RgbSensor
from optisight.types import Action


def _observe_ms(scenario_id: str, sensors: SensorConfig, frames: int) -> tuple[float, object]:
    from dataclasses import replace

    cfg = replace(EVAL_SIM_CONFIG, sensors=sensors)
    times = []
    with MujocoSimulator(get_scenario(scenario_id), cfg) as sim:
        obs, _ = sim.reset(seed=0)
        for _ in range(frames):
            sim.step(Action.turn(10.0))  # not timed: the step renders once more
            t0 = time.perf_counter()
            obs = sim.observe()
            times.append((time.perf_counter() - t0) * 1000.0)
    return statistics.median(times), obs


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--frames", type=int, default=20)
    ap.add_argument("--scenario", default="exit-reflective-surface-01-v1")
    args = ap.parse_args()
    ideal_ms, obs = _observe_ms(args.scenario, SensorConfig(), args.frames)
    real = SensorConfig.profile("realistic")
    real_ms, _ = _observe_ms(args.scenario, real, args.frames)
    rng = np.random.default_rng(0)
    depth_t, rgb_t = [], []
    rgb_sensor = RgbSensor(real.rgb, rng)
    for _ in range(args.frames):
        t0 = time.perf_counter()
        apply_depth_model(obs.depth_m, obs.intrinsics, real.depth, rng)  # type: ignore[attr-defined]
        t1 = time.perf_counter()
        rgb_sensor.apply(obs.rgb)  # type: ignore[attr-defined]
        t2 = time.perf_counter()
        depth_t.append((t1 - t0) * 1000.0)
        rgb_t.append((t2 - t1) * 1000.0)
    print(
        json.dumps(
            {
                "scenario": args.scenario,
                "resolution": [EVAL_SIM_CONFIG.width, EVAL_SIM_CONFIG.height],
                "frames": args.frames,
                "observe_ms_ideal": round(ideal_ms, 2),
                "observe_ms_realistic": round(real_ms, 2),
                "depth_model_ms": round(statistics.median(depth_t), 2),
                "rgb_model_ms": round(statistics.median(rgb_t), 2),
            },
            indent=2,
        )
    )


if __name__ == "__main__":
    main()
