"""The perception/VLM server (needs the ``server`` extra; loaded on first use).

Public names load on first access (PEP 562), so importing the package imports nothing heavy.
"""

from __future__ import annotations

from optisight._lazy import lazy_module

_EXPORTS: dict[str, str] = {
    "LoadedModels": "optisight.server.app",
    "create_app": "optisight.server.app",
    "load_models": "optisight.server.app",
    "serve": "optisight.server.app",
}
"""Public name -> the module that defines it."""

__all__ = sorted(_EXPORTS)

__getattr__, __dir__ = lazy_module(__name__, _EXPORTS)
