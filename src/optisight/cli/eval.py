"""``optisight eval``: run a suite (scenarios x runs), resumable, and summarize it.

    optisight eval --suite paper24 --runs 10 --out DIR [--workers N] [--executor local|ray]
                   [--ray-address A] [--scenario ID ...] [--retry-errors] [--force-new]
                   [agent options: --agent --grounder --reasoner --vlm-url --vlm-model --sim
                    --width --height ...]

``--runs N`` runs the first N seeds of each scenario. Re-running with the same ``--out`` skips
finished episodes; a different configuration is refused unless ``--force-new``.
"""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path
from typing import Any

from optisight.cli.options import add_agent_options, run_config_from_args


def register(subparsers: Any) -> None:
    """Add the ``eval`` command."""
    p = subparsers.add_parser(
        "eval", help="run a suite of scenarios x runs (resumable) and write results.jsonl"
    )
    p.add_argument("--suite", default="paper24", help="suite name (default paper24)")
    p.add_argument("--scenario", action="append", default=[], metavar="ID",
                   help="run only this scenario id (repeatable; ids need not be in --suite)")
    p.add_argument("--runs", type=int, default=10,
                   help="runs per scenario: its first N seeds (default 10)")
    p.add_argument("--out", type=Path, required=True, help="evaluation folder")
    p.add_argument("--workers", type=int, default=None,
                   help="parallel episodes (default: the number of CPU cores)")
    p.add_argument("--executor", choices=("local", "ray"), default="local",
                   help="local process pool (default) or Ray tasks")
    p.add_argument("--ray-address", default=None,
                   help="address of a running Ray cluster (default: start a local instance)")
    p.add_argument("--retry-errors", action="store_true",
                   help="run again the episodes that crashed in an earlier attempt")
    p.add_argument("--force-new", action="store_true",
                   help="move a previous evaluation in --out aside and start over")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.add_argument("--wait", action="store_true",
                   help="if another eval is writing to --out, wait for it instead of refusing")
    p.add_argument("--verify", action="store_true",
                   help="afterwards check every record and trace in --out (exit 1 if damaged)")
    p.add_argument("--no-artefacts", action="store_true",
                   help="skip the per-episode trajectory.png (faster)")
    add_agent_options(p)
    p.set_defaults(func=_eval)


def _eval(args: argparse.Namespace) -> int:
    from optisight.evaluation.aggregate import summarize
    from optisight.evaluation.suite_runner import RESULTS_FILE, run_suite
    from optisight.scenarios.suites import get_scenario, get_suite

    cfg = run_config_from_args(args)
    scenarios = [get_scenario(s) for s in args.scenario] if args.scenario else get_suite(args.suite)
    hook = None
    if not args.no_artefacts:
        from optisight.reports.episode import episode_artefacts

        hook = episode_artefacts
    workers = args.workers or os.cpu_count() or 1
    records = run_suite(
        scenarios,
        args.runs,
        cfg,
        args.out,
        workers=workers,
        executor=args.executor,
        ray_address=args.ray_address,
        progress=not args.no_progress,
        suite_name=None if args.scenario else args.suite,
        retry_errors=args.retry_errors,
        force_new=args.force_new,
        on_episode_end=hook,
        wait=args.wait,
    )
    if args.verify:
        from optisight.cli.verify import print_report

        if not print_report(Path(args.out)):
            return 1
    s = summarize(records)
    o = s.overall
    rate = o.success_rate_pct
    ci = f" ± {rate.half_width:.1f}" if rate.half_width is not None else ""
    print(
        f"{o.n_runs} episodes in {o.n_scenarios} scenarios (agent {cfg.agent}, grounder "
        f"{cfg.grounder}, reasoner {cfg.reasoner}): success rate {rate.mean or 0.0:.1f}%{ci} "
        f"(95 % CI), Mission Success {o.mission_successes}/{o.n_scenarios}, "
        f"SPL {o.metrics['spl'].mean or 0.0:.2f}, {o.n_errors} crashed"
    )
    for name, g in s.categories.items():
        print(f"  {name:<26} {g.success_rate_pct.mean or 0.0:5.1f}%  "
              f"mission {g.mission_successes}/{g.n_scenarios}")
    out = Path(args.out)
    print(f"results: {out / RESULTS_FILE}\nepisodes: {out / 'episodes'}\n"
          f"report: optisight report {out} [--compare-paper] [--format latex]")
    if o.n_errors:
        print(f"{o.n_errors} episodes crashed; their tracebacks are in the records "
              "(re-run with --retry-errors)", file=sys.stderr)
    return 0
