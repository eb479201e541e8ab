"""``optisight serve``: run the perception server (VLM chat + Grounded-SAM grounding)."""

from __future__ import annotations

import argparse
from typing import Any

from optisight.server.runtime import DEVICES, DTYPES
from optisight.server.settings import (
    DEFAULT_DETECTOR,
    DEFAULT_SEGMENTER,
    DEFAULT_VLM,
    ServerSettings,
)

_DEFAULT = "default"


def _model(value: str) -> str | None:
    return None if value.lower() == "none" else value


def register(subparsers: Any) -> None:
    """Add the ``serve`` subcommand."""
    p = subparsers.add_parser(
        "serve",
        help="run the perception server (OpenAI-compatible VLM chat + /v1/ground)",
        description="Load the models once and serve them on a loopback HTTP port. Pass 'none' "
        "to a model option to disable it.",
    )
    p.add_argument(
        "--vlm",
        type=_model,
        default=DEFAULT_VLM,
        help=f"VLM checkpoint or hub id, or none (default {DEFAULT_VLM})",
    )
    p.add_argument(
        "--detector",
        type=_model,
        default=_DEFAULT,
        help=f"Grounding DINO checkpoint, or none (default {DEFAULT_DETECTOR})",
    )
    p.add_argument(
        "--segmenter",
        type=_model,
        default=_DEFAULT,
        help=f"SAM / SAM 2 checkpoint, or none (default {DEFAULT_SEGMENTER})",
    )
    p.add_argument(
        "--sam3",
        type=_model,
        default=None,
        help="SAM 3 checkpoint: text-prompted masks instead of detector + segmenter",
    )
    p.add_argument("--device", choices=DEVICES, default="auto")
    p.add_argument("--dtype", choices=DTYPES, default="auto")
    p.add_argument(
        "--max-image-side",
        type=int,
        default=640,
        help="shrink VLM input images to this longest side in pixels (default 640)",
    )
    p.add_argument(
        "--host",
        default="127.0.0.1",
        help="bind address (default 127.0.0.1; other addresses need --token)",
    )
    p.add_argument("--port", type=int, default=8000)
    p.add_argument(
        "--token",
        default=None,
        help="require 'Authorization: Bearer TOKEN' on every endpoint but /health",
    )
    p.add_argument("--api-key", dest="token", help=argparse.SUPPRESS)  # deprecated alias
    p.add_argument("--max-request-mb", type=float, default=16.0)
    p.add_argument("--request-timeout-s", type=float, default=120.0)
    p.add_argument(
        "--max-concurrency",
        type=int,
        default=2,
        help="model requests in progress at once; more get HTTP 503 (default 2)",
    )
    p.add_argument(
        "--max-new-tokens",
        type=int,
        default=256,
        help="generation limit when a request has no max_tokens (default 256)",
    )
    p.add_argument(
        "--served-model-name",
        default=None,
        help="model id clients must name (default: the --vlm value)",
    )
    p.add_argument(
        "--trust-remote-code",
        action="store_true",
        help="allow checkpoints with remote model code (Moondream2)",
    )
    p.add_argument("--threads", type=int, default=None, help="torch CPU threads")
    p.add_argument("--debug-delay-s", type=float, default=None, help=argparse.SUPPRESS)
    p.set_defaults(func=run)


def settings_from_args(args: argparse.Namespace) -> ServerSettings:
    """Build :class:`ServerSettings` from parsed arguments (SAM 3 replaces the default pair)."""
    sam3 = args.sam3
    detector = (None if sam3 else DEFAULT_DETECTOR) if args.detector == _DEFAULT else args.detector
    segmenter = (
        (None if sam3 else DEFAULT_SEGMENTER) if args.segmenter == _DEFAULT else args.segmenter
    )
    return ServerSettings(
        vlm=args.vlm,
        detector=detector,
        segmenter=segmenter,
        sam3=sam3,
        device=args.device,
        dtype=args.dtype,
        max_image_side=args.max_image_side,
        host=args.host,
        port=args.port,
        token=args.token,
        max_request_mb=args.max_request_mb,
        request_timeout_s=args.request_timeout_s,
        max_concurrency=args.max_concurrency,
        trust_remote_code=args.trust_remote_code,
        threads=args.threads,
        max_new_tokens=args.max_new_tokens,
        served_model_name=args.served_model_name,
        debug_delay_s=args.debug_delay_s,
    )


def run(args: argparse.Namespace) -> int:
    """Start the server; returns when it stops."""
    from optisight.server.app import serve

    serve(settings_from_args(args))
    return 0


def main(argv: list[str] | None = None) -> int:
    """Run ``serve`` alone (used by :class:`optisight.perception.server_process.ServerProcess`).

    Builds a parser with only this subcommand, so the server starts without importing the
    other subcommands. Exit codes follow ``optisight``: 0 ok, 1 failure, 2 bad config.
    """
    import logging
    import sys

    from optisight.errors import ConfigError, OptiSightError

    parser = argparse.ArgumentParser(prog="optisight")
    register(parser.add_subparsers(dest="command"))
    args = parser.parse_args(["serve", *(sys.argv[1:] if argv is None else argv)])
    logging.basicConfig(level=logging.INFO, format="%(levelname)s %(name)s: %(message)s")
    try:
        return int(args.func(args) or 0)
    except ConfigError as exc:
        print(f"optisight: error: {exc}", file=sys.stderr)
        return 2
    except OptiSightError as exc:
        print(f"optisight: {type(exc).__name__}: {exc}", file=sys.stderr)
        return 1


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
