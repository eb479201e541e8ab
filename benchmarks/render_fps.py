"""Rendering throughput of the MuJoCo backend: frames/s for RGB, RGB+D and RGB+D+segmentation.

Usage::

    MUJOCO_GL=egl python benchmarks/render_fps.py --json [--frames 40] [--scenario ID]

Renders from a sweep of poses in a real scene: the given scenario (or, by default, the first
scenario of the ``paper24`` suite that has a mirror, when the suite is available), falling back
to a built-in representative room (6 x 4 m, doorway, table, box, mirror). Prints one JSON object.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import sys
import time
from typing import Any

os.environ.setdefault("MUJOCO_GL", "egl")

import mujoco

from optisight.scenarios.scenario import Category, Scenario
from optisight.scenarios.spec import scene_from_dict
from optisight.sim.base import SimConfig
from optisight.sim.mujoco import MujocoSimulator
from optisight.types import Action, Pose

SIZES = ((640, 480), (320, 240))
MODES = ("rgb", "rgb+depth", "rgb+depth+seg")


def representative_scenario() -> Scenario:
    """A 6 x 4 m room with a doorway, a table, a box and a mirror."""
    spec = scene_from_dict(
        {
            "name": "bench-room",
            "rooms": [
                {"name": "room", "polygon": [[0, 0], [6, 0], [6, 4], [0, 4]], "is_start": True},
                {"name": "hall", "polygon": [[6, 0], [8, 0], [8, 4], [6, 4]]},
            ],
            "walls": [
                {"name": "south", "start": [0, 0], "end": [8, 0]},
                {
                    "name": "east_in",
                    "start": [6, 0],
                    "end": [6, 4],
                    "openings": [
                        {
                            "name": "exit",
                            "kind": "doorway",
                            "center_m": 2.0,
                            "width_m": 0.9,
                            "height_m": 2.1,
                            "is_exit": True,
                        }
                    ],
                },
                {"name": "north", "start": [8, 4], "end": [0, 4]},
                {"name": "west", "start": [0, 4], "end": [0, 0]},
                {"name": "east", "start": [8, 0], "end": [8, 4]},
            ],
            "objects": [
                {
                    "name": "table_1",
                    "kind": "table",
                    "label": "table",
                    "position": [3.0, 2.8],
                    "size": [1.2, 0.7, 0.75],
                },
                {
                    "name": "box_1",
                    "kind": "box",
                    "label": "box",
                    "position": [3.5, 1.2],
                    "size": [0.5, 0.5, 0.5],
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
                }
            ],
        }
    )
    return Scenario(
        id="bench-room-v1",
        category=Category.REFLECTIVE_SURFACE,
        title="benchmark room",
        build=lambda rng: spec,
        start=Pose(2.0, 2.0, 0.0),
    )


def pick_scenario(scenario_id: str | None) -> tuple[Scenario, str]:
    """The scenario to benchmark and where it came from."""
    try:
        from optisight.scenarios import suites
    except ImportError:
        if scenario_id:
            raise
        return representative_scenario(), "built-in"
    if scenario_id:
        return suites.get_scenario(scenario_id), "suite"
    for sc in suites.get_suite("paper24"):
        if any(d.kind == "mirror" for d in sc.scene(0).decor):
            return sc, "paper24"
    return representative_scenario(), "built-in"


def measure(sim: MujocoSimulator, mode: str, frames: int) -> float:
    """Frames per second while the robot turns in place, one frame per step.

    ``rgb`` times :meth:`MujocoSimulator.render_rgb`; the other modes time a full
    ``step(turn)`` + observation, with depth, and with segmentation when the simulator's config
    asks for it.
    """
    turn = Action.turn(360.0 / frames)
    sim.step(turn)  # warm up
    start = time.perf_counter()
    for _ in range(frames):
        if mode == "rgb":
            sim.render_rgb()
        else:
            sim.step(turn)
    return frames / (time.perf_counter() - start)


def main(argv: list[str] | None = None) -> int:
    """Run the benchmark and print the JSON figures."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--json", action="store_true", help="print JSON (the only output)")
    parser.add_argument("--frames", type=int, default=40, help="frames per measurement")
    parser.add_argument("--scenario", default=None, help="a scenario id from the suites")
    parser.add_argument("--shadows", action="store_true", help="render with shadows")
    args = parser.parse_args(argv)
    scenario, source = pick_scenario(args.scenario)
    load_before = os.getloadavg()[0]
    results: dict[str, Any] = {}
    for width, height in SIZES:
        fps: dict[str, float] = {}
        reset_s = 0.0
        for seg in (False, True):
            cfg = SimConfig(
                width=width, height=height, shadows=args.shadows, render_segmentation=seg
            )
            with MujocoSimulator(scenario, cfg) as sim:
                t0 = time.perf_counter()
                sim.reset(seed=0, options={"start_pose": scenario.start})
                reset_s = max(reset_s, time.perf_counter() - t0)
                for mode in MODES[:2] if not seg else MODES[2:]:
                    fps[mode] = round(measure(sim, mode, args.frames), 1)
        results[f"{width}x{height}"] = {"fps": fps, "first_reset_s": round(reset_s, 3)}
    out = {
        "benchmark": "render_fps",
        "scenario": scenario.id,
        "scenario_source": source,
        "frames": args.frames,
        "shadows": args.shadows,
        "mujoco": mujoco.__version__,
        "gl": os.environ.get("MUJOCO_GL", ""),
        "machine": platform.machine(),
        "cpus": os.cpu_count(),
        "load_avg_1m_before_after": [round(load_before, 2), round(os.getloadavg()[0], 2)],
        "results": results,
        "note": "rgb: render_rgb() of a fixed view; rgb+depth and rgb+depth+seg: a full "
        "step(turn 9 deg) + Observation (segmentation remapped to instance ids)",
    }
    print(json.dumps(out, indent=None if args.json else 2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
