"""Recover: back off after a collision (marking it as an obstacle), ask the reasoner to
re-establish the objective, escalate, and never retry a blocked route unchanged."""

from __future__ import annotations

import math

import numpy as np

from optisight.agent.base import Decision, State
from optisight.agent.belief import route_signature
from optisight.agent.handlers.core import AgentCore
from optisight.types import Action, ActionKind, Observation, StepResult

R = State.RECOVER


def enter_recover(
    core: AgentCore, state: State, reason: str, obs: Observation, last: StepResult | None
) -> Decision:
    """Leave ``state`` for Recover because of ``reason`` (``"collision"`` or
    ``"invalid path: ..."``), or give up after ``max_recoveries``."""
    b, cfg = core.belief, core.config
    b.recoveries += 1
    b.recover_reason = reason
    collision = reason == "collision"
    if b.plan is not None and collision:
        b.blocked_routes.append(route_signature(b.plan.waypoints_xy, cfg.route_cell_m))
    if collision and last is not None:
        _mark_collision(core, obs, last)
    elif reason.startswith("invalid path"):
        b.margin_scale = max(cfg.min_margin_scale, b.margin_scale * cfg.margin_shrink)
    core.emit({"type": "recovery", "reason": reason, "attempt": b.recoveries, "step": obs.step})
    if b.recoveries > cfg.max_recoveries:
        why = f"giving up after {b.recoveries - 1} recoveries"
        return core.act(state, State.DONE, Action.stop(), why, done=True)
    b.plan, core.follower, core.explore_follower = None, None, None
    if collision:
        backoff = cfg.recover_backoff_m * min(cfg.max_backoff_multiple, b.recoveries)
        return core.act(state, R, Action.backward(backoff), f"{reason}: back off")
    return core.goto(state, R, reason)


def _mark_collision(core: AgentCore, obs: Observation, last: StepResult) -> None:
    """Mark the blocked spot just beyond the robot (ahead, or behind after a backward move)."""
    cfg = core.config
    heading = np.array([math.cos(obs.pose.yaw_rad), math.sin(obs.pose.yaw_rad)])
    backward = last.info.get("action", {}).get("kind") == ActionKind.MOVE_BACKWARD.value
    sign = -1.0 if backward else 1.0
    reach_m = cfg.map.robot_radius_m + cfg.collision_mark_offset_m
    core.map.mark_obstacle(obs.pose.xy + sign * heading * reach_m, cfg.collision_mark_radius_m)


def handle_recover(core: AgentCore, obs: Observation) -> Decision:
    """Re-establish the objective: keep and replan, re-localize, or search again."""
    b, cfg = core.belief, core.config
    visible = False
    if cfg.reasoner_in_recover:
        reply = core.ask(R, obs, reason=b.recover_reason, attempt=b.recoveries)
        if reply is None:
            wait = Action(ActionKind.WAIT, cfg.search_turn_interval_s)
            return core.act(R, R, wait, "waiting for the reasoner")
        visible = reply.target_visible
    if b.door is not None and b.recoveries <= cfg.keep_target_recoveries:
        return core.goto(R, State.SCAN, "objective kept: replan with the new obstacle")
    if visible:
        return core.goto(R, State.FIND, "objective re-established: re-localize the target")
    b.door = None
    b.turned_deg = 0.0
    b.ask_on_arrival = True
    return core.goto(R, State.SEARCH, "target lost: search again")
