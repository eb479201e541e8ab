"""Episode metrics computed from the trace and the oracle — never from log text."""

from __future__ import annotations

import math
from collections import defaultdict
from itertools import pairwise
from typing import Any, Protocol

import numpy as np

from optisight.evaluation.records import EpisodeMetrics

CLEARANCE_SAMPLE_M = 0.05
"""Trajectory segments are sampled at this spacing for the clearance metrics."""


class MetricsOracle(Protocol):
    """What the metrics need from an oracle (grid or navmesh based)."""

    def is_success(self, xy: Any) -> bool: ...
    def clearance_m(self, xy: Any) -> float: ...
    def object_clearance_m(self, xy: Any) -> float: ...
    def geodesic_distance_m(self, xy: Any) -> float: ...


def compute_metrics(
    events: list[dict[str, Any]], oracle: MetricsOracle, *, wall_time_s: float, outcome_hint: str
) -> EpisodeMetrics:
    """Metrics of one episode.

    Args:
        events: The trace events (see :mod:`optisight.evaluation.runner` for their types).
        oracle: The scene oracle.
        wall_time_s: Wall-clock duration of the episode loop.
        outcome_hint: ``stopped``, ``truncated`` or ``error`` — how the loop ended when the agent
            did not end outside the room.
    """
    start = next(e for e in events if e["type"] == "episode_start")
    steps = [e for e in events if e["type"] == "step"]
    poses = [start["start_pose"]] + [s["pose"] for s in steps]
    xy = np.array([[p[0], p[1]] for p in poses], dtype=float)

    seg = np.diff(xy, axis=0)
    distance = float(np.linalg.norm(seg, axis=1).sum()) if len(seg) else 0.0
    samples = _densify(xy, CLEARANCE_SAMPLE_M)
    obj = [oracle.object_clearance_m(p) for p in samples]
    surf = [oracle.clearance_m(p) for p in samples]
    min_obj = min(obj) if obj and math.isfinite(min(obj)) else None
    min_surf = min(surf) if surf and math.isfinite(min(surf)) else None

    final = xy[-1]
    success = bool(oracle.is_success(final))
    claimed = any(e.get("claimed_success") for e in events if e["type"] == "decision")
    if success:
        outcome = "success"
    elif claimed:
        outcome = "false_claim"
    else:
        outcome = outcome_hint

    geo_start = float(oracle.geodesic_distance_m(xy[0]))
    geo_final = 0.0 if success else float(oracle.geodesic_distance_m(final))
    spl = soft_spl = 0.0
    if math.isfinite(geo_start) and geo_start > 0:
        ratio = geo_start / max(geo_start, distance)
        spl = ratio if success else 0.0
        progress = 1.0 if success else max(0.0, 1.0 - _finite(geo_final, geo_start) / geo_start)
        soft_spl = progress * ratio

    time_per_state: dict[str, float] = defaultdict(float)
    steps_per_state: dict[str, int] = defaultdict(int)
    for s in steps:
        time_per_state[s["state"]] += float(s.get("dt_sim_s", 0.0))
        steps_per_state[s["state"]] += 1

    replies = [e for e in events if e["type"] == "reasoner_reply"]
    grounds = [e for e in events if e["type"] == "grounder_call"]
    return EpisodeMetrics(
        success=success,
        claimed_success=claimed,
        outcome=outcome,
        execution_time_wall_s=round(wall_time_s, 3),
        execution_time_sim_s=round(steps[-1]["t_sim_s"], 3) if steps else 0.0,
        total_distance_m=round(distance, 4),
        total_steps=len(steps),
        collisions=sum(1 for s in steps if s["collided"]),
        recoveries=sum(1 for e in events if e["type"] == "transition" and e["to"] == "recover"),
        vlm_requests=sum(1 for r in replies if r.get("used_vlm")),
        reasoner_requests=len(replies),
        parse_failures=sum(1 for r in replies if not r.get("parse_ok") and not r.get("error")),
        reasoner_errors=sum(1 for r in replies if r.get("error")),
        # the FSM's own calls plus those a reasoner made for its replies (the heuristic's)
        grounder_calls=len(grounds) + sum(int(r.get("grounder_calls") or 0) for r in replies),
        grounder_errors=sum(1 for g in grounds if g.get("error")),
        min_obstacle_clearance_m=None if min_obj is None else round(min_obj, 4),
        min_surface_clearance_m=None if min_surf is None else round(min_surf, 4),
        geodesic_start_m=round(geo_start, 4) if math.isfinite(geo_start) else -1.0,
        spl=round(spl, 4),
        soft_spl=round(soft_spl, 4),
        final_distance_to_goal_m=round(_finite(geo_final, -1.0), 4),
        time_per_state_s={k: round(v, 3) for k, v in sorted(time_per_state.items())},
        steps_per_state=dict(sorted(steps_per_state.items())),
    )


def _densify(xy: np.ndarray, spacing_m: float) -> np.ndarray:
    """Points along a polyline at most ``spacing_m`` apart (vertices included)."""
    out = [xy[0]]
    for a, b in pairwise(xy):
        n = max(1, math.ceil(float(np.linalg.norm(b - a)) / spacing_m))
        out.extend(a + (b - a) * (i / n) for i in range(1, n + 1))
    return np.asarray(out)


def _finite(x: float, default: float) -> float:
    return x if math.isfinite(x) else default
