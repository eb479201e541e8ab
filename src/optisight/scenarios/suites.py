"""The built-in scenario suites and lookup by id.

* ``paper24`` — 24 scenarios, 4 in each :class:`~optisight.scenarios.scenario.Category`
  (see :mod:`optisight.scenarios.paper24`).
* ``smoke`` — 3 small, fast scenarios for tests and quick checks.
* ``house24`` / ``house-smoke`` — procedural multi-room homes, a new instance per seed
  (see :mod:`optisight.scenarios.homes`).

>>> [s.id for s in get_suite("smoke")]
['smoke-single-obstacle-v1', 'smoke-turn-around-v1', 'smoke-closet-door-v1']
>>> get_scenario("exit-single-obstacle-01-v1").category.value
'single-obstacle'
"""

from __future__ import annotations

import difflib
import math
from collections.abc import Callable

from optisight.errors import ConfigError
from optisight.scenarios.generators import (
    ExitPlan,
    Furniture,
    RoomPlan,
    WallFeature,
    rect_polygon,
)
from optisight.scenarios.homes.suite import HOUSE_SUITES
from optisight.scenarios.paper24 import paper24
from optisight.scenarios.scenario import Category, Scenario, plan_scenario
from optisight.types import Pose


def _smoke_scenario(
    sid: str, category: Category, title: str, plan: RoomPlan, start: Pose, description: str
) -> Scenario:
    return plan_scenario(
        sid, category, title, plan, start, description=description, step_budget=300
    )


def smoke() -> list[Scenario]:
    """Three small scenarios: a box, a turn-around, a closet door."""
    return [
        _smoke_scenario(
            "smoke-single-obstacle-v1",
            Category.SINGLE_OBSTACLE,
            "A small box before the exit, 4 x 4 m",
            RoomPlan(
                "sm01",
                rect_polygon(4.0, 4.0),
                ExitPlan(at=(2.0, 4.0)),
                furniture=(Furniture("box", (2.0, 2.0), size=(0.4, 0.4, 0.5)),),
            ),
            Pose(2.0, 0.8, math.radians(90.0)),
            "A 0.4 m box on the direct line to a visible exit in a small room.",
        ),
        _smoke_scenario(
            "smoke-turn-around-v1",
            Category.PARTIAL_OBSERVABILITY,
            "The exit behind the robot, 3 x 3 m",
            RoomPlan("sm02", rect_polygon(3.0, 3.0), ExitPlan(at=(1.5, 0.0))),
            Pose(1.5, 1.6, math.radians(90.0)),
            "An empty 3 x 3 m room; the robot must turn around to see the exit.",
        ),
        _smoke_scenario(
            "smoke-closet-door-v1",
            Category.SEMANTIC_DISAMBIGUATION,
            "The exit beside a closed closet door, 4 x 3 m",
            RoomPlan(
                "sm03",
                rect_polygon(4.0, 3.0),
                ExitPlan(at=(2.8, 3.0), corridor_length_m=2.0),
                features=(WallFeature("closet_door", (1.0, 3.0), 0.8, 2.1),),
            ),
            Pose(2.0, 0.8, math.radians(90.0)),
            "A closed closet door and the exit side by side on the wall ahead.",
        ),
    ]


SUITES: dict[str, Callable[[], list[Scenario]]] = {
    "paper24": paper24,
    "smoke": smoke,
    **HOUSE_SUITES,
}
"""Suite name -> factory of its scenarios (in a fixed order)."""

_CACHE: dict[str, tuple[Scenario, ...]] = {}


def get_suite(name: str) -> list[Scenario]:
    """The scenarios of suite ``name``.

    Raises:
        ConfigError: For an unknown suite; the message lists the valid names.
    """
    if name not in SUITES:
        raise ConfigError(f"unknown suite {name!r}; valid suites: {', '.join(SUITES)}")
    if name not in _CACHE:
        _CACHE[name] = tuple(SUITES[name]())
    return list(_CACHE[name])


def all_scenarios() -> dict[str, Scenario]:
    """Every built-in scenario by id."""
    return {s.id: s for name in SUITES for s in get_suite(name)}


def get_scenario(scenario_id: str) -> Scenario:
    """The built-in scenario with this id.

    Raises:
        ConfigError: For an unknown id; the message lists close matches.
    """
    table = all_scenarios()
    if scenario_id in table:
        return table[scenario_id]
    close = difflib.get_close_matches(scenario_id, list(table), n=5, cutoff=0.5)
    hint = f"; did you mean: {', '.join(close)}" if close else ""
    raise ConfigError(
        f"unknown scenario id {scenario_id!r}{hint} (list them with: optisight scenarios list)"
    )
