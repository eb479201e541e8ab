"""Small pixel-mask and ray helpers shared by the grounders and door localization. Pure numpy.

Frames follow :mod:`optisight.types`: pixel ``(u, v)`` = (column, row); camera frame OpenCV;
depth is z-depth in metres.
"""

from __future__ import annotations

import numpy as np
from scipy import ndimage


def box_from_mask(mask: np.ndarray) -> tuple[float, float, float, float] | None:
    """The tight pixel box ``(x_min, y_min, x_max, y_max)`` of a boolean mask.

    The box spans pixel edges, so a single pixel at ``(u, v)`` gives ``(u, v, u + 1, v + 1)``.

    >>> m = np.zeros((4, 5), bool); m[1:3, 2:4] = True
    >>> box_from_mask(m)
    (2.0, 1.0, 4.0, 3.0)
    >>> box_from_mask(np.zeros((2, 2), bool)) is None
    True
    """
    rows = np.flatnonzero(mask.any(axis=1))
    if rows.size == 0:
        return None
    cols = np.flatnonzero(mask.any(axis=0))
    return (float(cols[0]), float(rows[0]), float(cols[-1] + 1), float(rows[-1] + 1))


def boundary_band(mask: np.ndarray, width_px: int) -> np.ndarray:
    """Pixels within ``width_px`` of the mask's boundary, on both sides of it.

    >>> m = np.zeros((9, 9), bool); m[2:7, 2:7] = True
    >>> int(boundary_band(m, 1).sum())   # 7x7 ring out + 3x3 core removed
    40
    """
    if width_px <= 0:
        return np.zeros_like(mask, dtype=bool)
    structure = ndimage.generate_binary_structure(2, 2)
    grown = ndimage.binary_dilation(mask, structure, iterations=width_px)
    shrunk = ndimage.binary_erosion(mask, structure, iterations=width_px, border_value=1)
    return grown & ~shrunk


def morph_signed(mask: np.ndarray, pixels: int) -> np.ndarray:
    """Dilate a mask by ``pixels`` (> 0) or erode it by ``-pixels`` (< 0); 0 returns a copy."""
    if pixels == 0:
        return mask.copy()
    structure = ndimage.generate_binary_structure(2, 1)
    if pixels > 0:
        return ndimage.binary_dilation(mask, structure, iterations=pixels)
    return ndimage.binary_erosion(mask, structure, iterations=-pixels)


def quad_ray_hits(
    corners_world: np.ndarray, origin_world: np.ndarray, dir_world: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Where pixel rays cross a planar rectangle.

    Args:
        corners_world: ``(4, 3)`` corners in order bottom-left, bottom-right, top-right,
            top-left.
        origin_world: ``(3,)`` ray origin (the optical centre).
        dir_world: ``(..., 3)`` ray directions scaled to z-depth
            (see :func:`optisight.geometry.camera.world_rays`).

    Returns:
        ``(inside, t)``: a ``(...)`` flag for rays that cross the rectangle in front of the
        camera and the z-depth ``t`` in metres of the crossing (``inf`` where none).
    """
    c = np.asarray(corners_world, dtype=float)
    e1, e2 = c[1] - c[0], c[3] - c[0]
    normal = np.cross(e1, e2)
    denom = dir_world @ normal
    with np.errstate(divide="ignore", invalid="ignore"):
        t = ((c[0] - origin_world) @ normal) / denom
    ok = np.isfinite(t) & (t > 1e-6)
    t = np.where(ok, t, np.inf)
    rel = origin_world + np.where(ok[..., None], t[..., None], 0.0) * dir_world - c[0]
    a = rel @ e1 / float(e1 @ e1)
    b = rel @ e2 / float(e2 @ e2)
    inside = ok & (a >= 0.0) & (a <= 1.0) & (b >= 0.0) & (b <= 1.0)
    return inside, np.where(inside, t, np.inf)
