"""Per-frame cost of depth unprojection, obstacle-map integration and planning.

Frames come from two sources:

* ``synthetic``: exact z-depth of a floor and a few boxes (a 6 x 5 m room with furniture),
  ray-cast here, seen from a robot moving through the room with the camera alternating
  between level and -40 deg;
* ``mujoco``: real rendered depth of the paper24 scenario ``exit-single-obstacle-01-v1``
  (skipped with a note if the MuJoCo backend cannot render here).

For every frame: ``unproject_ms`` (lift the strided depth to world points), ``integrate_ms``
(the whole map update, unprojection included), ``plan_ms`` (derived layers + plan to a goal
across the room), ``total_ms`` = integrate + plan. Median and p90 over the frames.

Usage::

    MUJOCO_GL=egl python benchmarks/mapping_planning_speed.py --json
"""

from __future__ import annotations

import argparse
import json
import logging
import math
import os
import platform
import sys
import time
from collections.abc import Iterator
from typing import Any

import numpy as np

from optisight.errors import PlanningError
from optisight.geometry.camera import T_world_camera_from_pose
from optisight.mapping import ObstacleMap, ObstacleMapConfig, lift_depth
from optisight.planning import WaypointPlanner
from optisight.types import CameraIntrinsics, Pose

log = logging.getLogger("benchmarks.mapping_planning_speed")

BOXES = [  # ((x0, y0, z0), (x1, y1, z1)): walls of a 6 x 5 m room and furniture
    ((-0.1, -0.1, 0.0), (6.1, 0.0, 2.6)),
    ((-0.1, 5.0, 0.0), (6.1, 5.1, 2.6)),
    ((-0.1, 0.0, 0.0), (0.0, 5.0, 2.6)),
    ((6.0, 0.0, 0.0), (6.1, 2.0, 2.6)),
    ((6.0, 2.9, 0.0), (6.1, 5.0, 2.6)),
    ((2.6, 1.8, 0.0), (3.4, 3.0, 0.75)),
    ((4.2, 3.8, 0.0), (5.4, 4.4, 2.0)),
    ((1.2, 3.6, 0.0), (1.7, 4.1, 0.5)),
]
GOAL_XY = (6.5, 2.45)


def cast_depth(k: CameraIntrinsics, T: np.ndarray) -> np.ndarray:
    """Exact z-depth of the floor plus :data:`BOXES` (``inf`` = nothing hit)."""
    vs, us = np.mgrid[0 : k.height, 0 : k.width].astype(float)
    d = np.stack([(us - k.cx) / k.fx, (vs - k.cy) / k.fy, np.ones_like(us)], -1) @ T[:3, :3].T
    o = T[:3, 3]
    with np.errstate(divide="ignore", invalid="ignore"):
        t_floor = -o[2] / d[..., 2]
        best = np.where((d[..., 2] < 0) & (t_floor > 0), t_floor, np.inf)
        for lo, hi in BOXES:
            t0 = (np.asarray(lo) - o) / d
            t1 = (np.asarray(hi) - o) / d
            near = np.nanmax(np.minimum(t0, t1), axis=-1)
            far = np.nanmin(np.maximum(t0, t1), axis=-1)
            hit = (near <= far) & (near > 0) & (near < best)
            best = np.where(hit, near, best)
    return best.astype(np.float32)


def synthetic_frames(width: int, height: int, n: int) -> Iterator[tuple[Any, ...]]:
    k = CameraIntrinsics.from_hfov(79.0, width, height)
    for i in range(n):
        s = i / max(n - 1, 1)
        pose = Pose(0.8 + 4.0 * s, 1.0 + 0.3 * math.sin(6 * s), 0.3 * math.sin(9 * s))
        tilt = -math.radians(40.0) if i % 2 else 0.0
        T = T_world_camera_from_pose(pose, 1.25, tilt)
        yield cast_depth(k, T), k, T, pose


def mujoco_frames(width: int, height: int, n: int) -> Iterator[tuple[Any, ...]]:
    from optisight.scenarios.suites import get_scenario
    from optisight.sim.base import SimConfig
    from optisight.sim.mujoco import MujocoSimulator
    from optisight.types import Action

    scenario = get_scenario("exit-single-obstacle-01-v1")
    config = SimConfig(width=width, height=height, render_segmentation=False)
    with MujocoSimulator(scenario, config) as sim:
        obs, _ = sim.reset(seed=0)
        for i in range(n):
            yield obs.depth_m, obs.intrinsics, obs.T_world_camera, obs.pose
            action = Action.tilt(-40.0 if i % 2 == 0 else 0.0) if i % 4 < 2 else Action.turn(15)
            obs = sim.step(action).observation


def measure(frames: Iterator[tuple[Any, ...]], goal_xy: Any) -> dict[str, Any]:
    cfg = ObstacleMapConfig()
    obstacle_map = ObstacleMap(cfg)
    planner = WaypointPlanner()
    rows: dict[str, list[float]] = {"unproject_ms": [], "integrate_ms": [], "plan_ms": []}
    kinds: dict[str, int] = {}
    for depth, k, T, pose in frames:
        t0 = time.perf_counter()
        lift_depth(depth, k, T, cfg.depth_stride)
        t1 = time.perf_counter()
        obstacle_map.integrate_depth(depth, k, T, robot_xy=pose.xy)
        t2 = time.perf_counter()
        try:
            kind = planner.plan(pose.xy, goal_xy, obstacle_map).kind
        except PlanningError:
            kind = "error"
        t3 = time.perf_counter()
        kinds[kind] = kinds.get(kind, 0) + 1
        rows["unproject_ms"].append((t1 - t0) * 1e3)
        rows["integrate_ms"].append((t2 - t1) * 1e3)
        rows["plan_ms"].append((t3 - t2) * 1e3)
    rows["total_ms"] = [a + b for a, b in zip(rows["integrate_ms"], rows["plan_ms"], strict=True)]
    out: dict[str, Any] = {"frames": len(rows["total_ms"]), "plan_kinds": kinds}
    for name, values in rows.items():
        v = np.asarray(values)
        out[name] = {
            "median": round(float(np.median(v)), 3),
            "p90": round(float(np.percentile(v, 90)), 3),
        }
    return out


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    parser.add_argument("--frames", type=int, default=50, help="frames per source and size")
    args = parser.parse_args(argv)
    logging.basicConfig(level=logging.WARNING)
    os.environ.setdefault("MUJOCO_GL", "egl")
    result: dict[str, Any] = {
        "benchmark": "mapping_planning_speed",
        "python": platform.python_version(),
        "machine": platform.machine(),
        "cpu_count": os.cpu_count(),
        "results": {},
    }
    for width, height in ((320, 240), (640, 480)):
        size = f"{width}x{height}"
        frames = list(synthetic_frames(width, height, args.frames))  # cast before timing
        result["results"][f"synthetic_{size}"] = measure(iter(frames), GOAL_XY)
        try:
            real = list(mujoco_frames(width, height, args.frames))
        except Exception as exc:  # report why the real-depth run is missing
            result["results"][f"mujoco_{size}"] = {"skipped": f"{type(exc).__name__}: {exc}"}
            continue
        from optisight.scenarios.suites import get_scenario

        spec = get_scenario("exit-single-obstacle-01-v1").scene(0)
        centre, normal, _ = spec.exit_threshold()
        result["results"][f"mujoco_{size}"] = measure(iter(real), centre + 0.5 * normal)
    if args.json:
        print(json.dumps(result, indent=2))
    else:
        for name, r in result["results"].items():
            total = r.get("total_ms", {})
            print(f"{name:22s} total median {total.get('median')} ms  p90 {total.get('p90')} ms")
    return 0


if __name__ == "__main__":
    sys.exit(main())
