"""Baseline policies, registered into :data:`~optisight.evaluation.policies.POLICIES` on import.

* ``oracle-path`` — PRIVILEGED upper bound: follows the oracle's geodesic shortest path with the
  proportional controller of :mod:`optisight.planning`. It reads the ground-truth map, so its
  SPL is close to 1; it says so in its ``plan`` trace events (``privileged: true``).
* ``spin-and-go`` — the upstream behaviour, naive: turn until the configured grounder detects a
  door, turn to the detection's bearing, drive straight the estimated distance plus the goal
  offset plus three steps, and stop believing it passed. No obstacle scan, no map, no reasoner;
  after a collision it backs off and looks again (at most five detections).
* ``vlm-every-step`` — the continuous-query design the paper argues against: the configured
  reasoner is asked at EVERY control step and its ``next_action`` is executed.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence
from functools import partial
from typing import Any

import numpy as np

from optisight.agent.base import Decision, EventSink, State
from optisight.errors import ConfigError, OptiSightError
from optisight.evaluation.config import RunConfig
from optisight.evaluation.metrics import MetricsOracle
from optisight.evaluation.policies import POLICIES, build_grounder, build_reasoner
from optisight.geometry.camera import bearing_of_pixel
from optisight.perception.base import DOOR_PROMPTS, Grounder
from optisight.planning import FollowerConfig, ProportionalController, WaypointFollower
from optisight.scenarios.scenario import Scenario
from optisight.types import Action, Detection, Observation, StepResult

ORACLE_GOAL_EXTENSION_M = 0.3
"""The oracle path's last point is pushed this far deeper into the success region."""

MAX_ORACLE_REPLANS = 20
"""Replans (after collisions or a path that ended short) before ``oracle-path`` gives up."""

ORACLE_PLAN_MARGINS_M: tuple[float, ...] = (0.12, 0.06)
"""``oracle-path`` plans on oracles whose robot radius is this much larger, so that the discrete
turn-then-move controller does not graze the surfaces the exact shortest path touches. Where the
widest finds no path (a narrow passage) the next is tried, and last the exact oracle."""

DOOR_DEPTH_PERCENTILE = 20.0
"""``spin-and-go`` takes this percentile of the detection's depths as the door distance."""

PASS_STEPS = 3
"""``spin-and-go`` adds this many forward steps after its goal, as upstream does at its last
waypoint before it reports the door passed."""

ORACLE_REACH_RADIUS_M = 0.10
"""``oracle-path`` pops a waypoint this close (the agent's 0.30 m would cut the corner at a door
jamb that the shortest path turns around)."""

ORACLE_BACKOFF_M = 0.1
"""After a collision ``oracle-path`` backs off this far before replanning."""


def _noop(event: dict[str, Any]) -> None:
    return None


class OraclePathPolicy:
    """Follows the oracle's shortest path to the success region (privileged upper bound).

    Args:
        oracle: The scene oracle; must provide ``shortest_path(xy)`` and ``is_free(xy)``.
        config: The run configuration (controller settings).
        planning_oracles: Oracles with larger robot radii to plan on, widest first (see
            :data:`ORACLE_PLAN_MARGINS_M`); ``oracle`` itself is always the last resort.
    """

    name = "oracle-path"

    def __init__(
        self,
        oracle: MetricsOracle,
        config: RunConfig,
        planning_oracles: Sequence[Callable[[], Any]] = (),
    ) -> None:
        if not hasattr(oracle, "shortest_path"):
            raise ConfigError(
                "the oracle-path baseline needs an oracle with shortest_path(); this simulator's "
                "oracle has none: choose another --agent"
            )
        self._oracle: Any = oracle
        self._planning = [_Lazy(make) for make in planning_oracles]
        self._backoff_m = min(ORACLE_BACKOFF_M, config.sim_config.forward_step_m)
        self._backing = False
        self._follow_cfg = FollowerConfig(
            reach_radius_m=ORACLE_REACH_RADIUS_M,
            final_reach_radius_m=min(ORACLE_REACH_RADIUS_M, FollowerConfig().final_reach_radius_m),
        )
        self._controller = ProportionalController(config.agent_config.controller)
        self._follower: WaypointFollower | None = None
        self._emit: EventSink = _noop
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
            path = np.asarray(planner.shortest_path(observation.pose.xy), dtype=float)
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
            WaypointFollower(waypoints, observation.pose.xy, self._follow_cfg, self._controller)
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
        pose = observation.pose
        if self._oracle.is_success(pose.xy):
            return Decision(
                Action.stop(), State.NAVIGATE, State.DONE, "inside the success region (oracle)",
                done=True, claimed_success=True,
            )
        action = None
        backing, self._backing = self._backing, False
        if last is not None and last.collided:
            self._replan(observation, "collision")
            if self._follower is not None and not backing:
                self._backing = True
                return Decision(
                    Action.backward(self._backoff_m), State.NAVIGATE, State.NAVIGATE,
                    "collided: back off, then follow the new oracle path",
                )
        if self._follower is not None:
            action = self._follower.command(pose)
            if action is None:
                self._replan(observation, "path ended outside the success region")
                action = self._follower.command(pose) if self._follower else None
        if action is None:
            return Decision(
                Action.stop(), State.NAVIGATE, State.DONE, "the oracle has no path from here",
                done=True,
            )
        idx = self._follower.index if self._follower else 0
        return Decision(
            action, State.NAVIGATE, State.NAVIGATE, f"following the oracle path (waypoint {idx})"
        )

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

    def __init__(self, make: Callable[[], Any]) -> None:
        self._make: Callable[[], Any] | None = make
        self._value: Any = None

    def get(self) -> Any:
        if self._make is not None:
            self._value, self._make = self._make(), None
        return self._value


def _target_depth_m(observation: Observation, det: Detection) -> float:
    """A low percentile of the finite depth inside the detection (mask, else the box's central
    third): a doorway mask also covers what is seen through the opening, its frame is nearest."""
    depth = observation.depth_m
    if det.mask is not None and det.mask.shape == depth.shape and det.mask.any():
        vals = depth[det.mask]
    else:
        x0, y0, x1, y1 = det.box_xyxy
        w, h = x1 - x0, y1 - y0
        r0, r1 = int(y0 + h / 3), max(int(y0 + h / 3) + 1, int(y1 - h / 3))
        c0, c1 = int(x0 + w / 3), max(int(x0 + w / 3) + 1, int(x1 - w / 3))
        vals = depth[max(0, r0) : r1, max(0, c0) : c1].ravel()
    vals = vals[np.isfinite(vals)]
    return float(np.percentile(vals, DOOR_DEPTH_PERCENTILE)) if vals.size else math.nan


class SpinAndGoPolicy:
    """Turn until a door is detected, then drive straight at it (naive upstream baseline).

    Args:
        grounder: The configured grounder.
        config: The run configuration (turn/step sizes, goal offset).
        prompts: Door prompts for the grounder.
        max_spin_deg: Rotation without a detection before giving up.
        max_attempts: Detections (after collisions) before giving up.
    """

    name = "spin-and-go"

    def __init__(
        self,
        grounder: Grounder,
        config: RunConfig,
        prompts: Sequence[str] = DOOR_PROMPTS,
        max_spin_deg: float = 720.0,
        max_attempts: int = 5,
    ) -> None:
        self._grounder = grounder
        self._cfg = config
        self._prompts = tuple(prompts)
        self._max_spin_deg = max_spin_deg
        self._max_attempts = max_attempts
        self._emit: EventSink = _noop
        self._reset_state()

    def _reset_state(self) -> None:
        self._phase = State.SEARCH
        self._turned_deg = 0.0
        self._remaining_m = 0.0
        self._attempts = 0
        self._aligned = False
        self._bearing_deg = 0.0

    def reset(self, observation: Observation, instruction: str, emit: EventSink) -> None:
        """Start spinning."""
        self._emit = emit
        self._reset_state()

    def act(self, observation: Observation, last: StepResult | None) -> Decision:
        """Spin, detect, align, go."""
        if abs(observation.camera_tilt_rad) > math.radians(0.5):
            return Decision(Action.tilt(0.0), self._phase, self._phase, "level the camera")
        if self._phase is State.NAVIGATE:
            return self._go(last)
        return self._spin(observation)

    def _spin(self, observation: Observation) -> Decision:
        t0 = time.perf_counter()
        error = None
        try:
            dets = self._grounder.detect(observation, self._prompts)
        except OptiSightError as exc:
            dets, error = [], f"{type(exc).__name__}: {exc}"
        self._emit(
            {
                "type": "grounder_call",
                "state": State.SEARCH.value,
                "latency_ms": round(1000 * (time.perf_counter() - t0), 3),
                "n_detections": len(dets),
                "error": error,
            }
        )
        if dets:
            det = dets[0]
            theta, _ = bearing_of_pixel(observation.intrinsics, np.array(det.box_center))
            steer_deg = -math.degrees(float(theta))  # image right (theta > 0) is a right turn
            dist = _target_depth_m(observation, det)
            if not math.isfinite(dist):
                dist = 2.0
            pose = observation.pose
            heading = pose.yaw_rad + math.radians(steer_deg)
            dist_m = dist / max(math.cos(math.radians(steer_deg)), 0.2)
            self._remaining_m = (
                dist_m + self._cfg.agent_config.goal_offset_m
                + PASS_STEPS * self._cfg.sim_config.forward_step_m
            )
            self._phase = State.NAVIGATE
            self._attempts += 1
            self._emit(
                {
                    "type": "door_target",
                    "label": det.label,
                    "score": det.score,
                    "bearing_deg": round(steer_deg, 3),
                    "distance_m": round(dist_m, 3),
                    "center_xy": [pose.x_m + dist_m * math.cos(heading),
                                  pose.y_m + dist_m * math.sin(heading)],
                    "goal_xy": [pose.x_m + self._remaining_m * math.cos(heading),
                                pose.y_m + self._remaining_m * math.sin(heading)],
                }
            )
            if abs(steer_deg) > 1.0:
                action = Action.turn(steer_deg)
            else:
                action = Action.forward(min(self._cfg.sim_config.forward_step_m, self._remaining_m))
                self._remaining_m -= action.amount
            return Decision(
                action, State.SEARCH, State.NAVIGATE,
                f"door detected at {steer_deg:+.1f} deg, {dist_m:.2f} m: turn to it and go",
            )
        if self._turned_deg >= self._max_spin_deg:
            return Decision(
                Action.stop(), State.SEARCH, State.DONE, "no door found after spinning", done=True
            )
        step = self._cfg.agent_config.search_turn_deg
        self._turned_deg += step
        return Decision(Action.turn(step), State.SEARCH, State.SEARCH, "no door: keep turning")

    def _go(self, last: StepResult | None) -> Decision:
        if last is not None and last.collided:
            if self._attempts >= self._max_attempts:
                return Decision(
                    Action.stop(), State.NAVIGATE, State.DONE, "blocked too often; give up",
                    done=True,
                )
            self._phase = State.SEARCH
            self._turned_deg = 0.0
            return Decision(
                Action.backward(self._cfg.sim_config.forward_step_m), State.NAVIGATE,
                State.SEARCH, "collided: back off and look for the door again",
            )
        if self._remaining_m <= 1e-6:
            return Decision(
                Action.stop(), State.NAVIGATE, State.DONE,
                "drove the estimated distance past the door: believe we are out",
                done=True, claimed_success=True,
            )
        step = min(self._cfg.sim_config.forward_step_m, self._remaining_m)
        self._remaining_m -= step
        return Decision(
            Action.forward(step), State.NAVIGATE, State.NAVIGATE,
            f"drive straight ({self._remaining_m:.2f} m left)",
        )

    def close(self) -> None:
        """Nothing to release."""


def _spin_and_go(cfg: RunConfig, scenario: Scenario, seed: int, oracle: MetricsOracle) -> Any:
    return SpinAndGoPolicy(build_grounder(cfg), cfg)


def _oracle_path(cfg: RunConfig, scenario: Scenario, seed: int, oracle: MetricsOracle) -> Any:
    from optisight.sim.oracle import Oracle

    planning: list[Callable[[], Any]] = []
    if isinstance(oracle, Oracle):  # the grid oracle of a built-in scene: plan wider
        for margin in ORACLE_PLAN_MARGINS_M:
            planning.append(
                partial(
                    Oracle,
                    scenario.scene(seed),
                    robot_radius_m=cfg.sim_config.robot_radius_m + margin,
                    success_margin_m=scenario.success_margin_m,
                )
            )
    return OraclePathPolicy(oracle, cfg, planning)


def _vlm_every_step(cfg: RunConfig, scenario: Scenario, seed: int, oracle: MetricsOracle) -> Any:
    from optisight.evaluation.vlm_every_step import VlmEveryStepPolicy

    grounder = build_grounder(cfg)
    return VlmEveryStepPolicy(build_reasoner(cfg, grounder), cfg)


POLICIES.setdefault("oracle-path", _oracle_path)
POLICIES.setdefault("spin-and-go", _spin_and_go)
POLICIES.setdefault("vlm-every-step", _vlm_every_step)
