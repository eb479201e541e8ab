"""Scan: tilt the camera down, map the floor and plan a direct or bypass route to the target
(paper: -40 deg tilt, 0.50 m safety margin)."""

from __future__ import annotations

import math

import numpy as np

from optisight.agent.base import Decision, State
from optisight.agent.belief import came_through, route_signature, signed_distance_past
from optisight.agent.handlers.core import AgentCore
from optisight.agent.handlers.navigate import path_still_clear
from optisight.agent.handlers.pursuit import door_candidates, relocalize
from optisight.agent.handlers.recover import enter_recover
from optisight.errors import PlanningError
from optisight.geometry.camera import wrap_angle
from optisight.perception.door_target import DoorTarget
from optisight.planning import Plan
from optisight.types import Action, Observation

C = State.SCAN
SQUEEZE_SCALE = 1e-3
"""The margin scale of the last plan tried: the robot radius alone is kept (see
``AgentConfig.min_margin_scale``)."""


def handle_scan(core: AgentCore, obs: Observation) -> Decision:
    """Tilt down, then plan and hand the route to Navigate."""
    b, cfg = core.belief, core.config
    if b.look_turns_left > 0 and not core.is_tilted_from(obs, 0.0):
        door_candidates(core, obs)  # remembered: the dead-end check needs another doorway
        b.look_turns_left -= 1
        turn = Action.turn(cfg.dead_end_look_turn_deg)
        return core.act(C, C, turn, "look around for other doorways before committing")
    if b.door is not None and obs.step - b.relocalized_at_step > 1:  # once per Scan visit
        b.relocalized_at_step = obs.step
        if relocalize(core, obs):
            b.unlocalized_scans = 0
        elif should_see(core, b.door, obs):
            b.unlocalized_scans += 1
            if b.unlocalized_scans >= cfg.target_lost_scans:
                b.unlocalized_scans = 0
                why = f"target lost: not re-localized in {cfg.target_lost_scans} scans"
                return enter_recover(core, C, why, obs, None)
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
    plan = plan_shrinking(core, obs.pose.xy, target)
    beyond_m = cfg.route_beyond_goal_m + cfg.success_buffer_m
    tail = [door.center_xy, door.goal_xy + beyond_m * door.normal_xy]
    plan = plan.extended(np.asarray(tail))
    if before > 0.0 and came_through(door, b.trail, cfg.through_tolerance_m):
        # through the opening already (a re-scan beyond it): on from here, not back to it
        plan = plan.ahead_of(door.normal_xy)
    if route_signature(plan.waypoints_xy, cfg.route_cell_m) in b.blocked_routes:
        raise PlanningError("the only route found is one that was already blocked")
    return plan


def plan_shrinking(core: AgentCore, start_xy: np.ndarray, goal_xy: np.ndarray) -> Plan:
    """A plan with the widest safety margin that admits one: the belief's margin scale first,
    then shrunk by ``margin_shrink`` down to ``min_margin_scale``, then a squeeze with the
    robot radius alone (see ``AgentConfig.min_margin_scale``); the scale that worked becomes
    the belief's, so the route is revalidated with it (a squeeze route is not revalidated: the
    guard before every move watches it).

    Raises:
        PlanningError: No plan even with the smallest margins.
    """
    b, cfg = core.belief, core.config
    scale = b.margin_scale
    while True:
        try:
            plan = core.planner.plan(start_xy, goal_xy, core.map, margin_scale=scale)
        except PlanningError:
            if scale > cfg.min_margin_scale:
                scale = max(cfg.min_margin_scale, scale * cfg.margin_shrink)
                continue
            squeeze = core.squeeze_planner  # raises when even the robot radius finds no route
            plan = squeeze.plan(start_xy, goal_xy, core.map, margin_scale=SQUEEZE_SCALE)
        b.margin_scale = scale  # a squeeze is for this plan only
        return plan


def should_see(core: AgentCore, door: DoorTarget, obs: Observation) -> bool:
    """Whether ``door`` lies well inside the camera's horizontal field of view, before the robot
    and within the depth sensor's reliable range (so failing to re-localize it means
    something)."""
    k, cfg = obs.intrinsics, core.config
    rel = door.center_xy - obs.pose.xy
    dist = float(np.linalg.norm(rel))
    half_fov = math.atan2(k.width / 2, k.fx) - math.radians(cfg.find_off_centre_deg) / 2
    bearing = abs(float(wrap_angle(math.atan2(rel[1], rel[0]) - obs.pose.yaw_rad)))
    before = signed_distance_past(door, obs.pose.xy) < -cfg.approach_m
    return before and bearing < half_fov and 2 * door.width_m < dist < cfg.map.max_range_m
