"""The evaluation report of a run folder: Markdown always, LaTeX / CSV on request, figures.

Reads ``DIR/results.jsonl`` and ``DIR/run.json`` (never runs episodes) and writes
``DIR/report.md``, ``DIR/summary.json`` (the aggregate numbers), optionally ``DIR/report.tex``
and ``DIR/report.csv`` (+ ``report_categories.csv``, ``report_paper.csv``), and the figures in
``DIR/figures/``.
"""

from __future__ import annotations

import json
import logging
from collections.abc import Iterable
from pathlib import Path
from typing import Any

from optisight.errors import ConfigError, EvaluationError
from optisight.evaluation.aggregate import EvaluationSummary, summarize
from optisight.evaluation.records import EpisodeRecord
from optisight.evaluation.suite_runner import RESULTS_FILE, load_records, read_run_info
from optisight.reports.provenance import (
    PAPER_CONFIGURATION,
    SUCCESS_DEFINITION,
    RunProvenance,
    provenance,
)
from optisight.reports.tables import category_table, scenario_table, to_csv, to_latex, to_markdown

log = logging.getLogger(__name__)

FORMATS: tuple[str, ...] = ("md", "latex", "csv")
"""Report formats; Markdown is always written."""


def _fmt_ci(mean: float | None, half: float | None, unit: str = "") -> str:
    if mean is None:
        return "N/A"
    return f"{mean:.1f}{unit}" + (f" ± {half:.1f}{unit}" if half is not None else "")


def _header(
    info: dict[str, Any] | None,
    records: list[EpisodeRecord],
    s: EvaluationSummary,
    prov: RunProvenance,
) -> str:
    o = s.overall
    lines = [
        "# OptiSight evaluation report",
        "",
        f"**What ran**: {prov.line()}.",
        "",
        f"- suite: `{(info or {}).get('suite') or 'custom'}`; config hash "
        f"`{(info or {}).get('config_hash', records[0].config_hash)}`",
        f"- agent `{'/'.join(prov.agents)}`, grounder `{'/'.join(prov.grounders)}`, "
        f"reasoner `{'/'.join(prov.reasoners)}`, simulator `{'/'.join(prov.simulator)}`",
        f"- {o.n_scenarios} scenarios, {o.n_runs} episodes, {o.n_errors} crashed",
        f"- {SUCCESS_DEFINITION}",
        "",
        f"**Overall**: Mission Success {o.mission_successes}/{o.n_scenarios} scenarios; success "
        f"rate {_fmt_ci(o.success_rate_pct.mean, o.success_rate_pct.half_width, '%')} "
        f"(95 % CI across scenarios; pooled over episodes {o.pooled_success_rate_pct:.1f}%); "
        f"SPL {_fmt_ci2(o.metrics['spl'].mean)}; "
        f"{o.scenarios_with_collision} scenarios with any collision ({o.collided_runs} episodes).",
        "",
        "Outcomes: " + ", ".join(f"{k} {v}" for k, v in o.outcomes.items()),
        "",
    ]
    return "\n".join(lines)


def _fmt_ci2(x: float | None) -> str:
    return "N/A" if x is None else f"{x:.2f}"


def _norm_formats(formats: Iterable[str]) -> set[str]:
    fs = set(formats) | {"md"}
    bad = sorted(fs - set(FORMATS))
    if bad:
        raise ConfigError(f"unknown report formats {bad}; choose from: {', '.join(FORMATS)}")
    return fs


def write_report(
    run_dir: Path | str,
    *,
    formats: Iterable[str] = ("md",),
    compare_paper: bool = False,
    figures: bool = True,
) -> dict[str, Path]:
    """Write the report files of an evaluation folder.

    Args:
        run_dir: The folder ``optisight eval`` wrote.
        formats: Any of :data:`FORMATS` (Markdown is always written).
        compare_paper: Add the by-category comparison with the paper's published values.
        figures: Draw the figures into ``run_dir/figures``.

    Returns:
        Name -> path of every file written.

    Raises:
        EvaluationError: The folder holds no results.
    """
    out = Path(run_dir)
    fs = _norm_formats(formats)
    records = load_records(out)
    if not records:
        raise EvaluationError(
            f"no episode records in {out / RESULTS_FILE}; run `optisight eval --out {out}` first"
        )
    info = read_run_info(out)
    summary = summarize(records)
    prov = provenance(records)
    scen, cats = scenario_table(summary), category_table(summary)
    written: dict[str, Path] = {}

    md = [
        _header(info, records, summary, prov),
        "## By category and overall",
        "",
        cats.caption,
        "",
        to_markdown(cats),
        "## By scenario",
        "",
        scen.caption,
        "",
        to_markdown(scen),
    ]
    md += _failure_section(out, records, list(summary.categories))
    comp = None
    if compare_paper:
        from optisight.reports.paper import compare_table

        comp = compare_table(summary)
        md += [
            "## Compared with the paper (by category and overall only)",
            "",
            f"Configurations compared: {prov.line()}; paper: {PAPER_CONFIGURATION}.",
            "",
            comp.caption,
            "",
            _PAPER_NOTE,
            "",
            to_markdown(comp),
        ]
    if figures:
        from optisight.reports.figures import write_figures

        figs = write_figures(summary, records, out / "figures")
        written.update({f"figure:{k}": v for k, v in figs.items()})
        md += ["## Figures", ""] + [f"![{k}](figures/{v.name})" for k, v in figs.items()] + [""]

    written["report.md"] = _write(out / "report.md", "\n".join(md))
    summary_json = {**summary.to_dict(), "provenance": prov.to_dict()}
    written["summary.json"] = _write(
        out / "summary.json", json.dumps(summary_json, indent=2, sort_keys=True) + "\n"
    )
    if "latex" in fs:
        parts = [
            to_latex(cats, label="tab:categories"),
            to_latex(scen, label="tab:scenarios", preamble=False),
        ]
        if comp is not None:
            parts.append(to_latex(comp, label="tab:paper", preamble=False))
        written["report.tex"] = _write(out / "report.tex", "\n".join(parts))
    if "csv" in fs:
        written["report.csv"] = _write(out / "report.csv", to_csv(scen))
        written["report_categories.csv"] = _write(out / "report_categories.csv", to_csv(cats))
        if comp is not None:
            written["report_paper.csv"] = _write(out / "report_paper.csv", to_csv(comp))
    return written


_PAPER_NOTE = (
    "Cells read *ours / paper*. The paper's 24 experiments ran in other (Habitat) scenes with "
    "GPU VLMs; they are mapped to categories as documented in `optisight.reports.paper` "
    "(an assumption: four consecutive experiments per category). Its Execution Time includes "
    "model latency and fixed pauses, and its step and VLM-request counts were computed "
    "differently, so read the comparison as indicative only."
)


def _failure_section(out: Path, records: list[EpisodeRecord], categories: list[str]) -> list[str]:
    """The failure-cause table (empty when every episode succeeded)."""
    from optisight.reports.failures import diagnose_run, failure_table

    causes = diagnose_run(out, records)
    if all(c.cause is None for c in causes):
        return []
    table = failure_table(records, causes, categories)
    return ["## Failure causes by category", "", table.caption, "", to_markdown(table)]


def _write(path: Path, text: str) -> Path:
    path.write_text(text, encoding="utf-8")
    return path
