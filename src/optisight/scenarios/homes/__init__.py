"""Procedural multi-room homes: a recipe per scenario, a new validated instance per seed.

* :mod:`~optisight.scenarios.homes.recipe` — :class:`HomeRecipe`, the scenario-file data;
* :mod:`~optisight.scenarios.homes.layout` — the floor-plan data and its edge geometry;
* :mod:`~optisight.scenarios.homes.doors` — drawing the way out, hallway and dead ends;
* :mod:`~optisight.scenarios.homes.furnish` — furniture by room type, floor clutter;
* :mod:`~optisight.scenarios.homes.distractors` — paintings of doors, mirrors, glass, obstacles;
* :mod:`~optisight.scenarios.homes.validate` — the checks every instance passes;
* :mod:`~optisight.scenarios.homes.suite` — the ``house24`` and ``house-smoke`` suites.
"""

from __future__ import annotations

from optisight.scenarios.homes.generate import generate_home
from optisight.scenarios.homes.recipe import HomeRecipe

__all__ = ["HomeRecipe", "generate_home"]
