"""The agent: the policy interface, the OptiSight FSM and its configuration.

Public names load on first access (PEP 562), so importing the package imports nothing heavy.
"""

from __future__ import annotations

from typing import Any

from optisight._lazy import lazy_attribute

_EXPORTS: dict[str, str] = {
    "Decision": "optisight.agent.base",
    "Policy": "optisight.agent.base",
    "State": "optisight.agent.base",
    "AgentConfig": "optisight.agent.config",
    "OptiSightAgent": "optisight.agent.fsm",
}
"""Public name -> the module that defines it."""

__all__ = sorted(_EXPORTS)


def __getattr__(name: str) -> Any:
    return lazy_attribute(__name__, _EXPORTS, name)


def __dir__() -> list[str]:
    return sorted({*globals(), *_EXPORTS})
