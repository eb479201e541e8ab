"""``optisight demo``: the main job on the built-in default — what ``make demo`` runs.

Runs one paper24 scenario of each of the six challenge categories (seed 0) with the default
pipeline (weight-free depth-geometry perception, heuristic reasoner, MuJoCo at 320x240), writes
every episode's trace, metrics and trajectory plot, a report, and prints a summary table.
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

DEMO_SCENARIOS: tuple[str, ...] = (
    "exit-single-obstacle-01-v1",
    "exit-two-obstacles-01-v1",
    "exit-semantic-disambiguation-04-v1",
    "exit-partial-observability-01-v1",
    "exit-extreme-viewpoint-01-v1",
    "exit-reflective-surface-01-v1",
)
"""One scenario per category."""


def register(subparsers: Any) -> None:
    """Add the ``demo`` command."""
    p = subparsers.add_parser("demo", help="run one default episode per category and summarize")
    p.add_argument("--out", type=Path, default=Path("outputs/demo"), help="output folder")
    p.add_argument("--workers", type=int, default=None, help="parallel episodes (default: cores)")
    p.set_defaults(func=_demo)


def _demo(args: argparse.Namespace) -> int:
    from optisight.evaluation.aggregate import summarize
    from optisight.evaluation.config import RunConfig
    from optisight.evaluation.suite_runner import run_suite
    from optisight.reports.episode import episode_artefacts
    from optisight.reports.provenance import provenance
    from optisight.reports.report import write_report
    from optisight.scenarios.loading import resolve_scenarios

    records = run_suite(
        resolve_scenarios(DEMO_SCENARIOS),
        [0],
        RunConfig(),
        args.out,
        workers=args.workers,
        suite_name="demo",
        on_episode_end=episode_artefacts,
    )
    write_report(args.out, formats=("md",), compare_paper=True, figures=True)
    summary = summarize(records)
    print(
        f"\n{'scenario':38s} {'outcome':10s} {'steps':>5s} {'dist m':>7s} {'coll':>4s} "
        f"{'reasoner':>8s} {'SPL':>5s}"
    )
    for r in sorted(records, key=lambda r: r.scenario_id):
        m = r.metrics
        if m is None:
            print(f"{r.scenario_id:38s} error (see results.jsonl)")
            continue
        print(
            f"{r.scenario_id:38s} {m.outcome:10s} {m.total_steps:5d} {m.total_distance_m:7.2f} "
            f"{m.collisions:4d} {m.reasoner_requests:8d} {m.spl:5.2f}"
        )
    o = summary.overall
    wins = sum(1 for r in records if r.metrics is not None and r.metrics.success)
    print(f"\nsuccess {wins}/{o.n_runs} episodes; {provenance(records).line()}")
    print(
        f"outputs: {args.out}/  (report.md, results.jsonl, episodes/<id>/seed-00/"
        "{trace.jsonl,metrics.json,trajectory.png}, figures/)"
    )
    return 0 if all(r.metrics is not None for r in records) else 1
