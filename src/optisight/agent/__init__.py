"""The agent layer: the OptiSight FSM, the baselines, and the policy registry.

* :class:`~optisight.agent.base.Policy` — the role every agent implements;
  :class:`~optisight.agent.base.State` and :class:`~optisight.agent.base.Decision` — the FSM as
  data.
* :class:`~optisight.agent.config.AgentConfig` — every constant of the FSM.
* :mod:`optisight.agent.registry` — ``name -> factory`` (:func:`make_policy`,
  :func:`policy_names`); only privileged policies receive the oracle.
* :mod:`optisight.agent.handlers` — one module per FSM state.
"""

from __future__ import annotations

import importlib
from typing import Any

from optisight.agent.base import Decision, EventSink, Policy, State
from optisight.agent.config import AgentConfig
from optisight.agent.registry import (
    POLICIES,
    MotionSpec,
    PolicyContext,
    PolicySpec,
    PrivilegedInputs,
    make_policy,
    policy_names,
    policy_spec,
)

_LAZY = {"OptiSightAgent": "optisight.agent.fsm", "Belief": "optisight.agent.belief"}

__all__ = [
    "POLICIES",
    "AgentConfig",
    "Decision",
    "EventSink",
    "MotionSpec",
    "Policy",
    "PolicyContext",
    "PolicySpec",
    "PrivilegedInputs",
    "State",
    "make_policy",
    "policy_names",
    "policy_spec",
    *_LAZY,
]


def __getattr__(name: str) -> Any:
    if name in _LAZY:
        return getattr(importlib.import_module(_LAZY[name]), name)
    raise AttributeError(f"module 'optisight.agent' has no attribute {name!r}")
