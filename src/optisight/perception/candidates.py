"""Set-of-marks candidates: a grounder's door-like detections as numbered marks with facts.

:func:`marks_from_detections` turns detections (doorways, and what depth geometry rejected —
closet doors, windows — or what an open-vocabulary grounder labelled mirror, painting, glass)
into :class:`~optisight.types.Mark` values for ``ReasonerContext.marks``. Each mark gets its
kind from the detection's label (:data:`KIND_BY_CLASS`) and facts measured from the depth image
only (:func:`depth_facts`, never ground truth): ``distance_m`` to the opening's plane,
``depth_beyond_m`` (free depth seen past it: a hallway shows metres, a closet or a mirror
little), ``floor_beyond_seen``, ``width_m`` and ``bearing_left_deg``; plus ``dead_end_seen`` when
the opening lies within ``dead_end_radius_m`` of a floor point the caller already found to be a
dead end. Marks are numbered 1, 2, ... from left to right in the image.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from optisight.geometry.camera import pixel_to_world
from optisight.perception.vocabulary import prompt_classes
from optisight.types import Detection, Mark, Observation, SemanticClass

_C = SemanticClass
KIND_BY_CLASS: dict[SemanticClass, str] = {
    _C.DOORWAY: "doorway",
    _C.CLOSET_DOOR: "closet_door",
    _C.PAINTING: "door_painting",
    _C.MIRROR: "mirror",
    _C.WINDOW: "window",
    _C.GLASS: "glass",
}
"""The mark kind of a detection whose label names one of these classes (else ``opening``)."""

BEYOND_MARGIN_M = 0.25
"""Depth this far past the opening's plane counts as free space beyond it."""


def mark_kind(label: str) -> str:
    """The mark kind a detection label names.

    >>> mark_kind("open door"), mark_kind("closet door"), mark_kind("picture"), mark_kind("x")
    ('doorway', 'closet_door', 'door_painting', 'opening')
    """
    classes, _ = prompt_classes(label)
    for cls, kind in KIND_BY_CLASS.items():
        if cls in classes:
            return kind
    return "opening"


def depth_facts(observation: Observation, box_xyxy: Sequence[float]) -> dict[str, Any]:
    """Facts about a door-like box measured from the depth image (see the module doc).

    The plane distance is the 30th percentile of the finite depth on a ring around the box (the
    wall and frame); ``depth_beyond_m`` is the 80th percentile inside the box minus it.
    """
    k = observation.intrinsics
    depth = observation.depth_m
    x0, y0, x1, y1 = (round(float(v)) for v in box_xyxy)
    x0, x1 = max(0, min(x0, k.width - 1)), max(1, min(x1, k.width))
    y0, y1 = max(0, min(y0, k.height - 1)), max(1, min(y1, k.height))
    pad = max(2, (x1 - x0) // 8)
    ring = np.concatenate(
        [
            depth[y0:y1, max(0, x0 - pad) : x0].ravel(),
            depth[y0:y1, x1 : min(k.width, x1 + pad)].ravel(),
            depth[max(0, y0 - pad) : y0, x0:x1].ravel(),
        ]
    )
    inner = depth[y0:y1, x0:x1]
    far = np.where(np.isinf(inner), 20.0, inner)
    far = far[np.isfinite(far)]
    ring = ring[np.isfinite(ring)]
    facts: dict[str, Any] = {}
    if far.size == 0:
        return facts
    plane_m = float(np.percentile(ring, 30)) if ring.size else float(np.percentile(far, 5))
    facts["distance_m"] = round(plane_m, 3)
    facts["depth_beyond_m"] = round(max(0.0, float(np.percentile(far, 80)) - plane_m), 3)
    facts["width_m"] = round((x1 - x0) * plane_m / k.fx, 3)
    u_c = 0.5 * (x0 + x1)
    facts["bearing_left_deg"] = round(-math.degrees(math.atan2(u_c - k.cx, k.fx)), 1)
    vs, us = np.mgrid[y0:y1, x0:x1]
    beyond = np.isfinite(inner) & (inner > plane_m + BEYOND_MARGIN_M)
    if beyond.any():
        uv = np.stack([us[beyond], vs[beyond]], axis=-1).astype(float)
        z = pixel_to_world(k, observation.T_world_camera, uv, inner[beyond].astype(float))[:, 2]
        facts["floor_beyond_seen"] = bool((z < 0.1).any())
    else:
        facts["floor_beyond_seen"] = False
    return facts


def _floor_xy(observation: Observation, det: Detection, distance_m: float | None) -> np.ndarray:
    """The opening's floor point: the detection's ``floor_center``, else the box centre lifted
    to the plane distance."""
    centre = det.attributes.get("floor_center")
    if centre is not None:
        return np.asarray(centre, dtype=float)[:2]
    u, v = det.box_center
    d = distance_m if distance_m is not None else 1.0
    p = pixel_to_world(
        observation.intrinsics, observation.T_world_camera, np.array([[u, v]]), np.array([d])
    )
    return p[0, :2]


def box_iou(a: Sequence[float], b: Sequence[float]) -> float:
    """Intersection over union of two xyxy boxes."""
    ix = max(0.0, min(a[2], b[2]) - max(a[0], b[0]))
    iy = max(0.0, min(a[3], b[3]) - max(a[1], b[1]))
    inter = ix * iy
    union = (a[2] - a[0]) * (a[3] - a[1]) + (b[2] - b[0]) * (b[3] - b[1]) - inter
    return inter / union if union > 0 else 0.0


@dataclass(frozen=True)
class MarkedCandidates:
    """Marks and the detection behind each, so the FSM can pursue the mark a reasoner chose.

    Attributes:
        marks: The marks, numbered 1..n left to right (``ReasonerContext.marks``).
        detections: Mark id -> the detection it was made from (mask, plane, floor centre).
    """

    marks: tuple[Mark, ...]
    detections: dict[int, Detection]

    def detection(self, mark_id: int | None) -> Detection | None:
        """The detection of ``mark_id`` (``Reply.mark``), or ``None`` for none / unknown."""
        return None if mark_id is None else self.detections.get(int(mark_id))


def propose_marks(
    observation: Observation,
    detections: Sequence[Detection],
    *,
    dead_ends_xy: Sequence[Sequence[float]] = (),
    dead_end_radius_m: float = 0.6,
    max_marks: int = 6,
    min_box_px: float = 4.0,
) -> MarkedCandidates:
    """:func:`marks_from_detections` plus the detection behind each mark."""
    marks = marks_from_detections(
        observation,
        detections,
        dead_ends_xy=dead_ends_xy,
        dead_end_radius_m=dead_end_radius_m,
        max_marks=max_marks,
        min_box_px=min_box_px,
    )
    by_box = {d.box_xyxy: d for d in detections}
    return MarkedCandidates(marks, {m.id: by_box[m.box_xyxy] for m in marks})


def marks_from_detections(
    observation: Observation,
    detections: Sequence[Detection],
    *,
    dead_ends_xy: Sequence[Sequence[float]] = (),
    dead_end_radius_m: float = 0.6,
    max_marks: int = 6,
    min_box_px: float = 4.0,
) -> tuple[Mark, ...]:
    """Numbered marks for the door-like ``detections`` of ``observation`` (module doc).

    Args:
        observation: The observation the detections were made on.
        detections: Any grounder's detections; obstacles and other non-door labels are skipped
            unless depth geometry marked them rejected door candidates.
        dead_ends_xy: World floor points ``(x_m, y_m)`` of openings already found to be dead
            ends.
        dead_end_radius_m: A mark within this distance of a dead end gets ``dead_end_seen``.
        max_marks: At most this many marks (best scores kept).
        min_box_px: Boxes narrower or lower than this are skipped.

    Returns:
        Marks numbered 1..n from left to right.
    """
    chosen: list[tuple[Detection, str]] = []
    for det in sorted(detections, key=lambda d: -d.score):
        kind = str(det.attributes.get("kind") or mark_kind(det.label))
        if kind == "opening" and not prompt_classes(det.label)[0]:
            continue  # not door-like (an obstacle, furniture)
        x0, y0, x1, y1 = det.box_xyxy
        if x1 - x0 < min_box_px or y1 - y0 < min_box_px:
            continue
        if any(box_iou(det.box_xyxy, c.box_xyxy) > 0.5 for c, _ in chosen):
            continue
        chosen.append((det, kind))
        if len(chosen) >= max_marks:
            break
    chosen.sort(key=lambda t: t[0].box_center[0])
    ends = [np.asarray(p, dtype=float)[:2] for p in dead_ends_xy]
    marks = []
    for i, (det, kind) in enumerate(chosen, start=1):
        facts = depth_facts(observation, det.box_xyxy)
        if "width_m" in det.attributes:
            facts["width_m"] = round(float(det.attributes["width_m"]), 3)
        xy = _floor_xy(observation, det, facts.get("distance_m"))
        facts["dead_end_seen"] = any(
            float(np.linalg.norm(xy - e)) <= dead_end_radius_m for e in ends
        )
        marks.append(Mark(i, kind, det.box_xyxy, facts, float(det.score), det.source))
    return tuple(marks)
