"""Bounded, timed, cancellable execution of blocking model work off the event loop.

:class:`WorkLimiter` runs model work in a thread pool with at most ``max_concurrency`` jobs.
A request beyond that gets 503 at once (no queue); :meth:`WorkLimiter.full` lets the ASGI guard
shed load before the body is read. Each job gets a :class:`~optisight.server.cancel.CancelToken`
with the request deadline; the loop also cancels it when the client disconnects, so generation
stops after the current decoding step instead of computing an answer nobody reads. A job over
``timeout_s`` answers 504. Every exception of a job becomes an :class:`ApiError` with a reason.
"""

from __future__ import annotations

import asyncio
import logging
import time
from collections.abc import Awaitable, Callable
from concurrent.futures import ThreadPoolExecutor
from typing import Any, TypeVar

from optisight.errors import PerceptionError, ReasonerError
from optisight.server.cancel import CancelToken, RequestCancelledError
from optisight.server.errors import ApiError

logger = logging.getLogger(__name__)

T = TypeVar("T")

DEBUG_DELAY_HEADER = "x-optisight-debug-delay"
"""Request header that asks for the debug delay (only when the server enables the hook)."""

POLL_S = 0.1
"""How often a waiting request checks for a client disconnect, in seconds."""


def busy_error(max_concurrency: int) -> ApiError:
    """The 503 answer of a full server."""
    return ApiError(
        503,
        "overloaded",
        f"server is busy: {max_concurrency} model request(s) already in progress "
        "(--max-concurrency); retry after the Retry-After delay",
        headers={"Retry-After": "1"},
    )


def as_api_error(exc: BaseException) -> ApiError:
    """An :class:`ApiError` with a reason for any exception a model job raised."""
    if isinstance(exc, ApiError):
        return exc
    name = type(exc).__name__
    if isinstance(exc, (PerceptionError, ReasonerError, ValueError, OverflowError)):
        return ApiError(422, "model_error", f"the model could not process this input: {exc}")
    if isinstance(exc, (MemoryError,)) or "out of memory" in str(exc).lower():
        return ApiError(
            507,
            "insufficient_storage",
            f"the model ran out of memory on this request ({name}); send a smaller image or "
            "fewer tokens",
        )
    return ApiError(
        500, "server_error", f"the model failed ({name}: {exc}); the request was not served"
    )


class WorkLimiter:
    """Bounded, timed execution of blocking model work.

    Args:
        max_concurrency: Jobs in progress at once.
        timeout_s: Per-job answer limit in seconds.
        debug_delay_s: Extra sleep for jobs that ask for it (test hook), or ``None``.
    """

    def __init__(self, max_concurrency: int, timeout_s: float, debug_delay_s: float | None) -> None:
        self.max_concurrency = max_concurrency
        self.timeout_s = timeout_s
        self.debug_delay_s = debug_delay_s
        self.in_flight = 0
        self.cancelled_jobs = 0
        self._executor = ThreadPoolExecutor(
            max_workers=max_concurrency, thread_name_prefix="optisight-model"
        )

    def full(self) -> bool:
        """True when every slot is taken (a new model request would get 503)."""
        return self.in_flight >= self.max_concurrency

    def wants_delay(self, headers: Any) -> bool:
        """True when the debug hook is on and the request asks for the delay."""
        return bool(self.debug_delay_s) and headers.get(DEBUG_DELAY_HEADER, "") == "1"

    async def run(
        self,
        fn: Callable[[CancelToken], T],
        *,
        delay: bool = False,
        is_disconnected: Callable[[], Awaitable[bool]] | None = None,
    ) -> T:
        """Run ``fn(token)`` in the pool; 503 when full, 504 after ``timeout_s``.

        Args:
            fn: The blocking work; it should check the token between steps.
            delay: Apply the debug delay (test hook).
            is_disconnected: Polled every :data:`POLL_S`; a ``True`` cancels the job.

        Raises:
            ApiError: 503 (busy), 504 (timeout), 499 (client gone) or the job's own failure.
        """
        if self.full():
            raise busy_error(self.max_concurrency)
        self.in_flight += 1
        token = CancelToken(time.monotonic() + self.timeout_s)
        sleep_s = self.debug_delay_s if delay and self.debug_delay_s else 0.0

        def job() -> T:
            if sleep_s:
                _sleep_unless_cancelled(sleep_s, token)
            return fn(token)

        fut = asyncio.get_running_loop().run_in_executor(self._executor, job)
        fut.add_done_callback(self._release)
        try:
            return await self._wait(fut, token, is_disconnected)
        except RequestCancelledError:
            raise self._cancel_error(token) from None
        except ApiError:
            raise
        except Exception as exc:
            logger.warning("model job failed: %s: %s", type(exc).__name__, exc)
            raise as_api_error(exc) from None

    async def _wait(
        self,
        fut: asyncio.Future[T],
        token: CancelToken,
        is_disconnected: Callable[[], Awaitable[bool]] | None,
    ) -> T:
        deadline = time.monotonic() + self.timeout_s
        while True:
            left = deadline - time.monotonic()
            if left <= 0:
                token.cancel("request timed out")
                self.cancelled_jobs += 1
                raise self._cancel_error(token)
            done, _ = await asyncio.wait({fut}, timeout=min(POLL_S, left))
            if done:
                return fut.result()
            if is_disconnected is not None and await is_disconnected():
                token.cancel("client disconnected")
                self.cancelled_jobs += 1
                raise self._cancel_error(token)

    def _cancel_error(self, token: CancelToken) -> ApiError:
        if token.reason == "client disconnected":
            return ApiError(499, "client_closed_request", "the client disconnected")
        return ApiError(
            504,
            "timeout",
            f"the model did not finish within {self.timeout_s} s (--request-timeout-s); "
            "send a smaller image or fewer tokens, or raise the limit",
        )

    def _release(self, fut: asyncio.Future[Any]) -> None:
        self.in_flight -= 1
        if not fut.cancelled() and fut.exception() is not None:
            logger.debug("model job ended with %r", fut.exception())

    def shutdown(self) -> None:
        """Stop accepting work; running jobs are cancelled at their next check."""
        self._executor.shutdown(wait=False, cancel_futures=True)


def _sleep_unless_cancelled(seconds: float, token: CancelToken) -> None:
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        token.raise_if_cancelled()
        time.sleep(min(0.02, max(0.0, end - time.monotonic())))
