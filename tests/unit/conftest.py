"""Shared unit-test factories: episode records for the evaluation and report tests."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import pytest

from optisight.evaluation.records import EpisodeMetrics, EpisodeRecord


def make_record(
    scenario_id: str = "exit-single-obstacle-01-v1",
    seed: int = 0,
    *,
    category: str = "single-obstacle",
    crashed: bool = False,
    error: str | None = None,
    **metrics: Any,
) -> EpisodeRecord:
    """A record with plausible metrics; keyword arguments override single metrics."""
    m: dict[str, Any] = {
        "success": True,
        "claimed_success": True,
        "outcome": "success",
        "execution_time_wall_s": 10.0,
        "execution_time_sim_s": 20.0,
        "total_distance_m": 4.0,
        "total_steps": 40,
        "collisions": 0,
        "recoveries": 0,
        "vlm_requests": 0,
        "reasoner_requests": 2,
        "parse_failures": 0,
        "reasoner_errors": 0,
        "grounder_calls": 5,
        "grounder_errors": 0,
        "min_obstacle_clearance_m": 0.5,
        "min_surface_clearance_m": 0.3,
        "geodesic_start_m": 3.5,
        "spl": 0.875,
        "soft_spl": 0.875,
        "final_distance_to_goal_m": 0.0,
    }
    m.update(metrics)
    if "success" in metrics and not metrics["success"] and "outcome" not in metrics:
        m["outcome"] = "truncated"
    return EpisodeRecord(
        scenario_id=scenario_id,
        category=category,
        seed=seed,
        config={"agent": "oracle-path"},
        config_hash="0123456789ab",
        agent="oracle-path",
        grounder="sim-semantic",
        grounder_is_oracle=True,
        reasoner="heuristic",
        used_vlm=False,
        metrics=None if crashed else EpisodeMetrics(**m),
        trajectory=[[0.0, 0.0, 0.0], [1.0, 0.0, 0.0]],
        error=error if error is not None else ("Traceback: boom" if crashed else None),
    )


@pytest.fixture
def record_factory() -> Callable[..., EpisodeRecord]:
    """The :func:`make_record` factory."""
    return make_record
