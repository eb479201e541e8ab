"""Grounding: the grounder interface and registry, door localization.

Public names load on first access (PEP 562), so importing the package imports nothing heavy.
"""

from __future__ import annotations

from typing import Any

from optisight._lazy import lazy_attribute

_EXPORTS: dict[str, str] = {
    "DOOR_PROMPTS": "optisight.perception.base",
    "GROUNDERS": "optisight.perception.base",
    "OBSTACLE_PROMPTS": "optisight.perception.base",
    "Grounder": "optisight.perception.base",
    "make_grounder": "optisight.perception.base",
    "LocalizationConfig": "optisight.perception.localization",
    "localize_door": "optisight.perception.localization",
}
"""Public name -> the module that defines it."""

__all__ = sorted(_EXPORTS)


def __getattr__(name: str) -> Any:
    return lazy_attribute(__name__, _EXPORTS, name)


def __dir__() -> list[str]:
    return sorted({*globals(), *_EXPORTS})
