"""The policy role every agent (the OptiSight FSM and the baselines) implements.

An episode loop (see :mod:`optisight.evaluation.runner`) alternates ``policy.act(obs)`` and
``simulator.step(decision.action)``. A decision may carry no action (an internal transition,
e.g. Find -> Scan); the loop then asks again without stepping, bounded.
"""

from __future__ import annotations

import enum
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any, Protocol, runtime_checkable

from optisight.types import Action, Observation, StepResult

EventSink = Callable[[dict[str, Any]], None]
"""Receives trace events (JSON-ready dicts with at least a ``"type"`` key)."""


class State(str, enum.Enum):
    """The FSM states of the state-driven Chain-of-Thought."""

    SEARCH = "search"
    FIND = "find"
    SCAN = "scan"
    NAVIGATE = "navigate"
    RECOVER = "recover"
    DONE = "done"


@dataclass(frozen=True)
class Decision:
    """What a policy decided at one tick.

    Attributes:
        action: The action to execute, or ``None`` for an internal transition.
        state: The state that made the decision.
        next_state: The state to be in after it.
        reason: One sentence: why.
        done: True when the policy ends the episode (its action, if any, is the last).
        claimed_success: True when the policy believes the goal is reached.
        data: Extra JSON-ready details for the trace.
    """

    action: Action | None
    state: State
    next_state: State
    reason: str
    done: bool = False
    claimed_success: bool = False
    data: dict[str, Any] = field(default_factory=dict)

    def to_dict(self) -> dict[str, Any]:
        """A JSON-ready dict."""
        return {
            "action": self.action.to_dict() if self.action else None,
            "state": self.state.value,
            "next_state": self.next_state.value,
            "reason": self.reason,
            "done": self.done,
            "claimed_success": self.claimed_success,
            **({"data": self.data} if self.data else {}),
        }


@runtime_checkable
class Policy(Protocol):
    """An agent that turns observations into decisions."""

    name: str

    def reset(self, observation: Observation, instruction: str, emit: EventSink) -> None:
        """Start a new episode; ``emit`` receives the policy's own trace events."""
        ...

    def act(self, observation: Observation, last: StepResult | None) -> Decision:
        """Decide the next step given the latest observation and the last step's result."""
        ...

    def close(self) -> None:
        """Release background resources (threads, clients)."""
        ...
