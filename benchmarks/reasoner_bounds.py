"""What a reasoner changes: success, SPL, collisions, reasoner requests and dead-end entries per
category, for evaluation folders run with different reasoners (or agents) on the same suite.

    optisight eval --suite house24 --runs 10 --workers 2 --out H                       # heuristic
    optisight eval --suite house24 --runs 10 --workers 2 --reasoner oracle --out O
    optisight eval --suite house24 --runs 10 --workers 2 --reasoner random --out R
    python benchmarks/reasoner_bounds.py H O R --json

Each folder is summarized from its own records and traces (:mod:`optisight.reports.failures`
for the dead-end entries); the configuration of each folder (agent, grounder, reasoner, whether
the reasoner is an oracle, sensor profile) is printed with its figures, so an oracle bound is
never mistaken for a method. The last table, ``gain_over_first``, is each folder's success
minus the first folder's, per category: what a better reasoner adds.
"""

from __future__ import annotations

import argparse
import json
import sys
from collections import defaultdict
from pathlib import Path
from typing import Any

from optisight.evaluation.aggregate import summarize
from optisight.evaluation.suite_runner import load_records
from optisight.reports.failures import diagnose_run
from optisight.reports.provenance import provenance


def _mean(values: list[float]) -> float | None:
    return round(sum(values) / len(values), 4) if values else None


def folder_figures(run_dir: Path, runs: int | None = None) -> dict[str, Any]:
    """Per-category and overall figures of one evaluation folder (seeds below ``runs`` only,
    when given: folders that hold more seeds are compared on the same ones)."""
    records = [r for r in load_records(run_dir) if runs is None or r.seed < runs]
    if not records:
        raise SystemExit(f"{run_dir}: no episode records (results.jsonl); run optisight eval first")
    causes = diagnose_run(run_dir, records)
    summary = summarize(records)
    groups: dict[str, dict[str, list[float]]] = defaultdict(lambda: defaultdict(list))
    for rec, cause in zip(records, causes, strict=True):
        m = rec.metrics
        for name in (rec.category, "overall"):
            g = groups[name]
            g["success"].append(float(bool(m is not None and m.success)))
            g["dead_end_entries"].append(float(cause.dead_end_entries))
            if m is not None:
                g["spl"].append(float(m.spl))
                g["collisions"].append(float(m.collisions))
                g["reasoner_requests"].append(float(m.reasoner_requests))
    out: dict[str, Any] = {}
    for name, g in groups.items():
        out[name] = {
            "episodes": len(g["success"]),
            "success_pct": round(100 * sum(g["success"]) / len(g["success"]), 1),
            "spl": _mean(g["spl"]),
            "collisions_per_episode": _mean(g["collisions"]),
            "reasoner_requests_per_episode": _mean(g["reasoner_requests"]),
            "dead_end_entries_per_episode": _mean(g["dead_end_entries"]),
        }
    prov = provenance(records)
    return {
        "folder": str(run_dir),
        "provenance": prov.line(),
        "mission_successes": summary.overall.mission_successes,
        "categories": out,
    }


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("folders", nargs="+", type=Path, help="evaluation folders to compare")
    parser.add_argument("--runs", type=int, help="only seeds 0 .. RUNS-1 of every folder")
    parser.add_argument("--json", action="store_true", help="print JSON only")
    args = parser.parse_args(argv)
    figures = [folder_figures(f, args.runs) for f in args.folders]
    first = figures[0]["categories"]
    gains = {
        fig["folder"]: {
            cat: round(v["success_pct"] - first[cat]["success_pct"], 1)
            for cat, v in fig["categories"].items()
            if cat in first
        }
        for fig in figures[1:]
    }
    result = {"runs": args.runs, "folders": figures, "gain_over_first": gains}
    if args.json:
        json.dump(result, sys.stdout, indent=2)
        print()
        return 0
    for fig in figures:
        print(f"{fig['folder']}: {fig['provenance']}")
        for cat, v in sorted(fig["categories"].items(), key=lambda kv: kv[0] == "overall"):
            print(
                f"  {cat:28s} {v['success_pct']:5.1f}%  SPL {v['spl']}  dead-end entries "
                f"{v['dead_end_entries_per_episode']}"
            )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
