"""``optisight models``: model utilities (``make-tiny`` writes tiny random-weight checkpoints)."""

from __future__ import annotations

import argparse
import json
from typing import Any

TINY_NAMES: tuple[str, ...] = (
    "grounding-dino",
    "sam",
    "sam2",
    "sam3",
    "qwen3_5",
    "qwen2_5_vl",
    "smolvlm",
)
"""Names accepted by ``make-tiny --which`` (same as ``optisight.server.tiny.BUILDERS``)."""


def register(subparsers: Any) -> None:
    """Add the ``models`` subcommand group."""
    p = subparsers.add_parser("models", help="model utilities (tiny test checkpoints)")
    sub = p.add_subparsers(dest="models_command", metavar="ACTION")
    sub.required = True
    tiny = sub.add_parser(
        "make-tiny",
        help="write tiny random-weight checkpoints (for tests and smoke runs, not for use)",
    )
    tiny.add_argument("--out", required=True, help="directory to write into")
    tiny.add_argument(
        "--which",
        nargs="+",
        choices=TINY_NAMES,
        default=None,
        help="models to build (default: all)",
    )
    tiny.set_defaults(func=make_tiny)


def make_tiny(args: argparse.Namespace) -> int:
    """Build the tiny checkpoints and print ``{name: path}`` as JSON."""
    from optisight.server.tiny import make_tiny as build

    paths = build(args.out, args.which)
    print(json.dumps({k: str(v) for k, v in paths.items()}, indent=2))
    return 0
