"""Grounding: the grounder interface and registry, door localization.

Public names load on first access (PEP 562), so importing the package imports nothing heavy.
"""

from __future__ import annotations

from optisight._lazy import lazy_module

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

__getattr__, __dir__ = lazy_module(__name__, _EXPORTS)
