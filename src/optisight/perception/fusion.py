"""Fusion of door targets from several inference passes / views, in world coordinates.

The agent takes up to three passes from slightly different views (a few degrees of pan, or the
next frame) instead of re-running the detector on an unchanged frame.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from optisight.errors import PerceptionError
from optisight.perception.door_target import DoorTarget


@dataclass(frozen=True)
class FusionConfig:
    """Settings of :func:`fuse_door_targets`.

    Attributes:
        outlier_radius_m: Targets whose centre is farther than this from the robust centre are
            rejected.
        agreement_scale_m: Spread of the kept centres at which confidence drops by ``1/e``.
        goal_offset_m: The fused goal lies this far beyond the fused centre.
    """

    outlier_radius_m: float = 0.3
    agreement_scale_m: float = 0.15
    goal_offset_m: float = 0.5


def fuse_door_targets(
    targets: Sequence[DoorTarget], config: FusionConfig | None = None
) -> DoorTarget:
    """Fuse door targets from several passes/views into one (world coordinates).

    The centre is a confidence-weighted mean of the targets within ``outlier_radius_m`` of their
    geometric median; normals are sign-aligned with the most confident target and averaged;
    width and height are medians; the confidence is the kept targets' mean confidence times the
    kept fraction times ``exp(-spread / agreement_scale_m)``. With two targets that disagree,
    the more confident one is kept, at half its confidence.

    Raises:
        PerceptionError: If ``targets`` is empty.
    """
    cfg = config or FusionConfig()
    if not targets:
        raise PerceptionError("fuse_door_targets needs at least one target")
    n_all = len(targets)
    centres = np.array([t.center_xy for t in targets], dtype=float)
    conf = np.array([max(t.confidence, 1e-6) for t in targets])
    median = _geometric_median(centres)
    keep = np.linalg.norm(centres - median, axis=1) <= cfg.outlier_radius_m
    if not keep.any() or (n_all == 2 and not keep.all()):
        keep = np.zeros(n_all, dtype=bool)
        keep[int(np.argmax(conf))] = True
    idx = np.flatnonzero(keep)
    w = conf[idx] / conf[idx].sum()
    centre = (centres[idx] * w[:, None]).sum(axis=0)
    ref = targets[int(idx[int(np.argmax(conf[idx]))])].normal_xy
    kept = [targets[int(i)] for i in idx]
    normals = np.array([t.normal_xy * (1.0 if t.normal_xy @ ref >= 0 else -1.0) for t in kept])
    normal = (normals * w[:, None]).sum(axis=0)
    normal = normal / max(float(np.linalg.norm(normal)), 1e-9)
    spread = float(np.sqrt(np.mean(np.sum((centres[idx] - centre) ** 2, axis=1))))
    confidence = float(np.mean(conf[idx])) * len(idx) / n_all
    confidence *= math.exp(-spread / cfg.agreement_scale_m)
    if n_all == 2 and len(idx) == 1:  # a tie of two: keep the confident one at half
        confidence = 0.5 * float(conf[idx[0]])
    return DoorTarget(
        center_xy=centre,
        normal_xy=normal,
        width_m=float(np.median([t.width_m for t in kept])),
        height_m=float(np.median([t.height_m for t in kept])),
        goal_xy=centre + cfg.goal_offset_m * normal,
        confidence=float(np.clip(confidence, 0.0, 1.0)),
        n_inliers=int(sum(t.n_inliers for t in kept)),
        source=f"fused:{len(idx)}/{n_all}",
        partial=all(t.partial for t in kept),
        attributes={
            "spread_m": round(spread, 4),
            "rejected": [int(i) for i in np.flatnonzero(~keep)],
            "sources": sorted({t.source for t in kept}),
        },
    )


def _geometric_median(points: np.ndarray, iterations: int = 50) -> np.ndarray:
    """Weiszfeld's algorithm; the coordinate-wise median for fewer than 3 points."""
    guess = np.median(points, axis=0)
    if len(points) < 3:
        return guess
    for _ in range(iterations):
        dist = np.maximum(np.linalg.norm(points - guess, axis=1), 1e-9)
        new = (points / dist[:, None]).sum(axis=0) / (1.0 / dist).sum()
        if np.linalg.norm(new - guess) < 1e-7:
            return new
        guess = new
    return guess
