"""Recover: back off after a collision (marking it as an obstacle), ask the reasoner to
re-establish the objective, escalate, and never retry a blocked route unchanged."""

from __future__ import annotations

import math

import numpy as np
from scipy.cluster.hierarchy import fcluster, linkage

from optisight.agent.base import Decision, State
from optisight.agent.belief import distance_m, route_signature
from optisight.agent.handlers.core import AgentCore
from optisight.agent.handlers.dead_end import remember_dead_end
from optisight.agent.handlers.pursuit import offer_marks, pursued_from
from optisight.perception.door_target import DoorTarget
from optisight.reasoning.schema import NextAction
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
    """Mark the blocked spot just beyond the robot (ahead, or behind after a backward move).

    When the map holds no obstacle near the contact point, the robot hit something depth does
    not see (glass): a pane is marked and kept (see :func:`_mark_pane`). A pane in the
    target's doorway, or ``threshold_bumps`` collisions there (a mirror, a pane in a frame),
    make that doorway a dead end.
    """
    b, cfg = core.belief, core.config
    heading = np.array([math.cos(obs.pose.yaw_rad), math.sin(obs.pose.yaw_rad)])
    backward = last.info.get("action", {}).get("kind") == ActionKind.MOVE_BACKWARD.value
    sign = -1.0 if backward else 1.0
    contact = obs.pose.xy + sign * heading * (cfg.map.robot_radius_m + cfg.collision_mark_offset_m)
    seen = core.map.sample(core.map.occupied, _disk_points(contact, cfg.bump_seen_radius_m))
    unseen = not bool(np.any(seen))
    if unseen:
        _mark_pane(core, contact, sign * heading, obs.step)
    else:
        core.map.mark_obstacle(contact, cfg.collision_mark_radius_m)
    door = b.door
    if door is None or backward or not _in_doorway(core, door, contact):
        return
    b.threshold_hits.append(door.center_xy.copy())
    hits = sum(distance_m(xy, door.center_xy) < cfg.dead_end_radius_m for xy in b.threshold_hits)
    if unseen or hits >= cfg.threshold_bumps:
        what = "a pane depth does not see (glass)" if unseen else "something in the opening"
        reason = f"closed by {what}: {hits} collision(s) at the threshold"
        remember_dead_end(core, door, reason, obs.step)
        b.door = None


def _mark_pane(core: AgentCore, contact: np.ndarray, heading: np.ndarray, step: int) -> None:
    """Keep a pane at an unseen contact (:func:`bump_panes`). A pane in the opening of a
    doorway the agent localized before fills its frame, as a glass door does: the whole
    threshold is marked, and the doorway is remembered as a dead end (the target's own
    doorway is handled by the caller)."""
    b, cfg = core.belief, core.config
    b.bump_contacts.append((contact, heading))
    dead = cfg.dead_end_radius_m
    for door in b.candidates:
        if not _in_doorway(core, door, contact):
            continue
        across = np.array([-door.normal_xy[1], door.normal_xy[0]]) * door.width_m / 2
        if not any(distance_m((a + c) / 2, door.center_xy) < dead for a, c in b.frame_panes):
            b.frame_panes.append((door.center_xy - across, door.center_xy + across))
        is_target = b.door is not None and distance_m(b.door.center_xy, door.center_xy) < dead
        if not is_target and b.dead_end_near(door.center_xy, dead) is None:
            reason = "closed by a pane depth does not see (glass) in its frame"
            remember_dead_end(core, door, reason, step)
    b.bumps = bump_panes(
        b.bump_contacts, cfg.bump_pane_half_m, cfg.bump_join_m, cfg.map.robot_radius_m
    )
    mark_bumps(core)
    core.emit({"type": "unseen_obstacle", "step": step, "contact_xy": contact.tolist()})


def _in_doorway(core: AgentCore, door: DoorTarget, contact_xy: np.ndarray) -> bool:
    """Whether a contact point lies in ``door``'s opening (near its threshold, clear of its
    jambs by the robot radius)."""
    cfg = core.config
    offset = contact_xy - door.center_xy
    along = abs(float(np.dot(offset, door.normal_xy)))
    lateral = abs(float(door.normal_xy[0] * offset[1] - door.normal_xy[1] * offset[0]))
    return along < cfg.approach_m and lateral < door.width_m / 2 - cfg.map.robot_radius_m


def bump_panes(
    contacts: list[tuple[np.ndarray, np.ndarray]], half_m: float, join_m: float, min_spread_m: float
) -> list[tuple[np.ndarray, np.ndarray]]:
    """The flat panes that unseen contacts ``(contact_xy, heading_xy)`` imply.

    Contacts closer than ``join_m`` to one another (single linkage) lie on one pane: where they
    spread at least ``min_spread_m``, the pane is their principal line, ``half_m`` beyond the
    outer ones; otherwise each contact gets a pane across its heading, ``half_m`` to each side.
    """
    pts = np.array([c for c, _ in contacts], dtype=float).reshape(-1, 2)
    label = np.zeros(len(pts), dtype=int)
    if len(pts) >= 2:
        label = fcluster(linkage(pts, method="single"), join_m, criterion="distance")
    panes: list[tuple[np.ndarray, np.ndarray]] = []
    for lab in np.unique(label):
        idx = np.flatnonzero(label == lab)
        group = pts[idx]
        centre = group.mean(axis=0)
        spread = group[:, None, :] - group[None, :, :]
        if len(idx) >= 2 and float(np.linalg.norm(spread, axis=2).max()) >= min_spread_m:
            axis = np.linalg.svd(group - centre)[2][0]
            t = (group - centre) @ axis
            panes.append((centre + (t.min() - half_m) * axis, centre + (t.max() + half_m) * axis))
            continue
        for i in idx:
            heading = contacts[i][1]
            across = np.array([-heading[1], heading[0]]) * half_m
            panes.append((pts[i] - across, pts[i] + across))
    return panes


def mark_bumps(core: AgentCore) -> None:
    """Mark the panes depth does not see on the map (it sees through them, so they are
    re-marked after every frame). A pane that fills a doorway's frame is a wall, with the wall
    margin; a pane known only from contacts is structure, with the furniture margin: where it
    ends beyond the contacts is unknown, so the robot gives its ends the berth it gives
    furniture, whose outline depth measures, rather than the small margin of a measured wall."""
    b, step_m = core.belief, core.map.resolution_m
    for panes, wall in ((b.bumps, False), (b.frame_panes, True)):
        for a, c in panes:
            n = max(2, int(np.ceil(float(np.linalg.norm(c - a)) / step_m)) + 1)
            for t in np.linspace(0.0, 1.0, n):
                core.map.mark_obstacle(a + t * (c - a), step_m / 2, structure=True, wall=wall)


def _disk_points(centre: np.ndarray, radius_m: float, n: int = 5) -> np.ndarray:
    """A grid of points covering a disk (for sampling map cells around a point)."""
    g = np.linspace(-radius_m, radius_m, n)
    pts = np.stack(np.meshgrid(g, g), axis=-1).reshape(-1, 2)
    return centre + pts[np.linalg.norm(pts, axis=1) <= radius_m + 1e-9]


def handle_recover(core: AgentCore, obs: Observation) -> Decision:
    """Re-establish the objective from the reasoner's reply: pursue the candidate it chose,
    keep and replan the target, re-localize it, turn the way it says, or search again."""
    b, cfg = core.belief, core.config
    reply = None
    if cfg.reasoner_in_recover:
        if b.reasoner_ticket is None:
            b.offer = offer_marks(core, obs) if cfg.search_marks else None
            b.offer_obs = obs
        marks = b.offer.marks if b.offer is not None else ()
        reply = core.ask(R, obs, marks, reason=b.recover_reason, attempt=b.recoveries)
        if reply is None:
            wait = Action(ActionKind.WAIT, cfg.search_turn_interval_s)
            return core.act(R, R, wait, "waiting for the reasoner")
    if b.recover_reason.startswith("target lost"):
        b.door = None
    chosen = pursued_from(core, obs, reply) if reply is not None else None
    door = b.door
    far_m = (
        math.inf if door is None or chosen is None else distance_m(chosen.center_xy, door.center_xy)
    )
    if chosen is not None and far_m > cfg.pursue_radius_m:
        b.door, b.pursued = None, chosen
        b.reset_find()
        return core.goto(R, State.FIND, "reasoner chose another candidate: localize it")
    if door is not None and b.recoveries <= cfg.keep_target_recoveries:
        return core.goto(R, State.SCAN, "objective kept: replan with the new obstacle")
    if reply is not None and reply.target_visible:
        b.pursued = chosen
        b.reset_find()
        return core.goto(R, State.FIND, "objective re-established: re-localize the target")
    b.door = None
    b.turned_deg = 0.0
    b.ask_on_arrival = True
    if reply is not None and reply.next_action in (NextAction.TURN_LEFT, NextAction.TURN_RIGHT):
        sign = 1.0 if reply.next_action is NextAction.TURN_LEFT else -1.0
        turn = Action.turn(sign * cfg.reasoner_turn_deg)
        b.pending.append((turn, f"reasoner: {reply.reasoning}"))
    return core.goto(R, State.SEARCH, "target lost: search again")
