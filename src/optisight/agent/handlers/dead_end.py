"""Dead ends: before claiming success, make sure the space beyond the threshold leads on.

An open closet, an ensuite bathroom or a balcony is a doorway too; driving through it and
stopping 0.5 m past its threshold is a false success claim. When the agent believes it is past
the target's threshold and its map shows less than ``dead_end_ahead_m`` of free space ahead
along the door normal, it looks around once (``dead_end_look_turns`` turns) and then asks its
own map whether the region it stands in beyond the threshold is enclosed
(:func:`optisight.mapping.enclosure.region_beyond`). An enclosed region is a dead end: the
doorway is remembered with the reason, the target is dropped and Search starts again; Find
rejects any later target at a remembered dead end, seen from either side. An enclosed region
is only evidence against a doorway while another may exist: with no other doorway known, only
a region smaller than ``dead_end_single_max_m2`` (a closet, a shower: too small to be the rest
of a home) counts, and when Search has run out of
candidates and exploration legs, the agent goes back through the largest enclosed region's
doorway and claims it (:func:`fallback_dead_end`); a single opening is the best there is.
"""

from __future__ import annotations

import math

from optisight.agent.base import Decision, State
from optisight.agent.belief import DeadEnd, distance_m
from optisight.agent.handlers.core import AgentCore
from optisight.mapping.enclosure import open_beside, region_beyond
from optisight.perception.door_target import DoorTarget
from optisight.types import Action, Observation


def check_beyond(core: AgentCore, state: State, obs: Observation) -> Decision | None:
    """A look-around or a dead-end decision, or ``None`` when success may be claimed."""
    b, cfg = core.belief, core.config
    door = b.door
    if not cfg.dead_end_check or door is None:
        return None
    taken = b.accepted_dead_end
    if taken is not None and distance_m(taken.center_xy, door.center_xy) < cfg.dead_end_radius_m:
        return None  # taken back when nothing else was left
    if open_beside(core.map, door.center_xy, door.normal_xy, door.width_m):
        reason = "open floor beside it along its line (a gap between furniture, not a doorway)"
        return drop_dead_end(core, state, obs, door, reason, 0.0)
    if b.looked_around_at is not door:
        heading = float(math.atan2(door.normal_xy[1], door.normal_xy[0]))
        ahead = core.map.free_distance_m(obs.pose.xy, heading, max_m=cfg.dead_end_ahead_m)
        if ahead >= cfg.dead_end_ahead_m:
            return None  # open space ahead: nothing to check
        b.looked_around_at = door
        turn = Action.turn(cfg.dead_end_look_turn_deg)
        b.pending.extend(
            (turn, "look around beyond the threshold") for _ in range(cfg.dead_end_look_turns - 1)
        )
        why = f"past the threshold with {ahead:.2f} m free ahead: look around before claiming"
        return core.act(state, state, turn, why)
    region = region_beyond(core.map, obs.pose.xy, door.center_xy, door.normal_xy)
    core.emit(
        {
            "type": "dead_end_check",
            "step": obs.step,
            "enclosed": region.enclosed,
            "area_m2": round(region.area_m2, 3),
            "frontier_cells": region.frontier_cells,
        }
    )
    footprint_m2 = math.pi * cfg.map.robot_radius_m**2
    if region.area_m2 < footprint_m2:  # no free cell where the robot believes it stands
        reason = "no free space beyond the threshold (a wall, not an opening)"
    elif not region.enclosed:
        return None
    elif len(b.candidates) < 2 and region.area_m2 >= cfg.dead_end_single_max_m2:
        return None  # the only doorway known, with room beyond it: the best there is
    else:
        reason = f"enclosed beyond the threshold ({region.area_m2:.1f} m2, no frontier)"
    return drop_dead_end(core, state, obs, door, reason, region.area_m2 if region.enclosed else 0.0)


def drop_dead_end(
    core: AgentCore,
    state: State,
    obs: Observation,
    door: DoorTarget,
    reason: str,
    m2: float = 0.0,
) -> Decision:
    """Remember ``door`` as a dead end, drop it as the target and search again."""
    b = core.belief
    remember_dead_end(core, door, reason, obs.step, m2)
    b.door, b.plan, core.follower = None, None, None
    b.turned_deg, b.ask_on_arrival = 0.0, True
    return core.goto(state, State.SEARCH, f"dead end: {reason}; look for another doorway")


def remember_dead_end(
    core: AgentCore, door: DoorTarget, reason: str, step: int, enclosed_m2: float = 0.0
) -> None:
    """Remember ``door`` as a dead end with ``reason`` (and trace it); ``enclosed_m2`` is the
    area of the enclosed region beyond it (0 for a closed doorway)."""
    core.belief.dead_ends.append(DeadEnd(door, reason, float(enclosed_m2)))
    core.emit(
        {
            "type": "dead_end",
            "step": step,
            "center_xy": [float(v) for v in door.center_xy],
            "width_m": round(float(door.width_m), 3),
            "reason": reason,
        }
    )


def fallback_dead_end(core: AgentCore) -> DoorTarget | None:
    """The doorway of the largest enclosed region found, taken back as the target once nothing
    else is left (it is then claimed without a second check), or ``None``."""
    b = core.belief
    enclosed = [d for d in b.dead_ends if d.enclosed_m2 > 0]
    if not enclosed:
        return None
    best = max(enclosed, key=lambda d: d.enclosed_m2)
    b.dead_ends = [d for d in b.dead_ends if d is not best]
    b.accepted_dead_end = best.door
    core.emit({"type": "dead_end_fallback", "center_xy": [float(v) for v in best.center_xy]})
    return best.door
