"""Scenarios and scenes as data: specs, suites, lookup by id.

Public names load on first access (PEP 562), so importing the package imports nothing heavy.
"""

from __future__ import annotations

from typing import Any

from optisight._lazy import lazy_attribute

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


def __getattr__(name: str) -> Any:
    return lazy_attribute(__name__, _EXPORTS, name)


def __dir__() -> list[str]:
    return sorted({*globals(), *_EXPORTS})
