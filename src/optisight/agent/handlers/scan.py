"""Scan: tilt the camera down, map the floor and plan a direct or bypass route to the target
(paper: -40 deg tilt, 0.50 m safety margin)."""

from __future__ import annotations

import math

import numpy as np

from optisight.agent.base import Decision, State
from optisight.agent.belief import route_signature, signed_distance_past
from optisight.agent.handlers.core import AgentCore
from optisight.agent.handlers.navigate import path_still_clear
from optisight.agent.handlers.recover import enter_recover
from optisight.errors import PlanningError
from optisight.perception.door_target import DoorTarget
from optisight.planning import Plan
from optisight.types import Action, Observation

C = State.SCAN


def handle_scan(core: AgentCore, obs: Observation) -> Decision:
    """Tilt down, then plan and hand the route to Navigate."""
    b, cfg = core.belief, core.config
    if core.is_tilted_from(obs, math.radians(cfg.scan_tilt_deg)):
        return core.act(C, C, Action.tilt(cfg.scan_tilt_deg), "tilt down to scan the floor")
    door = b.door
    if door is None:
        return core.goto(C, State.SEARCH, "no target to plan for")
    if core.believes_past(door, obs):
        return core.claim(C, obs)
    try:
        plan = plan_route(core, door, obs)
    except PlanningError as exc:
        return enter_recover(core, C, f"invalid path: {exc}", obs, None)
    b.plan = plan
    core.follower = core.new_follower(plan.waypoints_xy, obs)
    b.steps_since_scan = 0
    b.plan_checkable = path_still_clear(core, obs, force=True)
    core.emit({"type": "plan", "step": obs.step, **plan.to_dict()})
    if plan.kind == "direct":
        b.pending.append((Action.tilt(0.0), "path is direct: restore the camera"))
        return core.goto(C, State.NAVIGATE, "direct path to the target")
    return core.goto(C, State.NAVIGATE, "bypass around obstacles; camera stays down")


def plan_route(core: AgentCore, door: DoorTarget, obs: Observation) -> Plan:
    """A route to the threshold (through its approach unless the robot is on the door's axis
    already), extended through the opening to beyond the goal.

    Raises:
        PlanningError: No route, or only one that already ended in a collision.
    """
    b, cfg = core.belief, core.config
    approach = door.center_xy - cfg.approach_m * door.normal_xy
    before = signed_distance_past(door, obs.pose.xy)
    offset = obs.pose.xy - door.center_xy
    lateral = float(door.normal_xy[0] * offset[1] - door.normal_xy[1] * offset[0])
    half_clear_m = max(cfg.near_axis_min_m, door.width_m / 2 - cfg.near_axis_jamb_m)
    near_axis = before > -cfg.near_axis_depth_m and abs(lateral) < half_clear_m
    target = door.center_xy if near_axis else approach
    plan = core.planner.plan(obs.pose.xy, target, core.map, margin_scale=b.margin_scale)
    beyond_m = cfg.route_beyond_goal_m + cfg.success_buffer_m
    tail = [door.center_xy, door.goal_xy + beyond_m * door.normal_xy]
    plan = plan.extended(np.asarray(tail))
    if route_signature(plan.waypoints_xy, cfg.route_cell_m) in b.blocked_routes:
        raise PlanningError("the only route found is one that was already blocked")
    return plan
