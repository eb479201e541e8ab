"""The agent layer: the OptiSight FSM, the baselines, and the policy registry.

* :class:`~optisight.agent.base.Policy` — the role every agent implements;
  :class:`~optisight.agent.base.State` and :class:`~optisight.agent.base.Decision` — the FSM as
  data.
* :class:`~optisight.agent.config.AgentConfig` — every constant of the FSM.
* :mod:`optisight.agent.registry` — ``name -> factory`` (:func:`make_policy`,
  :func:`policy_names`); only privileged policies receive the oracle.
* :mod:`optisight.agent.handlers` — one module per FSM state.

Public names load on first access (PEP 562), so importing the package imports nothing heavy.
"""

from __future__ import annotations

from optisight._lazy import lazy_module

_EXPORTS: dict[str, str] = {
    "Decision": "optisight.agent.base",
    "EventSink": "optisight.agent.base",
    "Policy": "optisight.agent.base",
    "State": "optisight.agent.base",
    "AgentConfig": "optisight.agent.config",
    "Belief": "optisight.agent.belief",
    "OptiSightAgent": "optisight.agent.fsm",
    "POLICIES": "optisight.agent.registry",
    "MotionSpec": "optisight.agent.registry",
    "PolicyContext": "optisight.agent.registry",
    "PolicySpec": "optisight.agent.registry",
    "PrivilegedInputs": "optisight.agent.registry",
    "make_policy": "optisight.agent.registry",
    "policy_names": "optisight.agent.registry",
    "policy_spec": "optisight.agent.registry",
}
"""Public name -> the module that defines it."""

__all__ = sorted(_EXPORTS)

__getattr__, __dir__ = lazy_module(__name__, _EXPORTS)
