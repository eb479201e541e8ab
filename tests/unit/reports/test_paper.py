"""The packaged paper results and the by-category comparison."""

from __future__ import annotations

import pytest

from optisight.evaluation.aggregate import summarize
from optisight.reports.paper import (
    PAPER_CATEGORY_OF_EXPERIMENT,
    compare_table,
    load_paper_results,
    paper_groups,
)
from optisight.reports.tables import to_csv, to_markdown


def test_packaged_csv_has_the_24_published_experiments():
    exps = load_paper_results()
    assert [e.experiment for e in exps] == list(range(1, 25))
    assert {e.vlm for e in exps[:12]} == {"Qwen3.5-2B"}
    assert {e.vlm for e in exps[12:]} == {"Moondream2-2B"}
    e5 = exps[4]
    assert e5.values["execution_time_s"] == 59.0 and e5.values["vlm_requests"] == 8
    assert exps[3].values["min_obstacle_dist_m"] is None  # "N/A" in the paper
    # The printed ticks: 7 and 6 (the text says 8 and 7); by the >= 50 % rule: 7 and 7.
    assert sum(e.mission_success_published for e in exps[:12]) == 7
    assert sum(e.mission_success_published for e in exps[12:]) == 6
    assert sum(e.mission_success for e in exps[:12]) == 7
    assert sum(e.mission_success for e in exps[12:]) == 7
    assert exps[19].mission_success and not exps[19].mission_success_published  # experiment 20


def test_paper_groups_by_hand():
    groups = paper_groups()
    assert list(groups)[-1] == "overall"
    single = groups["single-obstacle"]
    assert single.experiments == (1, 2, 3, 4)
    assert single.mission_successes == 3
    assert single.means["success_rate_pct"].mean == pytest.approx((80 + 60 + 100 + 20) / 4)
    assert single.means["min_obstacle_dist_m"].mean == pytest.approx((0.34 + 0.27 + 1.33) / 3)
    assert groups["overall"].mission_successes == 14
    assert len(set(PAPER_CATEGORY_OF_EXPERIMENT.values())) == 6


def test_compare_table_puts_ours_beside_the_paper(record_factory):
    summary = summarize(
        [
            record_factory("exit-single-obstacle-01-v1", 0, success=True, total_steps=40),
            record_factory("exit-single-obstacle-01-v1", 1, success=False, total_steps=60),
        ]
    )
    table = compare_table(summary)
    assert table.full_columns == ["single-obstacle", "overall"]
    md = to_markdown(table)
    rate = next(ln for ln in md.splitlines() if ln.startswith("| **Success Rate**"))
    assert "50% / 65%" in rate  # ours: 1 of 2; paper: mean of 80, 60, 100, 20
    steps = next(ln for ln in md.splitlines() if ln.startswith("| **Total Steps**"))
    assert "50 / 52.8" in steps  # paper (64 + 62 + 50 + 35) / 4 = 52.75
    assert "paper experiments 1-4 (Qwen3.5-2B)" in md
    rows = to_csv(table).splitlines()
    assert rows[0] == "metric,single-obstacle,single-obstacle_paper,overall,overall_paper"
