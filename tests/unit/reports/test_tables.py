"""Tables hold the right values in every format."""

from __future__ import annotations

import csv
import io

from optisight.evaluation.aggregate import summarize
from optisight.reports.tables import category_table, scenario_table, to_csv, to_latex, to_markdown

A = "exit-single-obstacle-01-v1"
B = "exit-two-obstacles-01-v1"


def _summary(make):
    return summarize(
        [
            make(
                A,
                0,
                success=True,
                execution_time_wall_s=30.0,
                total_distance_m=5.0,
                total_steps=60,
                collisions=0,
                min_obstacle_clearance_m=0.3,
            ),
            make(
                A,
                1,
                success=True,
                execution_time_wall_s=33.0,
                total_distance_m=5.06,
                total_steps=68,
                collisions=1,
                min_obstacle_clearance_m=0.38,
            ),
            make(
                B,
                0,
                category="two-obstacles",
                success=False,
                execution_time_wall_s=60.0,
                collisions=3,
                min_obstacle_clearance_m=None,
                vlm_requests=8,
                total_steps=111,
            ),
        ]
    )


def _md_row(md: str, label: str) -> list[str]:
    line = next(ln for ln in md.splitlines() if ln.startswith(f"| **{label}**"))
    return [c.strip() for c in line.strip("|").split("|")][1:]


def test_markdown_scenario_table_values(record_factory):
    md = to_markdown(scenario_table(_summary(record_factory)))
    assert _md_row(md, "Mission Success") == ["✓", "✗"]
    assert _md_row(md, "Success Rate") == ["100%", "0%"]
    assert _md_row(md, "Execution Time") == ["31.5 s", "60.0 s"]
    assert _md_row(md, "Total Distance") == ["5.03 m", "4.00 m"]
    assert _md_row(md, "Total Steps") == ["64", "111"]
    assert _md_row(md, "Collisions") == ["0.5", "3"]
    assert _md_row(md, "VLM Requests") == ["0", "8"]
    assert _md_row(md, "Min Obstacle Dist") == ["0.34 m", "N/A"]
    assert "SPL" in md and "Parse Failures" in md
    assert f"- `S01`: {A} (single-obstacle, 2 runs)" in md


def test_category_table_has_counts_and_intervals(record_factory):
    md = to_markdown(category_table(_summary(record_factory)))
    header = next(ln for ln in md.splitlines() if ln.startswith("| Metric"))
    assert "Single obstacle" in header and "Two obstacles" in header and "Overall" in header
    assert _md_row(md, "Mission Success") == ["1/1", "0/1", "1/2"]
    # overall success rate: rates (100, 0) -> mean 50, half width 12.7062 * 50 = 635.3
    assert _md_row(md, "Success Rate")[2] == "50 ± 635.3%"


def test_csv_is_raw_numbers_in_the_same_layout(record_factory):
    rows = list(csv.reader(io.StringIO(to_csv(scenario_table(_summary(record_factory))))))
    assert rows[0] == ["metric", A, B]
    by_label = {r[0]: r[1:] for r in rows[1:]}
    assert by_label["Mission Success"] == ["1", "0"]
    assert float(by_label["Execution Time"][0]) == 31.5
    assert by_label["Min Obstacle Dist"][1] == ""


def test_latex_is_booktabs_split_in_groups_of_twelve(record_factory):
    recs = [
        record_factory(f"exit-single-obstacle-{i:02d}-v1", 0, success=i % 2 == 0)
        for i in range(1, 15)
    ]
    tex = to_latex(scenario_table(summarize(recs)), label="tab:ours")
    assert tex.count(r"\begin{table*}") == 2
    assert tex.count(r"\toprule") == 2 and tex.count(r"\bottomrule") == 2
    assert r"\label{tab:ours-1}" in tex and r"\label{tab:ours-2}" in tex
    first, second = tex.split(r"\end{table*}")[:2]
    assert r"\textbf{S12}" in first and r"\textbf{S13}" not in first
    assert r"\textbf{S13}" in second and r"\textbf{S14}" in second
    assert "\\textbf{Mission Success} & \\xmark & \\cmark" in first
    assert r"100\%" in first and r"\providecommand{\cmark}" in tex
    assert "exit-single-obstacle-01-v1" in first  # the legend in the caption
