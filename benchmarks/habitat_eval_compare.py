"""Compare two ``optisight eval`` folders of the same suite, e.g. MuJoCo vs Habitat (JSON out).

    optisight eval --sim mujoco  --suite paper24 --runs 1 --workers 1 --out runs/mj
    optisight eval --sim habitat --suite paper24 --runs 1 --workers 1 --out runs/hab
    python benchmarks/habitat_eval_compare.py runs/mj runs/hab

For each folder: episodes, successes, mean SPL, mean steps, and wall time per step (the sum of
the episodes' ``execution_time_wall_s`` over the sum of their steps, in milliseconds). For the
episodes both folders hold (same scenario and seed): how many end with the same outcome and
step count, and the largest distance (metres) between the two robots' positions at the same
step, over the steps both trajectories have.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any

import numpy as np


def load(folder: Path) -> dict[tuple[str, int], dict[str, Any]]:
    """The episode records of an eval folder, keyed by (scenario id, seed)."""
    path = folder / "results.jsonl"
    if not path.is_file():
        raise SystemExit(f"{path} not found: pass the --out folder of an optisight eval")
    rows = [json.loads(line) for line in path.read_text().splitlines() if line.strip()]
    return {(r["scenario_id"], int(r["seed"])): r for r in rows}


def summary(rows: dict[tuple[str, int], dict[str, Any]]) -> dict[str, Any]:
    """Success, SPL, steps and wall time per step over the episodes."""
    m = [r["metrics"] for r in rows.values() if r.get("metrics")]
    steps = sum(int(x["total_steps"]) for x in m)
    wall = sum(float(x["execution_time_wall_s"]) for x in m)
    return {
        "episodes": len(rows),
        "crashed": sum(1 for r in rows.values() if r.get("error")),
        "successes": sum(1 for x in m if x["success"]),
        "spl_mean": round(float(np.mean([x["spl"] for x in m])), 4) if m else None,
        "steps_mean": round(steps / len(m), 2) if m else None,
        "wall_ms_per_step": round(1000.0 * wall / steps, 1) if steps else None,
    }


def agreement(
    a: dict[tuple[str, int], dict[str, Any]], b: dict[tuple[str, int], dict[str, Any]]
) -> dict[str, Any]:
    """How alike the episodes both folders hold are."""
    common = sorted(set(a) & set(b))
    same_outcome = same_steps = 0
    worst = 0.0
    for key in common:
        ma, mb = a[key]["metrics"], b[key]["metrics"]
        same_outcome += int(ma["outcome"] == mb["outcome"])
        same_steps += int(ma["total_steps"] == mb["total_steps"])
        ta, tb = np.asarray(a[key]["trajectory"])[:, :2], np.asarray(b[key]["trajectory"])[:, :2]
        n = min(len(ta), len(tb))
        if n:
            worst = max(worst, float(np.linalg.norm(ta[:n] - tb[:n], axis=1).max()))
    return {
        "episodes": len(common),
        "same_outcome": same_outcome,
        "same_steps": same_steps,
        "max_position_difference_m": round(worst, 5),
    }


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("first", type=Path, help="eval folder, e.g. the MuJoCo run")
    p.add_argument("second", type=Path, help="eval folder, e.g. the Habitat run")
    args = p.parse_args(argv)
    a, b = load(args.first), load(args.second)
    out = {
        "benchmark": "habitat_eval_compare",
        str(args.first): summary(a),
        str(args.second): summary(b),
        "agreement": agreement(a, b),
    }
    print(json.dumps(out, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
