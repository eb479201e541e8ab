"""Reports and figures from episode records.

Public names load on first access (PEP 562), so importing the package imports nothing heavy.
"""

from __future__ import annotations

from optisight._lazy import lazy_module

_EXPORTS: dict[str, str] = {
    "write_report": "optisight.reports.report",
    "draw_episode": "optisight.reports.episode",
    "episode_artefacts": "optisight.reports.episode",
    "save_trajectory": "optisight.reports.episode",
}
"""Public name -> the module that defines it."""

__all__ = sorted(_EXPORTS)

__getattr__, __dir__ = lazy_module(__name__, _EXPORTS)
