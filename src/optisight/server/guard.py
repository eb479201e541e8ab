"""Request hardening at the ASGI edge, before any handler runs.

:class:`GuardMiddleware` (pure ASGI, outermost) checks, in this order and from the headers only:

1. bearer auth: 401 without a valid ``Authorization: Bearer <token>`` on every path but
   ``/health`` (constant-time comparison);
2. load shedding: 503 with ``Retry-After`` on the model paths while every model slot is taken,
   **before the body is read** (the connection is closed, so the unread body costs nothing);
3. body size: 413 for a ``Content-Length`` over the limit.

Then it reads the body with a per-chunk timeout (a stalled upload gets 408 instead of holding
a connection forever), counts streamed bytes (413 over the limit) and refuses JSON nested
deeper than :data:`~optisight.server.json_check.MAX_JSON_DEPTH` (422) before the parser
recurses into it. Model work limits live in :mod:`optisight.server.limiter`.
"""

from __future__ import annotations

import asyncio
import hmac
import json
import logging
from collections.abc import Awaitable, Callable
from typing import Any

from optisight.perception.wire import error_body
from optisight.server.errors import ApiError
from optisight.server.json_check import MAX_JSON_DEPTH, json_depth
from optisight.server.limiter import DEBUG_DELAY_HEADER, WorkLimiter, busy_error

__all__ = ["DEBUG_DELAY_HEADER", "OPEN_PATHS", "ApiError", "GuardMiddleware", "WorkLimiter"]

logger = logging.getLogger(__name__)

OPEN_PATHS: frozenset[str] = frozenset({"/health"})
"""Paths that need no token."""

MODEL_PATHS: frozenset[str] = frozenset({"/v1/chat/completions", "/v1/ground"})
"""Paths whose requests take a model slot (shed with 503 when the slots are full)."""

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


class _RefusedError(Exception):
    def __init__(self, status: int, body: Any, headers: dict[str, str] | None = None) -> None:
        super().__init__(status)
        self.status, self.body, self.headers = status, body, headers


class GuardMiddleware:
    """ASGI middleware for auth (401), load shedding (503), size (413) and stalled bodies (408).

    Args:
        app: The wrapped ASGI app.
        token: Required bearer token, or ``None`` for no auth.
        max_body_bytes: Largest accepted request body.
        limiter: The model work limiter whose :meth:`~WorkLimiter.full` sheds load; ``None``
            sheds nothing here.
        body_timeout_s: Longest wait for the next body chunk, in seconds.
    """

    def __init__(
        self,
        app: Any,
        *,
        token: str | None,
        max_body_bytes: int,
        limiter: WorkLimiter | None = None,
        body_timeout_s: float = 30.0,
    ) -> None:
        self.app = app
        self.token = token
        self.max_body_bytes = max_body_bytes
        self.limiter = limiter
        self.body_timeout_s = body_timeout_s
        self.shed = 0

    async def __call__(self, scope: dict[str, Any], receive: Receive, send: Send) -> None:
        if scope["type"] != "http":
            await self.app(scope, receive, send)
            return
        try:
            self._check_headers(scope)
            body = await self._read_body(receive)
        except _RefusedError as refused:
            await _send_json(send, refused.status, refused.body, refused.headers)
            return
        if body is None:
            return  # the client went away while sending
        replayed = False

        async def replay() -> dict[str, Any]:
            nonlocal replayed
            if not replayed:
                replayed = True
                return {"type": "http.request", "body": body, "more_body": False}
            return await receive()

        await self.app(scope, replay, send)

    def _check_headers(self, scope: dict[str, Any]) -> None:
        headers = {k.lower(): v for k, v in scope.get("headers", [])}
        path = scope.get("path", "")
        if self.token and path not in OPEN_PATHS:
            given = headers.get(b"authorization", b"")
            expected = f"Bearer {self.token}".encode()
            if not hmac.compare_digest(given, expected):
                msg = (
                    "missing or wrong bearer token: send 'Authorization: Bearer <token>' with "
                    "the token the server was started with (--token-file or the environment)"
                )
                raise _RefusedError(
                    401, error_body(msg, "authentication_error"), {"WWW-Authenticate": "Bearer"}
                )
        if self.limiter is not None and path in MODEL_PATHS and self.limiter.full():
            self.shed += 1
            err = busy_error(self.limiter.max_concurrency)
            raise _RefusedError(err.status, err.body(), {**err.headers, "Connection": "close"})
        declared = headers.get(b"content-length")
        if declared is not None:
            try:
                size = int(declared)
            except ValueError:
                raise _RefusedError(
                    400,
                    error_body("bad Content-Length header: not an integer", "invalid_request"),
                    {"Connection": "close"},
                ) from None
            if size > self.max_body_bytes:
                raise _RefusedError(413, self._too_big(), {"Connection": "close"})

    def _too_big(self) -> Any:
        return error_body(
            f"request body is larger than the server limit of {self.max_body_bytes} bytes; "
            "send a smaller image or restart the server with a larger --max-request-mb",
            "request_too_large",
        )

    async def _read_body(self, receive: Receive) -> bytes | None:
        body = bytearray()
        more = True
        while more:
            try:
                message = await asyncio.wait_for(receive(), self.body_timeout_s)
            except asyncio.TimeoutError:
                raise _RefusedError(
                    408,
                    error_body(
                        f"the request body stalled: no data for {self.body_timeout_s} s "
                        "(--body-timeout-s); send the whole body promptly",
                        "request_timeout",
                    ),
                    {"Connection": "close"},
                ) from None
            if message["type"] == "http.disconnect":
                return None
            body += message.get("body", b"")
            more = bool(message.get("more_body", False))
            if len(body) > self.max_body_bytes:
                raise _RefusedError(413, self._too_big(), {"Connection": "close"})
        data = bytes(body)
        bracket_count = data.count(b"{") + data.count(b"[")
        depth = json_depth(data) if bracket_count > MAX_JSON_DEPTH else 0
        if depth > MAX_JSON_DEPTH:
            raise _RefusedError(
                422,
                error_body(
                    f"the JSON body nests {depth} levels deep, more than the limit "
                    f"{MAX_JSON_DEPTH}",
                    "invalid_request_error",
                    "body",
                ),
            )
        return data
