"""Search: sweep in small turns and ask the reasoner at decision points; explore after a full
turn (paper: 9 x 10 deg between decision points; exploration is beyond the paper)."""

from __future__ import annotations

import math

import numpy as np

from optisight.agent.base import Decision, State
from optisight.agent.belief import distance_m
from optisight.agent.handlers.core import AgentCore
from optisight.agent.handlers.dead_end import fallback_dead_end
from optisight.agent.handlers.explore import queue_leg, start_frontier_leg, step_frontier_leg
from optisight.agent.handlers.pursuit import door_candidates, pursued_from
from optisight.geometry.camera import wrap_angle
from optisight.reasoning.schema import NextAction, Reply
from optisight.types import Action, ActionKind, Observation

S = State.SEARCH


def handle_search(core: AgentCore, obs: Observation) -> Decision:
    """Level the camera, sweep between decision points, and follow the reasoner's reply."""
    b, cfg = core.belief, core.config
    if core.is_tilted_from(obs, 0.0) and b.reasoner_ticket is None:
        return core.act(S, S, Action.tilt(0.0), "level the camera to search")
    if b.reasoner_ticket is None and not at_decision_point(core, obs):
        leg = step_frontier_leg(core, obs)
        if leg is not None:
            return leg
        if b.sweep_turns_left > 0:
            return sweep_turn(core)
        if b.turned_deg >= cfg.explore_after_deg:
            return after_full_turn(core, obs)
        b.sweep_turns_left = cfg.search_turns_per_sweep
        return sweep_turn(core)
    core.explore_follower = None  # a decision point ends an exploration leg
    if b.reasoner_ticket is None:
        b.asked_views.append((obs.pose.x_m, obs.pose.y_m, obs.pose.yaw_rad))
        if not cfg.search_marks:
            b.offer = None
        elif b.offer_obs is None or b.offer_obs.step != obs.step:
            door_candidates(core, obs)
    marks = b.offer.marks if b.offer is not None else ()
    reply = core.ask(S, obs, marks, turned_deg=round(b.turned_deg))
    if reply is None:  # asynchronous: keep scanning while the reasoner thinks
        if b.sweep_turns_left > 0:
            return sweep_turn(core)
        wait = Action(ActionKind.WAIT, cfg.search_turn_interval_s)
        return core.act(S, S, wait, "waiting for the reasoner")
    return _follow_reply(core, obs, reply)


def _follow_reply(core: AgentCore, obs: Observation, reply: Reply) -> Decision:
    b, cfg = core.belief, core.config
    if reply.target_visible or reply.next_action is NextAction.APPROACH_TARGET:
        asked_yaw = obs.pose.yaw_rad if b.request_yaw_rad is None else b.request_yaw_rad
        back = wrap_angle(asked_yaw - obs.pose.yaw_rad)
        b.sweep_turns_left = 0
        b.reset_find()
        b.pursued = pursued_from(core, obs, reply)
        if abs(math.degrees(back)) > 1.0:  # the reply is about an earlier view
            b.pending.append((Action.turn(math.degrees(back)), "turn back to the view"))
        mark = f"mark {reply.mark}" if reply.mark is not None else "no mark"
        return core.goto(S, State.FIND, f"reasoner: target visible, {mark} ({reply.reasoning})")
    if b.turned_deg >= cfg.explore_after_deg:
        return after_full_turn(core, obs)
    if reply.next_action in (NextAction.TURN_LEFT, NextAction.TURN_RIGHT):
        sign = 1.0 if reply.next_action is NextAction.TURN_LEFT else -1.0
        b.turned_deg += cfg.reasoner_turn_deg
        turn = Action.turn(sign * cfg.reasoner_turn_deg)
        return core.act(S, S, turn, f"reasoner: {reply.reasoning}")
    if reply.next_action is NextAction.TURN_BACK:
        step_deg = cfg.turn_back_deg / cfg.turn_back_turns
        b.turned_deg += cfg.turn_back_deg
        b.pending.extend(
            (Action.turn(step_deg), "turning back") for _ in range(cfg.turn_back_turns - 1)
        )
        return core.act(S, S, Action.turn(step_deg), "turning back")
    if reply.next_action is NextAction.GO_AHEAD and free_ahead_m(core, obs) > (
        cfg.go_ahead_min_free_m
    ):
        move = Action.forward(cfg.explore_step_m)
        return core.act(S, S, move, f"reasoner: {reply.reasoning}")
    # scan_around, stop (not allowed inside the room), parse failures and errors: sweep.
    return _sweep_on(core)


def _sweep_on(core: AgentCore) -> Decision:
    """Go on sweeping (a new sweep when the current one is done)."""
    b = core.belief
    if b.sweep_turns_left <= 0:
        b.sweep_turns_left = core.config.search_turns_per_sweep
    return sweep_turn(core)


def after_full_turn(core: AgentCore, obs: Observation) -> Decision:
    """A full turn without a target: pursue a remembered doorway, or explore."""
    return revisit_candidate(core, obs) or explore(core, obs)


def revisit_candidate(core: AgentCore, obs: Observation) -> Decision | None:
    """Face the nearest remembered doorway that is neither a known dead end nor already tried,
    and localize it again (Find). Not when the reasoner is asked as a VLM is
    (``AgentCore.vlm_protocol``): perception's candidates are the heuristic's own evidence, but
    they do not override what a VLM judged of the same views."""
    b, cfg = core.belief, core.config
    if core.vlm_protocol:
        return None
    best, best_d = None, math.inf
    for c in b.candidates:
        if b.dead_end_near(c.center_xy, cfg.dead_end_radius_m, obs.pose.xy) is not None:
            continue
        if any(distance_m(c.center_xy, t) < cfg.pursue_radius_m for t in b.tried):
            continue
        d = distance_m(c.center_xy, obs.pose.xy)
        if d < best_d:
            best, best_d = c, d
    if best is None:
        return None
    b.tried.append(best.center_xy.copy())
    b.pursued, b.turned_deg, b.sweep_turns_left = best, 0.0, 0
    b.reset_find()
    rel = best.center_xy - obs.pose.xy
    turn = math.degrees(wrap_angle(math.atan2(rel[1], rel[0]) - obs.pose.yaw_rad))
    b.pending.append((Action.turn(turn), "face the remembered doorway"))
    return core.goto(S, State.FIND, f"revisit a remembered doorway {best_d:.1f} m away")


def sweep_turn(core: AgentCore) -> Decision:
    """One rotation of the scan sweep (``explore_sweep_deg`` after an exploration leg when the
    reasoner is not asked as a VLM)."""
    b, cfg = core.belief, core.config
    b.sweep_turns_left -= 1
    step_deg = cfg.search_turn_deg
    if b.explore_legs > 0 and not core.vlm_protocol:  # no VLM decision points to keep
        step_deg = max(step_deg, cfg.explore_sweep_deg)
    b.turned_deg += step_deg
    sign = 1.0 if cfg.search_left_first else -1.0
    done = cfg.search_turns_per_sweep - b.sweep_turns_left
    turn = Action.turn(sign * step_deg)
    return core.act(S, S, turn, f"scan sweep: {done}/{cfg.search_turns_per_sweep}")


def explore(core: AgentCore, obs: Observation) -> Decision:
    """After a full turn without the target: head for open, least visited space.

    Each of ``explore_headings`` headings is scored by the free distance along it on the
    depth-built map (unknown counts as free, capped at ``explore_free_max_m``) minus a penalty
    for the visits of the cell along it. Bounded by ``max_explore_legs``.
    """
    b, cfg = core.belief, core.config
    if b.explore_legs >= cfg.max_explore_legs:
        door = fallback_dead_end(core)
        if door is not None:  # nothing else left: the largest enclosed space it is
            b.door, b.plan = door, None
            why = f"no other exit after {b.explore_legs} legs: back to the largest dead end"
            return core.goto(S, State.SCAN, why)
        reason = f"no exit found after {b.explore_legs} exploration legs"
        return core.act(S, State.DONE, Action.stop(), reason, done=True)
    b.explore_legs += 1
    b.turned_deg = 0.0
    if cfg.explore_frontiers and start_frontier_leg(core, obs):
        leg = step_frontier_leg(core, obs)
        if leg is not None:
            return leg
    best, best_score, best_free = obs.pose.yaw_rad, -math.inf, 0.0
    spacing_deg = 360.0 / cfg.explore_headings
    for k in range(cfg.explore_headings):
        heading = obs.pose.yaw_rad + math.radians(spacing_deg * k)
        free = float(core.map.free_distance_m(obs.pose.xy, heading, max_m=cfg.explore_free_max_m))
        along = min(free, cfg.explore_probe_m)
        probe = obs.pose.xy + along * np.array([math.cos(heading), math.sin(heading)])
        score = free - cfg.explore_visit_penalty_m * b.visits_near(probe, cfg.visit_cell_m)
        if score > best_score:
            best, best_score, best_free = heading, score, free
    turn = math.degrees(wrap_angle(best - obs.pose.yaw_rad))
    core.emit({"type": "explore", "heading_rad": best, "score": best_score, "leg": b.explore_legs})
    queue_leg(core, best_free, "exploring", at_least=1)
    reason = f"explore toward open, unvisited space (score {best_score:.1f})"
    return core.act(S, S, Action.turn(turn), reason)


def at_decision_point(core: AgentCore, obs: Observation) -> bool:
    """Whether Search should ask the reasoner about the current view.

    Decision points: the first view of the episode and the first view after Recover gave
    up the target; the end of every sweep when ``search_ask_every_sweep`` (the paper's
    schedule); and any view in which the grounder flags a door candidate the reasoner has
    not judged yet (it then confirms or rejects it: a closet door, a painting, a mirror
    image). Exploration legs and sweeps in between run without requests.
    """
    b, cfg = core.belief, core.config
    if not b.asked_views:
        return True
    ask_on_arrival, b.ask_on_arrival = b.ask_on_arrival, False
    if ask_on_arrival and novel_view(core, obs, math.inf):
        return True
    every_sweep = cfg.search_ask_every_sweep
    if every_sweep is None:  # the paper's schedule for a VLM, perception-triggered otherwise
        every_sweep = core.vlm_protocol
    if b.sweep_turns_left <= 0 and every_sweep and novel_view(core, obs, cfg.sweep_view_tol_deg):
        return True
    if not cfg.search_candidate_check or not novel_view(core, obs, cfg.candidate_view_tol_deg):
        return False
    if b.find_failures >= cfg.find_failures_to_move_on and b.find_fail_xy is not None:
        if float(np.linalg.norm(obs.pose.xy - b.find_fail_xy)) < cfg.find_fail_radius_m:
            return False  # candidates here could not be confirmed twice: move on first
        b.find_failures = 0
    return bool(door_candidates(core, obs))


def novel_view(core: AgentCore, obs: Observation, tol_deg: float) -> bool:
    """False if the reasoner already judged a view from within ``asked_view_radius_m`` and
    ``tol_deg`` degrees of heading."""
    radius_m = core.config.asked_view_radius_m
    for x, y, yaw in core.belief.asked_views:
        near = math.hypot(obs.pose.x_m - x, obs.pose.y_m - y) < radius_m
        if near and abs(math.degrees(float(wrap_angle(obs.pose.yaw_rad - yaw)))) < tol_deg:
            return False
    return True


def free_ahead_m(core: AgentCore, obs: Observation) -> float:
    """Free map distance straight ahead, metres (at most ``free_ahead_max_m``)."""
    max_m = core.config.free_ahead_max_m
    return float(core.map.free_distance_m(obs.pose.xy, obs.pose.yaw_rad, max_m=max_m))
