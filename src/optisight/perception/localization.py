"""Door localization: from a door detection (mask) and depth to a 3D target on the floor.

The door centre is NOT taken from box corners (whose depth often sees through the opening).
Instead, :func:`localize_door`:

1. fits the wall plane (vertical) robustly with RANSAC on the FRAME pixels: the band around the
   mask's boundary plus the wall around the box, never the pixels that see through the opening
   (floor points are left out; depth-geometry detections bring their own plane);
2. intersects every mask pixel's view ray with that plane, giving wall coordinates
   ``(s along the wall, h height)``; the pixels whose depth lies beyond the plane are the
   opening (the jamb reveal included), so their ``s`` extent is jamb to jamb; the threshold
   centre is the middle of that extent on the floor, moved into the wall's mid-plane by half
   the wall thickness (measured on the jamb reveals when they are visible);
3. rejects masks that do not see through (a closed door, a painting, a mirror) and openings
   with a wall below them (a window).

:func:`fuse_door_targets` fuses the targets of up to three passes taken from slightly
different views, in world coordinates (robust centre, sign-aligned normals, outlier rejection,
confidence from agreement).
"""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from optisight.errors import ConfigError, PerceptionError
from optisight.geometry.camera import pixel_grid, world_rays
from optisight.perception.door_target import DoorTarget
from optisight.perception.fusion import FusionConfig, fuse_door_targets
from optisight.perception.masks import boundary_band
from optisight.perception.planes import WallLine, fit_wall_line
from optisight.types import Detection, Observation

__all__ = [
    "DoorTarget",
    "FusionConfig",
    "LocalizationConfig",
    "WallLine",
    "fit_wall_line",
    "fuse_door_targets",
    "localize_door",
]

logger = logging.getLogger(__name__)


@dataclass(frozen=True)
class LocalizationConfig:
    """Settings of :func:`localize_door`.

    Attributes:
        band_px: Half-width of the band around the mask boundary used for the plane fit;
            ``0`` picks ``max(2, width / 100)``.
        context_frac: The box is grown by this fraction of its size (each side) to take in the
            wall around it.
        ransac_iterations: RANSAC line hypotheses.
        inlier_tol_m: Point-to-plane distance of an inlier.
        min_inliers: Fewer plane inliers give no target.
        floor_clearance_m: Points lower than this are floor and never used for the plane.
        through_margin_m: A mask pixel sees through the opening when its depth lies this far
            beyond the plane (or is ``inf``).
        min_through_fraction: Masks with fewer see-through pixels are not openings (closed doors,
            paintings, mirrors) and give no target.
        max_sill_m: Openings whose see-through part starts higher than this, with wall observed
            below, are windows and give no target.
        default_wall_thickness_m: Wall thickness assumed when no jamb reveal is visible (the
            threshold centre lies in the wall's mid-plane, half a thickness behind the face).
        max_wall_thickness_m: A reveal reaching deeper than this is not (only) a jamb (an open
            leaf continues it), and the default thickness is used.
        goal_offset_m: The goal lies this far beyond the threshold along the normal.
        seed: Seed of the RANSAC generator.
    """

    band_px: int = 0
    context_frac: float = 0.2
    ransac_iterations: int = 200
    inlier_tol_m: float = 0.03
    min_inliers: int = 30
    floor_clearance_m: float = 0.08
    through_margin_m: float = 0.02
    min_through_fraction: float = 0.15
    max_sill_m: float = 0.3
    default_wall_thickness_m: float = 0.12
    max_wall_thickness_m: float = 0.3
    goal_offset_m: float = 0.5
    seed: int = 0

    def __post_init__(self) -> None:
        if self.ransac_iterations < 1 or self.inlier_tol_m <= 0 or self.min_inliers < 2:
            raise ConfigError(
                "LocalizationConfig: ransac_iterations >= 1, inlier_tol_m > 0, min_inliers >= 2"
            )


def _wall_from_attributes(attributes: dict[str, Any], camera_xy: np.ndarray) -> WallLine | None:
    if "plane_point" not in attributes or "plane_normal" not in attributes:
        return None
    point = np.asarray(attributes["plane_point"], dtype=float)[:2]
    normal = np.asarray(attributes["plane_normal"], dtype=float)[:2]
    norm = float(np.linalg.norm(normal))
    if norm < 1e-9:
        return None
    normal = normal / norm
    if (camera_xy - point) @ normal < 0:
        normal = -normal
    n_inl = int(attributes.get("plane_inliers", 0))
    return WallLine(point, normal, n_inl, float(attributes.get("plane_inlier_ratio", 1.0)))


def localize_door(
    detection: Detection, observation: Observation, config: LocalizationConfig | None = None
) -> DoorTarget | None:
    """Lift a door detection to a :class:`DoorTarget` (see the module docstring).

    Args:
        detection: A doorway detection; its ``mask`` is used (the box if there is none). If its
            ``attributes`` hold ``plane_point`` and ``plane_normal`` (world, from depth-geometry)
            that plane is used instead of fitting one.
        observation: The observation it was detected in (depth, intrinsics, pose).
        config: Settings; defaults if ``None``.

    Returns:
        The target, or ``None`` when the evidence does not show an opening that reaches the floor
        (no wall plane, nothing seen through the mask, or a wall below the opening).
    """
    cfg = config or LocalizationConfig()
    k = observation.intrinsics
    H, W = k.height, k.width
    mask = _detection_mask(detection, H, W)
    if not mask.any():
        return None
    T = observation.T_world_camera
    camera_xy = T[:2, 3]
    depth = observation.depth_m.astype(float)
    finite = np.isfinite(depth) & (depth > 0)

    # region of interest: the box grown by context_frac
    x0, y0, x1, y1 = detection.box_xyxy
    gx, gy = cfg.context_frac * (x1 - x0), cfg.context_frac * (y1 - y0)
    c0, c1 = max(0, int(x0 - gx)), min(W, math.ceil(x1 + gx))
    r0, r1 = max(0, int(y0 - gy)), min(H, math.ceil(y1 + gy))
    us, vs = pixel_grid(k)
    us, vs = us[r0:r1, c0:c1], vs[r0:r1, c0:c1]
    m = mask[r0:r1, c0:c1]
    d = depth[r0:r1, c0:c1]
    fin = finite[r0:r1, c0:c1]
    origin, dirs = world_rays(k, T, us, vs)
    pts = origin + np.where(fin, d, 0.0)[..., None] * dirs

    wall = _wall_from_attributes(detection.attributes, camera_xy)
    if wall is None:
        band = cfg.band_px or max(2, round(W / 100))
        frame = (boundary_band(m, band) | ~m) & fin & (pts[..., 2] > cfg.floor_clearance_m)
        rng = np.random.default_rng(cfg.seed)
        fit = fit_wall_line(
            pts[frame][:, :2],
            camera_xy,
            cfg.inlier_tol_m,
            cfg.ransac_iterations,
            rng,
            cfg.min_inliers,
        )
        if fit is None:
            logger.debug("localize_door: no wall plane around the mask")
            return None
        wall = fit[0]
    n, t_dir, p0 = wall.normal_xy, wall.direction_xy, wall.point_xy

    # wall coordinates of every ROI pixel's ray crossing of the plane
    denom = dirs[..., :2] @ n
    with np.errstate(divide="ignore", invalid="ignore"):
        t_plane = ((p0 - origin[:2]) @ n) / denom
    hits = np.isfinite(t_plane) & (t_plane > 0)
    X = origin + np.where(hits, t_plane, 0.0)[..., None] * dirs
    s = (X[..., :2] - p0) @ t_dir
    h = X[..., 2]
    # signed: + toward the camera; no hit (inf) is through, an invalid reading (0/nan) unknown
    far = np.isposinf(depth[r0:r1, c0:c1])
    sd = np.where(fin, (pts[..., :2] - p0) @ n, np.where(far, -np.inf, np.nan))
    through = hits & (sd < -cfg.through_margin_m) & (h > -0.05)
    on_plane = hits & (np.abs(sd) < max(cfg.inlier_tol_m, 0.04))

    mt = m & through
    n_mask = int((m & hits).sum())
    n_through = int(mt.sum())
    if n_mask == 0 or n_through < max(10, cfg.min_through_fraction * n_mask):
        logger.debug(
            "localize_door: %d of %d mask pixels see through: not an opening", n_through, n_mask
        )
        return None
    s_t, h_t = s[mt], h[mt]
    s_lo, s_hi = np.percentile(s_t, [0.5, 99.5])
    # pixel centres lie half a pixel inside the opening's edges: add that back
    ds = np.abs(np.diff(s, axis=1))[mt[:, 1:] & mt[:, :-1]]
    half_px = 0.5 * float(np.median(ds)) if ds.size else 0.0
    s_lo, s_hi = s_lo - half_px, s_hi + half_px
    sill = float(np.percentile(h_t, 2.0))
    top = float(np.percentile(h_t, 99.5))
    width = float(s_hi - s_lo)
    bottom_seen = True
    if sill > cfg.max_sill_m:
        inner = (s > s_lo + 0.15 * width) & (s < s_hi - 0.15 * width)
        below = inner & hits & (h > 0.05) & (h < sill - 0.05)
        n_below = int(below.sum())
        n_wall_below = int((below & on_plane).sum())
        if n_wall_below >= max(10, 0.3 * n_below):
            logger.debug("localize_door: wall below the opening (sill %.2f m): a window", sill)
            return None
        bottom_seen = False
    u_t = us[mt]
    partial = bool(u_t.min() <= 1 or u_t.max() >= W - 2)
    top_seen = bool(vs[mt].min() > 1)

    # wall thickness from the jamb reveals (points ON the jamb faces, behind the near plane)
    s_pt = (pts[..., :2] - p0) @ t_dir
    reveal = mt & fin & (pts[..., 2] > 0.1)
    depths = []
    edges = [s_lo, s_hi]
    for i_edge, edge in enumerate((s_lo, s_hi)):
        near = reveal & (np.abs(s_pt - edge) < max(0.05, 3.0 * half_px))
        first = near & (-sd < 0.1)  # the first 10 cm behind the face are jamb for sure
        if not first.any():
            continue
        # a jamb face is perpendicular to the wall: its points keep one s exactly (an open
        # leaf hinged there drifts away from it, unless it stands at 90 deg)
        s_jamb = float(np.median(s_pt[first]))
        side = near & (np.abs(s_pt - s_jamb) < 0.01)
        if int(side.sum()) >= 10:
            edges[i_edge] = s_jamb  # the jamb face IS the edge (exact even at grazing angles)
        d_side = -sd[side]
        # trust a reveal only when it is resolved (several pixel columns) and ends within a
        # plausible wall thickness (a leaf at 90 deg continues it far beyond)
        if np.unique(us[side]).size >= 3 and d_side.max() < cfg.max_wall_thickness_m:
            depths.append(float(np.percentile(d_side, 95)))
    depth_est = max(depths) if depths else 0.0
    if depth_est >= 0.02:
        thickness, thickness_seen = depth_est, True
    else:
        thickness, thickness_seen = cfg.default_wall_thickness_m, False
    s_lo, s_hi = min(edges), max(edges)
    width = float(s_hi - s_lo)
    normal_through = -n
    center = p0 + 0.5 * (s_lo + s_hi) * t_dir + 0.5 * thickness * normal_through
    confidence = float(detection.score) * (0.5 + 0.5 * min(1.0, wall.inlier_ratio / 0.6))
    if partial:
        confidence *= 0.5
    if not bottom_seen:
        confidence *= 0.7
    return DoorTarget(
        center_xy=center,
        normal_xy=normal_through,
        width_m=width,
        height_m=top,
        goal_xy=center + cfg.goal_offset_m * normal_through,
        confidence=float(np.clip(confidence, 0.0, 1.0)),
        n_inliers=int(wall.n_inliers),
        source=f"{detection.source or 'unknown'}:mask",
        partial=partial,
        attributes={
            "plane_point_xy": [float(v) for v in p0],
            "plane_normal_xy": [float(v) for v in n],
            "plane_inlier_ratio": round(float(wall.inlier_ratio), 4),
            "n_through": n_through,
            "through_fraction": round(n_through / n_mask, 4),
            "sill_m": round(sill, 4),
            "bottom_seen": bottom_seen,
            "top_seen": top_seen,
            "wall_thickness_m": round(thickness, 4),
            "wall_thickness_seen": thickness_seen,
        },
    )


def _detection_mask(detection: Detection, height: int, width: int) -> np.ndarray:
    if detection.mask is not None:
        if detection.mask.shape != (height, width):
            raise PerceptionError(
                f"detection mask {detection.mask.shape} does not match the image "
                f"({height}, {width})"
            )
        return detection.mask.astype(bool)
    x0, y0, x1, y1 = detection.box_xyxy
    mask = np.zeros((height, width), dtype=bool)
    mask[
        max(0, int(y0)) : min(height, math.ceil(y1)),
        max(0, int(x0)) : min(width, math.ceil(x1)),
    ] = True
    return mask
