"""Optional Habitat-Sim backend: scene export to GLB, frame conversion, external scenes.

Importing this package never imports ``habitat_sim``; :class:`HabitatSimulator` is loaded on
first access and imports ``habitat_sim`` only when constructed. The export
(:func:`export_scene`) and the frame conversion (:mod:`.frames`) work without Habitat.
"""

from __future__ import annotations

import importlib
import importlib.metadata
import importlib.util
import re
from pathlib import Path
from typing import Any

__all__ = [
    "ExportedScene",
    "ExternalScenario",
    "HabitatConfig",
    "HabitatSimulator",
    "NavmeshOracle",
    "export_scene",
    "habitat_distribution",
    "habitat_version",
    "load_scenario_file",
]

_LAZY = {
    "HabitatSimulator": "optisight.sim.habitat.simulator",
    "HabitatConfig": "optisight.sim.habitat.simulator",
    "export_scene": "optisight.sim.habitat.export",
    "ExportedScene": "optisight.sim.habitat.export",
    "ExternalScenario": "optisight.sim.habitat.external",
    "load_scenario_file": "optisight.sim.habitat.external",
    "NavmeshOracle": "optisight.sim.habitat.navmesh_oracle",
}


def __getattr__(name: str) -> Any:
    if name in _LAZY:
        return getattr(importlib.import_module(_LAZY[name]), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def habitat_distribution() -> str | None:
    """The name of the installed distribution that provides ``habitat_sim`` (``habitat-sim``
    from conda or pip, or a community build such as ``habitat-sim-uv-wheels-experimental``),
    or ``None`` if no distribution metadata claims it."""
    names = importlib.metadata.packages_distributions().get("habitat_sim") or []
    for candidate in (*names, "habitat-sim", "habitat_sim"):
        try:
            importlib.metadata.version(candidate)
        except importlib.metadata.PackageNotFoundError:
            continue
        return candidate
    return None


def habitat_version() -> str | None:
    """The installed habitat-sim version, or ``None`` if ``habitat_sim`` is not importable.

    Reads package metadata (pip or conda) of whichever distribution provides ``habitat_sim``
    and, failing that, the ``__version__`` line of the package's ``__init__.py`` — it never
    imports ``habitat_sim`` (nor Magnum).
    """
    spec = importlib.util.find_spec("habitat_sim")
    if spec is None:
        return None
    dist = habitat_distribution()
    if dist is not None:
        return importlib.metadata.version(dist)
    if spec.origin:
        try:
            text = Path(spec.origin).read_text(errors="replace")
        except OSError:
            text = ""
        m = re.search(r"""__version__\s*=\s*['"]([^'"]+)['"]""", text)
        if m:
            return m.group(1)
    return "unknown"
