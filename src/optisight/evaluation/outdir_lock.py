"""One writer per evaluation folder: an exclusive ``flock`` on ``DIR/.lock``.

Two ``optisight eval`` runs on the same ``--out`` would run every episode twice and write into
the same episode folders. :class:`OutDirLock` makes the second one refuse at once with a
message naming the holder (pid, host, start time), or wait for the first to finish
(``wait=True``, ``optisight eval --wait``). The kernel drops the lock when its holder exits,
``kill -9`` included, so a crashed run never leaves a stale lock behind.

:func:`locks_out_dir` applies the lock around a function that takes ``out_dir`` (and
optionally ``wait``) arguments, such as :func:`optisight.evaluation.suite_runner.run_suite`.
"""

from __future__ import annotations

import datetime as _dt
import functools
import inspect
import logging
import os
import socket
from collections.abc import Callable
from pathlib import Path
from types import TracebackType
from typing import ParamSpec, TypeVar

from optisight.errors import EvaluationError

log = logging.getLogger(__name__)

LOCK_FILE = ".lock"
"""Name of the lock file inside an evaluation folder."""

P = ParamSpec("P")
R = TypeVar("R")


class OutDirLock:
    """An exclusive advisory lock on an evaluation folder (POSIX ``flock``).

    Args:
        out_dir: The evaluation folder (created if missing).
        wait: Block until the folder is free instead of refusing.

    Raises:
        EvaluationError: On entry, when another process holds the folder and ``wait`` is off.
    """

    def __init__(self, out_dir: Path | str, *, wait: bool = False) -> None:
        self.out_dir = Path(out_dir)
        self.wait = wait
        self._fd: int | None = None

    @property
    def path(self) -> Path:
        """The lock file."""
        return self.out_dir / LOCK_FILE

    def holder(self) -> str:
        """What the lock file says about its holder (empty when unknown)."""
        try:
            return self.path.read_text(encoding="utf-8").strip()
        except OSError:
            return ""

    def acquire(self) -> None:
        """Take the lock (see the class doc)."""
        import fcntl

        self.out_dir.mkdir(parents=True, exist_ok=True)
        fd = os.open(self.path, os.O_RDWR | os.O_CREAT, 0o644)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            if not self.wait:
                os.close(fd)
                who = self.holder() or "holder unknown"
                raise EvaluationError(
                    f"another evaluation is writing to {self.out_dir} ({who}); wait for it to "
                    "finish, use another --out folder, or pass --wait to start when it is done"
                ) from None
            log.info("waiting for the evaluation holding %s (%s)", self.out_dir, self.holder())
            fcntl.flock(fd, fcntl.LOCK_EX)
        stamp = _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds")
        os.ftruncate(fd, 0)
        os.write(fd, f"pid {os.getpid()} on {socket.gethostname()} since {stamp}\n".encode())
        self._fd = fd

    def release(self) -> None:
        """Drop the lock (closing the file releases it)."""
        if self._fd is not None:
            os.close(self._fd)
            self._fd = None

    def __enter__(self) -> OutDirLock:
        self.acquire()
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        self.release()


def locks_out_dir(fn: Callable[P, R]) -> Callable[P, R]:
    """Hold :class:`OutDirLock` on ``fn``'s ``out_dir`` argument while ``fn`` runs.

    ``fn`` must have an ``out_dir`` parameter; its ``wait`` parameter, when it has one, is
    passed to the lock.
    """
    sig = inspect.signature(fn)
    if "out_dir" not in sig.parameters:
        raise TypeError(f"{fn.__name__} has no out_dir parameter to lock")

    @functools.wraps(fn)
    def wrapper(*args: P.args, **kwargs: P.kwargs) -> R:
        bound = sig.bind(*args, **kwargs)
        bound.apply_defaults()
        wait = bool(bound.arguments.get("wait", False))
        with OutDirLock(Path(bound.arguments["out_dir"]), wait=wait):
            return fn(*args, **kwargs)

    return wrapper
