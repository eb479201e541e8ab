"""Ask a reasoner in the background while the control loop keeps running.

The paper's navigation side keeps moving while the VLM thinks. :class:`AsyncReasoner` wraps any
:class:`~optisight.reasoning.base.Reasoner` with a single worker thread: at most one request is in
flight; a submit while one is in flight (or while its reply waits to be collected) is refused with
a :class:`Ticket` whose ``accepted`` is False and whose ``refused_reason`` says why. Replies carry
``requested_at_s`` / ``responded_at_s`` (the monotonic clock, seconds) and the values the caller
attached. An exception inside ``ask`` never reaches the caller's thread as an exception: it comes
back as a :class:`~optisight.reasoning.schema.Reply` with ``error`` set, ``parse_ok=False`` and
the fallback action.

``blocking=True`` runs every request synchronously inside :meth:`AsyncReasoner.submit` (same
results, reproducible timing); :meth:`AsyncReasoner.poll` then returns the reply at once.
"""

from __future__ import annotations

import concurrent.futures
import dataclasses
import logging
import threading
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any

from optisight.reasoning.base import Reasoner, ReasonerContext
from optisight.reasoning.schema import NextAction, Reply
from optisight.types import Observation

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class Ticket:
    """The receipt of :meth:`AsyncReasoner.submit`.

    Attributes:
        accepted: True if the request was started.
        request_id: 1, 2, ... for accepted requests; 0 for a refused one.
        state: The FSM state of the request.
        requested_at_s: Monotonic clock at submission, in seconds.
        refused_reason: Why it was refused (``None`` if accepted).
        attached: The caller's values, returned on the reply.
    """

    accepted: bool
    request_id: int
    state: str
    requested_at_s: float
    refused_reason: str | None = None
    attached: Mapping[str, Any] = field(default_factory=dict)


class AsyncReasoner:
    """A background, one-at-a-time front of a reasoner.

    Args:
        reasoner: The reasoner to ask.
        blocking: Run requests synchronously in :meth:`submit` (default False).
        fallback_action: The command of a reply made from an exception (default
            ``scan_around``).
        clock: The clock for ``requested_at_s`` / ``responded_at_s`` (default
            :func:`time.monotonic`).
    """

    def __init__(
        self,
        reasoner: Reasoner,
        blocking: bool = False,
        *,
        fallback_action: NextAction | str = NextAction.SCAN_AROUND,
        clock: Callable[[], float] = time.monotonic,
    ) -> None:
        self.reasoner = reasoner
        self.blocking = blocking
        self.fallback_action = NextAction.coerce(fallback_action)
        self._clock = clock
        self._lock = threading.Lock()
        self._executor: concurrent.futures.ThreadPoolExecutor | None = None
        self._future: concurrent.futures.Future[Reply] | None = None
        self._ready: Reply | None = None
        self._current: Ticket | None = None
        self._next_id = 1
        self._closed = False
        self.submitted = 0
        self.refused = 0
        self.completed = 0

    @property
    def name(self) -> str:
        """The wrapped reasoner's name."""
        return self.reasoner.name

    @property
    def uses_vlm(self) -> bool:
        """Whether the wrapped reasoner uses a VLM."""
        return self.reasoner.uses_vlm

    @property
    def stands_for_vlm(self) -> bool:
        """Whether the wrapped reasoner is a bound of a VLM (see ``AgentCore.vlm_protocol``)."""
        return bool(getattr(self.reasoner, "stands_for_vlm", False))

    @property
    def is_oracle(self) -> bool:
        """Whether the wrapped reasoner answers from ground truth."""
        return bool(getattr(self.reasoner, "is_oracle", False))

    @property
    def in_flight(self) -> bool:
        """True while a request is running."""
        with self._lock:
            return self._future is not None and not self._future.done()

    @property
    def busy(self) -> bool:
        """True while a request runs or its reply has not been collected yet."""
        with self._lock:
            return self._future is not None or self._ready is not None

    @property
    def current(self) -> Ticket | None:
        """The ticket of the request running or waiting to be collected."""
        with self._lock:
            return self._current

    def submit(
        self,
        state: str,
        observation: Observation,
        context: ReasonerContext,
        *,
        attach: Mapping[str, Any] | None = None,
    ) -> Ticket:
        """Start asking; returns at once (unless ``blocking``).

        Args:
            state: The FSM state.
            observation: The observation to reason about (not copied: do not mutate it).
            context: The FSM context.
            attach: JSON-ready values returned on the reply's ``attached`` (e.g. the sim step).

        Returns:
            The ticket; ``accepted`` is False (with ``refused_reason``) if a request is in
            flight, a reply is waiting to be collected, or the reasoner is closed.
        """
        now = self._clock()
        attached = dict(attach or {})
        with self._lock:
            reason = None
            if self._closed:
                reason = "closed: make a new AsyncReasoner"
            elif self._future is not None or self._ready is not None:
                cur = self._current
                finished = self._ready is not None or (
                    self._future is not None and self._future.done()
                )
                what = "waiting to be collected by poll()" if finished else "in flight"
                reason = (
                    f"busy: request {cur.request_id if cur else '?'} "
                    f"({cur.state if cur else '?'}) is {what}"
                )
            if reason is not None:
                self.refused += 1
                return Ticket(False, 0, str(state), now, reason, attached)
            ticket = Ticket(True, self._next_id, str(state), now, None, attached)
            self._next_id += 1
            self.submitted += 1
            self._current = ticket
            if self.blocking:
                self._ready = self._run(ticket, observation, context)
                self.completed += 1
                return ticket
            if self._executor is None:
                self._executor = concurrent.futures.ThreadPoolExecutor(
                    max_workers=1, thread_name_prefix="optisight-reasoner"
                )
            self._future = self._executor.submit(self._run, ticket, observation, context)
            return ticket

    def poll(self) -> Reply | None:
        """The finished reply, exactly once; ``None`` while running or when nothing was asked."""
        with self._lock:
            return self._take_locked()

    def wait(self, timeout_s: float | None = None) -> Reply | None:
        """Block up to ``timeout_s`` seconds (forever if ``None``) for the reply, then collect it.

        Returns:
            The reply, or ``None`` on timeout or when nothing was asked.
        """
        with self._lock:
            future = self._future
        if future is not None:
            try:
                future.result(timeout=timeout_s)
            except concurrent.futures.TimeoutError:
                return None
        return self.poll()

    def close(self, wait: bool = True) -> None:
        """Refuse further requests, stop the worker (waiting for a running request if
        ``wait``) and close the wrapped reasoner if it has ``close()``."""
        with self._lock:
            self._closed = True
            executor, self._executor = self._executor, None
        if executor is not None:
            executor.shutdown(wait=wait, cancel_futures=True)
        closer = getattr(self.reasoner, "close", None)
        if callable(closer):
            closer()

    def __enter__(self) -> AsyncReasoner:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def _take_locked(self) -> Reply | None:
        if self._ready is None and self._future is not None and self._future.done():
            self._ready = self._future.result()  # _run never raises
            self._future = None
            self.completed += 1
        reply, self._ready = self._ready, None
        if reply is not None:
            self._current = None
        return reply

    def _run(self, ticket: Ticket, observation: Observation, context: ReasonerContext) -> Reply:
        t0 = self._clock()
        try:
            reply = self.reasoner.ask(ticket.state, observation, context)
        except Exception as exc:  # the caller's loop must never crash on a reasoner failure
            log.warning("reasoner %s failed: %s: %s", self.reasoner.name, type(exc).__name__, exc)
            reply = Reply.failure(
                error=f"{type(exc).__name__}: {exc}",
                fallback_action=self.fallback_action,
                state=ticket.state,
                backend=getattr(self.reasoner, "backend", self.reasoner.name),
                used_vlm=self.reasoner.uses_vlm,
                latency_s=self._clock() - t0,
            )
        return dataclasses.replace(
            reply,
            requested_at_s=ticket.requested_at_s,
            responded_at_s=self._clock(),
            attached=dict(ticket.attached),
        )
