"""The server's error answer: :class:`ApiError`, rendered as the standard JSON error body."""

from __future__ import annotations

from typing import Any

from optisight.perception.wire import error_body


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
        """The JSON body ``{"error": {"message", "type", "param", "code"}}``."""
        return error_body(self.message, self.type_, self.param)
