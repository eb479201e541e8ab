"""``optisight serve``: run the perception server (VLM chat + Grounded-SAM grounding)."""

from __future__ import annotations

import argparse
import logging
import os
from pathlib import Path
from typing import Any

from optisight.errors import ConfigError
from optisight.server.runtime import DEVICES, DTYPES
from optisight.server.settings import (
    DEFAULT_DETECTOR,
    DEFAULT_SEGMENTER,
    DEFAULT_VLM,
    ServerSettings,
)

_DEFAULT = "default"

TOKEN_ENV = "OPTISIGHT_SERVER_TOKEN"
"""Environment variable the server reads its bearer token from (when no option gives one)."""

logger = logging.getLogger(__name__)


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
        help="require 'Authorization: Bearer TOKEN' on every endpoint but /health (visible "
        f"in ps: prefer --token-file or ${TOKEN_ENV}); an empty token is refused",
    )
    p.add_argument(
        "--token-file",
        type=Path,
        default=None,
        help=f"read the bearer token from this file (else ${TOKEN_ENV}, else no auth)",
    )
    p.add_argument("--api-key", dest="token", help=argparse.SUPPRESS)  # deprecated alias
    p.add_argument("--max-request-mb", type=float, default=16.0)
    p.add_argument("--request-timeout-s", type=float, default=120.0)
    p.add_argument(
        "--max-total-tokens",
        type=int,
        default=8192,
        help="per-request token budget, prompt + generation (over it: HTTP 413; default 8192)",
    )
    p.add_argument(
        "--body-timeout-s",
        type=float,
        default=30.0,
        help="longest wait for the next chunk of a request body (stalled: HTTP 408; default 30)",
    )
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


def resolve_token(
    token: str | None, token_file: Path | None, environ: dict[str, str] | None = None
) -> str | None:
    """The bearer token from ``--token``, ``--token-file`` or ``$OPTISIGHT_SERVER_TOKEN``.

    Args:
        token: The ``--token`` value (``None`` when not given).
        token_file: The ``--token-file`` path (``None`` when not given).
        environ: The environment (``os.environ`` when ``None``).

    Raises:
        ConfigError: Both options given, an unreadable file, or an empty token from any source.
    """
    env = os.environ if environ is None else environ
    if token is not None and token_file is not None:
        raise ConfigError("pass either --token or --token-file, not both")
    source = "--token"
    if token_file is not None:
        source = f"--token-file {token_file}"
        try:
            token = token_file.read_text(encoding="utf-8").strip()
        except (OSError, UnicodeDecodeError) as exc:
            raise ConfigError(f"cannot read the token file {token_file}: {exc}") from None
    elif token is None and TOKEN_ENV in env:
        source, token = f"${TOKEN_ENV}", env[TOKEN_ENV].strip()
    if token is not None and not token.strip():
        raise ConfigError(
            f"the server token from {source} is empty (an unset variable expanded to ''?); "
            "give a non-empty token, or none for a loopback server without auth"
        )
    if source == "--token" and token is not None:
        logger.warning(
            "the token given with --token is visible to every local user in ps; use "
            "--token-file or $%s instead",
            TOKEN_ENV,
        )
    return token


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
        token=resolve_token(args.token, args.token_file),
        max_request_mb=args.max_request_mb,
        request_timeout_s=args.request_timeout_s,
        max_concurrency=args.max_concurrency,
        trust_remote_code=args.trust_remote_code,
        threads=args.threads,
        max_new_tokens=args.max_new_tokens,
        served_model_name=args.served_model_name,
        max_total_tokens=args.max_total_tokens,
        body_timeout_s=args.body_timeout_s,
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
