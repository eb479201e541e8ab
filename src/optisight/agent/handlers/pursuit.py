"""Candidates and pursuit: the marks offered to the reasoner, the candidate it chose, and the
target re-localized in the camera frame.

At a decision point the grounder's door-like detections (doorways, and what it rejected:
closet doors, windows, mirrors, paintings) become numbered marks
(:func:`optisight.perception.candidates.propose_marks`) that the reasoner sees. The reply's
``mark`` (or, when perception proposed nothing there, its ``target_box``) picks the detection
the FSM pursues: it is localized in 3D and kept as :attr:`Belief.pursued`, and Find localizes
only the detection nearest that point. Scan re-localizes the target from the current view
(the paper's camera-frame servoing), so odometry drift does not accumulate between the first
localization and the threshold; the new estimate keeps the side of the doorway the robot
first approached from (its normal is never flipped to point back into the room).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from optisight.agent.belief import distance_m
from optisight.agent.handlers.core import AgentCore
from optisight.geometry.camera import bearing_of_pixel
from optisight.perception.base import DOOR_PROMPTS
from optisight.perception.candidates import MarkedCandidates, box_iou, propose_marks
from optisight.perception.door_target import DoorTarget
from optisight.reasoning.schema import Reply, box_to_pixels
from optisight.types import Detection, Observation

CANDIDATE_PROMPTS: tuple[str, ...] = (
    *DOOR_PROMPTS,
    "closet door",
    "glass door",
    "mirror",
    "painting",
    "window",
)
"""What an open-vocabulary grounder is asked for when marks are proposed (depth-geometry
grounders answer with their own rejected candidates instead)."""


def offer_marks(core: AgentCore, obs: Observation) -> MarkedCandidates:
    """The numbered candidates of ``obs`` (traced as a grounder call), with known dead ends
    flagged ``dead_end_seen``."""
    b, cfg = core.belief, core.config
    dets = [d for d in core.detect(obs, CANDIDATE_PROMPTS, candidates=True) if d.score > 0]
    return propose_marks(
        obs,
        dets,
        dead_ends_xy=[tuple(float(v) for v in d.center_xy) for d in b.dead_ends],
        dead_end_radius_m=cfg.dead_end_radius_m,
        max_marks=cfg.max_marks,
    )


def chosen_detection(
    offer: MarkedCandidates | None, reply: Reply, image_size: tuple[int, int], min_iou: float
) -> Detection | None:
    """The detection the reply chose: its mark, else the offered detection that overlaps its
    ``target_box`` by at least ``min_iou``."""
    if offer is None:
        return None
    det = offer.detection(reply.mark)
    if det is not None or reply.target_box is None:
        return det
    box = box_to_pixels(reply.target_box, image_size)
    best, best_iou = None, min_iou
    for d in offer.detections.values():
        iou = box_iou(d.box_xyxy, box)
        if iou >= best_iou:
            best, best_iou = d, iou
    return best


def pursued_from(core: AgentCore, obs: Observation, reply: Reply) -> DoorTarget | None:
    """The 3D candidate a reply chose (its mark or box among the offered detections); a box
    that no offered detection matches, and the reply's phrase, are kept for Find
    (:attr:`Belief.find_box`, :attr:`Belief.find_phrase`)."""
    b, cfg = core.belief, core.config
    size = (obs.intrinsics.width, obs.intrinsics.height)
    det = chosen_detection(b.offer, reply, size, cfg.mark_box_iou)
    b.find_box, b.find_heading_rad, b.find_phrase = None, None, None
    if det is None:
        if reply.target_box is not None:
            b.find_box = box_to_pixels(reply.target_box, size)
            view = b.offer_obs or obs
            x0, y0, x1, y1 = b.find_box
            theta, _ = bearing_of_pixel(view.intrinsics, np.array([(x0 + x1) / 2, (y0 + y1) / 2]))
            b.find_heading_rad = view.pose.yaw_rad - float(theta)  # theta is positive right
        b.find_phrase = reply.target_phrase
        return None
    # The offer was made on the asked view: localize on that pose (the reply may arrive later).
    return core.localize(det, b.offer_obs or obs)


def _centre_inside(box: Sequence[float], outer: Sequence[float]) -> bool:
    u, v = (box[0] + box[2]) / 2, (box[1] + box[3]) / 2
    return outer[0] <= u <= outer[2] and outer[1] <= v <= outer[3]


def localized(core: AgentCore, obs: Observation, dets: Sequence[Detection]) -> list[DoorTarget]:
    """The full (not edge-cut) 3D targets of ``dets`` that are not known dead ends, in order."""
    b, cfg = core.belief, core.config
    out = []
    for det in dets:
        target = core.localize(det, obs)
        if target is None or target.partial:
            continue
        if b.dead_end_near(target.center_xy, cfg.dead_end_radius_m, obs.pose.xy) is not None:
            continue
        out.append(target)
    return out


def nearest(targets: Sequence[DoorTarget], xy: np.ndarray, radius_m: float) -> int | None:
    """The index of the target whose centre lies nearest ``xy`` within ``radius_m``."""
    best, best_d = None, radius_m
    for i, t in enumerate(targets):
        d = distance_m(t.center_xy, xy)
        if d < best_d:
            best, best_d = i, d
    return best


def pick_for_find(
    core: AgentCore, obs: Observation, dets: Sequence[Detection]
) -> tuple[Detection | None, DoorTarget | None]:
    """The detection Find works on, with its 3D target when it could be localized.

    While a candidate is pursued, only a detection localized within ``pursue_radius_m`` of it
    counts; otherwise the best-scored detection that is not a known dead end.
    """
    b, cfg = core.belief, core.config
    if b.pursued is None:
        box = b.find_box
        if box is not None:  # the reasoner saw it there; perception proposed nothing
            dets = [
                d
                for d in dets
                if _centre_inside(d.box_xyxy, box) or box_iou(d.box_xyxy, box) >= cfg.mark_box_iou
            ]
        for det in dets:
            target = core.localize(det, obs)
            if target is None or target.partial:
                return det, None  # Find centres it first
            if b.dead_end_near(target.center_xy, cfg.dead_end_radius_m, obs.pose.xy) is None:
                return det, target
        return None, None
    for det in dets:
        target = core.localize(det, obs)
        if target is None:
            continue
        if distance_m(target.center_xy, b.pursued.center_xy) < cfg.pursue_radius_m:
            return det, None if target.partial else target
    return None, None


def relocalize(core: AgentCore, obs: Observation) -> bool:
    """Re-localize the target from the current view (Scan); True if it was seen again.

    The detection nearest the target within ``relocalize_radius_m`` replaces it; its normal is
    flipped when needed to keep pointing away from the side the robot approached from.
    """
    b, cfg = core.belief, core.config
    door = b.door
    if door is None:
        return False
    dets = [d for d in core.detect(obs, DOOR_PROMPTS) if d.score > 0]
    targets = [t for t in (core.localize(d, obs) for d in dets) if t]
    full = [t for t in targets if not t.partial]
    i = nearest(full, door.center_xy, cfg.relocalize_radius_m)
    if i is None:
        return False
    new = full[i]
    if float(np.dot(new.normal_xy, door.normal_xy)) < 0:  # seen from the far side
        new = new.reversed()
    b.door = new
    core.emit(
        {
            "type": "door_relocalized",
            "step": obs.step,
            "shift_m": round(distance_m(new.center_xy, door.center_xy), 3),
            "center_xy": [float(v) for v in new.center_xy],
        }
    )
    return True


def door_candidates(core: AgentCore, obs: Observation) -> list[Detection]:
    """The grounder's door candidates in view (offered as marks when ``search_marks``); each
    one it localizes is remembered across views, whatever the reasoner makes of it."""
    b, cfg = core.belief, core.config
    if cfg.search_marks:
        b.offer, b.offer_obs = offer_marks(core, obs), obs
        found: list[Detection] = list(b.offer.detections.values())
    else:
        found = core.detect(obs, DOOR_PROMPTS)
    dets = [
        d for d in found if d.score >= cfg.search_candidate_score and "rejected" not in d.attributes
    ]
    for det in dets:
        target = core.localize(det, obs)
        if target is not None and not target.partial:
            b.remember_candidate(target, cfg.dead_end_radius_m)
    return dets
