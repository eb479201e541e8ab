"""Check an evaluation folder: every record, every trace, every metrics file.

``optisight verify DIR`` (and :func:`verify_out_dir`) reads ``DIR/results.jsonl`` line by line
and, for the latest record of each ``(scenario, seed)`` that has artefacts, its episode folder:

* ``trace.jsonl``: every line is a JSON object, ``seq`` runs 0, 1, 2 ... without gaps, the first
  event is ``episode_start`` and the last ``episode_end`` (a torn or truncated trace fails);
* ``metrics.json``: parses and names the same scenario and seed as the record.

Damage (a record or trace that cannot be trusted) is listed in :attr:`VerifyReport.damaged`;
things that are not damage but worth knowing (duplicate records, a torn last line that a
resume would cut, partial folders a crash left, episode folders without a record) go to
:attr:`VerifyReport.notes`.
"""

from __future__ import annotations

import json
from collections import Counter
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from optisight.evaluation.atomic import PARTIAL_MARK
from optisight.evaluation.records import EpisodeRecord

RESULTS_FILE = "results.jsonl"
EPISODES_DIR = "episodes"


@dataclass(frozen=True)
class VerifyReport:
    """What :func:`verify_out_dir` found.

    Attributes:
        out_dir: The folder checked.
        records: Records read from ``results.jsonl``.
        traces_checked: Episode traces read end to end.
        damaged: One line per damaged record, trace or metrics file.
        notes: One line per harmless finding.
    """

    out_dir: Path
    records: int
    traces_checked: int
    damaged: list[str] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)

    @property
    def ok(self) -> bool:
        """True when nothing is damaged."""
        return not self.damaged

    def to_dict(self) -> dict[str, Any]:
        """A JSON-ready dict."""
        return {
            "out_dir": str(self.out_dir),
            "ok": self.ok,
            "records": self.records,
            "traces_checked": self.traces_checked,
            "damaged": self.damaged,
            "notes": self.notes,
        }


def check_trace(path: Path) -> str | None:
    """``None`` when ``path`` is a complete trace, else what is wrong with it."""
    try:
        lines = path.read_bytes().split(b"\n")
    except OSError as exc:
        return f"unreadable ({exc.strerror})"
    if lines and lines[-1] == b"":
        lines.pop()
    else:
        return "the last line is torn (no newline at the end)"
    events: list[dict[str, Any]] = []
    for i, raw in enumerate(lines):
        try:
            event = json.loads(raw)
        except (json.JSONDecodeError, UnicodeDecodeError) as exc:
            return f"line {i + 1} is not JSON ({exc})"
        if not isinstance(event, dict) or event.get("seq") != i:
            return f"line {i + 1} is not event seq {i}"
        events.append(event)
    if not events or events[0].get("type") != "episode_start":
        return "does not start with episode_start"
    if events[-1].get("type") != "episode_end":
        return "does not end with episode_end (truncated)"
    return None


def _check_metrics(path: Path, record: EpisodeRecord) -> str | None:
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, json.JSONDecodeError, UnicodeDecodeError) as exc:
        return f"unreadable or not JSON ({exc})"
    if not isinstance(data, dict) or (data.get("scenario_id"), data.get("seed")) != record.key:
        return f"does not belong to {record.scenario_id} seed {record.seed}"
    return None


def _read_records(path: Path, damaged: list[str], notes: list[str]) -> list[EpisodeRecord]:
    if not path.exists():
        return []
    data = path.read_bytes()
    lines = data.split(b"\n")
    records = []
    for i, raw in enumerate(lines):
        if not raw.strip():
            continue
        last = i == len(lines) - 1
        try:
            records.append(EpisodeRecord.from_dict(json.loads(raw)))
        except (json.JSONDecodeError, UnicodeDecodeError, TypeError, KeyError) as exc:
            if last:
                notes.append(f"{path.name} line {i + 1}: torn last line (a resume cuts it)")
            else:
                damaged.append(f"{path.name} line {i + 1}: not an episode record ({exc})")
    return records


def verify_out_dir(out_dir: Path | str) -> VerifyReport:
    """Check every record and trace of the evaluation in ``out_dir`` (read only)."""
    out = Path(out_dir)
    damaged: list[str] = []
    notes: list[str] = []
    run = out / "run.json"
    if run.exists():
        try:
            json.loads(run.read_text(encoding="utf-8"))
        except (json.JSONDecodeError, UnicodeDecodeError) as exc:
            damaged.append(f"run.json: not JSON ({exc})")
    records = _read_records(out / RESULTS_FILE, damaged, notes)
    counts = Counter(r.key for r in records)
    dupes = sorted(k for k, n in counts.items() if n > 1)
    if dupes:
        notes.append(f"{len(dupes)} episode(s) have more than one record (latest wins)")
    latest = {r.key: r for r in records}
    checked = 0
    for key, record in sorted(latest.items()):
        if "trace" not in record.artefacts:
            continue
        folder = out / EPISODES_DIR / key[0] / f"seed-{key[1]:02d}"
        problem = check_trace(folder / "trace.jsonl")
        checked += 1
        if problem:
            damaged.append(f"{key[0]} seed {key[1]}: trace.jsonl {problem}")
        problem = _check_metrics(folder / "metrics.json", record)
        if problem:
            damaged.append(f"{key[0]} seed {key[1]}: metrics.json {problem}")
    _notes_on_folders(out, set(latest), notes)
    return VerifyReport(out, len(records), checked, damaged, notes)


def _notes_on_folders(out: Path, keys: set[tuple[str, int]], notes: list[str]) -> None:
    root = out / EPISODES_DIR
    if not root.exists():
        return
    partial = [p for p in root.rglob(".*") if p.is_dir() and PARTIAL_MARK in p.name]
    if partial:
        notes.append(
            f"{len(partial)} partial episode folder(s) from a crash (a resume removes them)"
        )
    orphans = 0
    for scenario in (p for p in root.iterdir() if p.is_dir() and not p.name.startswith(".")):
        for seed_dir in scenario.glob("seed-*"):
            try:
                seed = int(seed_dir.name.removeprefix("seed-"))
            except ValueError:
                continue
            orphans += (scenario.name, seed) not in keys
    if orphans:
        notes.append(f"{orphans} episode folder(s) have no record")
