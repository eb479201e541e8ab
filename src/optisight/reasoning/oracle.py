"""The ``oracle`` reasoner: answers from simulator ground truth — the score a perfect VLM reaches.

It reads :attr:`~optisight.types.Observation.ground_truth` (the opening quads with ``is_exit``)
and the true camera transform, never the image. Every reply says so: ``backend="oracle"``,
``used_vlm=False``, reasoning starting ``"ORACLE"``, and the class carries ``is_oracle = True``
(reports list it among the oracle parts). Use it only as an upper bound.

Answers: the exit is *visible* when at least :attr:`OracleReasonerConfig.min_visible_samples`
points of a grid on its opening quad project into the image unoccluded (the depth image is not
shorter than the point); the *mark* is the offered mark whose box holds most of those points
(at least half of them); the *turn* is toward the exit centre's bearing (left if it lies to the
left of the optical axis). :func:`opening_view` is the same test for any opening, shared with
the ``vlm-bench`` labels.
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from optisight.errors import ConfigError
from optisight.geometry.camera import invert_transform, project, transform_points
from optisight.reasoning.base import ReasonerContext
from optisight.reasoning.prompts import DEFAULT_ALLOWED_ACTIONS, canonical_state
from optisight.reasoning.schema import NextAction, Reply, box_from_pixels
from optisight.types import Mark, Observation, OpeningTruth, SemanticClass

ORACLE_LABEL = "ORACLE (ground truth, not a VLM)"
"""The prefix of every oracle reply's reasoning."""


@dataclass(frozen=True)
class OracleReasonerConfig:
    """Settings of :class:`OracleReasoner`.

    Attributes:
        grid: Samples per side of the grid on each opening quad (``grid x grid`` points).
        min_visible_samples: Unoccluded samples in view needed for "visible".
        occlusion_tolerance_m: A sample is unoccluded when the depth at its pixel is at least
            its z-depth minus this (metres).
        min_mark_share: Share of the visible samples a mark's box must hold to be the target.
        fallback_action: The command when the state allows none of the oracle's.
    """

    grid: int = 9
    min_visible_samples: int = 4
    occlusion_tolerance_m: float = 0.08
    min_mark_share: float = 0.5
    fallback_action: NextAction = NextAction.SCAN_AROUND

    def __post_init__(self) -> None:
        if self.grid < 2 or self.min_visible_samples < 1:
            raise ConfigError("OracleReasonerConfig: grid must be >= 2, min_visible_samples >= 1")
        if not 0.0 < self.min_mark_share <= 1.0:
            raise ConfigError(f"min_mark_share must be in (0, 1], got {self.min_mark_share}")
        object.__setattr__(self, "fallback_action", NextAction.coerce(self.fallback_action))


@dataclass(frozen=True)
class OpeningView:
    """How one ground-truth opening appears in one observation.

    Attributes:
        visible_uv: ``(N, 2)`` pixels of the unoccluded grid samples in view.
        box_xyxy: Pixel box of those samples (``None`` when none is visible).
        bearing_left_deg: Bearing of the opening centre from the optical axis, positive to the
            left, in ``(-180, 180]``.
        distance_m: Distance from the camera to the opening centre.
    """

    visible_uv: np.ndarray
    box_xyxy: tuple[float, float, float, float] | None
    bearing_left_deg: float
    distance_m: float

    def share_in(self, box_xyxy: Sequence[float]) -> float:
        """The share of the visible samples inside a pixel box (0 when none is visible)."""
        if len(self.visible_uv) == 0:
            return 0.0
        x0, y0, x1, y1 = box_xyxy
        u, v = self.visible_uv[:, 0], self.visible_uv[:, 1]
        inside = (u >= x0 - 1) & (u <= x1 + 1) & (v >= y0 - 1) & (v <= y1 + 1)
        return float(inside.mean())


def quad_samples(corners_world: np.ndarray, grid: int = 9) -> np.ndarray:
    """``(grid*grid, 3)`` points spread over a quad (bilinear, inset from the edges)."""
    bl, br, tr, tl = (np.asarray(c, dtype=float) for c in corners_world)
    t = (np.arange(grid) + 0.5) / grid
    a, b = np.meshgrid(t, t, indexing="xy")
    bottom = bl[None, None] + a[..., None] * (br - bl)[None, None]
    top = tl[None, None] + a[..., None] * (tr - tl)[None, None]
    return (bottom + b[..., None] * (top - bottom)).reshape(-1, 3)


def opening_view(
    observation: Observation, opening: OpeningTruth, grid: int = 9, tolerance_m: float = 0.08
) -> OpeningView:
    """Where ``opening`` appears in ``observation`` (ground truth; see the module doc).

    The projection uses the true camera pose when the ground truth carries it (the observation's
    own pose is the odometry estimate). A sample counts as occluded only where the depth image
    holds a valid reading in front of it that is not glass: an invalid reading (beyond the
    sensor's range, a shadow band) says nothing, and a transparent pane hides nothing.
    """
    gt = observation.ground_truth
    T_true = gt.T_world_camera_true if gt is not None else None
    T_camera_world = invert_transform(observation.T_world_camera if T_true is None else T_true)
    p_cam = transform_points(T_camera_world, quad_samples(opening.corners_world, grid))
    uv, behind = project(observation.intrinsics, p_cam)
    k = observation.intrinsics
    col, row = np.round(uv[:, 0]).astype(int), np.round(uv[:, 1]).astype(int)
    in_view = ~behind & (col >= 0) & (col < k.width) & (row >= 0) & (row < k.height)
    depth = np.full(len(uv), np.inf)
    depth[in_view] = observation.depth_m[row[in_view], col[in_view]]
    invalid = ~np.isfinite(depth) & ~np.isposinf(depth) | (depth <= 0)
    see_through = invalid | _transparent(observation, row, col, in_view)
    unoccluded = in_view & (see_through | (depth >= p_cam[:, 2] - tolerance_m))
    vis = uv[unoccluded]
    box = None
    if len(vis):
        box = (
            float(vis[:, 0].min()),
            float(vis[:, 1].min()),
            float(vis[:, 0].max()) + 1.0,
            float(vis[:, 1].max()) + 1.0,
        )
    centre = transform_points(T_camera_world, np.mean(opening.corners_world, axis=0)[None])[0]
    bearing = math.degrees(math.atan2(-centre[0], centre[2]))
    return OpeningView(vis, box, bearing, float(np.linalg.norm(centre)))


def _transparent(
    observation: Observation, row: np.ndarray, col: np.ndarray, in_view: np.ndarray
) -> np.ndarray:
    """Whether each in-view pixel shows glass (by the ground-truth segmentation)."""
    out = np.zeros(len(row), dtype=bool)
    gt = observation.ground_truth
    if gt is None or not in_view.any():
        return out
    ids = gt.instance_ids[row[in_view], col[in_view]]
    glass = {i for i, info in gt.instances.items() if info.semantic_class is SemanticClass.GLASS}
    out[in_view] = np.isin(ids, list(glass)) if glass else False
    return out


def exit_opening(observation: Observation) -> OpeningTruth:
    """The ground-truth exit opening of ``observation``.

    Raises:
        ConfigError: If the observation carries no ground truth or no exit.
    """
    gt = observation.ground_truth
    if gt is None:
        raise ConfigError(
            "the oracle reasoner reads ground truth, but the observation has none: run it in "
            "simulation (the simulator attaches ground truth to each observation)"
        )
    for opening in gt.openings:
        if opening.is_exit:
            return opening
    raise ConfigError("the oracle reasoner found no opening with is_exit=True in the scene")


def true_mark(view: OpeningView, marks: Sequence[Mark], min_share: float = 0.5) -> int | None:
    """The id of the mark whose box holds the largest share (>= ``min_share``) of the view."""
    best, best_share = None, min_share
    for m in marks:
        share = view.share_in(m.box_xyxy)
        if share >= best_share and (best is None or share > best_share):
            best, best_share = m.id, share
    return best


class OracleReasoner:
    """ORACLE reasoner: answers from ground truth (see the module doc).

    Args:
        config: Settings; defaults to :class:`OracleReasonerConfig()`.
        **options: :class:`OracleReasonerConfig` fields overriding ``config``.
    """

    name = "oracle"
    uses_vlm = False
    is_oracle = True
    stands_for_vlm = True  # the score a perfect VLM would reach: asked as a VLM is

    def __init__(self, config: OracleReasonerConfig | None = None, **options: Any) -> None:
        base = config if config is not None else OracleReasonerConfig()
        try:
            self.config = dataclasses.replace(base, **options)
        except TypeError as exc:
            valid = ", ".join(f.name for f in dataclasses.fields(OracleReasonerConfig))
            raise ConfigError(f"oracle reasoner: {exc}; valid options: {valid}") from None

    def ask(self, state: str, observation: Observation, context: ReasonerContext) -> Reply:
        """The ground-truth answer for ``observation``."""
        t0 = time.monotonic()
        name = canonical_state(state)
        cfg = self.config
        view = opening_view(
            observation, exit_opening(observation), cfg.grid, cfg.occlusion_tolerance_m
        )
        visible = len(view.visible_uv) >= cfg.min_visible_samples and view.box_xyxy is not None
        size = (observation.intrinsics.width, observation.intrinsics.height)
        box = box_from_pixels(view.box_xyxy, size) if visible and view.box_xyxy else None
        mark = true_mark(view, context.marks, cfg.min_mark_share) if visible else None
        if visible:
            action = NextAction.APPROACH_TARGET
            why = f"the exit is visible {view.distance_m:.1f} m away"
            why += f", inside mark {mark}" if mark is not None else ", no mark covers it"
        else:
            left = view.bearing_left_deg > 0
            action = NextAction.TURN_LEFT if left else NextAction.TURN_RIGHT
            why = f"the exit is not visible; it lies {abs(view.bearing_left_deg):.0f} deg to the "
            why += "left" if left else "right"
        allowed = context.allowed_actions or DEFAULT_ALLOWED_ACTIONS[name]
        if action not in allowed:
            why += f" ({action.value} not allowed in {name}; {cfg.fallback_action.value})"
            action = cfg.fallback_action
        return Reply(
            target_visible=visible,
            target_box=box,
            next_action=action,
            reasoning=f"{ORACLE_LABEL}: {why}.",
            parse_ok=True,
            parse_mode="direct",
            prompt_id=f"oracle:{name}",
            latency_s=time.monotonic() - t0,
            backend="oracle",
            used_vlm=False,
            state=name,
            mark=mark,
            target_phrase="exit doorway" if visible and mark is None else None,
        )
