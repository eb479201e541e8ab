"""Planner settings and the frozen :class:`Plan` it returns."""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import Any, Literal

import numpy as np

from optisight.errors import ConfigError

PlanKind = Literal["direct", "bypass"]


@dataclass(frozen=True)
class PlannerConfig:
    """Settings of :class:`~optisight.planning.planner.WaypointPlanner`.

    Attributes:
        waypoint_spacing_m: Largest distance between consecutive waypoints.
        reach_radius_m: A waypoint counts as reached within this distance (the paper's
            0.30 m); the follower uses it, the plan reports it.
        guard_cells: The keep-out mask used for planning is the map's inflated mask grown by
            this many cells, so that segments checked at one-cell sampling provably never
            touch an inflated cell, and grid steps never cut an inflated corner.
        unknown_cost: Extra cost per metre through never-observed cells (they are
            traversable: the camera cannot see everything).
        clearance_weight: Extra cost per metre at the inflation boundary, falling
            quadratically to zero at ``preferred_clearance_m`` beyond it.
        preferred_clearance_m: Clearance beyond the inflation radius the search prefers.
        search_margin_m: The grid search first runs on the bounding box of start and goal
            padded by this much (cheaper); only if that finds no path is the whole window
            searched.
        max_snap_distance_m: If the start or goal lies in the keep-out region, the nearest
            free cell within this distance is used instead (and the plan says so).
    """

    waypoint_spacing_m: float = 0.5
    reach_radius_m: float = 0.30
    guard_cells: int = 1
    unknown_cost: float = 1.0
    clearance_weight: float = 4.0
    preferred_clearance_m: float = 0.4
    search_margin_m: float = 2.0
    max_snap_distance_m: float = 1.5

    def __post_init__(self) -> None:
        if self.waypoint_spacing_m <= 0 or self.reach_radius_m <= 0:
            raise ConfigError("waypoint_spacing_m and reach_radius_m must be positive")
        if self.guard_cells < 0:
            raise ConfigError(f"guard_cells must be >= 0, got {self.guard_cells}")
        if self.unknown_cost < 0 or self.clearance_weight < 0:
            raise ConfigError("unknown_cost and clearance_weight must be >= 0")
        if self.search_margin_m < 0:
            raise ConfigError(f"search_margin_m must be >= 0, got {self.search_margin_m}")
        if self.preferred_clearance_m <= 0 or self.max_snap_distance_m < 0:
            raise ConfigError("need preferred_clearance_m > 0 and max_snap_distance_m >= 0")


@dataclass(frozen=True)
class Blockage:
    """Why the straight corridor to the goal was rejected.

    Attributes:
        kind: ``"furniture"`` (within the furniture margin) or ``"wall"`` (wall margin).
        xy: World ``(x, y)`` of the first blocked point along the corridor.
        distance_m: Its distance from the start along the corridor.
        clearance_m: Distance from that point to the nearest occupied cell of that kind.
    """

    kind: str
    xy: tuple[float, float]
    distance_m: float
    clearance_m: float

    def to_dict(self) -> dict[str, Any]:
        """A JSON-ready dict."""
        return {
            "kind": self.kind,
            "xy": list(self.xy),
            "distance_m": self.distance_m,
            "clearance_m": self.clearance_m,
        }


@dataclass(frozen=True)
class Plan:
    """A waypoint path from the start to the goal on the agent's own map.

    Attributes:
        waypoints_xy: ``(N, 2)`` world waypoints (start excluded), at most about
            ``waypoint_spacing_m`` apart; the last is the goal (the snapped goal if the goal
            lay in the keep-out region).
        kind: ``"direct"`` if the straight corridor was clear, else ``"bypass"``.
        start_xy: The requested start ``(x, y)``.
        goal_xy: The requested goal ``(x, y)``.
        min_clearance_m: Smallest distance from the path (start included) to any occupied
            cell centre in the map (``inf`` if none).
        min_furniture_clearance_m: The same, to furniture cells only (OBSTACLE cells and
            compact STRUCTURE such as a wardrobe; walls excluded).
        length_m: Path length from the start through all waypoints.
        blocked_by: Why the direct corridor was rejected (``None`` for direct plans).
        reach_radius_m: The waypoint-reached radius to follow it with.
        start_snapped: True if the start lay in the keep-out region and the path begins by
            moving to the nearest free cell (the first waypoint).
        goal_snapped: True if the goal lay in the keep-out region and the path ends at the
            nearest free cell instead.
        goal_clipped: True if the goal lay outside the map window and the path ends where the
            straight line to it leaves the window (replan as the window follows the robot).
        notes: Human-readable remarks for traces.
    """

    waypoints_xy: np.ndarray
    kind: PlanKind
    start_xy: tuple[float, float]
    goal_xy: tuple[float, float]
    min_clearance_m: float
    min_furniture_clearance_m: float
    length_m: float
    blocked_by: Blockage | None = None
    reach_radius_m: float = 0.30
    start_snapped: bool = False
    goal_snapped: bool = False
    goal_clipped: bool = False
    notes: tuple[str, ...] = field(default_factory=tuple)

    @property
    def path_xy(self) -> np.ndarray:
        """``(N+1, 2)`` the start followed by the waypoints."""
        return np.vstack([np.asarray(self.start_xy, dtype=float)[None], self.waypoints_xy])

    def extended(self, tail_xy: Any, spacing_m: float = 0.5) -> Plan:
        """This plan with more waypoints appended after its last one (e.g. through a doorway
        to a point beyond it), resampled to at most ``spacing_m``.

        The appended part is not checked against any map; the plan says so in its notes.
        """
        tail = np.asarray(tail_xy, dtype=float).reshape(-1, 2)
        if len(tail) == 0:
            return self
        pts = [self.waypoints_xy[-1:]]
        last = self.waypoints_xy[-1]
        for p in tail:
            length = float(np.linalg.norm(p - last))
            n = max(1, int(np.ceil(length / spacing_m)))
            pts.append(last + (np.arange(1, n + 1) / n)[:, None] * (p - last))
            last = p
        waypoints = np.vstack([self.waypoints_xy, *pts[1:]])
        path = np.vstack([np.asarray(self.start_xy, dtype=float)[None], waypoints])
        length_m = float(np.linalg.norm(np.diff(path, axis=0), axis=1).sum())
        note = f"extended by {len(waypoints) - len(self.waypoints_xy)} waypoints not checked"
        return replace(self, waypoints_xy=waypoints, length_m=length_m, notes=(*self.notes, note))

    def ahead_of(self, direction_xy: Any) -> Plan:
        """This plan without the waypoints that lie behind its start along ``direction_xy``
        (the last waypoint is always kept): a robot already past a doorway's threshold goes on
        rather than back to it."""
        start = np.asarray(self.start_xy, dtype=float)
        ahead = (self.waypoints_xy - start) @ np.asarray(direction_xy, dtype=float) > 0.0
        ahead[-1] = True
        if bool(np.all(ahead)):
            return self
        waypoints = self.waypoints_xy[ahead]
        path = np.vstack([start[None], waypoints])
        length_m = float(np.linalg.norm(np.diff(path, axis=0), axis=1).sum())
        note = f"{int((~ahead).sum())} waypoints behind the start dropped"
        return replace(self, waypoints_xy=waypoints, length_m=length_m, notes=(*self.notes, note))

    def to_dict(self) -> dict[str, Any]:
        """A JSON-ready dict for traces."""
        return {
            "kind": self.kind,
            "waypoints_xy": np.round(self.waypoints_xy, 4).tolist(),
            "start_xy": list(self.start_xy),
            "goal_xy": list(self.goal_xy),
            "min_clearance_m": _finite_or_none(self.min_clearance_m),
            "min_furniture_clearance_m": _finite_or_none(self.min_furniture_clearance_m),
            "length_m": self.length_m,
            "blocked_by": None if self.blocked_by is None else self.blocked_by.to_dict(),
            "reach_radius_m": self.reach_radius_m,
            "start_snapped": self.start_snapped,
            "goal_snapped": self.goal_snapped,
            "goal_clipped": self.goal_clipped,
            "notes": list(self.notes),
        }


def _finite_or_none(v: float) -> float | None:
    return float(v) if np.isfinite(v) else None
