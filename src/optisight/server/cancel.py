"""Cancelling model work whose answer nobody will read.

A :class:`CancelToken` is made per request. The event loop sets it when the request times out
or the client disconnects (:class:`optisight.server.guard.WorkLimiter`); the model thread checks
it between generated tokens through :func:`stopping_criteria` (a transformers
``StoppingCriteria``) and before a second validated-generation attempt, so a gone request stops
computing after at most one more decoding step.

>>> t = CancelToken(deadline_s=None)
>>> t.cancelled, t.cancel("client disconnected"), t.cancelled, t.reason
(False, None, True, 'client disconnected')
"""

from __future__ import annotations

import threading
import time
from typing import Any


class RequestCancelledError(Exception):
    """Raised in a model thread that found its token cancelled (its answer is discarded)."""


class CancelToken:
    """A cancel flag with an optional monotonic deadline.

    Args:
        deadline_s: ``time.monotonic()`` value after which the token counts as cancelled, or
            ``None`` for no deadline.
    """

    def __init__(self, deadline_s: float | None) -> None:
        self._event = threading.Event()
        self.deadline_s = deadline_s
        self.reason = ""
        self.checks = 0

    def cancel(self, reason: str) -> None:
        """Ask the work to stop; ``reason`` says why (first reason wins)."""
        if not self._event.is_set():
            self.reason = reason
            self._event.set()

    @property
    def cancelled(self) -> bool:
        """True once :meth:`cancel` was called or the deadline has passed."""
        self.checks += 1
        if self._event.is_set():
            return True
        if self.deadline_s is not None and time.monotonic() >= self.deadline_s:
            self.cancel("request timed out")
            return True
        return False

    def raise_if_cancelled(self) -> None:
        """Raise :class:`RequestCancelledError` when the token is cancelled."""
        if self.cancelled:
            raise RequestCancelledError(self.reason)


def stopping_criteria(token: CancelToken) -> Any:
    """A ``transformers.StoppingCriteriaList`` that ends generation once ``token`` is cancelled.

    transformers is imported here, lazily.
    """
    import torch
    from transformers import StoppingCriteria, StoppingCriteriaList

    class _CancelCriteria(StoppingCriteria):  # type: ignore[misc]
        def __call__(self, input_ids: Any, scores: Any, **kwargs: Any) -> Any:
            stop = token.cancelled
            return torch.full((input_ids.shape[0],), stop, dtype=torch.bool)

    return StoppingCriteriaList([_CancelCriteria()])
