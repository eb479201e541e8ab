"""Result tables in the paper's layout, as Markdown, CSV and LaTeX (booktabs).

The layout follows the paper's Tables 1-2: one column per scenario (the paper's "experiment"),
one row per metric — Mission Success, Success Rate, Execution Time, Total Distance, Total Steps,
Collisions, Recoveries, VLM Requests, Min Obstacle Dist — plus SPL, Soft SPL and Parse
Failures. Columns are split into groups of 12 like the paper. Scenario columns carry short
labels (``S01`` ...) with a legend giving the full ids, so that a 12-column table fits a page.

Tables are plain data (:class:`Table` of :class:`Cell`); the renderers only format.
*Execution Time* is the wall-clock time of the episode loop (rendering, grounding and reasoning
included), as in the paper.
"""

from __future__ import annotations

import csv
import io
import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Literal

from optisight.evaluation.aggregate import EvaluationSummary, GroupSummary, MeanCI, ScenarioSummary

Kind = Literal["check", "pct", "seconds", "metres", "count", "ratio"]

GROUP_SIZE = 12
"""Columns per table group (the paper prints 12 experiments per table)."""


@dataclass(frozen=True)
class Cell:
    """One table cell.

    Attributes:
        value: The number (or bool for ``check`` rows); ``None`` prints as N/A.
        ci_half: Half width of the 95 % interval, printed as ``± h`` when given.
        of: For ``check`` rows of groups: the number of scenarios (prints ``k/of``).
        reference: A second value printed after a slash (``ours / paper``).
    """

    value: float | bool | None
    ci_half: float | None = None
    of: int | None = None
    reference: Cell | None = None


@dataclass(frozen=True)
class Row:
    """One metric row: its label, its unit kind and one cell per column."""

    label: str
    kind: Kind
    cells: list[Cell]


@dataclass(frozen=True)
class Table:
    """A metric x column table.

    Attributes:
        columns: Column headers (short labels).
        rows: The metric rows.
        caption: One sentence for the caption.
        legend: ``(column label, description)`` pairs printed under the table.
        full_columns: Long column names for CSV headers (defaults to ``columns``).
    """

    columns: list[str]
    rows: list[Row]
    caption: str = ""
    legend: list[tuple[str, str]] = field(default_factory=list)
    full_columns: list[str] | None = None


@dataclass(frozen=True)
class RowSpec:
    """Which metric a row shows: its label, unit kind and summary key."""

    label: str
    kind: Kind
    key: str


PAPER_ROWS: tuple[RowSpec, ...] = (
    RowSpec("Mission Success", "check", "mission_success"),
    RowSpec("Success Rate", "pct", "success_rate_pct"),
    RowSpec("Execution Time", "seconds", "execution_time_wall_s"),
    RowSpec("Total Distance", "metres", "total_distance_m"),
    RowSpec("Total Steps", "count", "total_steps"),
    RowSpec("Collisions", "count", "collisions"),
    RowSpec("Recoveries", "count", "recoveries"),
    RowSpec("VLM Requests", "count", "vlm_requests"),
    RowSpec("Min Obstacle Dist", "metres", "min_obstacle_clearance_m"),
)
"""The paper's rows, in its order."""

EXTRA_ROWS: tuple[RowSpec, ...] = (
    RowSpec("Reasoner Requests", "count", "reasoner_requests"),
    RowSpec("SPL", "ratio", "spl"),
    RowSpec("Soft SPL", "ratio", "soft_spl"),
    RowSpec("Parse Failures", "count", "parse_failures"),
)
"""Rows the paper does not print."""

ROWS: tuple[RowSpec, ...] = PAPER_ROWS + EXTRA_ROWS


def scenario_cell(s: ScenarioSummary, key: str) -> Cell:
    """The cell of one scenario for a summary key."""
    if key == "mission_success":
        return Cell(s.mission_success)
    if key == "success_rate_pct":
        return Cell(s.success_rate_pct)
    return Cell(s.means[key])


def group_cell(g: GroupSummary, key: str) -> Cell:
    """The cell of a group (category / overall): mean +- 95 % CI half width."""
    if key == "mission_success":
        return Cell(float(g.mission_successes), of=g.n_scenarios)
    m: MeanCI = g.success_rate_pct if key == "success_rate_pct" else g.metrics[key]
    return Cell(m.mean, ci_half=m.half_width)


def scenario_table(summary: EvaluationSummary, rows: Sequence[RowSpec] = ROWS) -> Table:
    """One column per scenario (labels ``S01``...; the legend gives ids and categories)."""
    labels = [f"S{i + 1:02d}" for i in range(len(summary.scenarios))]
    return Table(
        columns=labels,
        rows=[
            Row(r.label, r.kind, [scenario_cell(s, r.key) for s in summary.scenarios]) for r in rows
        ],
        caption=(
            "Per-scenario results: means over the runs of each scenario "
            "(Mission Success: at least half of the runs succeed)."
        ),
        legend=[
            (lab, f"{s.scenario_id} ({s.category}, {s.n_runs} runs)")
            for lab, s in zip(labels, summary.scenarios, strict=True)
        ],
        full_columns=[s.scenario_id for s in summary.scenarios],
    )


def category_table(summary: EvaluationSummary, rows: Sequence[RowSpec] = ROWS) -> Table:
    """One column per category plus ``Overall``: means of scenario means +- 95 % CI."""
    groups = [*summary.categories.values(), summary.overall]
    return Table(
        columns=[_title(g.name) for g in groups],
        rows=[Row(r.label, r.kind, [group_cell(g, r.key) for g in groups]) for r in rows],
        caption=(
            "Per-category and overall results: mean of the per-scenario means with the 95 % "
            "Student-t interval across scenarios; Mission Success counts scenarios."
        ),
        full_columns=[g.name for g in groups],
    )


def _title(name: str) -> str:
    return name.replace("-", " ").capitalize()


# --------------------------------------------------------------------------- formatting


def _num(x: float, decimals: int) -> str:
    if abs(x - round(x)) < 1e-9:
        return str(round(x))
    return f"{x:.{decimals}f}"


def format_value(cell: Cell, kind: Kind, *, latex: bool = False) -> str:
    """A cell as text (``N/A`` for missing values)."""
    text = _format_one(cell, kind, latex=latex)
    if cell.reference is not None:
        text = f"{text} / {_format_one(cell.reference, kind, latex=latex)}"
    return text


def _format_one(cell: Cell, kind: Kind, *, latex: bool) -> str:
    v = cell.value
    if v is None or (isinstance(v, float) and not math.isfinite(v)):
        return "N/A"
    if kind == "check":
        if cell.of is not None:
            return f"{int(v)}/{cell.of}"
        if latex:
            return r"\cmark" if v else r"\xmark"
        return "✓" if v else "✗"
    pm = r" $\pm$ " if latex else " ± "
    unit = {"pct": r"\%" if latex else "%", "seconds": " s", "metres": " m"}.get(kind, "")
    text = _fmt(float(v), kind)
    if cell.ci_half is not None:
        text += pm + _fmt(cell.ci_half, kind)
    return text + unit


def _fmt(x: float, kind: Kind) -> str:
    """Numbers as the paper prints them: 1 decimal for times, 2 for metres and ratios,
    integers without decimals for percentages and counts."""
    if kind == "seconds":
        return f"{x:.1f}"
    if kind in ("metres", "ratio"):
        return f"{x:.2f}"
    return _num(x, 1)


def _groups(n: int, size: int) -> list[range]:
    return [range(i, min(n, i + size)) for i in range(0, max(n, 1), size)] if n else []


def to_markdown(table: Table, group_size: int = GROUP_SIZE) -> str:
    """Markdown pipe tables, split into groups of ``group_size`` columns, then the legend."""
    out: list[str] = []
    for cols in _groups(len(table.columns), group_size):
        header = ["Metric", *(table.columns[i] for i in cols)]
        out.append("| " + " | ".join(header) + " |")
        out.append("|" + "|".join(["---"] + [":---:"] * len(cols)) + "|")
        for row in table.rows:
            cells = [format_value(row.cells[i], row.kind) for i in cols]
            out.append(f"| **{row.label}** | " + " | ".join(cells) + " |")
        out.append("")
    if table.legend:
        out.extend(f"- `{lab}`: {text}" for lab, text in table.legend)
        out.append("")
    return "\n".join(out)


def to_csv(table: Table) -> str:
    """CSV in the same layout: a ``metric`` column, then one column per table column.

    Values are raw numbers (bools as 1/0, missing as empty). Columns with intervals get a
    companion ``<name>_ci95`` column holding the half width, and columns with reference values
    (the paper's) a ``<name>_paper`` column.
    """
    names = table.full_columns or table.columns
    n = len(names)
    with_ci = [any(r.cells[i].ci_half is not None for r in table.rows) for i in range(n)]
    with_ref = [any(r.cells[i].reference is not None for r in table.rows) for i in range(n)]
    header = ["metric"]
    for i, name in enumerate(names):
        header += [name] + ([f"{name}_ci95"] if with_ci[i] else [])
        header += [f"{name}_paper"] if with_ref[i] else []
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(header)
    for row in table.rows:
        line: list[str] = [row.label]
        for i, cell in enumerate(row.cells):
            line.append(_raw(cell.value))
            if with_ci[i]:
                line.append(_raw(cell.ci_half))
            if with_ref[i]:
                line.append(_raw(cell.reference.value if cell.reference else None))
        w.writerow(line)
    return buf.getvalue()


def _raw(v: float | bool | None) -> str:
    if v is None or (isinstance(v, float) and not math.isfinite(v)):
        return ""
    if isinstance(v, bool):
        return "1" if v else "0"
    return repr(round(float(v), 6))


LATEX_PREAMBLE = (
    "% Needs \\usepackage{booktabs}, \\usepackage{pifont} and \\usepackage{graphicx}.\n"
    "\\providecommand{\\cmark}{\\ding{51}}\n"
    "\\providecommand{\\xmark}{\\ding{55}}\n"
)
"""Macros the LaTeX tables use (check marks as in the paper)."""


def latex_escape(text: str) -> str:
    """Escape LaTeX special characters.

    >>> latex_escape("a_b & 50%")
    'a\\\\_b \\\\& 50\\\\%'
    """
    repl = {
        "\\": r"\textbackslash{}",
        "&": r"\&",
        "%": r"\%",
        "$": r"\$",
        "#": r"\#",
        "_": r"\_",
        "{": r"\{",
        "}": r"\}",
        "~": r"\textasciitilde{}",
        "^": r"\textasciicircum{}",
    }
    return "".join(repl.get(ch, ch) for ch in text)


def to_latex(
    table: Table,
    *,
    label: str = "tab:results",
    group_size: int = GROUP_SIZE,
    preamble: bool = True,
) -> str:
    """``table*`` environments with booktabs rules, one per group of ``group_size`` columns."""
    out: list[str] = [LATEX_PREAMBLE] if preamble else []
    groups = _groups(len(table.columns), group_size)
    for gi, cols in enumerate(groups):
        spec = "l" + "c" * len(cols)
        heads = " & ".join(rf"\textbf{{{latex_escape(table.columns[i])}}}" for i in cols)
        out += [
            r"\begin{table*}[ht]",
            r"\centering",
            r"\resizebox{\textwidth}{!}{%" if len(cols) > 8 else "",
            rf"\begin{{tabular}}{{{spec}}}",
            r"\toprule",
            rf"\textbf{{Metric}} & {heads} \\",
            r"\midrule",
        ]
        for row in table.rows:
            cells = " & ".join(format_value(row.cells[i], row.kind, latex=True) for i in cols)
            out.append(rf"\textbf{{{latex_escape(row.label)}}} & {cells} \\")
        out += [r"\bottomrule", r"\end{tabular}" + ("}" if len(cols) > 8 else "")]
        legend = [table.legend[i] for i in cols] if table.legend else []
        caption = latex_escape(table.caption)
        if len(groups) > 1:
            caption += f" (part {gi + 1} of {len(groups)})"
        if legend:
            caption += (
                " "
                + "; ".join(f"{latex_escape(lab)}: {latex_escape(text)}" for lab, text in legend)
                + "."
            )
        suffix = f"-{gi + 1}" if len(groups) > 1 else ""
        out += [rf"\caption{{{caption}}}", rf"\label{{{label}{suffix}}}", r"\end{table*}", ""]
    return "\n".join(line for line in out if line != "") + "\n"
