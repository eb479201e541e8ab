"""The paper's published results (package data) and a side-by-side comparison by category.

``data/paper_results.csv`` holds the values of the paper's Tables 1-2: 24 experiments, the
first 12 with Qwen3.5-2B, the last 12 with Moondream2-2B, 10 runs each, in AI Habitat scenes.

**The paper's experiments are not our scenes.** The paper names six challenge categories but does
not say which experiment belongs to which. We assume its experiments are listed in the order of
its categories, four consecutive experiments per category (as our ``paper24`` suite is):

====================  ===========================
category              paper experiments (assumed)
====================  ===========================
single-obstacle       1-4
two-obstacles         5-8
semantic-disambiguation  9-12
partial-observability 13-16
extreme-viewpoint     17-20
reflective-surface    21-24
====================  ===========================

So each category's paper figures come from one VLM (Qwen3.5-2B for the first three, Moondream2-2B
for the last three). The comparison is therefore **by category and overall only**; a
per-scenario comparison would be meaningless. The mapping is data
(:data:`PAPER_CATEGORY_OF_EXPERIMENT`) and can be replaced.

Caveats carried into the report: the paper's Mission Success flag for experiment 20 is ✗
although its success rate is 100 %, and its text counts 8 successful scenarios in Table 1 where
the table shows 7. We apply our own rule (success in at least half of the runs) to the published
success rates, which gives 7 of 12 and 7 of 12; the published flags are kept as
``mission_success_published``. The paper's Execution Time includes
GPU model latency and fixed pauses in Habitat; its step and VLM-request counts were not computed
the way ours are (ours count executed actions and VLM replies only).
"""

from __future__ import annotations

import csv
import io
from dataclasses import dataclass
from importlib import resources

from optisight.evaluation.aggregate import CATEGORY_ORDER, EvaluationSummary, MeanCI, mean_ci
from optisight.reports.tables import PAPER_ROWS, Cell, Row, RowSpec, Table, group_cell

PAPER_CATEGORY_OF_EXPERIMENT: dict[int, str] = {
    exp: CATEGORY_ORDER[(exp - 1) // 4] for exp in range(1, 25)
}
"""Assumed category of each paper experiment (four consecutive experiments per category)."""

_PAPER_KEYS: dict[str, str] = {
    "success_rate_pct": "success_rate_pct",
    "execution_time_wall_s": "execution_time_s",
    "total_distance_m": "total_distance_m",
    "total_steps": "total_steps",
    "collisions": "collisions",
    "recoveries": "recoveries",
    "vlm_requests": "vlm_requests",
    "min_obstacle_clearance_m": "min_obstacle_dist_m",
}
"""Our summary key -> the paper CSV column."""


@dataclass(frozen=True)
class PaperExperiment:
    """One column of the paper's Tables 1-2.

    Attributes:
        experiment: Experiment number (1-24).
        vlm: The VLM it used.
        category: Its category under :data:`PAPER_CATEGORY_OF_EXPERIMENT`.
        mission_success: Mission Success by our rule (published success rate >= 50 %).
        mission_success_published: The flag printed in the paper's table.
        values: The published numbers keyed by CSV column (``None`` for N/A).
    """

    experiment: int
    vlm: str
    category: str
    mission_success: bool
    mission_success_published: bool
    values: dict[str, float | None]


def load_paper_results() -> list[PaperExperiment]:
    """The 24 published experiments, read from the packaged CSV."""
    text = (
        resources.files("optisight.reports")
        .joinpath("data/paper_results.csv")
        .read_text(encoding="utf-8")
    )
    out = []
    for row in csv.DictReader(io.StringIO(text)):
        exp = int(row["experiment"])
        out.append(
            PaperExperiment(
                experiment=exp,
                vlm=row["vlm"],
                category=PAPER_CATEGORY_OF_EXPERIMENT[exp],
                mission_success=float(row["success_rate_pct"]) >= 50.0,
                mission_success_published=row["mission_success_table"].strip() == "1",
                values={c: float(row[c]) if row[c].strip() else None for c in _PAPER_KEYS.values()},
            )
        )
    return out


@dataclass(frozen=True)
class PaperGroup:
    """The paper's experiments of one category (or all): means of the published values.

    Attributes:
        name: Category name or ``overall``.
        experiments: Experiment numbers.
        vlms: The VLMs these experiments used.
        mission_successes: Experiments with Mission Success by our rule.
        means: Mean of each published value over the experiments that report it.
    """

    name: str
    experiments: tuple[int, ...]
    vlms: tuple[str, ...]
    mission_successes: int
    means: dict[str, MeanCI]


def paper_groups(experiments: list[PaperExperiment] | None = None) -> dict[str, PaperGroup]:
    """Per-category groups in the paper's category order, then ``overall``."""
    exps = experiments if experiments is not None else load_paper_results()
    groups: dict[str, list[PaperExperiment]] = {c: [] for c in CATEGORY_ORDER}
    for e in exps:
        groups.setdefault(e.category, []).append(e)
    groups["overall"] = list(exps)
    return {
        name: PaperGroup(
            name=name,
            experiments=tuple(e.experiment for e in es),
            vlms=tuple(sorted({e.vlm for e in es})),
            mission_successes=sum(e.mission_success for e in es),
            means={c: mean_ci(e.values[c] for e in es) for c in _PAPER_KEYS.values()},
        )
        for name, es in groups.items()
        if es
    }


def _paper_cell(g: PaperGroup | None, key: str) -> Cell:
    if g is None:
        return Cell(None)
    if key == "mission_success":
        return Cell(float(g.mission_successes), of=len(g.experiments))
    col = _PAPER_KEYS.get(key)
    return Cell(g.means[col].mean if col else None)


def compare_table(summary: EvaluationSummary, rows: tuple[RowSpec, ...] = PAPER_ROWS) -> Table:
    """Our categories (and overall) beside the paper's: cells read ``ours / paper``.

    Only the categories present in ``summary`` are shown; our cells carry the 95 % interval.
    """
    paper = paper_groups()
    ours = [*summary.categories.values(), summary.overall]
    names = [g.name for g in ours]
    table_rows = []
    for r in rows:
        cells = []
        for g in ours:
            mine = group_cell(g, r.key)
            ref = _paper_cell(paper.get(g.name), r.key)
            cells.append(Cell(mine.value, mine.ci_half, mine.of, reference=ref))
        table_rows.append(Row(r.label, r.kind, cells))
    legend = [
        (
            _title(name),
            f"paper experiments {_ranges(paper[name].experiments)} ({', '.join(paper[name].vlms)})",
        )
        for name in names
        if name in paper
    ]
    return Table(
        columns=[_title(n) for n in names],
        rows=table_rows,
        caption=(
            "Ours / paper, by category and overall only (the paper's scenes are not ours; "
            "experiments mapped to categories as documented in optisight.reports.paper)."
        ),
        legend=legend,
        full_columns=names,
    )


def _title(name: str) -> str:
    return name.replace("-", " ").capitalize()


def _ranges(nums: tuple[int, ...]) -> str:
    """Consecutive runs joined with a dash.

    >>> _ranges((1, 2, 3, 7))
    '1-3, 7'
    """
    runs: list[list[int]] = []
    for n in nums:
        if runs and runs[-1][-1] == n - 1:
            runs[-1].append(n)
        else:
            runs.append([n])
    return ", ".join(f"{r[0]}-{r[-1]}" if len(r) > 1 else str(r[0]) for r in runs)
