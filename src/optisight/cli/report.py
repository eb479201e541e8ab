"""``optisight report DIR [--compare-paper] [--format md|latex|csv|html]``: tables and figures.

Writes ``DIR/report.md`` (always), ``DIR/summary.json``, ``DIR/report.tex`` / ``DIR/report.csv``
/ ``DIR/report.html`` (a self-contained results browser) per ``--format`` (repeatable), and the
figures in ``DIR/figures/``.
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any


def register(subparsers: Any) -> None:
    """Add the ``report`` command."""
    p = subparsers.add_parser("report", help="tables (Markdown/LaTeX/CSV) and figures of an eval")
    p.add_argument("run_dir", type=Path, help="the folder written by optisight eval")
    p.add_argument(
        "--compare-paper",
        action="store_true",
        help="add the paper's published values side by side, by category",
    )
    p.add_argument(
        "--format",
        action="append",
        choices=("md", "latex", "csv", "html"),
        default=[],
        help="extra output format (Markdown is always written); repeatable",
    )
    p.add_argument("--no-figures", action="store_true", help="skip the figures")
    p.set_defaults(func=_report)


def _report(args: argparse.Namespace) -> int:
    from optisight.reports.report import write_report

    formats = [f for f in args.format if f != "html"] or ["md"]
    written = write_report(
        args.run_dir,
        formats=formats,
        compare_paper=args.compare_paper,
        figures=not args.no_figures,
    )
    if "html" in args.format:
        from optisight.reports.html import write_html_report

        written["report.html"] = write_html_report(args.run_dir, compare_paper=args.compare_paper)
    for name, path in written.items():
        print(f"{name}: {path}")
    return 0
