"""``optisight vlm-bench``: score a reasoner on the decision-point benchmark, or export it.

Examples::

    optisight vlm-bench --reasoner heuristic --out out/bench-heuristic
    optisight vlm-bench --reasoner openai --vlm-url http://127.0.0.1:8000/v1 --out out/bench-vlm
    optisight vlm-bench --export out/bench-data          # frames + metadata.jsonl, no scoring
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any

from optisight.cli.conventions import add_progress_option
from optisight.cli.options import add_token_option
from optisight.errors import ConfigError
from optisight.reasoning.base import reasoner_names
from optisight.sim.sensors.config import PROFILES

DEFAULT_SUITES = "house24,paper24"


def register(subparsers: Any) -> None:
    """Add the ``vlm-bench`` command."""
    p = subparsers.add_parser(
        "vlm-bench",
        help="score a reasoner on ~600 decision-point frames (visible? which mark? which way?)",
        description=(__doc__ or "").split("\n\n")[0],
    )
    p.add_argument(
        "--reasoner",
        choices=reasoner_names(),
        default=None,
        help="reasoner to score (oracle = ground truth, random = the floor)",
    )
    p.add_argument(
        "--vlm-url",
        default=None,
        help="OpenAI-compatible base URL, e.g. http://127.0.0.1:8000/v1 (openai)",
    )
    p.add_argument("--vlm-model", default=None, help="model name the server serves (openai)")
    p.add_argument(
        "--vlm-family",
        default=None,
        help="VLM family (qwen3_5, qwen3_vl, qwen2_5_vl, smolvlm, moondream): sends "
        "its configured image size (openai)",
    )
    p.add_argument("--out", type=Path, default=None, help="folder for summary.json/.md")
    p.add_argument(
        "--export",
        type=Path,
        default=None,
        help="also write the frames and labels here (image-folder dataset)",
    )
    p.add_argument(
        "--suites",
        default=DEFAULT_SUITES,
        help=f"source suites, comma separated (default {DEFAULT_SUITES}; the frames are split "
        "evenly between them)",
    )
    p.add_argument(
        "--sensors",
        choices=PROFILES,
        default=None,
        help="sensor profile of every frame (default: each suite's own: house24 realistic, "
        "paper24 ideal)",
    )
    p.add_argument("--seeds", default="0,1,2", help="scenario seeds, comma separated")
    p.add_argument("--frames", type=int, default=600, help="frames to sample (0 = all)")
    p.add_argument("--width", type=int, default=320, help="image width in pixels")
    p.add_argument("--height", type=int, default=240, help="image height in pixels")
    p.add_argument("--seed", type=int, default=0, help="dataset seed (also seeds random)")
    add_token_option(p)
    add_progress_option(p)
    p.set_defaults(func=_vlm_bench)


def _bench_config(args: argparse.Namespace) -> Any:
    from optisight.evaluation.vlm_bench import BenchConfig

    try:
        seeds = tuple(int(s) for s in args.seeds.split(",") if s.strip())
    except ValueError:
        raise ConfigError(
            f"--seeds must be integers separated by commas, got {args.seeds!r}"
        ) from None
    suites = tuple(s.strip() for s in args.suites.split(",") if s.strip())
    return BenchConfig(
        suites=suites,
        seeds=seeds,
        frames=args.frames,
        width=args.width,
        height=args.height,
        seed=args.seed,
        sensors=args.sensors,
    )


def _reasoner(args: argparse.Namespace) -> Any:
    from optisight.reasoning.base import make_reasoner

    name = args.reasoner
    if name == "openai":
        options = {
            "base_url": args.vlm_url,
            "model": args.vlm_model,
            "api_key": args.token,
            "family": args.vlm_family,
        }
        return make_reasoner("openai", **{k: v for k, v in options.items() if v is not None})
    if args.vlm_url or args.vlm_model or args.vlm_family:
        raise ConfigError("--vlm-url/--vlm-model/--vlm-family need --reasoner openai")
    if name == "random":
        return make_reasoner("random", scenario_id="vlm-bench", seed=args.seed)
    if name == "heuristic":
        from optisight.perception.base import make_grounder

        return make_reasoner("heuristic", grounder=make_grounder("depth-geometry"))
    return make_reasoner(name)


def _vlm_bench(args: argparse.Namespace) -> int:
    from optisight.evaluation.vlm_bench import export_dataset, run_bench

    config = _bench_config(args)
    if args.reasoner is None:
        if args.export is None:
            raise ConfigError("vlm-bench needs --reasoner NAME --out DIR, or --export DIR")
        n = export_dataset(config, args.export)
        print(f"exported {n} frames to {args.export} (metadata.jsonl + images/)")
        return 0
    if args.out is None:
        raise ConfigError("vlm-bench --reasoner needs --out DIR")
    reasoner = _reasoner(args)

    def progress(done: int) -> None:
        if not args.no_progress and done % 50 == 0:
            print(f"  {done} frames", file=sys.stderr, flush=True)

    try:
        summary = run_bench(reasoner, config, args.out, export_dir=args.export, progress=progress)
    finally:
        close = getattr(reasoner, "close", None)
        if callable(close):
            close()
    q = summary["questions"]
    print(
        json.dumps(
            {
                "reasoner": summary["reasoner"]["backend"],
                "accuracy": summary["accuracy"],
                **{f"{k}_accuracy": v["accuracy"] for k, v in q.items()},
                "frames": summary["frames"],
                "parse_failures": summary["parse_failures"],
                "errors": summary["errors"],
                "wall_s": summary["wall_s"],
            }
        )
    )
    print(f"wrote {args.out / 'summary.json'} and {args.out / 'summary.md'}")
    return 0
