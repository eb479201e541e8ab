"""Waypoint planning and control on the agent's own obstacle map (layer 1).

* :class:`WaypointPlanner` — direct corridor or clearance-aware bypass, as a frozen :class:`Plan`;
* :func:`path_is_clear` — revalidate a plan after a new scan;
* :class:`ProportionalController` — turn-then-move steering on the perspective-correct bearing;
* :class:`WaypointFollower` — pops waypoints within the reach radius and reports progress.
"""

from optisight.planning.controller import ControlDecision, ControllerConfig, ProportionalController
from optisight.planning.corridor import (
    first_blocked,
    path_clearance_m,
    path_is_clear,
    polyline_samples,
)
from optisight.planning.follower import FollowerConfig, WaypointFollower
from optisight.planning.grid import PlanningGrid
from optisight.planning.plan import Blockage, Plan, PlannerConfig
from optisight.planning.planner import WaypointPlanner

__all__ = [
    "Blockage",
    "ControlDecision",
    "ControllerConfig",
    "FollowerConfig",
    "Plan",
    "PlannerConfig",
    "PlanningGrid",
    "ProportionalController",
    "WaypointFollower",
    "WaypointPlanner",
    "first_blocked",
    "path_clearance_m",
    "path_is_clear",
    "polyline_samples",
]
