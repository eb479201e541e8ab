"""Simulators: the interface, the registry and the geometric oracle.

Public names load on first access (PEP 562), so importing the package imports nothing heavy.
"""

from __future__ import annotations

from optisight._lazy import lazy_module

_EXPORTS: dict[str, str] = {
    "SimConfig": "optisight.sim.base",
    "Simulator": "optisight.sim.base",
    "SIMULATORS": "optisight.sim.registry",
    "make_simulator": "optisight.sim.registry",
    "Oracle": "optisight.sim.oracle",
}
"""Public name -> the module that defines it."""

__all__ = sorted(_EXPORTS)

__getattr__, __dir__ = lazy_module(__name__, _EXPORTS)
