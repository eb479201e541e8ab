"""The ``optisight`` command: a thin dispatcher over one module per subcommand.

Each module in :data:`COMMANDS` defines ``register(subparsers)``, which adds its parser and
sets ``func(args) -> int``. Exit codes (:mod:`optisight.cli.conventions`): 0 ran, 1 the
program failed, 2 usage or configuration error, 3 an unsuccessful episode under ``--strict``.
"""

from __future__ import annotations

import argparse
import importlib
import logging
import os
import sys
from collections.abc import Sequence

from optisight import __version__
from optisight.cli.conventions import (
    EXIT_CODES_EPILOG,
    EXIT_FAILED,
    EXIT_INTERRUPTED,
    EXIT_USAGE,
)
from optisight.errors import ConfigError, OptiSightError

COMMANDS: tuple[str, ...] = (
    "demo",
    "info",
    "scenarios",
    "run",
    "eval",
    "report",
    "perceive",
    "vlm_bench",
    "serve",
    "models",
    "verify",
)
"""Subcommand modules under ``optisight.cli``, in help order."""


def build_parser() -> argparse.ArgumentParser:
    """The full argument parser."""
    parser = argparse.ArgumentParser(
        prog="optisight",
        description="VLM-guided embodied navigation: run, inspect and evaluate episodes.",
        epilog=EXIT_CODES_EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.add_argument("--version", action="version", version=f"optisight {__version__}")
    parser.add_argument(
        "-v", "--verbose", action="count", default=0, help="more logging (-vv for debug)"
    )
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    sub.required = True
    for name in COMMANDS:
        importlib.import_module(f"optisight.cli.{name}").register(sub)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the console script."""
    os.environ.setdefault("MUJOCO_GL", "egl")
    parser = build_parser()
    args = parser.parse_args(argv)
    level = [logging.WARNING, logging.INFO, logging.DEBUG][min(args.verbose, 2)]
    logging.basicConfig(level=level, format="%(levelname)s %(name)s: %(message)s")
    try:
        return int(args.func(args) or 0)
    except ConfigError as exc:
        print(f"optisight: error: {exc}", file=sys.stderr)
        return EXIT_USAGE
    except OptiSightError as exc:
        print(f"optisight: {type(exc).__name__}: {exc}", file=sys.stderr)
        return EXIT_FAILED
    except KeyboardInterrupt:
        print("optisight: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
