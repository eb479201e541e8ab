"""``optisight eval``: run a suite (scenarios x runs), resumable, and summarize it.

    optisight eval --suite paper24 --runs 10 --out DIR [--workers N] [--executor local|ray]
                   [--ray-address A] [--scenario ID|FILE ...] [--scenario-dir DIR]
                   [--retry-errors] [--force-new]
                   [--rerun-dir DIR [--rerun-episodes ID:SEED,...]] [--no-progress]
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

from optisight.cli.conventions import (
    EXIT_FAILED,
    add_progress_option,
    add_strict_option,
    strict_code,
)
from optisight.cli.options import (
    add_agent_options,
    print_config_if_asked,
    resolve_config,
    scenario_defaults,
)
from optisight.errors import ConfigError


def register(subparsers: Any) -> None:
    """Add the ``eval`` command."""
    p = subparsers.add_parser(
        "eval", help="run a suite of scenarios x runs (resumable) and write results.jsonl"
    )
    p.add_argument("--suite", default="paper24", help="suite name (default paper24)")
    p.add_argument(
        "--scenario",
        action="append",
        default=[],
        metavar="ID|FILE",
        help="run only this scenario id or file (repeatable; need not be in --suite)",
    )
    p.add_argument(
        "--scenario-dir",
        type=Path,
        default=None,
        metavar="DIR",
        help="run every scenario file in DIR as the suite (instead of --suite)",
    )
    p.add_argument(
        "--allow-any-path",
        action="store_true",
        help="let scenario files reference scenes outside their own folder tree",
    )
    p.add_argument(
        "--runs", type=int, default=10, help="runs per scenario: its first N seeds (default 10)"
    )
    p.add_argument("--out", type=Path, default=None, help="evaluation folder (required to run)")
    p.add_argument(
        "--workers",
        type=int,
        default=None,
        help="parallel episodes (default: the number of CPU cores)",
    )
    p.add_argument(
        "--executor",
        choices=("local", "ray"),
        default="local",
        help="local process pool (default) or Ray tasks",
    )
    p.add_argument(
        "--ray-address",
        default=None,
        help="address of a running Ray cluster (default: start a local instance)",
    )
    p.add_argument(
        "--retry-errors",
        action="store_true",
        help="run again the episodes that crashed in an earlier attempt",
    )
    p.add_argument(
        "--force-new",
        action="store_true",
        help="move a previous evaluation in --out aside and start over",
    )
    add_progress_option(p, "no progress bar")
    add_strict_option(p, "exit with 3 when any episode is not a success")
    p.add_argument(
        "--rerun-dir",
        type=Path,
        default=None,
        metavar="DIR",
        help="write Rerun recordings of chosen episodes into DIR (needs the viz extra)",
    )
    p.add_argument(
        "--rerun-episodes",
        default=None,
        metavar="ID:SEED,...",
        help="episodes to record with --rerun-dir (default: those that failed)",
    )
    p.add_argument(
        "--wait",
        action="store_true",
        help="if another eval is writing to --out, wait for it instead of refusing",
    )
    p.add_argument(
        "--verify",
        action="store_true",
        help="afterwards check every record and trace in --out (exit 1 if damaged)",
    )
    p.add_argument(
        "--no-artefacts", action="store_true", help="skip the per-episode trajectory.png (faster)"
    )
    add_agent_options(p)
    p.set_defaults(func=_eval)


def _eval(args: argparse.Namespace) -> int:
    from optisight.evaluation.aggregate import summarize
    from optisight.evaluation.suite_runner import RESULTS_FILE, run_suite
    from optisight.reports.provenance import provenance
    from optisight.scenarios.loading import load_scenario_dir, resolve_scenarios
    from optisight.scenarios.suites import get_suite

    anywhere = args.allow_any_path
    if args.scenario_dir is not None and args.scenario:
        raise ConfigError("give --scenario or --scenario-dir, not both")
    if args.scenario_dir is not None:
        scenarios = load_scenario_dir(args.scenario_dir, allow_outside_root=anywhere)
    elif args.scenario:
        scenarios = resolve_scenarios(args.scenario, allow_outside_root=anywhere)
    else:
        scenarios = get_suite(args.suite)
    resolved = resolve_config(args)
    base = None if resolved.recorded else scenario_defaults(scenarios)
    cfg = resolved.config if base is None else resolve_config(args, base).config
    if print_config_if_asked(args, cfg):
        return 0
    if args.out is None:
        raise ConfigError("eval needs --out DIR")
    suite_name = args.scenario_dir.name if args.scenario_dir is not None else args.suite
    hook = None
    if not args.no_artefacts:
        from optisight.reports.episode import episode_artefacts

        hook = episode_artefacts
    workers = args.workers or os.cpu_count() or 1
    rerun_wanted = _rerun_wanted(args, scenarios)  # checked before the long part
    progress = None
    if not args.no_progress:
        from optisight.cli.progress import EvalProgress

        progress = EvalProgress(len(scenarios) * args.runs)
    try:
        records = run_suite(
            scenarios,
            args.runs,
            cfg,
            args.out,
            workers=workers,
            executor=args.executor,
            ray_address=args.ray_address,
            progress=False,
            suite_name=None if args.scenario else suite_name,
            retry_errors=args.retry_errors,
            force_new=args.force_new,
            on_episode_end=hook,
            on_progress=progress,
            wait=args.wait,
        )
    finally:
        if progress is not None:
            progress.close()
    if args.rerun_dir is not None:
        _record_rerun(args, scenarios, cfg, records, rerun_wanted)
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
    if records:
        print(f"  {provenance(records).line()}")
    for name, g in s.categories.items():
        print(
            f"  {name:<26} {g.success_rate_pct.mean or 0.0:5.1f}%  "
            f"mission {g.mission_successes}/{g.n_scenarios}"
        )
    out = Path(args.out)
    print(
        f"results: {out / RESULTS_FILE}\nepisodes: {out / 'episodes'}\n"
        f"report: optisight report {out} [--compare-paper] [--format latex]"
    )
    if o.n_errors:
        print(
            f"{o.n_errors} episodes crashed; their tracebacks are in the records "
            "(re-run with --retry-errors)",
            file=sys.stderr,
        )
        return EXIT_FAILED
    return strict_code(
        args, unsuccessful=any(r.metrics is None or not r.metrics.success for r in records)
    )


def _rerun_wanted(args: argparse.Namespace, scenarios: list[Any]) -> list[tuple[str, int]] | None:
    if args.rerun_episodes and args.rerun_dir is None:
        raise ConfigError("--rerun-episodes needs --rerun-dir DIR (where to write them)")
    if args.rerun_dir is None:
        return None
    from optisight.viz import import_rerun
    from optisight.viz.episodes import parse_episode_list

    import_rerun()  # a missing extra stops here, not after the evaluation
    if not args.rerun_episodes:
        return None
    wanted = parse_episode_list(args.rerun_episodes)
    seeds = {sc.id: set(sc.seeds[: args.runs]) for sc in scenarios}
    bad = [f"{sid}:{seed}" for sid, seed in wanted if seed not in seeds.get(sid, ())]
    if bad:
        raise ConfigError(f"--rerun-episodes: not part of this evaluation: {', '.join(bad)}")
    return wanted


def _record_rerun(
    args: argparse.Namespace,
    scenarios: list[Any],
    cfg: Any,
    records: Any,
    wanted: list[tuple[str, int]] | None,
) -> None:
    from optisight.viz.episodes import choose_episodes, open_hint, record_episodes

    by_id = {sc.id: sc for sc in scenarios}
    chosen = [(by_id[sid], seed) for sid, seed in choose_episodes(records, wanted)]
    for path in record_episodes(chosen, cfg, args.rerun_dir, records):
        print(f"rerun: {path}")
    if chosen:
        print(open_hint(args.rerun_dir / "FILE.rrd"))
    else:
        print("rerun: every episode succeeded; name episodes with --rerun-episodes ID:SEED")
