"""Holding a plan and handing the controller one waypoint at a time."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from optisight.errors import ConfigError
from optisight.planning.controller import ProportionalController
from optisight.planning.plan import Plan
from optisight.types import Action, Pose


@dataclass(frozen=True)
class FollowerConfig:
    """Settings of :class:`WaypointFollower`.

    Attributes:
        reach_radius_m: An intermediate waypoint is popped within this distance (the paper's
            0.30 m).
        final_reach_radius_m: The last waypoint (the goal) is reached within this distance;
            tighter, because the goal itself is what the episode is judged on.
        skip_passed: Also pop a waypoint the robot has overshot: it lies behind the plane
            through the waypoint perpendicular to the direction it was approached from.
    """

    reach_radius_m: float = 0.30
    final_reach_radius_m: float = 0.10
    skip_passed: bool = True

    def __post_init__(self) -> None:
        if self.reach_radius_m <= 0 or self.final_reach_radius_m <= 0:
            raise ConfigError("reach radii must be positive")


class WaypointFollower:
    """Tracks progress along a waypoint list and asks the controller for the next command.

    Args:
        waypoints_xy: ``(N, 2)`` world waypoints, in order; the last is the goal.
        start_xy: Where the path starts (the approach direction of the first waypoint); if
            ``None``, the first waypoint is only popped within its reach radius.
        config: Follower settings.
        controller: The steering law (a default :class:`ProportionalController` if omitted).

    >>> f = WaypointFollower([[0.5, 0.0], [1.0, 0.0]], start_xy=(0.0, 0.0))
    >>> f.update(Pose(0.25, 0.0, 0.0)), f.index     # 0.25 m from the first: popped
    (1, 1)
    """

    def __init__(
        self,
        waypoints_xy: Any,
        start_xy: Any = None,
        config: FollowerConfig | None = None,
        controller: ProportionalController | None = None,
    ) -> None:
        self.config = config or FollowerConfig()
        self.controller = controller or ProportionalController()
        wp = np.asarray(waypoints_xy, dtype=float).reshape(-1, 2)
        if len(wp) == 0:
            raise ConfigError("a follower needs at least one waypoint")
        if start_xy is not None and np.ndim(start_xy) == 0:
            raise ConfigError(
                f"start_xy must be an (x, y) point, got {start_xy!r}; pass the reach radius as "
                f"config=FollowerConfig(reach_radius_m=...)"
            )
        self._waypoints = wp
        self._start = None if start_xy is None else np.asarray(start_xy, dtype=float).reshape(2)
        self._index = 0

    @classmethod
    def from_plan(
        cls,
        plan: Plan,
        config: FollowerConfig | None = None,
        controller: ProportionalController | None = None,
    ) -> WaypointFollower:
        """A follower for ``plan`` using the plan's reach radius for intermediate waypoints."""
        cfg = config or FollowerConfig(reach_radius_m=plan.reach_radius_m)
        return cls(plan.waypoints_xy, plan.start_xy, cfg, controller)

    @property
    def waypoints_xy(self) -> np.ndarray:
        """All waypoints ``(N, 2)``."""
        return self._waypoints.copy()

    @property
    def index(self) -> int:
        """Index of the active waypoint (``N`` once done)."""
        return self._index

    @property
    def done(self) -> bool:
        """True once the last waypoint was reached."""
        return self._index >= len(self._waypoints)

    @property
    def total(self) -> int:
        """Number of waypoints."""
        return len(self._waypoints)

    @property
    def current(self) -> np.ndarray | None:
        """Alias of :attr:`target_xy`."""
        return self.target_xy

    @property
    def target_xy(self) -> np.ndarray | None:
        """The active waypoint, or ``None`` when done."""
        return None if self.done else self._waypoints[self._index].copy()

    @property
    def remaining_xy(self) -> np.ndarray:
        """The waypoints not yet reached, ``(K, 2)``."""
        return self._waypoints[self._index :].copy()

    def update(self, pose: Pose) -> int:
        """Pop every waypoint reached (or, with ``skip_passed``, overshot) from ``pose``.

        Returns:
            How many waypoints were popped.
        """
        popped = 0
        r = pose.xy
        last = len(self._waypoints) - 1
        while not self.done:
            i = self._index
            w = self._waypoints[i]
            radius = self.config.final_reach_radius_m if i == last else self.config.reach_radius_m
            reached = float(np.linalg.norm(r - w)) <= radius
            if not reached and self.config.skip_passed and i < last:
                prev = self._waypoints[i - 1] if i > 0 else self._start
                if prev is not None:
                    approach = w - prev
                    reached = float(np.dot(r - w, approach)) > 0.0 and bool(np.any(approach))
            if not reached:
                break
            self._index += 1
            popped += 1
        return popped

    def advance(self, pose: Pose) -> int:
        """Alias of :meth:`update`."""
        return self.update(pose)

    def command(self, pose: Pose) -> Action | None:
        """Update progress and return the command toward the active waypoint (``None`` if done)."""
        self.update(pose)
        target = self.target_xy
        if target is None:
            return None
        return self.controller.command(pose, target)

    def progress(self, pose: Pose) -> dict[str, Any]:
        """JSON-ready progress: active index, count, remaining path length, done."""
        remaining = self.remaining_xy
        if len(remaining):
            pts = np.vstack([pose.xy[None], remaining])
            remaining_m = float(np.linalg.norm(np.diff(pts, axis=0), axis=1).sum())
        else:
            remaining_m = 0.0
        return {
            "index": self._index,
            "count": len(self._waypoints),
            "remaining_m": remaining_m,
            "done": self.done,
        }
