"""Array operations behind the obstacle map's derived layers (pure numpy/scipy)."""

from __future__ import annotations

import functools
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
    # The nearest-cell indices, then the distances from them in integers (exact, and cheaper
    # than letting ``distance_transform_edt`` square and sum float index differences).
    nearest = np.empty((2, *mask.shape), dtype=np.int32)
    ndimage.distance_transform_edt(
        ~mask, return_distances=False, return_indices=True, indices=nearest
    )
    rows, cols = _cell_indices(mask.shape)
    d_rows = nearest[0] - rows
    d_cols = nearest[1] - cols
    d_rows *= d_rows
    d_cols *= d_cols
    d_rows += d_cols
    return np.sqrt(d_rows, dtype=np.float64) * resolution_m


@functools.lru_cache(maxsize=8)
def _cell_indices(shape: tuple[int, int]) -> tuple[np.ndarray, np.ndarray]:
    """``(rows, cols)`` int32 index grids of ``shape`` (read-only, shared)."""
    rows, cols = np.indices(shape, dtype=np.int32)
    return readonly(rows), readonly(cols)


def grow_square(mask: np.ndarray, k: int) -> np.ndarray:
    """``mask`` dilated by a ``(2k+1) x (2k+1)`` square, clipped at the window edges.

    The same as ``ndimage.maximum_filter(mask, size=2 * k + 1)`` (whose default reflecting
    border never adds cells for a maximum), computed with shifted ORs: a few times faster on
    the map's small boolean layers.

    >>> m = np.zeros((5, 5), dtype=bool); m[0, 0] = True
    >>> grow_square(m, 1).astype(int).sum(axis=0).tolist()
    [2, 2, 0, 0, 0]
    """
    out = np.array(mask, dtype=bool, copy=True)
    if k <= 0:
        return out
    rows = np.flatnonzero(out.any(axis=1))
    if rows.size == 0:
        return out
    cols = np.flatnonzero(out.any(axis=0))
    # Only cells within k of a set cell change: work on the bounding box grown by k.
    box = (
        slice(max(int(rows[0]) - k, 0), int(rows[-1]) + k + 1),
        slice(max(int(cols[0]) - k, 0), int(cols[-1]) + k + 1),
    )
    _grow_in_place(out[box], k)
    return out


def _grow_in_place(a: np.ndarray, k: int) -> None:
    """Dilate the boolean 2-D array ``a`` in place by a ``(2k+1)`` square (clipped)."""
    for axis in (0, 1):
        src = a.copy()
        n = a.shape[axis]
        for s in range(1, min(k, n - 1) + 1):
            if axis == 0:
                a[s:] |= src[:-s]
                a[:-s] |= src[s:]
            else:
                a[:, s:] |= src[:, :-s]
                a[:, :-s] |= src[:, s:]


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
