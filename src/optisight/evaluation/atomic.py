"""Episode folders that appear only when complete.

An episode writes into a hidden sibling folder ``.<name>.partial-<pid>-<hex>`` and
:func:`atomic_dir` renames it to its final name when the episode returns. A crash or
``kill -9`` therefore leaves at most a hidden partial folder, never a torn ``trace.jsonl`` under
the final name; :func:`sweep_partials` removes such leftovers (call it while holding the
folder's :class:`~optisight.evaluation.outdir_lock.OutDirLock`).

>>> import tempfile
>>> root = Path(tempfile.mkdtemp())
>>> with atomic_dir(root / "seed-00") as tmp:
...     _ = (tmp / "trace.jsonl").write_text("{}\\n")
...     (root / "seed-00").exists()
False
>>> sorted(p.name for p in root.iterdir())
['seed-00']
"""

from __future__ import annotations

import logging
import os
import shutil
import uuid
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

log = logging.getLogger(__name__)

PARTIAL_MARK = ".partial-"
"""Part of the name of a folder that is still being written."""


def partial_name(final: Path) -> Path:
    """A fresh hidden sibling of ``final`` to write into."""
    return final.with_name(f".{final.name}{PARTIAL_MARK}{os.getpid()}-{uuid.uuid4().hex[:8]}")


@contextmanager
def atomic_dir(final: Path) -> Iterator[Path]:
    """Yield a temporary folder that replaces ``final`` when the block ends without error.

    An earlier ``final`` (a previous attempt of the same episode) is replaced as a whole. On an
    exception the temporary folder is removed and ``final`` is left as it was.
    """
    final = Path(final)
    final.parent.mkdir(parents=True, exist_ok=True)
    tmp = partial_name(final)
    tmp.mkdir()
    try:
        yield tmp
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    _fsync_tree(tmp)
    if final.exists():
        old = final.with_name(f".{final.name}.replaced-{uuid.uuid4().hex[:8]}")
        os.replace(final, old)
        os.replace(tmp, final)
        shutil.rmtree(old, ignore_errors=True)
    else:
        os.replace(tmp, final)
    _fsync_dir(final.parent)


def _fsync_tree(folder: Path) -> None:
    for path in folder.rglob("*"):
        if path.is_file():
            fd = os.open(path, os.O_RDONLY)
            try:
                os.fsync(fd)
            finally:
                os.close(fd)


def _fsync_dir(folder: Path) -> None:
    fd = os.open(folder, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


def sweep_partials(root: Path) -> list[Path]:
    """Remove the partial and replaced folders a crashed run left under ``root``.

    Returns:
        The removed folders.
    """
    removed: list[Path] = []
    if not Path(root).exists():
        return removed
    for path in sorted(Path(root).rglob(".*")):
        if path.is_dir() and (PARTIAL_MARK in path.name or ".replaced-" in path.name):
            shutil.rmtree(path, ignore_errors=True)
            removed.append(path)
    if removed:
        log.warning("removed %d partial episode folder(s) left by a crashed run", len(removed))
    return removed
