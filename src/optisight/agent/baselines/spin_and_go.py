"""The ``spin-and-go`` baseline: the upstream behaviour, naive.

Turn until the configured grounder detects a door, turn to the detection's bearing, drive
straight the estimated distance plus the goal offset plus three steps, and stop believing it
passed. No obstacle scan, no map, no reasoner; after a collision it backs off and looks again
(at most five detections).
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence

import numpy as np

from optisight.agent.base import Decision, EventSink, State
from optisight.agent.baselines import discard
from optisight.agent.config import AgentConfig
from optisight.agent.registry import MotionSpec, PolicyContext
from optisight.errors import OptiSightError
from optisight.geometry.camera import bearing_of_pixel
from optisight.perception.base import DOOR_PROMPTS, Grounder
from optisight.types import Action, Detection, Observation, StepResult

DOOR_DEPTH_PERCENTILE = 20.0
"""``spin-and-go`` takes this percentile of the detection's depths as the door distance."""

PASS_STEPS = 3
"""``spin-and-go`` adds this many forward steps after its goal, as upstream does at its last
waypoint before it reports the door passed."""

UNKNOWN_DOOR_DISTANCE_M = 2.0
"""Distance assumed when the detection has no finite depth."""

LEVEL_TOLERANCE_DEG = 0.5
"""The camera counts as level within this tilt."""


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
        agent_config: The agent's constants (turn size, goal offset).
        motion: The robot's action sizes.
        prompts: Door prompts for the grounder.
        max_spin_deg: Rotation without a detection before giving up.
        max_attempts: Detections (after collisions) before giving up.
    """

    name = "spin-and-go"

    def __init__(
        self,
        grounder: Grounder,
        agent_config: AgentConfig,
        motion: MotionSpec,
        prompts: Sequence[str] = DOOR_PROMPTS,
        max_spin_deg: float = 720.0,
        max_attempts: int = 5,
    ) -> None:
        self._grounder = grounder
        self._agent = agent_config
        self._step_m = motion.forward_step_m
        self._prompts = tuple(prompts)
        self._max_spin_deg = max_spin_deg
        self._max_attempts = max_attempts
        self._emit: EventSink = discard
        self._reset_state()

    def _reset_state(self) -> None:
        self._phase = State.SEARCH
        self._turned_deg = 0.0
        self._remaining_m = 0.0
        self._attempts = 0

    def reset(self, observation: Observation, instruction: str, emit: EventSink) -> None:
        """Start spinning."""
        self._emit = emit
        self._reset_state()

    def act(self, observation: Observation, last: StepResult | None) -> Decision:
        """Spin, detect, align, go."""
        if abs(observation.camera_tilt_rad) > math.radians(LEVEL_TOLERANCE_DEG):
            return Decision(Action.tilt(0.0), self._phase, self._phase, "level the camera")
        if self._phase is State.NAVIGATE:
            return self._go(last)
        return self._spin(observation)

    def _detect(self, observation: Observation) -> list[Detection]:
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
        return dets

    def _spin(self, observation: Observation) -> Decision:
        dets = self._detect(observation)
        if dets:
            return self._head_for(observation, dets[0])
        if self._turned_deg >= self._max_spin_deg:
            return Decision(
                Action.stop(), State.SEARCH, State.DONE, "no door found after spinning", done=True
            )
        step = self._agent.search_turn_deg
        self._turned_deg += step
        return Decision(Action.turn(step), State.SEARCH, State.SEARCH, "no door: keep turning")

    def _head_for(self, observation: Observation, det: Detection) -> Decision:
        theta, _ = bearing_of_pixel(observation.intrinsics, np.array(det.box_center))
        steer_deg = -math.degrees(float(theta))  # image right (theta > 0) is a right turn
        dist = _target_depth_m(observation, det)
        if not math.isfinite(dist):
            dist = UNKNOWN_DOOR_DISTANCE_M
        pose = observation.pose
        heading = pose.yaw_rad + math.radians(steer_deg)
        dist_m = dist / max(math.cos(math.radians(steer_deg)), 0.2)
        self._remaining_m = dist_m + self._agent.goal_offset_m + PASS_STEPS * self._step_m
        self._phase = State.NAVIGATE
        self._attempts += 1
        self._emit(
            {
                "type": "door_target",
                "label": det.label,
                "score": det.score,
                "bearing_deg": round(steer_deg, 3),
                "distance_m": round(dist_m, 3),
                "center_xy": [
                    pose.x_m + dist_m * math.cos(heading),
                    pose.y_m + dist_m * math.sin(heading),
                ],
                "goal_xy": [
                    pose.x_m + self._remaining_m * math.cos(heading),
                    pose.y_m + self._remaining_m * math.sin(heading),
                ],
            }
        )
        if abs(steer_deg) > 1.0:
            action = Action.turn(steer_deg)
        else:
            action = Action.forward(min(self._step_m, self._remaining_m))
            self._remaining_m -= action.amount
        return Decision(
            action,
            State.SEARCH,
            State.NAVIGATE,
            f"door detected at {steer_deg:+.1f} deg, {dist_m:.2f} m: turn to it and go",
        )

    def _go(self, last: StepResult | None) -> Decision:
        nav = State.NAVIGATE
        if last is not None and last.collided:
            if self._attempts >= self._max_attempts:
                return Decision(
                    Action.stop(), nav, State.DONE, "blocked too often; give up", done=True
                )
            self._phase = State.SEARCH
            self._turned_deg = 0.0
            why = "collided: back off and look for the door again"
            return Decision(Action.backward(self._step_m), nav, State.SEARCH, why)
        if self._remaining_m <= 1e-6:
            why = "drove the estimated distance past the door: believe we are out"
            return Decision(Action.stop(), nav, State.DONE, why, done=True, claimed_success=True)
        step = min(self._step_m, self._remaining_m)
        self._remaining_m -= step
        why = f"drive straight ({self._remaining_m:.2f} m left)"
        return Decision(Action.forward(step), nav, nav, why)

    def close(self) -> None:
        """Nothing to release."""


def build_spin_and_go(context: PolicyContext) -> SpinAndGoPolicy:
    """The registry factory of ``spin-and-go`` (it takes no oracle)."""
    return SpinAndGoPolicy(context.components.grounder(), context.agent_config, context.motion)
