"""How alike MuJoCo and Habitat-Sim images are: per-channel mean absolute RGB difference.

    python benchmarks/habitat_rgb_diff.py [--suite paper24] [--seed 0] [--width 320]
        [--height 240] [--lighting unlit|lit] [--save-dir DIR]

For every scenario of the suite, both backends render the seeded start pose (same scene, same
camera, start tilt included). MuJoCo renders first, all scenes, then Habitat (a MuJoCo renderer
cannot work in a process after a Habitat simulator existed; the other order is fine). Needs a
Python with habitat_sim and OptiSight installed.

Printed JSON: per scenario ``mean_abs_rgb`` (R, G, B; 0..255 over all pixels), ``mean_abs``
(their mean), ``instance_agreement`` (fraction of pixels where both backends see the same
instance id; ids and names are the same in both exports) and ``depth_median_abs_m``
(median |depth difference| over pixels finite in both), then the means over the suite.
``--save-dir`` also writes ``<scenario>.png``: MuJoCo left, Habitat right.
"""

from __future__ import annotations

import argparse
import json
import logging
import os
import platform
import sys
import tempfile
from pathlib import Path
from typing import Any

import numpy as np

os.environ.setdefault("MUJOCO_GL", "egl")

log = logging.getLogger("habitat_rgb_diff")


def _frames(sim: Any, seed: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    obs, _ = sim.reset(seed=seed)
    ids = obs.ground_truth.instance_ids if obs.ground_truth is not None else None
    sim.close()
    return obs.rgb.astype(np.int16), obs.depth_m, ids


def compare(args: argparse.Namespace) -> dict[str, Any]:
    """Render every start pose in both backends and summarise the differences."""
    from optisight.scenarios.suites import get_suite
    from optisight.sim.base import SimConfig
    from optisight.sim.habitat import HabitatConfig, HabitatSimulator, habitat_version
    from optisight.sim.mujoco.simulator import MujocoSimulator

    cfg = SimConfig(width=args.width, height=args.height, render_segmentation=True)
    scenarios = get_suite(args.suite)
    mujoco_frames = [_frames(MujocoSimulator(s, cfg), args.seed) for s in scenarios]
    cache = args.cache_dir or tempfile.mkdtemp(prefix="optisight-rgb-diff-")
    hab_cfg = HabitatConfig(cache_dir=cache, lighting=args.lighting)
    rows = []
    for scenario, (rgb_m, depth_m, ids_m) in zip(scenarios, mujoco_frames, strict=True):
        rgb_h, depth_h, ids_h = _frames(HabitatSimulator(scenario, cfg, hab_cfg), args.seed)
        per_channel = np.abs(rgb_m - rgb_h).reshape(-1, 3).mean(axis=0)
        both = np.isfinite(depth_m) & np.isfinite(depth_h)
        rows.append(
            {
                "scenario": scenario.id,
                "mean_abs_rgb": [round(float(c), 2) for c in per_channel],
                "mean_abs": round(float(per_channel.mean()), 2),
                "instance_agreement": round(float((ids_m == ids_h).mean()), 4),
                "depth_median_abs_m": round(float(np.median(np.abs(depth_m - depth_h)[both])), 5),
            }
        )
        if args.save_dir:
            from PIL import Image

            out = Path(args.save_dir)
            out.mkdir(parents=True, exist_ok=True)
            pair = np.concatenate([rgb_m, rgb_h], axis=1).astype(np.uint8)
            Image.fromarray(pair).save(out / f"{scenario.id}.png")
        log.info("%s: %s", scenario.id, rows[-1]["mean_abs_rgb"])
    summary = {
        key: round(float(np.mean([r[key] for r in rows])), 4)
        for key in ("mean_abs", "instance_agreement", "depth_median_abs_m")
    }
    summary["mean_abs_rgb"] = [
        round(float(np.mean([r["mean_abs_rgb"][c] for r in rows])), 2) for c in range(3)
    ]
    return {
        "benchmark": "habitat_rgb_diff",
        "suite": args.suite,
        "seed": args.seed,
        "resolution": [args.width, args.height],
        "lighting": args.lighting,
        "habitat_sim": habitat_version(),
        "python": platform.python_version(),
        "scenarios": rows,
        "mean": summary,
    }


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--suite", default="paper24")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--width", type=int, default=320)
    p.add_argument("--height", type=int, default=240)
    p.add_argument("--lighting", choices=("unlit", "lit"), default="unlit")
    p.add_argument("--cache-dir", default=None, help="export cache (default: a new temp folder)")
    p.add_argument("--save-dir", default=None, help="write side-by-side PNGs here")
    args = p.parse_args(argv)
    logging.basicConfig(level=logging.INFO, stream=sys.stderr, format="%(message)s")
    print(json.dumps(compare(args), indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
