"""The OptiSight agent: a state-driven Chain-of-Thought finite-state machine.

States (paper, Methodology): **Search** asks the reasoner whether the target is visible and
what to do, sweeping 9 x 10 deg between decision points (and, beyond the paper, exploring toward
open, unvisited space after a full turn); **Find** localizes the doorway with the grounder in up
to three passes from slightly different views and fuses them in 3D; **Scan** tilts the camera
down 40 deg, maps the floor and plans a direct or bypass route with a 0.50 m margin; **Navigate**
follows the waypoints with proportional steering, re-scanning every 15 control steps, and
declares success once it believes it is 0.5 m past the threshold; **Recover** backs off after a
collision (marking it as an obstacle), asks the reasoner to re-establish the objective, escalates
and never retries a blocked route unchanged.

Each handler takes the observation and returns a :class:`~optisight.agent.base.Decision`; the
episode loop logs every decision and transition. The grounder and reasoner are injected; the
agent never reads ground truth.
"""

from __future__ import annotations

import logging
import math
import time
from collections.abc import Callable
from typing import Any

import numpy as np

from optisight.agent.base import Decision, EventSink, State
from optisight.agent.belief import Belief, route_signature, signed_distance_past
from optisight.agent.config import AgentConfig
from optisight.errors import OptiSightError, PlanningError
from optisight.geometry.camera import bearing_of_pixel, wrap_angle
from optisight.mapping import ObstacleMap
from optisight.perception.base import DOOR_PROMPTS, Grounder
from optisight.perception.door_target import DoorTarget
from optisight.perception.fusion import fuse_door_targets
from optisight.perception.localization import localize_door
from optisight.planning import (
    FollowerConfig,
    ProportionalController,
    WaypointFollower,
    WaypointPlanner,
    path_is_clear,
)
from optisight.reasoning.async_reasoner import AsyncReasoner
from optisight.reasoning.base import Reasoner, ReasonerContext
from optisight.reasoning.schema import NextAction, Reply
from optisight.types import Action, ActionKind, Detection, Observation, StepResult

log = logging.getLogger(__name__)

Handler = Callable[[Observation], Decision]


class OptiSightAgent:
    """The FSM policy (registry name ``optisight``).

    Args:
        grounder: Finds the doorway (and obstacles) in images.
        reasoner: The VLM role, asked only at decision points (Search and Recover).
        config: All constants; defaults follow the paper.
    """

    name = "optisight"

    def __init__(
        self, grounder: Grounder, reasoner: Reasoner, config: AgentConfig | None = None
    ) -> None:
        self.grounder = grounder
        self.reasoner = reasoner
        self.config = config or AgentConfig()
        self.async_reasoner = AsyncReasoner(reasoner, blocking=not self.config.async_reasoning)
        self.planner = WaypointPlanner(self.config.planner)
        self.controller = ProportionalController(self.config.controller)
        self._handlers: dict[State, Handler] = {
            State.SEARCH: self._search,
            State.FIND: self._find,
            State.SCAN: self._scan,
            State.NAVIGATE: self._navigate,
            State.RECOVER: self._recover,
        }
        self._emit: EventSink = lambda event: None
        self.belief = Belief()
        self.map = ObstacleMap(self.config.map)
        self.follower: WaypointFollower | None = None
        self.instruction = self.config.goal
        self._last_detections: list[Detection] = []
        self._last_detections_step = -1
        self._integrated_step = -1

    # ---- Policy protocol --------------------------------------------------------------------

    def reset(self, observation: Observation, instruction: str, emit: EventSink) -> None:
        """Start an episode."""
        self._emit = emit
        self.instruction = instruction or self.config.goal
        self.belief = Belief()
        self.map = ObstacleMap(self.config.map)
        self.follower = None
        self._integrated_step = -1
        self._emit(
            {
                "type": "agent_config",
                "grounder": self.grounder.name,
                "grounder_is_oracle": self.grounder.is_oracle,
                "reasoner": self.reasoner.name,
                "reasoner_uses_vlm": self.reasoner.uses_vlm,
                "note": None
                if self.reasoner.uses_vlm
                else "no VLM used: the heuristic reasoner answers from the grounder",
            }
        )

    def act(self, observation: Observation, last: StepResult | None) -> Decision:
        """One FSM tick."""
        b = self.belief
        if observation.step != self._integrated_step:  # each frame enters the map once
            self.map.integrate(observation)
            b.visit(observation.pose)
            self._integrated_step = observation.step
        if last is not None and last.collided and b.state is not State.RECOVER:
            b.pending.clear()
            return self._enter_recover(b.state, "collision", observation, last)
        if b.pending:
            action, reason = b.pending.popleft()
            return self._act(b.state, b.state, action, reason)
        return self._handlers[b.state](observation)

    def close(self) -> None:
        """Stop the background reasoner thread."""
        self.async_reasoner.close()

    def overlay(self) -> dict[str, Any]:
        """What to draw on the current frame: last detections, remaining waypoints, target,
        the reasoner's last sentence."""
        return {
            "detections": self._last_detections,
            "detections_step": self._last_detections_step,
            "waypoints_xy": self.follower.remaining_xy if self.follower is not None else [],
            "door": self.belief.door,
            "reasoning": self.belief.notes.get("reasoning"),
        }

    # ---- helpers ----------------------------------------------------------------------------

    def _act(
        self,
        state: State,
        next_state: State,
        action: Action | None,
        reason: str,
        **kw: Any,
    ) -> Decision:
        self.belief.state = next_state
        if action is not None:
            self.belief.last_actions.append(f"{action} ({state.value})")
        return Decision(action, state, next_state, reason, **kw)

    def _goto(self, state: State, next_state: State, reason: str, **data: Any) -> Decision:
        return self._act(state, next_state, None, reason, data=data)

    def _context(self, state: State, obs: Observation, **hints: Any) -> ReasonerContext:
        b = self.belief
        return ReasonerContext(
            goal=self.instruction,
            state=state.value,
            last_actions=tuple(b.last_actions),
            counters={
                "turned_deg": round(b.turned_deg),
                "explore_legs": b.explore_legs,
                "recoveries": b.recoveries,
            },
            hints=hints,
            image_size=(obs.intrinsics.width, obs.intrinsics.height),
        )

    def _ask(self, state: State, obs: Observation, **hints: Any) -> Reply | None:
        """Ask the reasoner; returns the reply, or None while an async request is in flight."""
        b = self.belief
        if b.reasoner_ticket is None:
            ctx = self._context(state, obs, **hints)
            b.reasoner_ticket = self.async_reasoner.submit(state.value, obs, ctx)
            b.notes["request_yaw_rad"] = obs.pose.yaw_rad
            b.notes["request_step"] = obs.step
            self._emit(
                {"type": "reasoner_request", "state": state.value, "step": obs.step, **hints}
            )
        reply = self.async_reasoner.poll()
        if reply is None:
            return None
        b.reasoner_ticket = None
        b.notes["reasoning"] = reply.reasoning
        self._emit(
            {
                "type": "reasoner_reply",
                "state": state.value,
                "step": obs.step,
                "actions_meanwhile": obs.step - b.notes.get("request_step", obs.step),
                **reply.to_dict(),
            }
        )
        return reply

    def _detect(self, obs: Observation, prompts: tuple[str, ...]) -> list[Detection]:
        t0 = time.perf_counter()
        try:
            dets = list(self.grounder.detect(obs, prompts))
            # A fallback grounder answers for a failed primary; the failure is still recorded.
            error = getattr(self.grounder, "last_error", None)
        except OptiSightError as exc:
            dets, error = [], f"{type(exc).__name__}: {exc}"
        self._last_detections, self._last_detections_step = dets, obs.step
        self._emit(
            {
                "type": "grounder_call",
                "backend": self.grounder.name,
                "oracle": self.grounder.is_oracle,
                "step": obs.step,
                "prompts": list(prompts),
                "n": len(dets),
                "latency_ms": round(1000 * (time.perf_counter() - t0), 3),
                "error": error,
                "best": None
                if not dets
                else {"label": dets[0].label, "score": dets[0].score, "box": dets[0].box_xyxy},
            }
        )
        return dets

    # ---- Search -----------------------------------------------------------------------------

    def _search(self, obs: Observation) -> Decision:
        b, cfg = self.belief, self.config
        if abs(obs.camera_tilt_rad) > 1e-6 and b.reasoner_ticket is None:
            return self._act(
                State.SEARCH, State.SEARCH, Action.tilt(0.0), "level the camera to search"
            )
        if b.reasoner_ticket is None and not self._at_decision_point(obs):
            if b.sweep_turns_left > 0:
                return self._sweep_turn(obs)
            if b.turned_deg >= cfg.explore_after_deg:
                return self._explore(obs)
            b.sweep_turns_left = cfg.search_turns_per_sweep
            return self._sweep_turn(obs)
        if b.reasoner_ticket is None:
            b.asked_views.append((obs.pose.x_m, obs.pose.y_m, obs.pose.yaw_rad))
        reply = self._ask(State.SEARCH, obs, turned_deg=round(b.turned_deg))
        if reply is None:  # asynchronous: keep scanning while the reasoner thinks
            if b.sweep_turns_left > 0:
                return self._sweep_turn(obs)
            return self._act(
                State.SEARCH,
                State.SEARCH,
                Action(ActionKind.WAIT, cfg.search_turn_interval_s),
                "waiting for the reasoner",
            )
        if reply.target_visible or reply.next_action is NextAction.APPROACH_TARGET:
            back = wrap_angle(b.notes.get("request_yaw_rad", obs.pose.yaw_rad) - obs.pose.yaw_rad)
            b.sweep_turns_left = 0
            b.find_targets, b.find_pass, b.find_misses = [], 0, 0
            if abs(math.degrees(back)) > 1.0:  # the reply is about an earlier view
                b.pending.append((Action.turn(math.degrees(back)), "turn back to the view"))
            return self._goto(
                State.SEARCH, State.FIND, f"reasoner: target visible ({reply.reasoning})"
            )
        if b.turned_deg >= cfg.explore_after_deg:
            return self._explore(obs)
        if reply.next_action in (NextAction.TURN_LEFT, NextAction.TURN_RIGHT):
            sign = 1.0 if reply.next_action is NextAction.TURN_LEFT else -1.0
            b.turned_deg += 30.0
            return self._act(
                State.SEARCH, State.SEARCH, Action.turn(sign * 30.0), f"reasoner: {reply.reasoning}"
            )
        if reply.next_action is NextAction.TURN_BACK:
            b.turned_deg += 180.0
            b.pending.extend(
                (Action.turn(cfg.search_turn_deg * 2), "turning back") for _ in range(8)
            )
            return self._act(
                State.SEARCH, State.SEARCH, Action.turn(cfg.search_turn_deg * 2), "turning back"
            )
        if reply.next_action is NextAction.GO_AHEAD and self._free_ahead_m(obs) > 0.6:
            return self._act(
                State.SEARCH,
                State.SEARCH,
                Action.forward(cfg.explore_step_m),
                f"reasoner: {reply.reasoning}",
            )
        # scan_around, stop (not allowed inside the room), parse failures and errors: sweep.
        b.sweep_turns_left = cfg.search_turns_per_sweep
        return self._sweep_turn(obs)

    def _sweep_turn(self, obs: Observation) -> Decision:
        b, cfg = self.belief, self.config
        b.sweep_turns_left -= 1
        b.turned_deg += cfg.search_turn_deg
        sign = 1.0 if cfg.search_left_first else -1.0
        return self._act(
            State.SEARCH,
            State.SEARCH,
            Action.turn(sign * cfg.search_turn_deg),
            f"scan sweep: {cfg.search_turns_per_sweep - b.sweep_turns_left}/"
            f"{cfg.search_turns_per_sweep}",
        )

    def _explore(self, obs: Observation) -> Decision:
        """After a full turn without the target: head for open, least visited space.

        Each of 12 headings is scored by the free distance along it on the depth-built map
        (unknown counts as free, capped at 3 m) minus a penalty for the cells already visited
        along it. Bounded by ``max_explore_legs``.
        """
        b, cfg = self.belief, self.config
        if b.explore_legs >= cfg.max_explore_legs:
            return self._act(
                State.SEARCH,
                State.DONE,
                Action.stop(),
                f"no exit found after {b.explore_legs} exploration legs",
                done=True,
            )
        b.explore_legs += 1
        b.turned_deg = 0.0
        best, best_score, best_free = obs.pose.yaw_rad, -math.inf, 0.0
        for k in range(12):
            heading = obs.pose.yaw_rad + math.radians(30.0 * k)
            free = float(self.map.free_distance_m(obs.pose.xy, heading, max_m=3.0))
            probe = obs.pose.xy + min(free, 1.5) * np.array([math.cos(heading), math.sin(heading)])
            score = free - 0.5 * b.visits_near(probe)
            if score > best_score:
                best, best_score, best_free = heading, score, free
        turn = math.degrees(wrap_angle(best - obs.pose.yaw_rad))
        self._emit(
            {"type": "explore", "heading_rad": best, "score": best_score, "leg": b.explore_legs}
        )
        moves = int(np.clip((best_free - 0.6) / cfg.explore_step_m, 1, cfg.explore_moves_per_leg))
        for _ in range(moves):
            b.pending.append((Action.forward(cfg.explore_step_m), "exploring"))
        return self._act(
            State.SEARCH,
            State.SEARCH,
            Action.turn(turn),
            f"explore toward open, unvisited space (score {best_score:.1f})",
        )

    def _at_decision_point(self, obs: Observation) -> bool:
        """Whether Search should ask the reasoner about the current view.

        Decision points: the first view of the episode and the first view after Recover gave
        up the target; the end of every sweep when ``search_ask_every_sweep`` (the paper's
        schedule); and any view in which the grounder flags a door candidate the reasoner has
        not judged yet (it then confirms or rejects it: a closet door, a painting, a mirror
        image). Exploration legs and sweeps in between run without requests.
        """
        b, cfg = self.belief, self.config
        if not b.asked_views or (
            b.notes.pop("ask_on_arrival", False) and self._novel_view(obs, math.inf)
        ):
            return True
        if b.sweep_turns_left <= 0 and cfg.search_ask_every_sweep and self._novel_view(obs, 40.0):
            return True
        if not cfg.search_candidate_check or not self._novel_view(obs, 15.0):
            return False
        fail_xy = b.notes.get("find_fail_xy")
        if b.find_failures >= 2 and fail_xy is not None:
            if float(np.linalg.norm(obs.pose.xy - fail_xy)) < 0.5:
                return False  # candidates here could not be confirmed twice: move on first
            b.find_failures = 0
        dets = self._detect(obs, DOOR_PROMPTS)
        return any(d.score >= cfg.search_candidate_score for d in dets)

    def _novel_view(self, obs: Observation, tol_deg: float) -> bool:
        """False if the reasoner already judged a view from within 0.4 m and ``tol_deg``."""
        for x, y, yaw in self.belief.asked_views:
            near = math.hypot(obs.pose.x_m - x, obs.pose.y_m - y) < 0.4
            if near and abs(math.degrees(float(wrap_angle(obs.pose.yaw_rad - yaw)))) < tol_deg:
                return False
        return True

    def _free_ahead_m(self, obs: Observation) -> float:
        return float(self.map.free_distance_m(obs.pose.xy, obs.pose.yaw_rad, max_m=2.0))

    # ---- Find -------------------------------------------------------------------------------

    def _find(self, obs: Observation) -> Decision:
        b, cfg = self.belief, self.config
        if obs.camera_tilt_rad != 0.0:
            return self._act(State.FIND, State.FIND, Action.tilt(0.0), "level the camera to look")
        dets = [d for d in self._detect(obs, DOOR_PROMPTS) if d.score > 0]
        target = None
        if dets:
            det = dets[0]
            theta, _ = bearing_of_pixel(obs.intrinsics, np.array(det.box_center))
            x0, _, x1, _ = det.box_xyxy
            cut_left, cut_right = x0 <= 1.0, x1 >= obs.intrinsics.width - 2.0
            off_centre = abs(math.degrees(float(theta))) > 25.0
            if (off_centre or cut_left != cut_right) and b.find_pass < cfg.find_passes:
                b.find_pass += 1
                turn = 20.0 if cut_left and not cut_right else -20.0
                if off_centre and not (cut_left or cut_right):
                    turn = -math.degrees(float(theta))
                return self._act(
                    State.FIND, State.FIND, Action.turn(turn), "bring the whole target into view"
                )
            target = localize_door(det, obs)
            if target is not None and target.partial:
                target = None  # an opening cut by the image edge is not a confirmed doorway
        b.find_pass += 1
        if target is not None:
            b.find_targets.append(target)
        else:
            b.find_misses += 1
        enough = len(b.find_targets) >= cfg.find_min_passes and (
            len(b.find_targets) >= cfg.find_passes or _agree(b.find_targets)
        )
        if enough or (b.find_pass >= cfg.find_passes and b.find_targets):
            door = fuse_door_targets(b.find_targets)
            b.door = door
            self._emit({"type": "door_target", "passes": len(b.find_targets), **_door_dict(door)})
            b.find_targets, b.find_pass, b.find_misses = [], 0, 0
            b.turned_deg, b.find_failures = 0.0, 0
            return self._goto(State.FIND, State.SCAN, "target localized in 3D")
        if b.find_pass >= cfg.find_passes:
            b.find_targets, b.find_pass, b.find_misses = [], 0, 0
            b.find_failures += 1
            b.notes["find_fail_xy"] = obs.pose.xy
            return self._goto(State.FIND, State.SEARCH, "target not confirmed; back to Search")
        pan = cfg.find_pan_deg * (1 if b.find_pass % 2 else -1) * (1 if b.find_pass < 2 else 2)
        return self._act(State.FIND, State.FIND, Action.turn(pan), "new view for the next pass")

    # ---- Scan -------------------------------------------------------------------------------

    def _scan(self, obs: Observation) -> Decision:
        b, cfg = self.belief, self.config
        tilt = math.radians(cfg.scan_tilt_deg)
        if abs(obs.camera_tilt_rad - tilt) > 1e-6:
            return self._act(
                State.SCAN,
                State.SCAN,
                Action.tilt(cfg.scan_tilt_deg),
                "tilt down to scan the floor",
            )
        if b.door is None:
            return self._goto(State.SCAN, State.SEARCH, "no target to plan for")
        if self._believes_past(obs):
            return self._finish(State.SCAN)
        try:
            plan = self._plan(obs)
        except PlanningError as exc:
            return self._enter_recover(State.SCAN, f"invalid path: {exc}", obs, None)
        b.plan = plan
        self.follower = self._follower(plan.waypoints_xy, obs)
        b.steps_since_scan = 0
        b.notes["plan_checkable"] = self._path_still_clear(obs, force=True)
        self._emit({"type": "plan", "step": obs.step, **plan.to_dict()})
        if plan.kind == "direct":
            b.pending.append((Action.tilt(0.0), "path is direct: restore the camera"))
            return self._goto(State.SCAN, State.NAVIGATE, "direct path to the target")
        return self._goto(State.SCAN, State.NAVIGATE, "bypass around obstacles; camera stays down")

    def _plan(self, obs: Observation) -> Any:
        b = self.belief
        door: DoorTarget = b.door
        approach = door.center_xy - 0.6 * door.normal_xy
        before = signed_distance_past(door, obs.pose.xy)
        offset = obs.pose.xy - door.center_xy
        lateral = float(door.normal_xy[0] * offset[1] - door.normal_xy[1] * offset[0])
        near_axis = before > -0.7 and abs(lateral) < max(0.1, door.width_m / 2 - 0.25)
        target = door.center_xy if near_axis else approach
        plan = self.planner.plan(obs.pose.xy, target, self.map, margin_scale=b.margin_scale)
        tail = [
            door.center_xy,
            door.goal_xy + (0.1 + self.config.success_buffer_m) * door.normal_xy,
        ]
        plan = plan.extended(np.asarray(tail))
        sig = route_signature(plan.waypoints_xy)
        if sig in b.blocked_routes:
            raise PlanningError("the only route found is one that was already blocked")
        return plan

    # ---- Navigate ---------------------------------------------------------------------------

    def _navigate(self, obs: Observation) -> Decision:
        b, cfg = self.belief, self.config
        if b.door is None or self.follower is None:
            return self._goto(State.NAVIGATE, State.SEARCH, "no target or plan")
        if self._believes_past(obs):
            return self._finish(State.NAVIGATE)
        if b.steps_since_scan >= cfg.rescan_every_steps:
            return self._goto(
                State.NAVIGATE, State.SCAN, f"periodic re-scan after {b.steps_since_scan} steps"
            )
        self.follower.advance(obs.pose)
        if self.follower.done:
            # Waypoints exhausted but not yet past: push on along the door normal.
            goal = b.door.goal_xy + 0.3 * b.door.normal_xy
            self.follower = self._follower(np.asarray([goal]), obs)
        if not self._path_still_clear(obs):
            b.blocked_rescans += 1
            if b.blocked_rescans > 2:
                b.blocked_rescans = 0
                return self._enter_recover(
                    State.NAVIGATE, "invalid path: blocked after replanning", obs, None
                )
            return self._goto(State.NAVIGATE, State.SCAN, "new obstacle on the path: replan")
        waypoint = self.follower.current
        action = self.controller.command(obs.pose, waypoint)
        b.steps_since_scan += 1
        if action.kind is ActionKind.MOVE_FORWARD:
            b.blocked_rescans = 0
        return self._act(
            State.NAVIGATE,
            State.NAVIGATE,
            action,
            f"steer to waypoint {self.follower.index + 1}/{self.follower.total}",
        )

    def _path_still_clear(self, obs: Observation, *, force: bool = False) -> bool:
        """Revalidate the remaining route on the updated map, up to the approach of the door
        (the opening itself was measured by perception and its jambs are expected nearby).

        A plan that does not pass this check on the map it was made on (e.g. it starts by
        leaving an inflated region) is not revalidated; the periodic re-scan replans it.
        """
        b = self.belief
        if not force and (
            not b.notes.get("plan_checkable") or self.map.version == b.notes.get("plan_map_version")
        ):
            return True
        b.notes["plan_map_version"] = self.map.version
        door = b.door
        rest = self.follower.remaining_xy if self.follower is not None else np.zeros((0, 2))
        keep = [p for p in rest if signed_distance_past(door, p) < -0.45]
        if not keep:
            return True
        return path_is_clear(
            np.vstack([obs.pose.xy[None], np.asarray(keep)]),
            self.map,
            skip_start_m=0.5,
            margin_scale=b.margin_scale,
        )

    def _follower(self, waypoints_xy: np.ndarray, obs: Observation) -> WaypointFollower:
        return WaypointFollower(
            waypoints_xy,
            obs.pose.xy,
            FollowerConfig(reach_radius_m=self.config.planner.reach_radius_m),
            self.controller,
        )

    def _believes_past(self, obs: Observation) -> bool:
        """Past the believed threshold by the margin, plus a buffer for localization error."""
        cfg = self.config
        margin = cfg.success_margin_m + cfg.success_buffer_m
        return signed_distance_past(self.belief.door, obs.pose.xy) >= margin

    def _finish(self, state: State) -> Decision:
        return self._act(
            state,
            State.DONE,
            Action.stop(),
            f"passed the threshold by >= {self.config.success_margin_m} m "
            f"(+{self.config.success_buffer_m} m buffer): stop",
            done=True,
            claimed_success=True,
        )

    # ---- Recover ----------------------------------------------------------------------------

    def _enter_recover(
        self, state: State, reason: str, obs: Observation, last: StepResult | None
    ) -> Decision:
        b, cfg = self.belief, self.config
        b.recoveries += 1
        b.recover_reason = reason
        b.recover_stage = 0
        if b.plan is not None and reason == "collision":
            b.blocked_routes.append(route_signature(b.plan.waypoints_xy))
        if reason == "collision" and last is not None:
            heading = np.array([math.cos(obs.pose.yaw_rad), math.sin(obs.pose.yaw_rad)])
            sign = -1.0 if last.info.get("action", {}).get("kind") == "move_backward" else 1.0
            point = obs.pose.xy + sign * heading * (self.config.map.robot_radius_m + 0.05)
            self.map.mark_obstacle(point, cfg.collision_mark_radius_m)
        elif reason.startswith("invalid path"):
            b.margin_scale = max(0.2, b.margin_scale * 0.6)
        self._emit(
            {"type": "recovery", "reason": reason, "attempt": b.recoveries, "step": obs.step}
        )
        if b.recoveries > cfg.max_recoveries:
            return self._act(
                state,
                State.DONE,
                Action.stop(),
                f"giving up after {b.recoveries - 1} recoveries",
                done=True,
            )
        b.plan, self.follower = None, None
        if reason == "collision":
            backoff = cfg.recover_backoff_m * min(3, b.recoveries)
            return self._act(state, State.RECOVER, Action.backward(backoff), f"{reason}: back off")
        return self._goto(state, State.RECOVER, reason)

    def _recover(self, obs: Observation) -> Decision:
        b, cfg = self.belief, self.config
        if cfg.reasoner_in_recover:
            reply = self._ask(State.RECOVER, obs, reason=b.recover_reason, attempt=b.recoveries)
            if reply is None:
                return self._act(
                    State.RECOVER,
                    State.RECOVER,
                    Action(ActionKind.WAIT, cfg.search_turn_interval_s),
                    "waiting for the reasoner",
                )
            visible = reply.target_visible
        else:
            visible = False
        if b.door is not None and b.recoveries <= 2:
            return self._goto(
                State.RECOVER, State.SCAN, "objective kept: replan with the new obstacle"
            )
        if visible:
            return self._goto(
                State.RECOVER, State.FIND, "objective re-established: re-localize the target"
            )
        b.door = None
        b.turned_deg = 0.0
        b.notes["ask_on_arrival"] = True
        return self._goto(State.RECOVER, State.SEARCH, "target lost: search again")


def _agree(targets: list[DoorTarget], tol_m: float = 0.2) -> bool:
    if len(targets) < 2:
        return False
    a, c = targets[-1].center_xy, targets[-2].center_xy
    return bool(np.linalg.norm(a - c) < tol_m)


def _door_dict(door: DoorTarget) -> dict[str, Any]:
    return {
        "center_xy": [float(v) for v in door.center_xy],
        "normal_xy": [float(v) for v in door.normal_xy],
        "goal_xy": [float(v) for v in door.goal_xy],
        "width_m": float(door.width_m),
        "confidence": float(door.confidence),
    }
