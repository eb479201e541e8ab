"""The FSM's state handlers: one module per state, plus the shared I/O of :mod:`.core`.

Each handler is a function ``handle(core, observation) -> Decision``; :data:`HANDLERS` maps
every acting :class:`~optisight.agent.base.State` to its handler.
"""

from __future__ import annotations

from collections.abc import Callable

from optisight.agent.base import Decision, State
from optisight.agent.handlers.core import AgentCore
from optisight.agent.handlers.find import handle_find
from optisight.agent.handlers.navigate import handle_navigate
from optisight.agent.handlers.recover import enter_recover, handle_recover
from optisight.agent.handlers.scan import handle_scan
from optisight.agent.handlers.search import handle_search
from optisight.types import Observation

Handler = Callable[[AgentCore, Observation], Decision]
"""A state handler."""

HANDLERS: dict[State, Handler] = {
    State.SEARCH: handle_search,
    State.FIND: handle_find,
    State.SCAN: handle_scan,
    State.NAVIGATE: handle_navigate,
    State.RECOVER: handle_recover,
}
"""The handler of each acting state (``DONE`` has none)."""

__all__ = ["HANDLERS", "AgentCore", "Handler", "enter_recover"]
