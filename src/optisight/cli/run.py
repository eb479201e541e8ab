"""``optisight run``: one episode from start to finish, with every output recorded.

    optisight run --scenario ID [--seed N] [--grounder NAME] [--reasoner NAME]
                  [--vlm-url URL --vlm-model NAME] [--serve ...] --out DIR [--video]
                  [--rerun FILE.rrd] [--rerun-spawn]

Writes ``trace.jsonl``, ``metrics.json`` (scenario id, seed, the full resolved config),
``trajectory.png``, ``scenario.json``, with ``--video``, ``episode.mp4`` and, with ``--rerun``, a
Rerun recording (see :mod:`optisight.viz`). ``--scenario`` also takes the path of a scenario
file (``optisight scenarios export``; external Habitat scenes, see docs/habitat.md).
"""

from __future__ import annotations

import argparse
import contextlib
import sys
from dataclasses import replace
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
from optisight.server.settings import DEFAULT_DETECTOR, DEFAULT_SEGMENTER


def register(subparsers: Any) -> None:
    """Add the ``run`` command."""
    p = subparsers.add_parser("run", help="run one episode and record trace, metrics and plots")
    p.add_argument(
        "--scenario",
        default=None,
        help="scenario id (or a scenario file path); with --config DIR/metrics.json "
        "the recorded one",
    )
    p.add_argument(
        "--allow-any-path",
        action="store_true",
        help="let a scenario file reference scenes outside its own folder tree",
    )
    p.add_argument(
        "--seed",
        type=int,
        default=None,
        help="run seed (default 0; with --config DIR/metrics.json the recorded one)",
    )
    p.add_argument("--out", type=Path, default=None, help="output folder (required to run)")
    p.add_argument("--video", action="store_true", help="also write episode.mp4")
    add_progress_option(p, "no progress line on stderr")
    add_strict_option(p, "exit with 3 when the episode is not a success")
    p.add_argument(
        "--rerun",
        type=Path,
        default=None,
        metavar="FILE.rrd",
        help="also write a Rerun recording of every step (needs the viz extra)",
    )
    p.add_argument(
        "--rerun-spawn",
        action="store_true",
        help="open a live Rerun viewer when a display is available (implies --rerun, "
        "default file OUT/episode.rrd)",
    )
    s = p.add_argument_group("local perception server (--serve)")
    s.add_argument(
        "--serve",
        action="store_true",
        help="start a local perception server for this run and use it for grounding "
        "(and reasoning when --serve-vlm is given); stopped at the end",
    )
    s.add_argument("--serve-vlm", default="none", help="VLM for the local server (hub id or path)")
    s.add_argument("--serve-detector", default=DEFAULT_DETECTOR)
    s.add_argument("--serve-segmenter", default=DEFAULT_SEGMENTER)
    s.add_argument("--serve-device", default="auto")
    s.add_argument(
        "--serve-arg",
        action="append",
        default=[],
        metavar="ARG",
        help="extra argument passed to `optisight serve` (repeatable)",
    )
    add_agent_options(p)
    p.set_defaults(func=_run)


def load_scenario(ref: str, allow_any_path: bool = False) -> Any:
    """A scenario by id, or from a scenario file (see ``resolve_scenario``)."""
    from optisight.scenarios.loading import resolve_scenario

    return resolve_scenario(ref, allow_outside_root=allow_any_path)


def _run(args: argparse.Namespace) -> int:
    from optisight.cli.progress import RunProgress
    from optisight.evaluation.runner import EpisodeHooks, run_episode
    from optisight.reports.episode import episode_artefacts
    from optisight.reports.video import VideoRecorder

    resolved = resolve_config(args)
    cfg = resolved.config
    if print_config_if_asked(args, cfg):
        return 0
    scenario_ref = args.scenario or resolved.recorded.get("scenario_id")
    seed = args.seed if args.seed is not None else int(resolved.recorded.get("seed", 0))
    if scenario_ref is None or args.out is None:
        raise ConfigError("run needs --scenario ID (or --config DIR/metrics.json) and --out DIR")
    scenario = load_scenario(scenario_ref, args.allow_any_path)
    base = None if resolved.recorded else scenario_defaults([scenario])
    if base is not None:  # the scenario's own defaults lie below every explicit setting
        cfg = resolve_config(args, base).config
    video = VideoRecorder() if args.video else None
    progress = None if args.no_progress else RunProgress()

    def on_step(obs: Any, decision: Any, result: Any, overlay: dict[str, Any]) -> None:
        if progress is not None:
            progress(decision, result)
        if video is not None:
            video(obs, decision, result, overlay)

    def on_end(record: Any, events: list[dict[str, Any]], out_dir: Path) -> dict[str, str]:
        artefacts = episode_artefacts(record, events, out_dir)
        if video is not None and video.write(out_dir / "episode.mp4") is not None:
            artefacts["video"] = "episode.mp4"
        return artefacts

    args.out.mkdir(parents=True, exist_ok=True)
    hooks = EpisodeHooks(on_step, on_end)
    recorder = None
    if args.rerun is not None or args.rerun_spawn:
        from optisight.viz.recording import RerunRecorder

        recorder = RerunRecorder(
            args.rerun or args.out / "episode.rrd",
            f"{scenario.id} seed {seed}",
            spawn=args.rerun_spawn,
        )
        hooks = recorder.hooks(hooks)
    with contextlib.ExitStack() as stack:
        if args.serve:
            cfg = _with_local_server(args, cfg, stack)
        record = run_episode(scenario, seed, cfg, args.out, hooks)
    if progress is not None:
        progress.end()
    if recorder is not None:
        _report_recording(recorder, args.rerun_spawn)
    m = record.metrics
    if record.error:
        print(record.error, file=sys.stderr)
    if m is None:
        print(f"episode failed before any metric could be computed; see {args.out}/trace.jsonl")
        return EXIT_FAILED
    print(
        f"{scenario.id} seed {seed}: {m.outcome}  steps {m.total_steps}  "
        f"distance {m.total_distance_m:.2f} m  collisions {m.collisions}  "
        f"reasoner requests {m.reasoner_requests} (VLM {m.vlm_requests})  SPL {m.spl:.2f}"
    )
    if not record.used_vlm:
        print("note: no VLM was used (heuristic reasoner answering from the grounder)")
    if record.grounder_is_oracle:
        print("note: the grounder is the sim-semantic ORACLE (ground-truth masks)")
    print(f"outputs: {args.out}")
    if record.error:
        return EXIT_FAILED  # the episode crashed: its record says where
    return strict_code(args, unsuccessful=not m.success)


def _report_recording(recorder: Any, spawn: bool) -> None:
    from optisight.viz.episodes import open_hint

    recorder.close()
    if recorder.failed:
        print(f"rerun: recording stopped early ({recorder.failed})", file=sys.stderr)
    if recorder.spawned:
        print(f"rerun: streamed to the viewer and written to {recorder.path}")
        return
    if spawn:
        print("rerun: no display for a viewer here; the recording is written instead")
    print(f"rerun: {recorder.path}; {open_hint(recorder.path)}")


def _with_local_server(args: argparse.Namespace, cfg: Any, stack: contextlib.ExitStack) -> Any:
    from optisight.perception.server_process import ServerProcess

    server_args = [
        "--vlm",
        args.serve_vlm,
        "--detector",
        args.serve_detector,
        "--segmenter",
        args.serve_segmenter,
        "--device",
        args.serve_device,
        *args.serve_arg,
    ]
    server = stack.enter_context(ServerProcess(server_args))
    changes: dict[str, Any] = {
        "grounder": "remote",
        "grounder_options": {**cfg.grounder_options, "url": server.url},
    }
    if args.serve_vlm != "none":
        changes["reasoner"] = "openai"
        changes["reasoner_options"] = {**cfg.reasoner_options, "base_url": f"{server.url}/v1"}
    return replace(cfg, **changes)
