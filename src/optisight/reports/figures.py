"""Evaluation figures (matplotlib, Agg, no pyplot state).

* :func:`success_by_category` — success rate per category with 95 % intervals;
* :func:`trajectory_grid` — one top-down panel per scenario with all its runs overlaid
  (green: success, red: failure), on the scene of the first run's seed;
* :func:`distributions` — VLM requests and execution time per episode, by category.
"""

from __future__ import annotations

import logging
import math
from collections.abc import Sequence
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from optisight.evaluation.aggregate import EvaluationSummary
from optisight.evaluation.records import EpisodeRecord

log = logging.getLogger(__name__)

SUCCESS_COLOR = "#2ca02c"
FAILURE_COLOR = "#d62728"


def _save(fig: Figure, path: Path, dpi: int) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.tight_layout()
    fig.savefig(path, dpi=dpi)
    return path


def success_by_category(summary: EvaluationSummary, path: Path, dpi: int = 110) -> Path:
    """Bar chart: success rate per category (and overall) with 95 % CI whiskers."""
    groups = [*summary.categories.values(), summary.overall]
    names = [g.name.replace("-", "\n") for g in groups]
    means = [g.success_rate_pct.mean or 0.0 for g in groups]
    errs = [g.success_rate_pct.half_width or 0.0 for g in groups]
    fig = Figure(figsize=(max(5.0, 1.2 * len(groups) + 1.0), 3.6))
    ax = fig.add_subplot()
    colors = ["#4c72b0"] * (len(groups) - 1) + ["#333333"]
    x = np.arange(len(groups))
    ax.bar(x, means, color=colors, yerr=errs, capsize=4, ecolor="#555555")
    for xi, g, m in zip(x.tolist(), groups, means, strict=True):
        ax.text(
            float(xi),
            min(m, 100.0) + 2.0,
            f"{m:.0f}%\n{g.mission_successes}/{g.n_scenarios}",
            ha="center",
            va="bottom",
            fontsize=7,
        )
    ax.set_xticks(x, names, fontsize=7)
    ax.set_ylim(0, 120)
    ax.set_ylabel("success rate [%]")
    ax.set_title("Success rate by category (95 % CI; label: mission successes)", fontsize=9)
    ax.grid(True, axis="y", lw=0.3, alpha=0.5)
    return _save(fig, path, dpi)


def trajectory_grid(
    records: Sequence[EpisodeRecord], path: Path, columns: int = 4, dpi: int = 90
) -> Path:
    """One panel per scenario, every run's trajectory overlaid."""
    from optisight.errors import ConfigError
    from optisight.reports.topdown import draw_scene
    from optisight.scenarios.suites import get_scenario

    by_scenario: dict[str, list[EpisodeRecord]] = {}
    for r in records:
        by_scenario.setdefault(r.scenario_id, []).append(r)
    n = max(1, len(by_scenario))
    cols = min(columns, n)
    rows = math.ceil(n / cols)
    fig = Figure(figsize=(3.6 * cols, 3.4 * rows))
    for i, (sid, runs) in enumerate(by_scenario.items()):
        ax = fig.add_subplot(rows, cols, i + 1)
        runs = sorted(runs, key=lambda r: r.seed)
        try:
            draw_scene(ax, get_scenario(sid).scene(runs[0].seed), None, labels=False, legend=False)
        except ConfigError:
            log.warning("scenario %s is not built in: drawing its trajectories only", sid)
            ax.set_aspect("equal")
        ok = 0
        for r in runs:
            good = r.metrics is not None and r.metrics.success
            ok += good
            if len(r.trajectory) >= 1:
                t = np.asarray(r.trajectory, dtype=float)
                color = SUCCESS_COLOR if good else FAILURE_COLOR
                ax.plot(t[:, 0], t[:, 1], "-", color=color, lw=1.0, alpha=0.7, zorder=9)
                ax.plot(t[0, 0], t[0, 1], "o", color="#1f3a93", ms=3, zorder=10)
                ax.plot(t[-1, 0], t[-1, 1], "s", color=color, ms=3, zorder=10)
        ax.set_title(f"{sid}\n{ok}/{len(runs)} successful", fontsize=7)
        ax.tick_params(labelsize=6)
        ax.set_xlabel("")
        ax.set_ylabel("")
    return _save(fig, path, dpi)


def distributions(
    summary: EvaluationSummary, records: Sequence[EpisodeRecord], path: Path, dpi: int = 110
) -> Path:
    """Box plots of VLM requests and execution time per episode, by category."""
    cats = list(summary.categories)
    vlm: list[list[float]] = [
        [float(r.metrics.vlm_requests) for r in records if r.metrics and r.category == c]
        for c in cats
    ]
    times: list[list[float]] = [
        [r.metrics.execution_time_wall_s for r in records if r.metrics and r.category == c]
        for c in cats
    ]
    panels: tuple[tuple[list[list[float]], str], ...] = (
        (vlm, "VLM requests per episode"),
        (times, "execution time [s] (wall clock)"),
    )
    fig = Figure(figsize=(max(6.0, 1.3 * len(cats) + 2.0), 6.0))
    labels = [c.replace("-", "\n") for c in cats]
    for k, (data, ylabel) in enumerate(panels):
        ax = fig.add_subplot(2, 1, k + 1)
        present = [d if d else [math.nan] for d in data]
        ax.boxplot(present, showmeans=True)
        ax.set_xticks(np.arange(1, len(cats) + 1), labels, fontsize=7)
        ax.set_ylabel(ylabel, fontsize=8)
        ax.grid(True, axis="y", lw=0.3, alpha=0.5)
    return _save(fig, path, dpi)


def write_figures(
    summary: EvaluationSummary, records: Sequence[EpisodeRecord], out_dir: Path
) -> dict[str, Path]:
    """All figures into ``out_dir`` (``success_by_category.png``, ``trajectories.png``,
    ``distributions.png``)."""
    out = Path(out_dir)
    return {
        "success_by_category": success_by_category(summary, out / "success_by_category.png"),
        "trajectories": trajectory_grid(records, out / "trajectories.png"),
        "distributions": distributions(summary, records, out / "distributions.png"),
    }
