"""Aggregation against numbers computed by hand."""

from __future__ import annotations

import math

import pytest

from optisight.evaluation.aggregate import dedupe_latest, mean_ci, summarize, summarize_scenario

A = "exit-single-obstacle-01-v1"
B = "exit-single-obstacle-02-v1"
C = "exit-two-obstacles-01-v1"


def _records(make):
    return [
        # A: 2 of 4 succeed, one run crashed without metrics.
        make(
            A,
            0,
            success=True,
            execution_time_wall_s=10.0,
            collisions=0,
            spl=0.8,
            min_obstacle_clearance_m=0.5,
        ),
        make(
            A,
            1,
            success=True,
            execution_time_wall_s=20.0,
            collisions=1,
            spl=0.6,
            min_obstacle_clearance_m=None,
        ),
        make(
            A,
            2,
            success=False,
            execution_time_wall_s=30.0,
            collisions=0,
            spl=0.0,
            min_obstacle_clearance_m=0.3,
        ),
        make(A, 3, crashed=True),
        # B: 0 of 2.
        make(B, 0, success=False, execution_time_wall_s=40.0),
        make(B, 1, success=False, execution_time_wall_s=60.0),
        # C: 1 of 1, another category.
        make(C, 0, category="two-obstacles", success=True, execution_time_wall_s=5.0),
    ]


def test_scenario_means_by_hand(record_factory):
    s = summarize_scenario([r for r in _records(record_factory) if r.scenario_id == A])
    assert (s.n_runs, s.successes, s.n_errors) == (4, 2, 1)
    assert s.success_rate_pct == 50.0
    assert s.mission_success is True  # 2 of 4 is "at least half"
    assert s.means["execution_time_wall_s"] == pytest.approx(20.0)  # crash left out
    assert s.means["collisions"] == pytest.approx(1 / 3)
    assert s.means["min_obstacle_clearance_m"] == pytest.approx(0.4)  # None left out
    assert s.means["spl"] == pytest.approx((0.8 + 0.6 + 0.0 + 0.0) / 4)  # crash counts as 0
    assert s.outcomes == {"error": 1, "success": 2, "truncated": 1}
    assert s.collided_runs == 1
    assert s.seeds == (0, 1, 2, 3)


def test_mission_success_needs_half_the_runs(record_factory):
    runs = [record_factory(A, i, success=i < 4) for i in range(10)]
    assert summarize_scenario(runs).mission_success is False  # 4 of 10
    runs = [record_factory(A, i, success=i < 5) for i in range(10)]
    assert summarize_scenario(runs).mission_success is True  # 5 of 10


def test_category_and_overall_by_hand(record_factory):
    summary = summarize(_records(record_factory))
    assert [s.scenario_id for s in summary.scenarios] == [A, B, C]
    assert list(summary.categories) == ["single-obstacle", "two-obstacles"]

    single = summary.categories["single-obstacle"]
    assert (single.n_scenarios, single.n_runs, single.mission_successes) == (2, 6, 1)
    assert single.success_rate_pct.mean == pytest.approx(25.0)
    # rates (50, 0): sd = 35.3553, t(0.975, 1) = 12.7062 -> half width 12.7062 * 25 = 317.655
    assert single.success_rate_pct.half_width == pytest.approx(317.655, abs=1e-3)
    assert single.pooled_success_rate_pct == pytest.approx(100 * 2 / 6)
    assert single.metrics["execution_time_wall_s"].mean == pytest.approx((20.0 + 50.0) / 2)
    assert single.scenarios_with_collision == 1

    overall = summary.overall
    assert overall.n_scenarios == 3 and overall.n_runs == 7 and overall.n_errors == 1
    assert overall.mission_successes == 2
    # rates (50, 0, 100): mean 50, sd 50, t(0.975, 2) = 4.302653 -> half 124.207
    assert overall.success_rate_pct.mean == pytest.approx(50.0)
    assert overall.success_rate_pct.half_width == pytest.approx(4.302653 * 50 / math.sqrt(3))
    assert overall.metrics["execution_time_wall_s"].mean == pytest.approx((20 + 50 + 5) / 3)
    assert summary.to_dict()["overall"]["mission_successes"] == 2


def test_mean_ci_edge_cases():
    assert mean_ci([]).mean is None
    one = mean_ci([2.5, None])
    assert (one.mean, one.ci_low, one.n) == (2.5, None, 1)
    same = mean_ci([1.0, 1.0, 1.0])
    assert (same.ci_low, same.ci_high) == (1.0, 1.0)


def test_dedupe_keeps_the_latest_record(record_factory):
    first = record_factory(A, 0, crashed=True)
    retry = record_factory(A, 0, success=True)
    other = record_factory(A, 1, success=False)
    out = dedupe_latest([first, other, retry])
    assert [r.key for r in out] == [(A, 0), (A, 1)]
    assert out[0].metrics is not None and out[0].metrics.success


def test_summarize_scenario_rejects_mixed_input(record_factory):
    with pytest.raises(ValueError, match="several scenarios"):
        summarize_scenario([record_factory(A, 0), record_factory(B, 0)])
