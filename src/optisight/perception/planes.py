"""Robust fitting of vertical wall planes (lines on the floor) with RANSAC. Pure numpy."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

_CHUNK = 16
"""Hypotheses scored at once by :func:`_best_hypothesis`."""


@dataclass(frozen=True)
class WallLine:
    """A vertical plane seen from above: ``n . (xy - point) = 0``.

    Attributes:
        point_xy: ``(2,)`` a point on the line.
        normal_xy: ``(2,)`` unit normal pointing to the camera's side.
        n_inliers: Points that support it.
        inlier_ratio: ``n_inliers`` over the points tried.
    """

    point_xy: np.ndarray
    normal_xy: np.ndarray
    n_inliers: int
    inlier_ratio: float

    @property
    def direction_xy(self) -> np.ndarray:
        """Unit direction along the wall (normal rotated clockwise)."""
        return np.array([self.normal_xy[1], -self.normal_xy[0]])


def fit_wall_line(
    points_xy: np.ndarray,
    camera_xy: np.ndarray,
    tol_m: float,
    iterations: int,
    rng: np.random.Generator,
    min_inliers: int = 2,
    max_score_points: int = 3000,
) -> tuple[WallLine, np.ndarray] | None:
    """RANSAC + least-squares refit of a 2D line to floor-projected points.

    Args:
        points_xy: ``(N, 2)`` points, metres.
        camera_xy: ``(2,)`` where the camera stands; the normal is oriented toward it.
        tol_m: Inlier distance.
        iterations: Number of 2-point hypotheses.
        rng: Random generator.
        min_inliers: Fewer inliers give ``None``.
        max_score_points: Hypotheses are scored on a random subset of this many points.

    Returns:
        ``(line, inlier_mask)`` or ``None``.
    """
    n = len(points_xy)
    if n < max(2, min_inliers):
        return None
    i = rng.integers(0, n, size=iterations)
    j = rng.integers(0, n, size=iterations)
    d = points_xy[j] - points_xy[i]
    length = np.linalg.norm(d, axis=1)
    good = length > 4 * tol_m
    if not good.any():
        return None
    i, d, length = i[good], d[good], length[good]
    normals = np.stack([-d[:, 1], d[:, 0]], axis=1) / length[:, None]
    # score hypotheses on at most max_score_points points
    score_pts = points_xy
    if n > max_score_points:
        score_pts = points_xy[rng.choice(n, size=max_score_points, replace=False)]
    best = _best_hypothesis(score_pts, points_xy[i], normals, tol_m)
    normal = normals[best]
    point = points_xy[i[best]]
    inliers = np.abs((points_xy - point) @ normal) < tol_m
    for _ in range(2):  # least-squares refit on the inliers
        if inliers.sum() < 2:
            return None
        p = points_xy[inliers]
        centre = p.mean(axis=0)
        _, _, vt = np.linalg.svd(p - centre, full_matrices=False)
        normal, point = vt[1], centre
        inliers = np.abs((points_xy - point) @ normal) < tol_m
    count = int(inliers.sum())
    if count < min_inliers:
        return None
    if (np.asarray(camera_xy) - point) @ normal < 0:
        normal = -normal
    return WallLine(point, normal / np.linalg.norm(normal), count, count / n), inliers


def _best_hypothesis(
    score_pts: np.ndarray, anchors: np.ndarray, normals: np.ndarray, tol_m: float
) -> int:
    """Index of the first hypothesis ``(anchor, normal)`` with the most points within ``tol_m``.

    The signed distance of every point from every line is ``(x - ax) nx + (y - ay) ny``, computed
    per coordinate in place, in chunks of :data:`_CHUNK` hypotheses (small enough to stay in the
    CPU cache). The chunking does not change the answer.
    """
    sx = np.ascontiguousarray(score_pts[:, 0])
    sy = np.ascontiguousarray(score_pts[:, 1])
    best_count, best = -1, 0
    for start in range(0, len(anchors), _CHUNK):
        a, nrm = anchors[start : start + _CHUNK], normals[start : start + _CHUNK]
        dist = np.subtract(sx[None, :], a[:, 0:1])
        dist *= nrm[:, 0:1]
        dy = np.subtract(sy[None, :], a[:, 1:2])
        dy *= nrm[:, 1:2]
        dist += dy
        np.abs(dist, out=dist)
        counts = np.count_nonzero(dist < tol_m, axis=1)
        k = int(np.argmax(counts))
        if counts[k] > best_count:
            best_count, best = int(counts[k]), start + k
    return best
