"""Scenarios and scenes as data: specs, suites, lookup by id.

Public names load on first access (PEP 562), so importing the package imports nothing heavy.
"""

from __future__ import annotations

from optisight._lazy import lazy_module

_EXPORTS: dict[str, str] = {
    "Category": "optisight.scenarios.scenario",
    "Scenario": "optisight.scenarios.scenario",
    "SUITES": "optisight.scenarios.suites",
    "all_scenarios": "optisight.scenarios.suites",
    "get_scenario": "optisight.scenarios.suites",
    "get_suite": "optisight.scenarios.suites",
    "SceneSpec": "optisight.scenarios.spec",
    "load_scene": "optisight.scenarios.spec",
    "scene_from_dict": "optisight.scenarios.spec",
}
"""Public name -> the module that defines it."""

__all__ = sorted(_EXPORTS)

__getattr__, __dir__ = lazy_module(__name__, _EXPORTS)
