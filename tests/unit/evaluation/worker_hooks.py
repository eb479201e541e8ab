"""Episode hooks that run inside pool workers (importable by name from spawned processes)."""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

from optisight.evaluation.records import EpisodeRecord

DEATH_EXIT_CODE = 17


def die_on_seed_1(record: EpisodeRecord, events: list[dict[str, Any]], out_dir: Path) -> dict:
    """Kill the worker process (as a driver segfault would) when the episode's seed is 1."""
    if record.seed == 1:
        os._exit(DEATH_EXIT_CODE)
    return {}


def hang_after_writing_pid(
    record: EpisodeRecord, events: list[dict[str, Any]], out_dir: Path
) -> dict:
    """Write this worker's pid next to the episode folder, then hang (a stuck worker)."""
    import time

    (out_dir.parent.parent / f"worker-{record.seed}.pid").write_text(str(os.getpid()))
    time.sleep(600)
    return {}
