"""``optisight verify DIR``: check every record and trace of an evaluation folder.

Exit code 0 when nothing is damaged, 1 when something is (each damaged item is listed).
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Any


def register(subparsers: Any) -> None:
    """Add the ``verify`` subcommand."""
    p = subparsers.add_parser(
        "verify",
        help="check every record and trace of an evaluation folder",
        description="Read results.jsonl and every episode's trace.jsonl and metrics.json; "
        "list what is damaged (exit 1) and what is merely worth knowing.",
    )
    p.add_argument("out", type=Path, help="evaluation folder (the --out of optisight eval)")
    p.add_argument("--json", action="store_true", help="print the report as one JSON object")
    p.set_defaults(func=run)


def print_report(out: Path, as_json: bool = False) -> bool:
    """Verify ``out``, print the findings, and return True when nothing is damaged."""
    from optisight.errors import ConfigError
    from optisight.evaluation.verify import verify_out_dir

    if not out.is_dir():
        raise ConfigError(f"{out} is not a folder; pass the --out folder of an evaluation")
    report = verify_out_dir(out)
    if as_json:
        print(json.dumps(report.to_dict(), indent=2))
        return report.ok
    state = "OK" if report.ok else f"DAMAGED ({len(report.damaged)})"
    print(f"{out}: {state}: {report.records} records, {report.traces_checked} traces checked")
    for line in report.damaged:
        print(f"  damaged: {line}")
    for line in report.notes:
        print(f"  note: {line}")
    return report.ok


def run(args: argparse.Namespace) -> int:
    """Run ``verify``."""
    return 0 if print_report(args.out, args.json) else 1
