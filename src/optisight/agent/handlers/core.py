"""What every state handler shares: the agent's parts and belief, and its small I/O.

I/O means asking the reasoner (:meth:`AgentCore.ask`), detecting with the grounder
(:meth:`AgentCore.detect`) and emitting trace events; decisions are made with
:meth:`AgentCore.act` / :meth:`AgentCore.goto`, which also move the belief to the next state.
"""

from __future__ import annotations

import dataclasses
import time
from typing import Any

import numpy as np

from optisight.agent.base import Decision, EventSink, State
from optisight.agent.belief import Belief, came_through, signed_distance_past
from optisight.agent.config import AgentConfig
from optisight.errors import OptiSightError
from optisight.mapping import ObstacleMap
from optisight.mapping.layers import grow_square
from optisight.mapping.obstacle_map import ClearanceKind
from optisight.perception.base import Grounder
from optisight.perception.door_target import DoorTarget
from optisight.perception.fusion import FusionConfig
from optisight.perception.localization import LocalizationConfig, localize_door
from optisight.planning import (
    FollowerConfig,
    ProportionalController,
    WaypointFollower,
    WaypointPlanner,
)
from optisight.reasoning.async_reasoner import AsyncReasoner
from optisight.reasoning.base import Reasoner, ReasonerContext
from optisight.reasoning.schema import Reply
from optisight.types import Action, ActionKind, Detection, Mark, Observation


def _discard(event: dict[str, Any]) -> None:
    return None


class AgentCore:
    """The FSM's parts (injected roles, map, planner, controller) and its episode memory.

    Args:
        grounder: Finds the doorway (and obstacles) in images.
        reasoner: The VLM role, asked only at decision points (Search and Recover).
        config: All constants.
    """

    def __init__(self, grounder: Grounder, reasoner: Reasoner, config: AgentConfig) -> None:
        self.grounder = grounder
        self.reasoner = reasoner
        self.config = config
        self.async_reasoner = AsyncReasoner(reasoner, blocking=not config.async_reasoning)
        self.planner = WaypointPlanner(config.planner)
        self.squeeze_planner = WaypointPlanner(dataclasses.replace(config.planner, guard_cells=0))
        self.controller = ProportionalController(config.controller)
        self.localization = LocalizationConfig(goal_offset_m=config.goal_offset_m)
        self.fusion = FusionConfig(goal_offset_m=config.goal_offset_m)
        self.emit: EventSink = _discard
        self.belief = Belief()
        self.map = ObstacleMap(config.map)
        self.follower: WaypointFollower | None = None
        self.explore_follower: WaypointFollower | None = None
        self.instruction = config.goal
        self.last_detections: list[Detection] = []
        self.last_detections_step = -1

    def start(self, instruction: str, emit: EventSink) -> None:
        """Forget the last episode: a new belief, an empty map, no route."""
        self.emit = emit
        self.instruction = instruction or self.config.goal
        self.belief = Belief()
        self.map = ObstacleMap(self.config.map)
        self.follower = None
        self.explore_follower = None

    # ---- decisions --------------------------------------------------------------------------

    def act(
        self,
        state: State,
        next_state: State,
        action: Action | None,
        reason: str,
        **kw: Any,
    ) -> Decision:
        """A decision by ``state``; the belief moves to ``next_state``."""
        self.belief.state = next_state
        if action is not None:
            self.belief.last_actions.append(f"{action} ({state.value})")
        return Decision(action, state, next_state, reason, **kw)

    def goto(self, state: State, next_state: State, reason: str, **data: Any) -> Decision:
        """An internal transition (no action) with trace ``data``."""
        return self.act(state, next_state, None, reason, data=data)

    def is_tilted_from(self, obs: Observation, tilt_rad: float) -> bool:
        """Whether the camera is away from ``tilt_rad`` by more than the tolerance."""
        return abs(obs.camera_tilt_rad - tilt_rad) > self.config.tilt_tolerance_rad

    # ---- I/O --------------------------------------------------------------------------------

    def context(
        self, state: State, obs: Observation, marks: tuple[Mark, ...] = (), **hints: Any
    ) -> ReasonerContext:
        """What the reasoner is told besides the image (and the marks drawn on it)."""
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
            marks=marks,
        )

    def ask(
        self, state: State, obs: Observation, marks: tuple[Mark, ...] = (), **hints: Any
    ) -> Reply | None:
        """Ask the reasoner (with ``marks`` drawn on the image); returns the reply, or None
        while an async request is in flight."""
        b = self.belief
        if b.reasoner_ticket is None:
            ctx = self.context(state, obs, marks, **hints)
            b.reasoner_ticket = self.async_reasoner.submit(state.value, obs, ctx)
            b.request_yaw_rad, b.request_step = obs.pose.yaw_rad, obs.step
            self.emit(
                {
                    "type": "reasoner_request",
                    "state": state.value,
                    "step": obs.step,
                    "marks": [m.to_dict() for m in marks],
                    **hints,
                }
            )
        reply = self.async_reasoner.poll()
        if reply is None:
            return None
        b.reasoner_ticket = None
        b.last_reasoning = reply.reasoning
        requested = obs.step if b.request_step is None else b.request_step
        self.emit(
            {
                "type": "reasoner_reply",
                "state": state.value,
                "step": obs.step,
                "actions_meanwhile": obs.step - requested,
                **reply.to_dict(),
            }
        )
        return reply

    def detect(
        self, obs: Observation, prompts: tuple[str, ...], *, candidates: bool = False
    ) -> list[Detection]:
        """The grounder's detections (none if it fails; the failure is traced).

        With ``candidates``, a grounder that proposes its own rejected candidates (closet
        doors, windows: ``detect_candidates``) is asked for those too, instead of ``prompts``.
        """
        t0 = time.perf_counter()
        propose = getattr(self.grounder, "detect_candidates", None) if candidates else None
        try:
            dets = list(propose(obs) if callable(propose) else self.grounder.detect(obs, prompts))
            # A fallback grounder answers for a failed primary; the failure is still recorded.
            error = getattr(self.grounder, "last_error", None)
        except OptiSightError as exc:
            dets, error = [], f"{type(exc).__name__}: {exc}"
        self.last_detections, self.last_detections_step = dets, obs.step
        self.emit(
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

    # ---- shared by Scan and Navigate --------------------------------------------------------

    def new_follower(self, waypoints_xy: np.ndarray, obs: Observation) -> WaypointFollower:
        """A follower of ``waypoints_xy`` (world) from the current pose."""
        return WaypointFollower(
            waypoints_xy,
            obs.pose.xy,
            FollowerConfig(reach_radius_m=self.config.planner.reach_radius_m),
            self.controller,
        )

    def localize(self, det: Detection, obs: Observation) -> DoorTarget | None:
        """The 3D target of ``det`` (see :func:`localize_door`), its normal pointing away
        from the episode's start: a doorway seen from its far side (the robot went through it
        on the way to another one) still leads out of the start room the same way."""
        target = localize_door(det, obs, self.localization)
        start = self.belief.start_xy
        if target is None or start is None or signed_distance_past(target, start) <= 0.0:
            return target
        return target.reversed()

    def forward_blocked(self, obs: Observation, action: Action) -> bool:
        """Whether ``action``, a forward move, would bring the robot's footprint onto an occupied
        cell of its own map (see :meth:`safe_forward_m`)."""
        if action.kind is not ActionKind.MOVE_FORWARD or action.amount <= 0.0:
            return False
        return self.safe_forward_m(obs, action.amount) < action.amount

    def safe_forward_m(self, obs: Observation, amount_m: float, *, backward: bool = False) -> float:
        """How far (up to ``amount_m``) the robot can drive straight ahead (or back, with
        ``backward``) before its footprint comes closer to an occupied cell of its own map than
        the robot radius, and closer than it already is: the last guard before a collision
        with anything the map shows.

        Clearance is measured between cell centres, and the surface that put a cell on the
        map can lie up to half its diagonal nearer: furniture is kept that much farther
        (``ObstacleMapConfig.furniture_floor_m``, which the planner's keep-out also keeps).
        Walls are not: the planner's wall margin is about one cell diagonal, and a doorway the
        robot passes off-centre would stop it at the jamb."""
        m = self.map
        step = m.resolution_m / 2
        dist = np.append(np.arange(step, amount_m, step), amount_m)
        heading = np.array([np.cos(obs.pose.yaw_rad), np.sin(obs.pose.yaw_rad)])
        heading = -heading if backward else heading
        pts = np.vstack([obs.pose.xy, obs.pose.xy + dist[:, None] * heading])
        radius = m.config.robot_radius_m
        closer = np.zeros(len(dist), dtype=bool)
        needs: tuple[tuple[ClearanceKind, float], ...] = (
            ("furniture", m.config.furniture_floor_m),
            ("wall", radius),
        )
        for kind, need in needs:
            clear = m.sample(m.clearance_m(kind), pts, outside=np.inf)
            closer |= (clear[1:] < need) & (clear[1:] < clear[0] - 1e-3)
        bad = np.flatnonzero(closer)
        if bad.size == 0:
            return float(amount_m)
        return float(dist[bad[0] - 1]) if bad[0] > 0 else 0.0

    def unseen_ahead(self, obs: Observation, amount_m: float) -> bool:
        """Whether any floor cell the footprint would sweep moving ``amount_m`` straight ahead
        (from its front edge on, a footprint wide) was never observed by the map, nor a cell
        next to it (the depth stride leaves single cells unobserved among seen floor)."""
        m, radius = self.map, self.config.map.robot_radius_m
        seen = grow_square(~m.unknown, 1)
        step = m.resolution_m / 2
        ahead = np.arange(radius, radius + amount_m + 1e-9, step)
        side = np.arange(-radius, radius + 1e-9, step)
        c, s = float(np.cos(obs.pose.yaw_rad)), float(np.sin(obs.pose.yaw_rad))
        a, lat = (g.ravel() for g in np.meshgrid(ahead, side))
        pts = obs.pose.xy + np.stack([a * c - lat * s, a * s + lat * c], axis=1)
        return not bool(np.all(m.sample(seen, pts, outside=False)))

    @property
    def vlm_protocol(self) -> bool:
        """Whether the reasoner is asked as a VLM is: on the paper's schedule, its judgment of
        the views above perception's candidates. True for a VLM and for the bounds that stand
        for one (the ``oracle`` and ``random`` reasoners); the heuristic, which judges
        perception's own candidates, is asked when perception flags one."""
        r = self.reasoner
        return bool(r.uses_vlm or getattr(r, "stands_for_vlm", False))

    def believes_past(self, door: DoorTarget, obs: Observation) -> bool:
        """Past ``door``'s threshold by the margin, plus a buffer for localization error, having
        come through its opening (see :func:`came_through`)."""
        cfg = self.config
        margin = cfg.success_margin_m + cfg.success_buffer_m
        if signed_distance_past(door, obs.pose.xy) < margin:
            return False
        return came_through(door, self.belief.trail, cfg.through_tolerance_m)

    def claim(self, state: State, obs: Observation) -> Decision:
        """Past the target's threshold: claim success, unless the space beyond is a dead end
        (see :func:`optisight.agent.handlers.dead_end.check_beyond`)."""
        from optisight.agent.handlers.dead_end import check_beyond

        return check_beyond(self, state, obs) or self.finish(state)

    def finish(self, state: State) -> Decision:
        """Stop, claiming success."""
        return self.act(
            state,
            State.DONE,
            Action.stop(),
            f"passed the threshold by >= {self.config.success_margin_m} m "
            f"(+{self.config.success_buffer_m} m buffer): stop",
            done=True,
            claimed_success=True,
        )
