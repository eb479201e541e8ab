"""Perception accuracy on a suite's start views: door detection, door localization, local map.

For every scenario and seed the robot is reset, the camera levelled (the door view) and then
tilted to -40 deg (the Scan view). On the level view the grounder's door detections are
localized and the most confident target is the *chosen* one.

* The exit is *in view* (decided from ground truth) when both jambs of its
  :class:`~optisight.types.OpeningTruth` quad project inside the image (all four corners in
  front of the camera with ``0 <= u < W``) and at least ``--min-visible`` of the quad's pixels in
  the image are unoccluded.
* A chosen target *is the exit* when its centre lies within 0.5 m of the true threshold centre
  (``spec.exit_threshold()``).
* ``door_detect_rate``: in-view views whose chosen target is the exit.
* ``false_door_rate``: all views whose chosen target is not the exit (a closet door, window,
  painting, mirror image ...).
* ``door_center_error_m_median`` / ``_p90``: over in-view views whose chosen target is the exit.
* ``obstacle_map_iou_mean``: the local ObstacleMap from the level + tilted views vs the oracle
  occupancy (furniture and walls) of the same cells, IoU over the cells the map observed.
* Per-frame latency (ms, median and p90) of each stage: render, detect, localize, map.

Usage::

    MUJOCO_GL=egl python benchmarks/perception_accuracy.py --suite paper24 \\
        --grounder depth-geometry --seeds 0-9 --json
"""

from __future__ import annotations

import argparse
import json
import logging
import math
import os
import sys
import time
from typing import Any

import numpy as np

os.environ.setdefault("MUJOCO_GL", "egl")

from optisight.geometry.camera import world_to_pixel
from optisight.mapping import ObstacleMap
from optisight.perception.base import DOOR_PROMPTS, make_grounder
from optisight.perception.localization import DoorTarget, localize_door
from optisight.perception.sim_semantic import opening_visibility
from optisight.scenarios.suites import get_suite
from optisight.sim.base import SimConfig
from optisight.sim.oracle import Oracle
from optisight.sim.registry import make_simulator
from optisight.types import Action, Observation, OpeningTruth

EXIT_RADIUS_M = 0.5
SCAN_TILT_DEG = -40.0


def parse_seeds(text: str) -> list[int]:
    """``"0-9"`` or ``"0,3,5"`` to a list of seeds."""
    out: list[int] = []
    for part in text.split(","):
        if "-" in part:
            a, b = part.split("-")
            out += list(range(int(a), int(b) + 1))
        elif part:
            out.append(int(part))
    return out


def exit_in_view(observation: Observation, exit_truth: OpeningTruth, min_visible: float) -> bool:
    """Both jambs of the exit project inside the image and enough of it is unoccluded."""
    k = observation.intrinsics
    uv, behind = world_to_pixel(k, observation.T_world_camera, exit_truth.corners_world)
    if behind.any() or uv[:, 0].min() < 0 or uv[:, 0].max() > k.width - 1:
        return False
    inside, visible = opening_visibility(exit_truth, observation)
    n_inside = int(inside.sum())
    return n_inside > 0 and visible.sum() / n_inside >= min_visible


def choose_target(
    grounder: Any, observation: Observation
) -> tuple[DoorTarget | None, float, float, int]:
    """The most confident localized door target; detect and localize times (ms); #detections."""
    t0 = time.perf_counter()
    detections = grounder.detect(observation, DOOR_PROMPTS)
    t1 = time.perf_counter()
    targets = [localize_door(d, observation) for d in detections]
    t2 = time.perf_counter()
    valid = [t for t in targets if t is not None]
    best = max(valid, key=lambda t: t.confidence) if valid else None
    return best, 1e3 * (t1 - t0), 1e3 * (t2 - t1), len(detections)


def map_iou(obstacle_map: ObstacleMap, oracle: Oracle) -> float | None:
    """IoU of occupied cells (map vs oracle) over the cells the map observed."""
    observed = ~obstacle_map.unknown
    if not observed.any():
        return None
    iy, ix = np.nonzero(observed)
    centres = obstacle_map.cell_to_world(np.stack([ix, iy], axis=-1))
    truth = oracle.clearances_m(centres) <= obstacle_map.resolution_m * math.sqrt(0.5)
    pred = obstacle_map.occupied[iy, ix]
    union = int((truth | pred).sum())
    return float((truth & pred).sum()) / union if union else None


def _stats(values: list[float]) -> dict[str, float | None]:
    if not values:
        return {"median": None, "p90": None, "n": 0}
    a = np.asarray(values, dtype=float)
    return {
        "median": round(float(np.median(a)), 4),
        "p90": round(float(np.percentile(a, 90)), 4),
        "n": len(values),
    }


def run(args: argparse.Namespace) -> dict[str, Any]:
    """Evaluate; returns the JSON-ready summary."""
    grounder = make_grounder(args.grounder)
    cfg = SimConfig(width=args.width, height=args.height)
    seeds = parse_seeds(args.seeds)
    lat: dict[str, list[float]] = {"render": [], "detect": [], "localize": [], "map": []}
    n_views = n_in_view = n_detected = n_false = 0
    errors: list[float] = []
    ious: list[float] = []
    per_view: list[dict[str, Any]] = []
    scenarios = get_suite(args.suite)
    if args.scenario:
        scenarios = [s for s in scenarios if s.id in args.scenario]
    for scenario in scenarios:
        sim = make_simulator("mujoco", scenario, cfg)
        try:
            for seed in seeds:
                t0 = time.perf_counter()
                obs, _ = sim.reset(seed=seed)
                if abs(obs.camera_tilt_rad) > 1e-9:
                    obs = sim.step(Action.tilt(0.0)).observation
                lat["render"].append(1e3 * (time.perf_counter() - t0))
                spec = scenario.scene(seed)
                centre, _, _ = spec.exit_threshold()
                assert obs.ground_truth is not None
                exit_truth = next(o for o in obs.ground_truth.openings if o.is_exit)
                in_view = bool(exit_in_view(obs, exit_truth, args.min_visible))
                target, t_det, t_loc, n_det = choose_target(grounder, obs)
                lat["detect"].append(t_det)
                lat["localize"].append(t_loc)
                err = None if target is None else float(np.linalg.norm(target.center_xy - centre))
                is_exit = bool(err is not None and err <= EXIT_RADIUS_M)
                n_views += 1
                n_in_view += int(in_view)
                n_detected += int(in_view and is_exit)
                n_false += int(target is not None and not is_exit)
                if in_view and is_exit:
                    errors.append(err)  # type: ignore[arg-type]
                tilted = sim.step(Action.tilt(SCAN_TILT_DEG)).observation
                t0 = time.perf_counter()
                m = ObstacleMap(center_xy=obs.pose.xy)
                m.integrate(obs)
                m.integrate(tilted)
                _ = m.occupied
                lat["map"].append(1e3 * (time.perf_counter() - t0))
                iou = map_iou(m, Oracle(spec))
                if iou is not None:
                    ious.append(iou)
                per_view.append(
                    {
                        "scenario": scenario.id,
                        "seed": seed,
                        "in_view": bool(in_view),
                        "n_detections": n_det,
                        "chosen_is_exit": bool(is_exit),
                        "center_error_m": None if err is None else round(err, 4),
                        "chosen": None if target is None else target.to_dict(),
                        "map_iou": None if iou is None else round(iou, 4),
                    }
                )
                logging.info(
                    "%s seed %d: in_view=%s err=%s iou=%s", scenario.id, seed, in_view, err, iou
                )
        finally:
            sim.close()
    err_stats = _stats(errors)
    result: dict[str, Any] = {
        "suite": args.suite,
        "grounder": args.grounder,
        "oracle": bool(getattr(grounder, "is_oracle", False)),
        "seeds": seeds,
        "image_size": [args.width, args.height],
        "views": n_views,
        "views_exit_in_view": n_in_view,
        "door_detect_rate": round(n_detected / n_in_view, 4) if n_in_view else None,
        "false_door_rate": round(n_false / n_views, 4) if n_views else None,
        "door_center_error_m_median": err_stats["median"],
        "door_center_error_m_p90": err_stats["p90"],
        "obstacle_map_iou_mean": round(float(np.mean(ious)), 4) if ious else None,
        "latency_ms": {k: _stats(v) for k, v in lat.items()},
    }
    if args.per_view:
        result["per_view"] = per_view
    return result


def main(argv: list[str] | None = None) -> int:
    """Command-line entry point."""
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--suite", default="paper24")
    parser.add_argument("--grounder", default="depth-geometry")
    parser.add_argument("--seeds", default="0-9", help="e.g. 0-9 or 0,2,4")
    parser.add_argument("--scenario", action="append", help="only these scenario ids")
    parser.add_argument("--width", type=int, default=320)
    parser.add_argument("--height", type=int, default=240)
    parser.add_argument("--min-visible", type=float, default=0.3)
    parser.add_argument("--per-view", action="store_true", help="include every view's record")
    parser.add_argument("--json", action="store_true", help="print JSON (the only output)")
    parser.add_argument("-v", "--verbose", action="store_true")
    args = parser.parse_args(argv)
    logging.basicConfig(level=logging.INFO if args.verbose else logging.WARNING)
    result = run(args)
    if args.json:
        print(json.dumps(result, indent=2))
    else:
        for key, value in result.items():
            if key not in ("per_view", "latency_ms"):
                print(f"{key}: {value}")
        for key, value in result["latency_ms"].items():
            print(f"latency {key}: {value}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
