"""Compare two evaluations record by record: did a change leave every episode the same?

    python benchmarks/compare_records.py A/results.jsonl B/results.jsonl [--tolerance-m 1e-6]

Prints one JSON object: the number of identical records, the (scenario, seed) keys found in only
one file, and per differing key the outcome, steps and total distance of both sides (distance
equal within ``--tolerance-m`` metres). Retried episodes count by their latest record. Exit code
0 only when both files hold the same keys and every record is identical; 1 otherwise; 2 for an
unreadable file.
"""

from __future__ import annotations

import argparse
import json
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import Any

Key = tuple[str, int]


@dataclass(frozen=True)
class Episode:
    """What must not change: outcome, steps, distance (None when the episode crashed)."""

    outcome: str
    steps: int | None
    distance_m: float | None

    def to_dict(self) -> dict[str, Any]:
        return {"outcome": self.outcome, "steps": self.steps, "distance_m": self.distance_m}


def read_episodes(path: Path) -> dict[Key, Episode]:
    """The latest record per ``(scenario_id, seed)`` of a ``results.jsonl``."""
    out: dict[Key, Episode] = {}
    for n, line in enumerate(path.read_text(encoding="utf-8").splitlines(), start=1):
        if not line.strip():
            continue
        try:
            rec = json.loads(line)
            key = (str(rec["scenario_id"]), int(rec["seed"]))
        except (json.JSONDecodeError, KeyError, TypeError, ValueError) as exc:
            raise ValueError(f"{path} line {n} is not an episode record: {exc}") from None
        m = rec.get("metrics")
        if m is None:
            out[key] = Episode("error", None, None)
        else:
            out[key] = Episode(
                str(m["outcome"]), int(m["total_steps"]), float(m["total_distance_m"])
            )
    return out


def _same(a: Episode, b: Episode, tol_m: float) -> bool:
    if (a.outcome, a.steps) != (b.outcome, b.steps):
        return False
    if a.distance_m is None or b.distance_m is None:
        return a.distance_m == b.distance_m
    return abs(a.distance_m - b.distance_m) <= tol_m


def compare(a: dict[Key, Episode], b: dict[Key, Episode], tol_m: float = 1e-6) -> dict[str, Any]:
    """The differences of two record sets (see the module docstring)."""
    diffs = []
    identical = 0
    for key in sorted(set(a) & set(b)):
        if _same(a[key], b[key], tol_m):
            identical += 1
        else:
            diffs.append(
                {
                    "scenario_id": key[0],
                    "seed": key[1],
                    "a": a[key].to_dict(),
                    "b": b[key].to_dict(),
                }
            )
    only = {"a": sorted(set(a) - set(b)), "b": sorted(set(b) - set(a))}
    return {
        "identical": identical,
        "different": len(diffs),
        "only_in_a": [list(k) for k in only["a"]],
        "only_in_b": [list(k) for k in only["b"]],
        "tolerance_m": tol_m,
        "differences": diffs,
        "same": not diffs and not only["a"] and not only["b"],
    }


def main(argv: list[str] | None = None) -> int:
    """Print the comparison as JSON; 0 when identical."""
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("a", type=Path, help="first results.jsonl")
    p.add_argument("b", type=Path, help="second results.jsonl")
    p.add_argument(
        "--tolerance-m",
        type=float,
        default=1e-6,
        help="largest total-distance difference that counts as equal (m)",
    )
    args = p.parse_args(argv)
    try:
        result = compare(read_episodes(args.a), read_episodes(args.b), args.tolerance_m)
    except (OSError, ValueError) as exc:
        print(json.dumps({"error": str(exc)}))
        return 2
    result["a"], result["b"] = str(args.a), str(args.b)
    print(json.dumps(result, indent=2))
    return 0 if result["same"] else 1


if __name__ == "__main__":
    sys.exit(main())
