"""Array operations behind the obstacle map's derived layers (pure numpy/scipy)."""

from __future__ import annotations

from typing import Any

import numpy as np
from scipy import ndimage

from optisight.mapping.config import ObstacleMapConfig


def long_regions(mask: np.ndarray, config: ObstacleMapConfig) -> np.ndarray:
    """Cells of the 8-connected regions of ``mask`` whose main-axis length reaches
    ``wall_min_length_m`` (from second moments: a uniform segment of length L has variance
    L^2 / 12 along it)."""
    if not mask.any():
        return np.zeros_like(mask)
    labels, n = ndimage.label(mask, structure=np.ones((3, 3), dtype=bool))
    iy, ix = np.nonzero(mask)
    lab = labels[iy, ix]
    count = np.maximum(np.bincount(lab, minlength=n + 1), 1).astype(float)

    def mean(v: np.ndarray) -> np.ndarray:
        return np.bincount(lab, weights=v, minlength=n + 1) / count

    x, y = ix.astype(float), iy.astype(float)
    mx, my = mean(x), mean(y)
    sxx = mean(x * x) - mx * mx + 1.0 / 12.0  # + a cell's own extent
    syy = mean(y * y) - my * my + 1.0 / 12.0
    sxy = mean(x * y) - mx * my
    major = (sxx + syy) / 2 + np.sqrt(((sxx - syy) / 2) ** 2 + sxy**2)
    long_label = np.sqrt(12.0 * np.maximum(major, 0.0)) * config.resolution_m
    is_long = long_label >= config.wall_min_length_m
    is_long[0] = False
    return is_long[labels]


def distance_m(mask: np.ndarray, resolution_m: float) -> np.ndarray:
    """Euclidean distance in metres from every cell centre to the nearest set cell centre
    (``inf`` everywhere if ``mask`` is empty)."""
    if not mask.any():
        return np.full(mask.shape, np.inf)
    return ndimage.distance_transform_edt(~mask) * resolution_m


def readonly(a: np.ndarray) -> np.ndarray:
    """A read-only view of ``a``."""
    v = a.view()
    v.setflags(write=False)
    return v


def shift_cells(a: np.ndarray, shift: np.ndarray, fill: Any) -> np.ndarray:
    """``out[iy, ix] = a[iy + sy, ix + sx]`` with ``fill`` where that falls outside."""
    sx, sy = int(shift[0]), int(shift[1])
    ny, nx = a.shape
    out = np.full_like(a, fill)
    if abs(sx) >= nx or abs(sy) >= ny:
        return out
    src_x = slice(max(sx, 0), nx + min(sx, 0))
    dst_x = slice(max(-sx, 0), nx + min(-sx, 0))
    src_y = slice(max(sy, 0), ny + min(sy, 0))
    dst_y = slice(max(-sy, 0), ny + min(-sy, 0))
    out[dst_y, dst_x] = a[src_y, src_x]
    return out
