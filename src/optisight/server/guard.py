"""Request hardening: bearer auth, body size limit, concurrency limit, per-request timeout.

* :class:`GuardMiddleware` (pure ASGI, outermost) answers 401 without a valid
  ``Authorization: Bearer <token>`` on every path but ``/health``, and 413 for bodies over the
  limit (by ``Content-Length`` or by counting a streamed body) before any handler runs.
* :class:`WorkLimiter` runs model work in a thread pool with at most ``max_concurrency`` jobs.
  A request beyond that gets 503 at once (no queue). A job over ``timeout_s`` answers 504; its
  slot stays taken until the thread really finishes, so a stuck model cannot be overloaded.
* :class:`ApiError` is rendered as ``{"error": {"message", "type", "param", "code"}}``.
"""

from __future__ import annotations

import asyncio
import hmac
import json
import logging
import time
from collections.abc import Awaitable, Callable
from concurrent.futures import ThreadPoolExecutor
from typing import Any, TypeVar

from optisight.perception.wire import error_body

logger = logging.getLogger(__name__)

T = TypeVar("T")

OPEN_PATHS: frozenset[str] = frozenset({"/health"})
"""Paths that need no token."""

DEBUG_DELAY_HEADER = "x-optisight-debug-delay"


class ApiError(Exception):
    """An error answer with a status code and the standard JSON body.

    Args:
        status: HTTP status.
        type_: Machine-readable kind (``invalid_request_error``, ``overloaded`` ...).
        message: What went wrong and what to change.
        param: The offending request field, if any.
        headers: Extra response headers.
    """

    def __init__(
        self,
        status: int,
        type_: str,
        message: str,
        param: str | None = None,
        headers: dict[str, str] | None = None,
    ) -> None:
        super().__init__(message)
        self.status = status
        self.type_ = type_
        self.message = message
        self.param = param
        self.headers = headers or {}

    def body(self) -> Any:
        """The JSON body."""
        return error_body(self.message, self.type_, self.param)


Send = Callable[[dict[str, Any]], Awaitable[None]]
Receive = Callable[[], Awaitable[dict[str, Any]]]


async def _send_json(
    send: Send, status: int, body: Any, headers: dict[str, str] | None = None
) -> None:
    data = json.dumps(body).encode()
    raw = [(b"content-type", b"application/json"), (b"content-length", str(len(data)).encode())]
    raw += [(k.lower().encode(), v.encode()) for k, v in (headers or {}).items()]
    await send({"type": "http.response.start", "status": status, "headers": raw})
    await send({"type": "http.response.body", "body": data})


class GuardMiddleware:
    """ASGI middleware for auth (401) and request size (413).

    Args:
        app: The wrapped ASGI app.
        token: Required bearer token, or ``None`` for no auth.
        max_body_bytes: Largest accepted request body.
    """

    def __init__(self, app: Any, *, token: str | None, max_body_bytes: int) -> None:
        self.app = app
        self.token = token
        self.max_body_bytes = max_body_bytes

    async def __call__(self, scope: dict[str, Any], receive: Receive, send: Send) -> None:
        if scope["type"] != "http":
            await self.app(scope, receive, send)
            return
        headers = {k.lower(): v for k, v in scope.get("headers", [])}
        if self.token and scope.get("path", "") not in OPEN_PATHS:
            given = headers.get(b"authorization", b"")
            expected = f"Bearer {self.token}".encode()
            if not hmac.compare_digest(given, expected):
                msg = (
                    "missing or wrong bearer token: send 'Authorization: Bearer <token>' with "
                    "the token the server was started with (--token)"
                )
                await _send_json(
                    send,
                    401,
                    error_body(msg, "authentication_error"),
                    {"WWW-Authenticate": "Bearer"},
                )
                return
        limit = self.max_body_bytes
        too_big = error_body(
            f"request body is larger than the server limit of {limit} bytes; send a smaller "
            "image or restart the server with a larger --max-request-mb",
            "request_too_large",
        )
        declared = headers.get(b"content-length")
        if declared is not None:
            try:
                if int(declared) > limit:
                    await _send_json(send, 413, too_big, {"Connection": "close"})
                    return
            except ValueError:
                await _send_json(send, 400, error_body("bad Content-Length", "invalid_request"))
                return
        body = bytearray()
        more = True
        while more:
            message = await receive()
            if message["type"] == "http.disconnect":
                return
            body += message.get("body", b"")
            more = bool(message.get("more_body", False))
            if len(body) > limit:
                await _send_json(send, 413, too_big, {"Connection": "close"})
                return
        replayed = False

        async def replay() -> dict[str, Any]:
            nonlocal replayed
            if not replayed:
                replayed = True
                return {"type": "http.request", "body": bytes(body), "more_body": False}
            return await receive()

        await self.app(scope, replay, send)


class WorkLimiter:
    """Bounded, timed execution of blocking model work off the event loop.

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
        self._executor = ThreadPoolExecutor(
            max_workers=max_concurrency, thread_name_prefix="optisight-model"
        )

    def wants_delay(self, headers: Any) -> bool:
        """True when the debug hook is on and the request asks for the delay."""
        return bool(self.debug_delay_s) and headers.get(DEBUG_DELAY_HEADER, "") == "1"

    async def run(self, fn: Callable[[], T], *, delay: bool = False) -> T:
        """Run ``fn`` in the pool; 503 when full, 504 after ``timeout_s``.

        Raises:
            ApiError: 503 (busy) or 504 (timeout).
        """
        if self.in_flight >= self.max_concurrency:
            raise ApiError(
                503,
                "overloaded",
                f"server is busy: {self.max_concurrency} model request(s) already in progress "
                "(--max-concurrency); retry later",
                headers={"Retry-After": "1"},
            )
        self.in_flight += 1
        sleep_s = self.debug_delay_s if delay and self.debug_delay_s else 0.0

        def job() -> T:
            if sleep_s:
                time.sleep(sleep_s)
            return fn()

        loop = asyncio.get_running_loop()
        fut = loop.run_in_executor(self._executor, job)
        fut.add_done_callback(self._release)
        try:
            return await asyncio.wait_for(asyncio.shield(fut), self.timeout_s)
        except asyncio.TimeoutError:
            raise ApiError(
                504,
                "timeout",
                f"the model did not finish within {self.timeout_s} s (--request-timeout-s); "
                "send a smaller image or fewer tokens, or raise the limit",
            ) from None

    def _release(self, fut: asyncio.Future[Any]) -> None:
        self.in_flight -= 1
        if not fut.cancelled() and fut.exception() is not None:
            logger.debug("model job ended with %r", fut.exception())

    def shutdown(self) -> None:
        """Stop accepting work; running jobs finish in the background."""
        self._executor.shutdown(wait=False, cancel_futures=True)
