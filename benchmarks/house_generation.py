"""Home generation time per instance and redraw counts for the house suites.

    python benchmarks/house_generation.py [--suite house24] [--seeds 10]

Draws every seed of every scenario of the suite (``Scenario.scene``: layout, furniture,
distractors, start pose, validation, redraws) and prints one JSON object: per scenario the
mean / max wall-clock seconds per instance and the mean number of draws it took (1 = no
redraw; layouts that did not fit count as draws), and overall
figures. Run it on an idle machine; the numbers scale with CPU load.
"""

from __future__ import annotations

import argparse
import json
import platform
import statistics
import time

import numpy as np

from optisight.scenarios.homes.generate import draw_home
from optisight.scenarios.homes.recipe import HomeRecipe
from optisight.scenarios.homes.suite import HOUSE24_RECIPES, HOUSE_SMOKE_RECIPES
from optisight.scenarios.scenario import episode_rng


def _draws(recipe: HomeRecipe, seed: int, sid: str) -> tuple[float, int]:
    t0 = time.perf_counter()
    _, draws = draw_home(recipe, episode_rng(sid, seed, "scene"))
    return time.perf_counter() - t0, draws


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--suite", choices=["house24", "house-smoke"], default="house24")
    ap.add_argument("--seeds", type=int, default=10)
    args = ap.parse_args()
    recipes = HOUSE24_RECIPES if args.suite == "house24" else HOUSE_SMOKE_RECIPES
    rows, all_t = [], []
    for r in recipes:
        sid = f"house-{r.name}-v1"
        ts, ds = zip(*(_draws(r, s, sid) for s in range(args.seeds)), strict=True)
        all_t.extend(ts)
        rows.append(
            {
                "scenario": sid,
                "mean_s": round(statistics.mean(ts), 3),
                "max_s": round(max(ts), 3),
                "mean_draws": statistics.mean(ds),
            }
        )
    print(
        json.dumps(
            {
                "benchmark": "house_generation",
                "suite": args.suite,
                "instances": len(all_t),
                "mean_s_per_instance": round(float(np.mean(all_t)), 3),
                "median_s_per_instance": round(float(np.median(all_t)), 3),
                "max_s_per_instance": round(float(np.max(all_t)), 3),
                "total_s": round(float(np.sum(all_t)), 1),
                "python": platform.python_version(),
                "scenarios": rows,
            },
            indent=1,
        )
    )


if __name__ == "__main__":
    main()
