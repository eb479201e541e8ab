"""The HTML results browser: one self-contained ``report.html`` for an evaluation folder.

``optisight report DIR --format html`` writes it. The page holds the paper-style tables, a
sortable per-episode table (scenario, category, seed, outcome, steps, SPL, collisions, reasoner
requests, failure cause) and, per episode, its trajectory plot, its video when one was
recorded, its state timeline and its reasoner exchanges. Styles, script, images and videos are
inline: the file opens from disk with no server and no network.
"""

from __future__ import annotations

import logging
from importlib import resources
from pathlib import Path
from typing import Any

from optisight.errors import EvaluationError
from optisight.evaluation.aggregate import EvaluationSummary, summarize
from optisight.evaluation.records import EpisodeRecord
from optisight.evaluation.suite_runner import (
    RESULTS_FILE,
    episode_dir,
    load_records,
    read_run_info,
)
from optisight.evaluation.trace import read_trace
from optisight.reports.html_episode import (
    episode_anchor,
    esc,
    exchanges_html,
    failure_cause,
    media_html,
    timeline_svg,
)
from optisight.reports.provenance import SUCCESS_DEFINITION, provenance
from optisight.reports.tables import Table, category_table, format_value, scenario_table

log = logging.getLogger(__name__)

HTML_FILE = "report.html"
"""Name of the page inside the evaluation folder."""

EPISODE_COLUMNS: tuple[tuple[str, str], ...] = (
    ("Scenario", "text"),
    ("Category", "text"),
    ("Seed", "num"),
    ("Outcome", "text"),
    ("Steps", "num"),
    ("SPL", "num"),
    ("Collisions", "num"),
    ("Reasoner requests", "num"),
    ("Failure cause", "text"),
    ("", "text"),
)
"""Header and sort type of each per-episode column."""


def _asset(name: str) -> str:
    return resources.files("optisight.reports").joinpath("assets", name).read_text("utf-8")


def table_html(table: Table, css_class: str = "paper") -> str:
    """A paper-style metric x column table as HTML, with its caption and legend."""
    head = "".join(f"<th>{esc(c)}</th>" for c in ["Metric", *table.columns])
    body = "".join(
        f"<tr><th>{esc(row.label)}</th>"
        + "".join(f"<td>{esc(format_value(c, row.kind))}</td>" for c in row.cells)
        + "</tr>"
        for row in table.rows
    )
    legend = "".join(f"<li><code>{esc(a)}</code>: {esc(b)}</li>" for a, b in table.legend)
    return (
        f'<p class="note">{esc(table.caption)}</p><div style="overflow-x:auto">'
        f'<table class="{css_class}"><thead><tr>{head}</tr></thead><tbody>{body}</tbody>'
        f"</table></div>" + (f'<ul class="note">{legend}</ul>' if legend else "")
    )


def _header(info: dict[str, Any] | None, records: list[EpisodeRecord], s: EvaluationSummary) -> str:
    prov = provenance(records)
    o = s.overall
    rate = o.success_rate_pct
    ci = f" ± {rate.half_width:.1f}" if rate.half_width is not None else ""
    spl = o.metrics["spl"].mean
    return (
        "<h1>OptiSight evaluation report</h1>"
        f"<p><b>What ran</b>: {esc(prov.line())}.</p><ul>"
        f"<li>suite <code>{esc((info or {}).get('suite') or 'custom')}</code>, config hash "
        f"<code>{esc((info or {}).get('config_hash', records[0].config_hash))}</code></li>"
        f"<li>agent <code>{esc('/'.join(prov.agents))}</code>, grounder "
        f"<code>{esc('/'.join(prov.grounders))}</code>, reasoner "
        f"<code>{esc('/'.join(prov.reasoners))}</code>, simulator "
        f"<code>{esc('/'.join(prov.simulator))}</code></li>"
        f"<li>{o.n_scenarios} scenarios, {o.n_runs} episodes, {o.n_errors} crashed</li>"
        f"<li>{esc(SUCCESS_DEFINITION)}</li>"
        f"</ul><p><b>Overall</b>: Mission Success {o.mission_successes}/{o.n_scenarios}; "
        f"success rate {rate.mean or 0.0:.1f}%{ci} (95 % CI across scenarios); SPL "
        f"{'N/A' if spl is None else f'{spl:.2f}'}. Outcomes: "
        + esc(", ".join(f"{k} {v}" for k, v in o.outcomes.items()))
        + "</p>"
    )


def _episode_row(record: EpisodeRecord, cause: str) -> str:
    m = record.metrics
    anchor = episode_anchor(record)
    cells = [
        f"<td>{esc(record.scenario_id)}</td>",
        f"<td>{esc(record.category)}</td>",
        f"<td>{record.seed}</td>",
        f'<td class="outcome">{esc(m.outcome if m else "error")}</td>',
        f"<td>{m.total_steps if m else ''}</td>",
        f'<td data-value="{m.spl if m else ""}">{f"{m.spl:.2f}" if m else ""}</td>',
        f"<td>{m.collisions if m else ''}</td>",
        f"<td>{m.reasoner_requests if m else ''}</td>",
        f'<td class="cause">{esc(cause)}</td>',
        f'<td><button class="open" data-target="{esc(anchor)}">details</button></td>',
    ]
    status = "ok" if m is not None and m.success else "fail"
    return f'<tr class="{status}" data-episode="{esc(anchor)}">{"".join(cells)}</tr>'


def _episode_details(record: EpisodeRecord, events: list[dict[str, Any]], folder: Path) -> str:
    m = record.metrics
    verdict = (
        f"{m.outcome}, {m.total_steps} steps, {m.total_distance_m:.2f} m, SPL {m.spl:.2f}, "
        f"{m.collisions} collisions"
        if m
        else "crashed"
    )
    error = f"<pre>{esc(record.error)}</pre>" if record.error else ""
    return (
        f'<details class="episode" id="{esc(episode_anchor(record))}"><summary>'
        f"{esc(record.scenario_id)} seed {record.seed}: {esc(verdict)}</summary>"
        f"{media_html(record, folder)}<h4>State timeline</h4>{timeline_svg(events)}"
        f"<h4>Reasoner exchanges</h4>{exchanges_html(events)}{error}</details>"
    )


def _read_events(folder: Path) -> list[dict[str, Any]]:
    path = folder / "trace.jsonl"
    if not path.is_file():
        return []
    try:
        return read_trace(path)
    except ValueError:
        log.warning("unreadable trace %s; its episode is shown without details", path)
        return []


def render_html(run_dir: Path | str, *, compare_paper: bool = False) -> str:
    """The page of an evaluation folder as one HTML string.

    Raises:
        EvaluationError: The folder holds no results.
    """
    out = Path(run_dir)
    records = load_records(out)
    if not records:
        raise EvaluationError(
            f"no episode records in {out / RESULTS_FILE}; run `optisight eval --out {out}` first"
        )
    summary = summarize(records)
    parts = [
        _header(read_run_info(out), records, summary),
        "<h2>By category and overall</h2>",
        table_html(category_table(summary)),
        "<h2>By scenario</h2>",
        table_html(scenario_table(summary)),
    ]
    if compare_paper:
        from optisight.reports.paper import compare_table

        parts += ["<h2>Compared with the paper</h2>", table_html(compare_table(summary))]
    rows, details = [], []
    for record in records:
        folder = episode_dir(out, record.scenario_id, record.seed)
        events = _read_events(folder)
        rows.append(_episode_row(record, failure_cause(record, events)))
        details.append(_episode_details(record, events, folder))
    head = "".join(f'<th data-type="{t}">{esc(h)}</th>' for h, t in EPISODE_COLUMNS)
    parts += [
        '<h2>Episodes</h2><p class="note">Click a column header to sort; '
        "<i>details</i> opens the episode below.</p>",
        f'<table id="episodes" class="sortable"><thead><tr>{head}</tr></thead>'
        f"<tbody>{''.join(rows)}</tbody></table>",
        "<h2>Episode details</h2>",
        *details,
    ]
    return (
        '<!DOCTYPE html><html lang="en"><head><meta charset="utf-8">'
        '<meta name="viewport" content="width=device-width, initial-scale=1">'
        f"<title>OptiSight report: {esc(out.name)}</title>"
        f"<style>{_asset('report.css')}</style></head><body>{''.join(parts)}"
        f"<script>{_asset('report.js')}</script></body></html>\n"
    )


def write_html_report(run_dir: Path | str, *, compare_paper: bool = False) -> Path:
    """Write ``DIR/report.html`` (see :func:`render_html`) and return its path."""
    path = Path(run_dir) / HTML_FILE
    path.write_text(render_html(run_dir, compare_paper=compare_paper), encoding="utf-8")
    return path
