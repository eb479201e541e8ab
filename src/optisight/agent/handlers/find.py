"""Find: localize the doorway with the grounder in up to ``find_passes`` passes from slightly
different views and fuse them in 3D (paper: up to three passes)."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from optisight.agent.base import Decision, State
from optisight.agent.handlers.core import AgentCore
from optisight.agent.handlers.explore import queue_leg
from optisight.agent.handlers.pursuit import CANDIDATE_PROMPTS, pick_for_find
from optisight.geometry.camera import bearing_of_pixel, wrap_angle
from optisight.perception.base import DOOR_PROMPTS
from optisight.perception.door_target import DoorTarget
from optisight.perception.fusion import fuse_door_targets
from optisight.types import Action, Detection, Observation

F = State.FIND


def handle_find(core: AgentCore, obs: Observation) -> Decision:
    """One Find pass: centre the target, localize it, and fuse the passes into the target."""
    b, cfg = core.belief, core.config
    if core.is_tilted_from(obs, 0.0):
        return core.act(F, F, Action.tilt(0.0), "level the camera to look")
    pursuing = b.pursued is not None
    prompts = CANDIDATE_PROMPTS if pursuing else DOOR_PROMPTS
    if b.find_phrase and not pursuing:
        prompts = (b.find_phrase, *DOOR_PROMPTS)
    dets = [d for d in core.detect(obs, prompts, candidates=pursuing) if d.score > 0]
    det, target = pick_for_find(core, obs, dets)
    turn = None if det is None else _centring_turn(core, obs, det)
    b.find_pass += 1
    if target is not None:
        # a whole opening localized off-centre is a pass too: close by, the centred view may
        # show only the opening, with no wall beside it to find it in
        b.find_targets.append(target)
    if turn is not None:
        return core.act(F, F, Action.turn(turn), "bring the whole target into view")
    enough = len(b.find_targets) >= cfg.find_min_passes and (
        len(b.find_targets) >= cfg.find_passes or agree(b.find_targets, cfg.find_agree_m)
    )
    if enough or (b.find_pass >= cfg.find_passes and b.find_targets):
        door = fuse_door_targets(b.find_targets, core.fusion)
        passes = len(b.find_targets)
        b.reset_find()
        known = b.dead_end_near(door.center_xy, cfg.dead_end_radius_m, obs.pose.xy)
        if known is not None:
            core.emit({"type": "dead_end_rejected", "reason": known.reason, **door_dict(door)})
            b.find_failures += 1
            b.find_fail_xy = obs.pose.xy
            return core.goto(F, State.SEARCH, f"a known dead end ({known.reason}); search on")
        b.door, b.pursued, b.find_box, b.find_phrase = door, None, None, None
        b.find_heading_rad = None  # the reasoner's box, if any, was this target
        b.unlocalized_scans = 0
        b.relocalized_at_step = obs.step
        b.remember_candidate(door, cfg.dead_end_radius_m)
        b.tried.append(door.center_xy.copy())
        core.emit({"type": "door_target", "passes": passes, **door_dict(door)})
        b.turned_deg, b.find_failures = 0.0, 0
        if cfg.look_before_commit and not b.looked_before_commit and len(b.candidates) < 2:
            b.looked_before_commit, b.look_turns_left = True, cfg.dead_end_look_turns
        return core.goto(F, State.SCAN, "target localized in 3D")
    if b.find_pass >= cfg.find_passes:
        heading = b.find_heading_rad if b.find_box is not None else None
        b.reset_find()
        b.pursued, b.find_box, b.find_heading_rad, b.find_phrase = None, None, None, None
        b.find_failures += 1
        b.find_fail_xy = obs.pose.xy
        leg = None if heading is None else _approach_unconfirmed(core, obs, heading)
        return leg or core.goto(F, State.SEARCH, "target not confirmed; back to Search")
    pan = cfg.find_pan_deg * (1 if b.find_pass % 2 else -1) * (1 if b.find_pass < 2 else 2)
    return core.act(F, F, Action.turn(pan), "new view for the next pass")


def _approach_unconfirmed(core: AgentCore, obs: Observation, heading: float) -> Decision | None:
    """The reasoner saw a target where perception localizes nothing (too far, too oblique, cut
    by clutter): drive towards it, as far as the map shows free floor (an exploration leg's
    length at most), and ask again on arrival. ``None`` when there is no room to move."""
    cfg = core.config
    free = core.map.free_distance_m(obs.pose.xy, heading, max_m=cfg.explore_free_max_m)
    moves = queue_leg(core, free, "towards the unconfirmed target")
    if moves < 1:
        return None
    core.belief.ask_on_arrival = True
    turn = math.degrees(float(wrap_angle(heading - obs.pose.yaw_rad)))
    why = f"target not confirmed: {moves * cfg.explore_step_m:.2f} m towards where it was seen"
    return core.act(F, State.SEARCH, Action.turn(turn), why)


def _centring_turn(core: AgentCore, obs: Observation, det: Detection) -> float | None:
    """The turn (degrees, left positive) that brings an off-centre or edge-cut detection into
    full view while passes remain, else ``None``."""
    cfg = core.config
    theta, _ = bearing_of_pixel(obs.intrinsics, np.array(det.box_center))
    x0, _, x1, _ = det.box_xyxy
    cut_left = x0 <= cfg.find_edge_px
    cut_right = x1 >= obs.intrinsics.width - 1 - cfg.find_edge_px
    off_centre = abs(math.degrees(float(theta))) > cfg.find_off_centre_deg
    if not (off_centre or cut_left != cut_right) or core.belief.find_pass >= cfg.find_passes:
        return None
    if off_centre and not (cut_left or cut_right):
        return -math.degrees(float(theta))
    return cfg.find_cut_turn_deg if cut_left and not cut_right else -cfg.find_cut_turn_deg


def agree(targets: list[DoorTarget], tol_m: float) -> bool:
    """Whether the last two targets' centres lie within ``tol_m`` metres."""
    if len(targets) < 2:
        return False
    a, c = targets[-1].center_xy, targets[-2].center_xy
    return bool(np.linalg.norm(a - c) < tol_m)


def door_dict(door: DoorTarget) -> dict[str, Any]:
    """The trace form of a door target."""
    return {
        "center_xy": [float(v) for v in door.center_xy],
        "normal_xy": [float(v) for v in door.normal_xy],
        "goal_xy": [float(v) for v in door.goal_xy],
        "width_m": float(door.width_m),
        "confidence": float(door.confidence),
    }
