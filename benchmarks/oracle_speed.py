"""Oracle speed and geodesic accuracy over a suite: build, cost-to-go, path queries.

    python benchmarks/oracle_speed.py --json [--suite paper24] [--seeds 3]

For every scenario and seed it times the oracle construction (exact clearance field, free
grid), the first geodesic query (cost-to-go map + traceback + line-of-sight shortening), a
second (cached) query, and the sealed-exit connectivity check; it also reports the ratio of
the geodesic distance to the straight-line distance from the start to the exit threshold.
"""

from __future__ import annotations

import argparse
import json
import platform
import statistics
import time
from typing import Any

import numpy as np

from optisight.scenarios.suites import get_suite
from optisight.sim.oracle import Oracle


def _timed(fn: Any) -> tuple[Any, float]:
    t0 = time.perf_counter()
    out = fn()
    return out, (time.perf_counter() - t0) * 1000.0


def run(suite: str, seeds: int) -> dict[str, Any]:
    """Measure the oracle on the first ``seeds`` seeds of every scenario of ``suite``."""
    rows = []
    for scenario in get_suite(suite):
        for seed in scenario.seeds[:seeds]:
            spec = scenario.scene(seed)
            start = scenario.start_pose(seed).xy
            oracle, build_ms = _timed(lambda spec=spec: Oracle(spec))
            geo, first_ms = _timed(lambda o=oracle, s=start: o.geodesic_distance_m(s))
            _, again_ms = _timed(lambda o=oracle, s=start: o.geodesic_distance_m(s))
            _, sealed_ms = _timed(lambda o=oracle, s=start: o.reachable(s, seal_exit=True))
            centre = spec.exit_threshold()[0]
            rows.append(
                {
                    "id": scenario.id,
                    "seed": seed,
                    "cells": int(np.prod(oracle.grid_shape)),
                    "build_ms": build_ms,
                    "first_query_ms": first_ms,
                    "cached_query_ms": again_ms,
                    "sealed_check_ms": sealed_ms,
                    "geodesic_m": geo,
                    "geodesic_over_straight": geo / float(np.linalg.norm(centre - start)),
                }
            )

    def stat(key: str) -> dict[str, float]:
        vals = [r[key] for r in rows]
        return {"median": statistics.median(vals), "max": max(vals)}

    return {
        "suite": suite,
        "seeds_per_scenario": seeds,
        "queries": len(rows),
        "python": platform.python_version(),
        "build_ms": stat("build_ms"),
        "first_query_ms": stat("first_query_ms"),
        "cached_query_ms": stat("cached_query_ms"),
        "sealed_check_ms": stat("sealed_check_ms"),
        "geodesic_over_straight": stat("geodesic_over_straight"),
        "rows": rows,
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--suite", default="paper24")
    parser.add_argument("--seeds", type=int, default=3)
    parser.add_argument("--json", action="store_true", help="print the full JSON")
    args = parser.parse_args()
    result = run(args.suite, args.seeds)
    if args.json:
        print(json.dumps(result, indent=2))
    else:
        print(json.dumps({k: v for k, v in result.items() if k != "rows"}, indent=2))


if __name__ == "__main__":
    main()
