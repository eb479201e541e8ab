"""What the agent believes and counts during an episode (never ground truth)."""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from optisight.agent.base import State
from optisight.types import Action, Pose


@dataclass
class Belief:
    """Mutable episode memory of the FSM.

    Attributes:
        state: The current FSM state.
        door: The fused exit target (world frame), or ``None``.
        plan: The active plan (waypoints in the world frame), or ``None``.
        pending: Primitive actions queued by a state (a sweep, a back-off).
        last_actions: The last few executed actions (context for the reasoner).
        turned_deg: Rotation accumulated in Search since the target was last seen.
        sweep_turns_left: Rotations left in the current Search sweep.
        explore_legs: Exploration legs done.
        find_targets: Door targets gathered by the current Find passes.
        find_pass: The current Find pass index.
        find_misses: Passes of the current Find visit that localized nothing.
        find_failures: Find visits in a row that ended without a target.
        steps_since_scan: Control steps in Navigate since the last Scan.
        recoveries: Times Recover was entered.
        recover_reason: Why Recover was entered.
        recover_stage: Escalation stage inside the current Recover visit.
        margin_scale: Factor applied to the safety margin after repeated planning failures.
        blocked_routes: Signatures of routes that ended in a collision.
        visited: Grid cells (0.5 m) visited, for exploration.
        asked_views: Poses ``(x, y, yaw)`` at which the reasoner judged the view in Search.
        reasoner_ticket: An in-flight asynchronous reasoner request.
        notes: Free-form counters for the trace.
    """

    state: State = State.SEARCH
    door: Any = None
    plan: Any = None
    pending: deque[tuple[Action, str]] = field(default_factory=deque)
    last_actions: deque[str] = field(default_factory=lambda: deque(maxlen=5))
    turned_deg: float = 0.0
    sweep_turns_left: int = 0
    explore_legs: int = 0
    find_targets: list[Any] = field(default_factory=list)
    find_pass: int = 0
    find_misses: int = 0
    find_failures: int = 0
    steps_since_scan: int = 0
    blocked_rescans: int = 0
    recoveries: int = 0
    recover_reason: str = ""
    recover_stage: int = 0
    margin_scale: float = 1.0
    blocked_routes: list[tuple[int, ...]] = field(default_factory=list)
    visited: dict[tuple[int, int], int] = field(default_factory=dict)
    asked_views: list[tuple[float, float, float]] = field(default_factory=list)
    reasoner_ticket: Any = None
    notes: dict[str, Any] = field(default_factory=dict)

    def visit(self, pose: Pose, cell_m: float = 0.5) -> None:
        """Count a visit of the pose's cell."""
        key = (math.floor(pose.x_m / cell_m), math.floor(pose.y_m / cell_m))
        self.visited[key] = self.visited.get(key, 0) + 1

    def visits_near(self, xy: np.ndarray, cell_m: float = 0.5) -> int:
        """Visits of the cell containing ``xy``."""
        return self.visited.get((math.floor(xy[0] / cell_m), math.floor(xy[1] / cell_m)), 0)


def signed_distance_past(door: Any, xy: np.ndarray) -> float:
    """How far ``xy`` lies past the door threshold along its normal (negative: before it)."""
    return float(np.dot(np.asarray(xy, dtype=float) - door.center_xy, door.normal_xy))


def route_signature(waypoints: np.ndarray, cell_m: float = 0.25) -> tuple[int, ...]:
    """A coarse, hashable signature of a route, to recognise one that was already blocked."""
    q = np.round(np.asarray(waypoints, dtype=float) / cell_m).astype(int)
    return tuple(int(v) for v in q.ravel())
