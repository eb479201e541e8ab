"""Frontier exploration inside Search: drive to the most promising frontier of the agent's own
map (as VLFM does) instead of a bounded local leg.

Frontiers (:func:`optisight.mapping.frontiers.find_frontiers`) are scored by

    score = min(size_m, frontier_size_cap_m) / (distance_m + explore_step_m)
            - explore_visit_penalty_m * visits(goal cell)

i.e. metres of frontier per metre of travel, less a penalty for the times the robot already
stood in the frontier's cell. Ties are broken by the shorter distance, then the smaller turn
(never by list order). The best frontier that the planner reaches on the current map is
visited with the waypoint follower for at most ``frontier_leg_steps`` control steps; then
Search sweeps again. Without a reachable frontier, Search falls back to the heading legs of
:func:`optisight.agent.handlers.search.explore`.
"""

from __future__ import annotations

import numpy as np

from optisight.agent.base import Decision, State
from optisight.agent.handlers.core import AgentCore
from optisight.errors import PlanningError
from optisight.mapping.frontiers import Frontier, find_frontiers
from optisight.types import Action, Observation

S = State.SEARCH


def frontier_score(core: AgentCore, f: Frontier) -> float:
    """The score of frontier ``f`` (see the module docstring)."""
    cfg, b = core.config, core.belief
    gain = min(f.size_m, cfg.frontier_size_cap_m) / (f.distance_m + cfg.explore_step_m)
    return gain - cfg.explore_visit_penalty_m * b.visits_near(f.goal_xy, cfg.visit_cell_m)


def start_frontier_leg(core: AgentCore, obs: Observation) -> bool:
    """Plan to the best reachable frontier; True if a leg was started."""
    cfg, b = core.config, core.belief
    found = [
        f
        for f in find_frontiers(core.map, obs.pose.xy, obs.pose.yaw_rad)
        if f.distance_m >= cfg.frontier_min_distance_m
    ]
    ranked = sorted(
        found, key=lambda f: (-frontier_score(core, f), f.distance_m, abs(f.bearing_rad))
    )
    for f in ranked[: cfg.frontier_tries]:
        try:
            plan = core.planner.plan(obs.pose.xy, f.goal_xy, core.map, margin_scale=b.margin_scale)
        except PlanningError:
            continue
        core.explore_follower = core.new_follower(plan.waypoints_xy, obs)
        b.explore_steps = 0
        core.emit(
            {
                "type": "explore",
                "mode": "frontier",
                "leg": b.explore_legs,
                "goal_xy": [float(v) for v in f.goal_xy],
                "size_m": round(f.size_m, 3),
                "distance_m": round(f.distance_m, 3),
                "score": round(frontier_score(core, f), 4),
                "frontiers": len(found),
            }
        )
        return True
    return False


def step_frontier_leg(core: AgentCore, obs: Observation) -> Decision | None:
    """One control step of the current leg, or ``None`` when it is over (Search sweeps)."""
    b, cfg = core.belief, core.config
    follower = core.explore_follower
    if follower is None:
        return None
    follower.advance(obs.pose)
    over = follower.done or b.explore_steps >= cfg.frontier_leg_steps
    action = None if over else core.controller.command(obs.pose, follower.current)
    if action is not None and core.forward_blocked(obs, action):  # the map changed under it
        core.emit({"type": "guard", "step": obs.step, "state": S.value})
        over = True
    if over or action is None:
        core.explore_follower = None
        b.turned_deg = 0.0
        return None
    b.explore_steps += 1
    left = float(np.linalg.norm(follower.remaining_xy[-1] - obs.pose.xy))
    return core.act(S, S, action, f"explore: to the frontier ({left:.2f} m)")


def queue_leg(core: AgentCore, free_m: float, reason: str, at_least: int = 0) -> int:
    """Queue the forward steps of a straight leg with ``free_m`` of free floor ahead: up to
    ``explore_stop_short_m`` short of it, ``at_least`` and at most ``explore_moves_per_leg``
    steps of ``explore_step_m``. Returns the number queued."""
    cfg = core.config
    fits = int(max((free_m - cfg.explore_stop_short_m) / cfg.explore_step_m, 0.0))
    moves = max(at_least, min(fits, cfg.explore_moves_per_leg))
    core.belief.pending.extend((Action.forward(cfg.explore_step_m), reason) for _ in range(moves))
    return moves
