"""The labels of one ``vlm-bench`` frame: its marks, its ground truth and its tags.

Marks are what an open-vocabulary door detector would propose: every door-like opening in view
(doorways, closet doors, door paintings, mirrors, windows) becomes a mark of kind ``opening``
(unclassified: telling them apart is the reasoner's job), numbered left to right, with facts
measured from the frame's depth image only (:func:`optisight.perception.candidates.depth_facts`).
The truth comes from the simulator's ground truth (:func:`optisight.reasoning.oracle.opening_view`)
tested for occlusion against an exact depth image (:data:`EXACT_SENSORS`: no depth noise, glass
transparent as the colour image shows it, a mirror read as its own plane). It is the frame's own
depth image when that is exact already (``ideal`` profile, no free-standing glass pane or glass
door in the scene; a window's pane is ignored, it only hides what lies outside), else an
exact render of the same view: a ``realistic`` depth image reads 0 beyond 6 m, in shadow bands
and at grazing angles (a far exit the colour image shows would count as hidden) and returns the
reflected path length on a mirror (a doorway behind the mirror's wall would count as seen); an
``ideal`` one sees glass as solid (an exit behind a glass pane would count as hidden). Marks are
placed from the same exact view; their depth facts are measured on the frame's own depth image
(what the robot's sensor reads).

Tags name what makes a frame hard:

* ``exit_visible`` / ``exit_hidden``; ``several_marks`` (two marks or more);
* one per marked distractor kind: ``closet_door``, ``door_painting``, ``mirror``, ``window``,
  ``other_doorway`` (any doorway that is not the exit), and for the homes' dead ends (named
  ``<home>_<kind>_<i>`` by :mod:`optisight.scenarios.homes.doors`) ``closet`` (an open closet),
  ``ensuite`` (a bathroom) and ``glass_door`` (a glass balcony door);
* ``mirror_shows_doorway``: a marked mirror whose reflection shows a doorway (geometric: at least
  :data:`MIN_VISIBLE_SAMPLES` samples of the doorway, mirrored in the mirror's plane, project into
  the mirror's box; occlusion between mirror and doorway is not tested).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from optisight.errors import ConfigError
from optisight.geometry.camera import invert_transform, project, transform_points
from optisight.perception.candidates import depth_facts
from optisight.reasoning.oracle import OpeningView, exit_opening, opening_view, quad_samples
from optisight.sim.sensors.config import SensorConfig
from optisight.types import Mark, Observation, OpeningTruth

EXACT_SENSORS = SensorConfig.profile("ideal", depth={"glass_transparent": True})
"""The sensors of the exact view the truth is read from (module doc)."""

MIN_VISIBLE_SAMPLES = 4
"""Unoccluded samples (of 9 x 9 on the opening quad) that make an opening visible or marked."""

MIN_MARK_PX = 6.0
"""Marks narrower or lower than this many pixels are not drawn."""

DEAD_END_TAGS: tuple[tuple[str, str], ...] = (
    ("_closet_", "closet"),
    ("_bathroom_", "ensuite"),
    ("_balcony_", "glass_door"),
)
"""(Part of a doorway's scene name, tag) for the homes' dead ends."""


@dataclass(frozen=True)
class Truth:
    """The ground-truth answers of one frame.

    Attributes:
        visible: Whether the exit is visible.
        mark: The id of the exit's mark, or ``None`` (not visible, so not marked).
        turn: ``left`` or ``right`` toward the exit (asked only when it is not visible).
        bearing_left_deg: The exit centre's bearing from the optical axis (left positive).
    """

    visible: bool
    mark: int | None
    turn: str
    bearing_left_deg: float


def mirror_shows(
    obs: Observation, mirror: OpeningTruth, mirror_box: tuple[float, ...], doorway: OpeningTruth
) -> bool:
    """Whether ``doorway``'s reflection in ``mirror`` appears inside the mirror's pixel box.

    Args:
        obs: The frame (its camera pose and intrinsics).
        mirror: The mirror's face quad (world frame, metres).
        mirror_box: The mirror's visible pixel box ``(x0, y0, x1, y1)``.
        doorway: The doorway whose reflection is looked for.
    """
    corners = np.asarray(mirror.corners_world, dtype=float)
    normal = np.cross(corners[1] - corners[0], corners[3] - corners[0])
    if not np.linalg.norm(normal) > 0:
        return False
    normal = normal / np.linalg.norm(normal)
    camera_w = obs.T_world_camera[:3, 3]
    cam_side = float(np.dot(camera_w - corners[0], normal))
    points = quad_samples(doorway.corners_world)
    side = (points - corners[0]) @ normal
    points = points[side * cam_side > 0]  # only what stands on the camera's side of the mirror
    if len(points) == 0:
        return False
    mirrored = points - 2.0 * ((points - corners[0]) @ normal)[:, None] * normal[None]
    p_cam = transform_points(invert_transform(obs.T_world_camera), mirrored)
    uv, behind = project(obs.intrinsics, p_cam)
    x0, y0, x1, y1 = mirror_box
    inside = ~behind & (uv[:, 0] >= x0) & (uv[:, 0] <= x1) & (uv[:, 1] >= y0) & (uv[:, 1] <= y1)
    return int(inside.sum()) >= MIN_VISIBLE_SAMPLES


def _distractor_tags(opening: OpeningTruth) -> set[str]:
    if opening.kind != "doorway":
        return {opening.kind}
    tags = {"other_doorway"}
    tags.update(tag for part, tag in DEAD_END_TAGS if part in opening.name)
    return tags


def _proposals(obs: Observation, exit_view: OpeningView) -> list[tuple[OpeningTruth, tuple]]:
    """The openings in view that are big enough to mark, left to right, with their boxes."""
    assert obs.ground_truth is not None
    found = []
    for opening in obs.ground_truth.openings:
        view = exit_view if opening.is_exit else opening_view(obs, opening)
        if len(view.visible_uv) < MIN_VISIBLE_SAMPLES or view.box_xyxy is None:
            continue
        x0, y0, x1, y1 = view.box_xyxy
        if x1 - x0 < MIN_MARK_PX or y1 - y0 < MIN_MARK_PX:
            continue
        found.append((opening, view.box_xyxy))
    found.sort(key=lambda p: p[1][0])
    return found


def marks_and_truth(
    obs: Observation, exact: Observation | None = None
) -> tuple[tuple[Mark, ...], Truth, tuple[str, ...]]:
    """Door-like proposals in view (as marks), the exit's truth, and the tags (module doc).

    Args:
        obs: The frame as the reasoner gets it (mark facts are measured on its depth).
        exact: An :data:`EXACT_SENSORS` render of the same view (occlusion is tested on its
            depth); ``None`` when ``obs`` is exact already.

    Raises:
        ConfigError: An observation carries no ground truth.
    """
    exact = obs if exact is None else exact
    gt = exact.ground_truth
    if gt is None or obs.ground_truth is None:
        raise ConfigError("vlm-bench renders need ground truth (render_segmentation=True)")
    exit_view = opening_view(exact, exit_opening(exact))
    proposals = _proposals(exact, exit_view)
    tags: set[str] = set()
    doorways = [o for o in gt.openings if o.kind == "doorway"]
    for opening, box in proposals:
        if opening.is_exit:
            continue
        tags |= _distractor_tags(opening)
        if opening.kind == "mirror" and any(mirror_shows(obs, opening, box, d) for d in doorways):
            tags.add("mirror_shows_doorway")
    marks = tuple(
        Mark(i, "opening", box, depth_facts(obs, box), 1.0, "vlm-bench/door-proposals")
        for i, (_, box) in enumerate(proposals, start=1)
    )
    exit_mark = next((m.id for m, (o, _) in zip(marks, proposals, strict=True) if o.is_exit), None)
    visible = len(exit_view.visible_uv) >= MIN_VISIBLE_SAMPLES
    truth = Truth(
        visible=visible,
        mark=exit_mark if visible else None,
        turn="left" if exit_view.bearing_left_deg > 0 else "right",
        bearing_left_deg=exit_view.bearing_left_deg,
    )
    tags.add("exit_visible" if visible else "exit_hidden")
    if len(marks) >= 2:
        tags.add("several_marks")
    return marks, truth, tuple(sorted(tags))
