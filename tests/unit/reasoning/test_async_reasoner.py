"""AsyncReasoner: overlaps with the caller, one request at a time, errors become replies."""

from __future__ import annotations

import threading
from collections.abc import Callable

from optisight.errors import PerceptionError
from optisight.reasoning.async_reasoner import AsyncReasoner
from optisight.reasoning.base import ReasonerContext
from optisight.reasoning.heuristic import HeuristicReasoner
from optisight.reasoning.parse import parse_reply
from optisight.reasoning.schema import NextAction
from optisight.types import Detection

_DOOR = Detection("doorway", 0.9, (16.0, 12.0, 32.0, 48.0))


def test_request_runs_while_the_caller_works(
    obs_factory: Callable, grounder_factory: Callable
) -> None:
    gate = threading.Event()
    g = grounder_factory([_DOOR], gate=gate)
    with AsyncReasoner(HeuristicReasoner(g)) as ar:
        ticket = ar.submit("search", obs_factory(), ReasonerContext(), attach={"step": 7})
        # submit returned while the request is still blocked inside the grounder:
        assert ticket.accepted and ticket.request_id == 1 and ar.in_flight
        assert ar.poll() is None
        refused = ar.submit("search", obs_factory(), ReasonerContext())
        assert not refused.accepted and "busy: request 1 (search) is in flight" in (
            refused.refused_reason or ""
        )
        caller_work = parse_reply("No, turn left.")  # the caller works while the request runs
        gate.set()
        reply = ar.wait(timeout_s=5.0)
    assert caller_work.next_action is NextAction.TURN_LEFT
    assert g.gate_was_open == [True]  # the request could only finish after the caller's work
    assert reply is not None and reply.next_action is NextAction.APPROACH_TARGET
    assert reply.attached == {"step": 7}
    assert reply.requested_at_s == ticket.requested_at_s
    assert reply.responded_at_s is not None and reply.responded_at_s >= reply.requested_at_s
    assert (ar.submitted, ar.refused, ar.completed) == (1, 1, 1)


def test_reply_is_returned_once_and_unpolled_reply_blocks_submit(
    obs_factory: Callable, grounder_factory: Callable
) -> None:
    with AsyncReasoner(HeuristicReasoner(grounder_factory([])), blocking=True) as ar:
        assert ar.poll() is None and ar.wait(0.01) is None  # nothing asked yet
        assert ar.submit("search", obs_factory(), ReasonerContext()).accepted
        assert ar.busy and not ar.in_flight  # finished, not collected
        refused = ar.submit("search", obs_factory(), ReasonerContext())
        assert not refused.accepted
        assert "request 1 (search) is waiting to be collected" in (refused.refused_reason or "")
        first = ar.poll()
        assert first is not None and first.next_action is NextAction.SCAN_AROUND
        assert ar.poll() is None and not ar.busy
        assert ar.submit("recover", obs_factory(), ReasonerContext()).request_id == 2


def test_exceptions_come_back_as_replies(obs_factory: Callable, grounder_factory: Callable) -> None:
    g = grounder_factory(error=PerceptionError("grounder exploded"))
    with AsyncReasoner(HeuristicReasoner(g), fallback_action="turn_left") as ar:
        ar.submit("search", obs_factory(), ReasonerContext(), attach={"why": "test"})
        reply = ar.wait(timeout_s=5.0)
    assert reply is not None
    assert reply.error == "PerceptionError: grounder exploded"
    assert (reply.parse_ok, reply.parse_mode, reply.next_action) == (
        False,
        "fallback",
        NextAction.TURN_LEFT,
    )
    assert reply.backend == "heuristic" and reply.used_vlm is False and reply.state == "search"
    assert reply.attached == {"why": "test"}


def test_blocking_mode_runs_in_submit(obs_factory: Callable, grounder_factory: Callable) -> None:
    g = grounder_factory([_DOOR])
    ar = AsyncReasoner(HeuristicReasoner(g), blocking=True)
    ticket = ar.submit("find", obs_factory(), ReasonerContext())
    assert ticket.accepted and len(g.calls) == 1 and not ar.in_flight
    reply = ar.poll()
    assert reply is not None and reply.target_visible and reply.state == "find"
    ar.close()
    closed = ar.submit("find", obs_factory(), ReasonerContext())
    assert not closed.accepted and (closed.refused_reason or "").startswith("closed")
