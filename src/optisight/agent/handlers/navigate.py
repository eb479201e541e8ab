"""Navigate: follow the waypoints with proportional steering, re-scan periodically, and stop
once the robot believes it is past the threshold (paper: re-scan every 15 control steps)."""

from __future__ import annotations

import math

import numpy as np

from optisight.agent.base import Decision, State
from optisight.agent.belief import came_through, distance_m, signed_distance_past
from optisight.agent.handlers.core import AgentCore
from optisight.agent.handlers.dead_end import check_beyond, drop_dead_end
from optisight.agent.handlers.recover import enter_recover
from optisight.geometry.camera import bearing_in_base
from optisight.perception.door_target import DoorTarget
from optisight.planning import path_is_clear
from optisight.types import Action, ActionKind, Observation

N = State.NAVIGATE


def handle_navigate(core: AgentCore, obs: Observation) -> Decision:
    """One control step toward the current waypoint (or a transition to Scan / Recover)."""
    b, cfg = core.belief, core.config
    door = b.door
    if door is None or core.follower is None:
        return core.goto(N, State.SEARCH, "no target or plan")
    if core.believes_past(door, obs):
        return core.claim(N, obs)
    if b.steps_since_scan >= cfg.rescan_every_steps:
        return core.goto(N, State.SCAN, f"periodic re-scan after {b.steps_since_scan} steps")
    core.follower.advance(obs.pose)
    if core.follower.done:
        # Waypoints exhausted but not yet past: push on along the door normal.
        goal = door.goal_xy + cfg.push_on_m * door.normal_xy
        core.follower = core.new_follower(np.asarray([goal]), obs)
    if not path_still_clear(core, obs):
        if _count_block(core, obs):
            return enter_recover(core, N, "invalid path: blocked after replanning", obs, None)
        return core.goto(N, State.SCAN, "new obstacle on the path: replan")
    follower = core.follower
    action = core.controller.command(obs.pose, follower.current)
    if action.kind is ActionKind.MOVE_FORWARD and follower.current is not None:
        safe = core.safe_forward_m(obs, action.amount)  # the move, shortened to what the map allows
        if safe < min(action.amount, core.map.resolution_m):
            # not even a cell: face the waypoint exactly once, then replan or check beyond
            bearing = math.degrees(float(bearing_in_base(obs.pose, follower.current)))
            if abs(bearing) < 1.0 or b.guard_turn_step == obs.step - 1:
                return blocked_ahead(core, obs, door)
            b.guard_turn_step = obs.step
            return core.act(N, N, Action.turn(bearing), "blocked ahead: face the waypoint exactly")
        action = Action.forward(safe)
    b.steps_since_scan += 1
    if action.kind is ActionKind.MOVE_FORWARD:
        note_progress(core, obs)
    reason = f"steer to waypoint {follower.index + 1}/{follower.total}"
    return core.act(N, N, action, reason)


def _count_block(core: AgentCore, obs: Observation) -> bool:
    """Count a re-scan for an obstacle on the path; True (and the count restarts) once there
    were more than ``max_blocked_rescans`` without progress (see ``block_progress_m``)."""
    b = core.belief
    b.blocked_rescans += 1
    b.blocked_xy = obs.pose.xy.copy()
    if b.blocked_rescans <= core.config.max_blocked_rescans:
        return False
    b.blocked_rescans, b.blocked_xy = 0, None
    return True


def note_progress(core: AgentCore, obs: Observation) -> None:
    """A forward move from ``obs``: the block count restarts once the robot is farther than
    ``block_progress_m`` from where the guard last stopped it."""
    b = core.belief
    if b.blocked_xy is not None and distance_m(obs.pose.xy, b.blocked_xy) > (
        core.config.block_progress_m
    ):
        b.blocked_rescans, b.blocked_xy = 0, None


def blocked_ahead(core: AgentCore, obs: Observation, door: DoorTarget) -> Decision:
    """The next move would touch something on the map: past a threshold the robot came
    through, the space beyond is checked for a dead end (a shallow closet's back wall); otherwise
    the route is replanned, and Recover is entered when replanning keeps leading into it."""
    b, cfg = core.belief, core.config
    core.emit({"type": "guard", "step": obs.step, "state": N.value})
    if signed_distance_past(door, obs.pose.xy) > 0.0 and came_through(
        door, b.trail, cfg.through_tolerance_m
    ):
        checked = check_beyond(core, N, obs)
        if checked is not None:
            return checked
    if _count_door_block(core, obs, door) > cfg.max_door_blocks:
        reason = f"the robot's map leaves no way through it ({cfg.max_door_blocks} stops there)"
        return drop_dead_end(core, N, obs, door, reason)
    if _count_block(core, obs):
        reason = "invalid path: a mapped obstacle ahead after replanning"
        return enter_recover(core, N, reason, obs, None)
    back = core.safe_forward_m(obs, cfg.recover_backoff_m, backward=True)
    if back >= core.map.resolution_m:  # room behind: replan from where the margins allow
        why = "a mapped obstacle right ahead: back off and replan"
        return core.act(N, State.SCAN, Action.backward(back), why)
    return core.goto(N, State.SCAN, "a mapped obstacle right ahead: replan")


def _count_door_block(core: AgentCore, obs: Observation, door: DoorTarget) -> int:
    """Count a guard stop at ``door``'s threshold; returns the count for this doorway (0 when
    the robot stopped elsewhere). A re-localized target within the dead-end radius of the
    doorway counted at is the same doorway."""
    b, cfg = core.belief, core.config
    near = cfg.approach_m + 2.0 * core.map.config.robot_radius_m
    if distance_m(obs.pose.xy, door.center_xy) > near:
        return 0
    same = b.door_blocks_xy is not None and (
        distance_m(b.door_blocks_xy, door.center_xy) < cfg.dead_end_radius_m
    )
    b.door_blocks = b.door_blocks + 1 if same else 1
    b.door_blocks_xy = door.center_xy.copy()
    return b.door_blocks


def path_still_clear(core: AgentCore, obs: Observation, *, force: bool = False) -> bool:
    """Revalidate the remaining route on the updated map, up to the approach of the door
    (the opening itself was measured by perception and its jambs are expected nearby).

    A plan that does not pass this check on the map it was made on (e.g. it starts by
    leaving an inflated region) is not revalidated; the periodic re-scan replans it.
    """
    b, cfg = core.belief, core.config
    if not force and (not b.plan_checkable or core.map.version == b.plan_map_version):
        return True
    b.plan_map_version = core.map.version
    door = b.door
    if door is None:
        return True
    rest = core.follower.remaining_xy if core.follower is not None else np.zeros((0, 2))
    keep = [p for p in rest if signed_distance_past(door, p) < -cfg.path_check_before_m]
    if not keep:
        return True
    return path_is_clear(
        np.vstack([obs.pose.xy[None], np.asarray(keep)]),
        core.map,
        skip_start_m=cfg.path_check_skip_m,
        margin_scale=b.margin_scale,
    )
