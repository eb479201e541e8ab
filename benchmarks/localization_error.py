"""How far the agent's pose estimate is from the true pose: raw odometry against the
scan-matched estimate, from the traces of an evaluation folder (nothing is re-run).

    optisight eval --suite house24 --runs 3 --workers 2 --out RUN    # realistic sensing
    python benchmarks/localization_error.py RUN --json

Every ``step`` event holds the true pose (``pose``) and, with noisy odometry, the odometry's
estimate (``pose_estimate``); every ``localized`` event holds the agent's correction of the
odometry frame from that step on. Per episode the script prints the final and the largest
position and heading errors of both, and over the folder their median and 90th percentile.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path
from typing import Any

import numpy as np

from optisight.evaluation.suite_runner import episode_dir, load_records
from optisight.geometry.camera import wrap_angle


def _corrected(pose: list[float], c: tuple[float, float, float]) -> list[float]:
    tx, ty, yaw = c
    x, y = pose[0], pose[1]
    return [
        math.cos(yaw) * x - math.sin(yaw) * y + tx,
        math.sin(yaw) * x + math.cos(yaw) * y + ty,
        pose[2] + yaw,
    ]


def _error(est: list[float], true: list[float]) -> tuple[float, float]:
    d = est[2] - true[2]
    return math.hypot(est[0] - true[0], est[1] - true[1]), abs(math.degrees(float(wrap_angle(d))))


def episode_errors(trace: Path) -> dict[str, float] | None:
    """Final and largest errors of the raw and the corrected estimate, or ``None`` when the
    trace has no odometry estimate (ideal sensing)."""
    correction = (0.0, 0.0, 0.0)
    raw, fixed = [], []
    for line in trace.read_text().splitlines():
        e = json.loads(line)
        if e["type"] == "localized":
            correction = tuple(e["correction"])  # type: ignore[assignment]
        elif e["type"] == "step" and "pose_estimate" in e:
            raw.append(_error(e["pose_estimate"], e["pose"]))
            fixed.append(_error(_corrected(e["pose_estimate"], correction), e["pose"]))
    if not raw:
        return None
    r, f = np.array(raw), np.array(fixed)
    return {
        "raw_final_m": float(r[-1, 0]),
        "raw_final_deg": float(r[-1, 1]),
        "raw_max_m": float(r[:, 0].max()),
        "raw_max_deg": float(r[:, 1].max()),
        "corrected_final_m": float(f[-1, 0]),
        "corrected_final_deg": float(f[-1, 1]),
        "corrected_max_m": float(f[:, 0].max()),
        "corrected_max_deg": float(f[:, 1].max()),
    }


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("run", type=Path, help="an evaluation folder (optisight eval --out)")
    ap.add_argument("--json", action="store_true", help="print only the JSON summary")
    args = ap.parse_args(argv)
    episodes: list[dict[str, Any]] = []
    for rec in load_records(args.run):
        errs = episode_errors(episode_dir(args.run, rec.scenario_id, rec.seed) / "trace.jsonl")
        if errs is not None:
            episodes.append({"scenario": rec.scenario_id, "seed": rec.seed, **errs})
    if not episodes:
        print(f"{args.run}: no trace has an odometry estimate (ideal sensing?)", file=sys.stderr)
        return 1
    keys = [k for k in episodes[0] if k not in ("scenario", "seed")]
    summary = {
        "run": str(args.run),
        "episodes": len(episodes),
        "median": {k: round(float(np.median([e[k] for e in episodes])), 4) for k in keys},
        "p90": {k: round(float(np.percentile([e[k] for e in episodes], 90)), 4) for k in keys},
    }
    if not args.json:
        for e in episodes:
            print(
                f"{e['scenario']} s{e['seed']}: final raw {e['raw_final_m']:.3f} m "
                f"{e['raw_final_deg']:.1f} deg, corrected {e['corrected_final_m']:.3f} m "
                f"{e['corrected_final_deg']:.1f} deg"
            )
    print(json.dumps(summary, indent=2))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
