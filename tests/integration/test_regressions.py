"""Episodes that once crashed, run again end to end (real MuJoCo, realistic sensing)."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

from optisight.cli.options import scenario_defaults
from optisight.evaluation.runner import run_episode
from optisight.scenarios.suites import get_scenario


def test_a_doorway_seen_through_only_at_its_edges_is_rejected_not_a_crash(tmp_path: Path) -> None:
    """The depth-geometry grounder took the maximum of an empty selection on one view of this
    home (realistic depth), which ended the episode with a ValueError."""
    scenario = get_scenario("house-smoke-extreme-viewpoint-v1")
    base = scenario_defaults([scenario])
    assert base is not None  # the house suites run with realistic sensing
    record = run_episode(scenario, 0, replace(base, agent="random-doorway"), tmp_path)
    assert record.error is None, record.error
    assert record.metrics is not None and record.metrics.total_steps > 0
