"""Aggregate episode records into per-scenario, per-category and overall figures.

Pure functions over :class:`~optisight.evaluation.records.EpisodeRecord` values; nothing here
reads files or runs episodes.

Rules, stated once:

* **Per scenario**, every metric is the mean over its runs. ``Success Rate`` is the percentage
  of successful runs; ``Mission Success`` holds when at least half of the runs succeed (the
  paper's ">= 5 of 10").
* An episode **without metrics** (it crashed before its first observation) counts as a failed
  run: success 0, SPL 0, soft SPL 0; it is left out of every other mean. Clearances that are
  ``None`` (no furniture in the scene) are left out too; a scenario whose runs all lack one
  reports ``None`` ("N/A" in tables).
* **Per category and overall**, a metric is the mean of the per-scenario means (each scenario
  weighs the same, whatever its number of runs), with a 95 % Student-t confidence interval
  across scenarios. Scenarios are the independent units: the runs of one scenario share its
  scene, so treating episodes as independent would make the interval too narrow. With one
  scenario the interval is undefined (``None``).
"""

from __future__ import annotations

import math
from collections import Counter
from collections.abc import Iterable, Sequence
from dataclasses import asdict, dataclass, field
from typing import Any

from optisight.evaluation.records import EpisodeRecord

MEAN_METRICS: tuple[str, ...] = (
    "execution_time_wall_s",
    "execution_time_sim_s",
    "total_distance_m",
    "total_steps",
    "collisions",
    "recoveries",
    "vlm_requests",
    "reasoner_requests",
    "parse_failures",
    "reasoner_errors",
    "grounder_calls",
    "grounder_errors",
    "min_obstacle_clearance_m",
    "min_surface_clearance_m",
    "geodesic_start_m",
    "spl",
    "soft_spl",
    "final_distance_to_goal_m",
)
"""Episode metrics averaged per scenario (besides success)."""

FAILURE_ZERO_METRICS: frozenset[str] = frozenset({"spl", "soft_spl"})
"""Metrics that count as 0 for an episode without metrics (a crash is a failure)."""

CATEGORY_ORDER: tuple[str, ...] = (
    "single-obstacle",
    "two-obstacles",
    "semantic-disambiguation",
    "partial-observability",
    "extreme-viewpoint",
    "reflective-surface",
)
"""The paper's six categories, in its order (values of ``scenarios.scenario.Category``)."""

CONFIDENCE = 0.95
"""Confidence level of the intervals."""


@dataclass(frozen=True)
class MeanCI:
    """A mean with its confidence interval.

    Attributes:
        mean: The mean, or ``None`` when there are no values.
        ci_low: Lower bound of the interval, or ``None`` (fewer than two values).
        ci_high: Upper bound of the interval, or ``None``.
        n: Number of values.
    """

    mean: float | None
    ci_low: float | None
    ci_high: float | None
    n: int

    @property
    def half_width(self) -> float | None:
        """Half the interval width, or ``None``."""
        if self.ci_low is None or self.ci_high is None:
            return None
        return (self.ci_high - self.ci_low) / 2.0


@dataclass(frozen=True)
class ScenarioSummary:
    """The runs of one scenario.

    Attributes:
        scenario_id: The scenario id.
        category: Its category.
        n_runs: Runs recorded.
        n_errors: Runs that crashed (an error text in the record).
        successes: Successful runs.
        success_rate_pct: ``100 * successes / n_runs``.
        mission_success: At least half of the runs succeeded.
        means: Mean of each metric of :data:`MEAN_METRICS` (``None`` when no run has it).
        outcomes: How many runs ended with each outcome (``success``, ``truncated``, ...).
        collided_runs: Runs with at least one collision.
        seeds: The seeds of the runs, sorted.
    """

    scenario_id: str
    category: str
    n_runs: int
    n_errors: int
    successes: int
    success_rate_pct: float
    mission_success: bool
    means: dict[str, float | None]
    outcomes: dict[str, int]
    collided_runs: int
    seeds: tuple[int, ...]


@dataclass(frozen=True)
class GroupSummary:
    """Several scenarios together (a category, or all of them).

    Attributes:
        name: The category name, or ``overall``.
        n_scenarios: Scenarios in the group.
        n_runs: Runs in the group.
        n_errors: Crashed runs.
        mission_successes: Scenarios with Mission Success.
        success_rate_pct: Mean of the per-scenario success rates, with its interval.
        pooled_success_rate_pct: All successes over all runs, in percent.
        metrics: Mean of per-scenario means for each metric of :data:`MEAN_METRICS`.
        scenarios_with_collision: Scenarios with at least one collided run.
        collided_runs: Runs with at least one collision.
        outcomes: Outcome counts over all runs.
    """

    name: str
    n_scenarios: int
    n_runs: int
    n_errors: int
    mission_successes: int
    success_rate_pct: MeanCI
    pooled_success_rate_pct: float
    metrics: dict[str, MeanCI]
    scenarios_with_collision: int
    collided_runs: int
    outcomes: dict[str, int] = field(default_factory=dict)


@dataclass(frozen=True)
class EvaluationSummary:
    """Everything the reports print.

    Attributes:
        scenarios: One summary per scenario, in category order then id.
        categories: One summary per category present, in the paper's order.
        overall: All scenarios together.
    """

    scenarios: list[ScenarioSummary]
    categories: dict[str, GroupSummary]
    overall: GroupSummary

    def to_dict(self) -> dict[str, Any]:
        """A JSON-ready dict."""
        return {
            "scenarios": [asdict(s) for s in self.scenarios],
            "categories": {k: asdict(v) for k, v in self.categories.items()},
            "overall": asdict(self.overall),
        }


def t_critical(confidence: float, dof: int) -> float:
    """The two-sided Student-t critical value.

    >>> round(t_critical(0.95, 2), 4)
    4.3027
    """
    from scipy.stats import t

    return float(t.ppf(0.5 + confidence / 2.0, dof))


def mean_ci(values: Iterable[float | None], confidence: float = CONFIDENCE) -> MeanCI:
    """Mean and Student-t confidence interval of the values that are not ``None``.

    >>> m = mean_ci([1.0, 2.0, 3.0])
    >>> m.mean, round(m.ci_low, 4), round(m.ci_high, 4)
    (2.0, -0.4841, 4.4841)
    """
    xs = [float(v) for v in values if v is not None and math.isfinite(float(v))]
    n = len(xs)
    if n == 0:
        return MeanCI(None, None, None, 0)
    mean = sum(xs) / n
    if n == 1:
        return MeanCI(mean, None, None, 1)
    sd = math.sqrt(sum((x - mean) ** 2 for x in xs) / (n - 1))
    half = t_critical(confidence, n - 1) * sd / math.sqrt(n)
    return MeanCI(mean, mean - half, mean + half, n)


def dedupe_latest(records: Iterable[EpisodeRecord]) -> list[EpisodeRecord]:
    """One record per ``(scenario_id, seed)``: the last one wins (a retried episode).

    The order of first appearance is kept.
    """
    latest: dict[tuple[str, int], EpisodeRecord] = {}
    for r in records:
        latest[r.key] = r
    return list(latest.values())


def _mean(xs: Sequence[float]) -> float | None:
    return sum(xs) / len(xs) if xs else None


def summarize_scenario(records: Sequence[EpisodeRecord]) -> ScenarioSummary:
    """Summarize the runs of one scenario (all records must share its id).

    Raises:
        ValueError: If ``records`` is empty or mixes scenarios.
    """
    if not records:
        raise ValueError("summarize_scenario needs at least one record")
    ids = {r.scenario_id for r in records}
    if len(ids) != 1:
        raise ValueError(f"records of several scenarios given: {sorted(ids)}")
    n = len(records)
    successes = sum(1 for r in records if r.metrics is not None and r.metrics.success)
    means: dict[str, float | None] = {}
    for key in MEAN_METRICS:
        vals: list[float] = []
        for r in records:
            if r.metrics is None:
                if key in FAILURE_ZERO_METRICS:
                    vals.append(0.0)
                continue
            v = getattr(r.metrics, key)
            if v is not None and not (key == "geodesic_start_m" and v < 0):
                vals.append(float(v))
        means[key] = _mean(vals)
    outcomes = Counter(r.metrics.outcome if r.metrics else "error" for r in records)
    return ScenarioSummary(
        scenario_id=records[0].scenario_id,
        category=records[0].category,
        n_runs=n,
        n_errors=sum(1 for r in records if r.error is not None or r.metrics is None),
        successes=successes,
        success_rate_pct=100.0 * successes / n,
        mission_success=2 * successes >= n,
        means=means,
        outcomes=dict(sorted(outcomes.items())),
        collided_runs=sum(1 for r in records if r.metrics is not None and r.metrics.collisions),
        seeds=tuple(sorted(r.seed for r in records)),
    )


def summarize_group(name: str, scenarios: Sequence[ScenarioSummary]) -> GroupSummary:
    """Combine scenario summaries (equal weight per scenario)."""
    n_runs = sum(s.n_runs for s in scenarios)
    outcomes: Counter[str] = Counter()
    for s in scenarios:
        outcomes.update(s.outcomes)
    return GroupSummary(
        name=name,
        n_scenarios=len(scenarios),
        n_runs=n_runs,
        n_errors=sum(s.n_errors for s in scenarios),
        mission_successes=sum(1 for s in scenarios if s.mission_success),
        success_rate_pct=mean_ci(s.success_rate_pct for s in scenarios),
        pooled_success_rate_pct=(
            100.0 * sum(s.successes for s in scenarios) / n_runs if n_runs else 0.0
        ),
        metrics={k: mean_ci(s.means[k] for s in scenarios) for k in MEAN_METRICS},
        scenarios_with_collision=sum(1 for s in scenarios if s.collided_runs),
        collided_runs=sum(s.collided_runs for s in scenarios),
        outcomes=dict(sorted(outcomes.items())),
    )


def _category_rank(category: str) -> int:
    try:
        return CATEGORY_ORDER.index(category)
    except ValueError:
        return len(CATEGORY_ORDER)


def summarize(records: Iterable[EpisodeRecord]) -> EvaluationSummary:
    """Per-scenario, per-category and overall summaries of an evaluation.

    Duplicate ``(scenario, seed)`` records are reduced to the latest (see
    :func:`dedupe_latest`).
    """
    by_scenario: dict[str, list[EpisodeRecord]] = {}
    for r in dedupe_latest(records):
        by_scenario.setdefault(r.scenario_id, []).append(r)
    scen = sorted(
        (summarize_scenario(rs) for rs in by_scenario.values()),
        key=lambda s: (_category_rank(s.category), s.category, s.scenario_id),
    )
    cats: dict[str, list[ScenarioSummary]] = {}
    for s in scen:
        cats.setdefault(s.category, []).append(s)
    return EvaluationSummary(
        scenarios=scen,
        categories={c: summarize_group(c, ss) for c, ss in cats.items()},
        overall=summarize_group("overall", scen),
    )
