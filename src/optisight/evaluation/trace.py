"""The episode trace: JSON Lines, flushed as it goes, also kept in memory for the metrics."""

from __future__ import annotations

import json
import math
import time
from pathlib import Path
from typing import IO, Any


def _clean(o: Any) -> Any:
    """Make a value strict-JSON safe (numpy scalars/arrays, enums, non-finite floats)."""
    if isinstance(o, dict):
        return {str(k): _clean(v) for k, v in o.items()}
    if isinstance(o, (list, tuple)):
        return [_clean(v) for v in o]
    if hasattr(o, "tolist"):
        return _clean(o.tolist())
    if hasattr(o, "value") and not isinstance(o, (int, float, str, bool)):
        return o.value
    if isinstance(o, float) and not math.isfinite(o):
        return None if math.isnan(o) else ("inf" if o > 0 else "-inf")
    return o


class TraceWriter:
    """Collects trace events and appends each to ``trace.jsonl`` at once (flushed).

    Every event gets ``seq`` (its index) and ``t_wall_s`` (seconds since the writer started).
    """

    def __init__(self, path: Path | None = None) -> None:
        self.events: list[dict[str, Any]] = []
        self._t0 = time.monotonic()
        self._fh: IO[str] | None = None
        if path is not None:
            path.parent.mkdir(parents=True, exist_ok=True)
            self._fh = path.open("w", encoding="utf-8")

    def __call__(self, event: dict[str, Any]) -> None:
        """Record one event (a dict with a ``"type"`` key)."""
        ev = {"seq": len(self.events), "t_wall_s": round(time.monotonic() - self._t0, 6)}
        ev.update(_clean(event))
        self.events.append(ev)
        if self._fh is not None:
            self._fh.write(json.dumps(ev, allow_nan=False) + "\n")
            self._fh.flush()

    def close(self) -> None:
        """Close the file (events stay in memory)."""
        if self._fh is not None:
            self._fh.close()
            self._fh = None


def read_trace(path: Path) -> list[dict[str, Any]]:
    """Read a ``trace.jsonl`` back."""
    with path.open(encoding="utf-8") as fh:
        return [json.loads(line) for line in fh if line.strip()]
