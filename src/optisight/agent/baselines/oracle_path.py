"""The ``oracle-path`` baseline: PRIVILEGED upper bound.

It follows the oracle's geodesic shortest path with the proportional controller of
:mod:`optisight.planning`. It reads the ground-truth map, so its SPL is close to 1; it says so
in its ``plan`` trace events (``privileged: true``). It is the only registered policy that
receives the oracle (:class:`~optisight.agent.registry.PrivilegedInputs`).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from functools import partial
from typing import Any

import numpy as np

from optisight.agent.base import Decision, EventSink, State
from optisight.agent.baselines import discard
from optisight.agent.registry import MotionSpec, PathOracle, PolicyContext, PrivilegedInputs
from optisight.errors import ConfigError
from optisight.planning import (
    ControllerConfig,
    FollowerConfig,
    ProportionalController,
    WaypointFollower,
)
from optisight.types import Action, Observation, Pose, StepResult

ORACLE_GOAL_EXTENSION_M = 0.3
"""The oracle path's last point is pushed this far deeper into the success region."""

MAX_ORACLE_REPLANS = 20
"""Replans (after collisions or a path that ended short) before ``oracle-path`` gives up."""

ORACLE_PLAN_MARGINS_M: tuple[float, ...] = (0.12, 0.06)
"""``oracle-path`` plans on oracles whose robot radius is this much larger, so that the discrete
turn-then-move controller does not graze the surfaces the exact shortest path touches. Where the
widest finds no path (a narrow passage) the next is tried, and last the exact oracle."""

ORACLE_REACH_RADIUS_M = 0.10
"""``oracle-path`` pops a waypoint this close (the agent's 0.30 m would cut the corner at a door
jamb that the shortest path turns around)."""

ORACLE_BACKOFF_M = 0.1
"""After a collision ``oracle-path`` backs off this far before replanning."""


def true_pose(observation: Observation) -> Pose:
    """The robot's true pose where the simulator attached it (privileged: under realistic
    sensing ``Observation.pose`` is the odometry estimate), else ``Observation.pose``."""
    truth = observation.ground_truth
    if truth is not None and truth.true_pose is not None:
        return truth.true_pose
    return observation.pose


class OraclePathPolicy:
    """Follows the oracle's shortest path to the success region (privileged upper bound).

    Args:
        oracle: The scene oracle; must provide ``shortest_path(xy)`` and ``is_free(xy)``.
        controller: Proportional controller settings.
        motion: The robot's action sizes (the back-off is at most one move).
        planning_oracles: Oracles with larger robot radii to plan on, widest first (see
            :data:`ORACLE_PLAN_MARGINS_M`); ``oracle`` itself is always the last resort.
    """

    name = "oracle-path"

    def __init__(
        self,
        oracle: Any,
        controller: ControllerConfig,
        motion: MotionSpec,
        planning_oracles: Sequence[Callable[[], PathOracle]] = (),
    ) -> None:
        if not hasattr(oracle, "shortest_path"):
            raise ConfigError(
                "the oracle-path baseline needs an oracle with shortest_path(); this simulator's "
                "oracle has none: choose another --agent"
            )
        self._oracle: PathOracle = oracle
        self._planning = [_Lazy(make) for make in planning_oracles]
        self._backoff_m = min(ORACLE_BACKOFF_M, motion.forward_step_m)
        self._backing = False
        self._follow_cfg = FollowerConfig(
            reach_radius_m=ORACLE_REACH_RADIUS_M,
            final_reach_radius_m=min(ORACLE_REACH_RADIUS_M, FollowerConfig().final_reach_radius_m),
        )
        self._controller = ProportionalController(controller)
        self._follower: WaypointFollower | None = None
        self._emit: EventSink = discard
        self._replans = 0

    def reset(self, observation: Observation, instruction: str, emit: EventSink) -> None:
        """Plan from the start pose."""
        self._emit = emit
        self._replans = 0
        self._backing = False
        self._plan(observation, "start")

    def _plan(self, observation: Observation, reason: str) -> None:
        path = np.zeros((0, 2))
        for planner in [*(lazy.get() for lazy in self._planning), self._oracle]:
            path = np.asarray(planner.shortest_path(true_pose(observation).xy), dtype=float)
            if len(path):
                break
        if len(path) >= 2:
            tail = path[-1] - path[-2]
            norm = float(np.linalg.norm(tail))
            if norm > 1e-9:
                deeper = path[-1] + tail / norm * ORACLE_GOAL_EXTENSION_M
                if self._oracle.is_free(deeper):
                    path = np.vstack([path, deeper])
        waypoints = path[1:] if len(path) >= 2 else path
        self._follower = (
            WaypointFollower(
                waypoints, true_pose(observation).xy, self._follow_cfg, self._controller
            )
            if len(waypoints)
            else None
        )
        self._emit(
            {
                "type": "plan",
                "source": "oracle",
                "privileged": True,
                "note": "privileged upper bound: the oracle's geodesic shortest path",
                "reason": reason,
                "waypoints_xy": np.round(waypoints, 4).tolist(),
            }
        )

    def act(self, observation: Observation, last: StepResult | None) -> Decision:
        """Stop inside the success region, else steer toward the next waypoint."""
        pose = true_pose(observation)
        nav, done = State.NAVIGATE, State.DONE
        if self._oracle.is_success(pose.xy):
            reason = "inside the success region (oracle)"
            return Decision(Action.stop(), nav, done, reason, done=True, claimed_success=True)
        action = None
        backing, self._backing = self._backing, False
        if last is not None and last.collided:
            self._replan(observation, "collision")
            if self._follower is not None and not backing:
                self._backing = True
                reason = "collided: back off, then follow the new oracle path"
                return Decision(Action.backward(self._backoff_m), nav, nav, reason)
        if self._follower is not None:
            action = self._follower.command(pose)
            if action is None:
                self._replan(observation, "path ended outside the success region")
                action = self._follower.command(pose) if self._follower else None
        if action is None:
            return Decision(Action.stop(), nav, done, "the oracle has no path from here", done=True)
        idx = self._follower.index if self._follower else 0
        return Decision(action, nav, nav, f"following the oracle path (waypoint {idx})")

    def _replan(self, observation: Observation, reason: str) -> None:
        self._replans += 1
        if self._replans > MAX_ORACLE_REPLANS:
            self._follower = None
            return
        self._plan(observation, reason)

    def close(self) -> None:
        """Nothing to release."""


class _Lazy:
    """Builds a value on first use (a wider planning oracle is only made when needed)."""

    def __init__(self, make: Callable[[], PathOracle]) -> None:
        self._make: Callable[[], PathOracle] | None = make
        self._value: PathOracle | None = None

    def get(self) -> PathOracle:
        if self._make is not None:
            self._value, self._make = self._make(), None
        assert self._value is not None
        return self._value


def build_oracle_path(context: PolicyContext, privileged: PrivilegedInputs) -> OraclePathPolicy:
    """The registry factory of ``oracle-path`` (privileged: it receives the oracle)."""
    planning: list[Callable[[], PathOracle]] = []
    if privileged.widened is not None:  # a rebuildable oracle (a built-in scene): plan wider
        planning = [partial(privileged.widened, margin) for margin in ORACLE_PLAN_MARGINS_M]
    return OraclePathPolicy(
        privileged.oracle, context.agent_config.controller, context.motion, planning
    )
