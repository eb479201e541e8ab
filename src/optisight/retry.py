"""One retry loop for every client: bounded attempts with exponential back-off.

A client describes one attempt as a function; an attempt that failed in a way worth retrying
raises :class:`Retryable` carrying the error to raise when the attempts run out (and an optional
server hint such as ``Retry-After``); any other exception ends the loop at once.

>>> calls = []
>>> def attempt():
...     calls.append(1)
...     if len(calls) < 3:
...         raise Retryable(TimeoutError("slow"))
...     return "ok"
>>> call_with_retries(attempt, RetryPolicy(max_retries=2, backoff_s=0.0), what="demo")
'ok'
>>> len(calls)
3
"""

from __future__ import annotations

import logging
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import TypeVar

log = logging.getLogger(__name__)

T = TypeVar("T")


class Retryable(Exception):  # noqa: N818 - a signal between an attempt and the loop, not an error
    """Raised by an attempt that may succeed when tried again.

    Args:
        error: What to raise when no attempt is left.
        retry_after_s: The server's own hint for the wait, seconds (0: none).
    """

    def __init__(self, error: Exception, retry_after_s: float = 0.0) -> None:
        super().__init__(str(error))
        self.error = error
        self.retry_after_s = retry_after_s


@dataclass(frozen=True)
class RetryPolicy:
    """How often to retry and how long to wait.

    Attributes:
        max_retries: Extra attempts after the first (0: no retry).
        backoff_s: The first wait in seconds; doubled after each failure, and never shorter
            than the server's hint.
    """

    max_retries: int
    backoff_s: float

    def delay_s(self, failures: int, hint_s: float = 0.0) -> float:
        """The wait before retry number ``failures + 1``.

        >>> RetryPolicy(2, 0.25).delay_s(0), RetryPolicy(2, 0.25).delay_s(2, hint_s=0.5)
        (0.25, 1.0)
        """
        return max(self.backoff_s * (2**failures), hint_s)


def call_with_retries(
    attempt: Callable[[], T],
    policy: RetryPolicy,
    *,
    what: str,
    sleep: Callable[[float], None] | None = None,
) -> T:
    """Call ``attempt`` until it returns, raises a non-retryable error, or attempts run out.

    Args:
        attempt: One try; raises :class:`Retryable` for a failure worth retrying.
        policy: The bounds.
        what: The request in words, for the log.
        sleep: Waits between attempts (seconds); :func:`time.sleep` by default.

    Raises:
        Exception: The last :attr:`Retryable.error`, or whatever ``attempt`` raised otherwise.
    """
    failures = 0
    while True:
        try:
            return attempt()
        except Retryable as exc:
            if failures >= policy.max_retries:
                raise exc.error from None
            delay = policy.delay_s(failures, exc.retry_after_s)
            failures += 1
            log.info("%s failed (%s); retry %d in %.2f s", what, exc.error, failures, delay)
            (sleep or time.sleep)(delay)
