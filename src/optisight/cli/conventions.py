"""CLI conventions shared by every subcommand: exit codes and the one name of each common flag.

Exit codes (also in ``optisight --help`` and the README):

* 0 — the command ran. An episode that did not get out of the room is an *outcome*, recorded
  in its metrics, not an error.
* 1 — the program failed: an episode crashed (its traceback is in the record), a server or
  model could not be reached, a resumed evaluation does not match its configuration.
* 2 — usage or configuration error: unknown option, key, value, backend or scenario; a
  missing optional dependency. The message says what to change.
* 3 — with ``--strict`` only: the command ran, but an episode was not a success.
* 130 — interrupted (Ctrl-C).

One flag per job: ``--no-progress`` silences progress output (``--quiet`` is a hidden alias),
``--token`` is the bearer token (``--api-key`` is a hidden alias).
"""

from __future__ import annotations

import argparse
from typing import Any

EXIT_OK = 0
EXIT_FAILED = 1
EXIT_USAGE = 2
EXIT_UNSUCCESSFUL = 3
EXIT_INTERRUPTED = 130

EXIT_CODES_EPILOG = """exit codes:
  0    the command ran (an unsuccessful episode is an outcome, not an error)
  1    the program failed (an episode crashed, a server was unreachable ...)
  2    usage or configuration error (the message says what to change)
  3    --strict only: an episode was not a success
  130  interrupted"""
"""The exit-code table shown by ``optisight --help``."""


def add_progress_option(parser: Any, help_text: str = "no progress output") -> None:
    """Add ``--no-progress`` (``--quiet`` kept as a hidden alias)."""
    parser.add_argument("--no-progress", action="store_true", dest="no_progress", help=help_text)
    parser.add_argument("--quiet", action="store_true", dest="no_progress", help=argparse.SUPPRESS)


def add_strict_option(parser: Any, help_text: str) -> None:
    """Add ``--strict``: an unsuccessful episode makes the exit code 3."""
    parser.add_argument("--strict", action="store_true", help=help_text)


def strict_code(args: argparse.Namespace, *, unsuccessful: bool) -> int:
    """0, or 3 when ``--strict`` was given and an episode was not a success."""
    return EXIT_UNSUCCESSFUL if unsuccessful and getattr(args, "strict", False) else EXIT_OK
