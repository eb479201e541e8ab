"""The likelihood field of scan matching, sampled at the points of many candidate poses.

The field is ``exp(-d^2 / 2 sigma^2)``, ``d`` the clearance at cell centres, interpolated
bilinearly: nearest-cell lookups would make a score flat within a cell and let a half-cell
shift win on quantization alone. It is evaluated only over the cells the points can touch (the
same values as over the whole map: bilinear interpolation reads the 4 cells around a point).

:func:`sample_shifted` scores a grid of shifts of every point at once. When the shift step
divides the cell (half a cell by default) the field is first resampled at the shift step (its
bilinear interpolant is unchanged: within each finer cell it is the same bilinear function),
so that every shift of a point falls at the same place within a finer cell: one set of
interpolation weights per point, and one patch of finer-grid values serves all its shifts.
That reads 36 values per point for a 5 x 5 shift grid instead of 100.
"""

from __future__ import annotations

import math

import numpy as np
from scipy import ndimage

from optisight.mapping.obstacle_map import ObstacleMap


def sample_field(
    clearance_m: np.ndarray, sigma_m: float, grid: ObstacleMap, xy: np.ndarray
) -> np.ndarray:
    """The field at world points ``(..., 2)``; 0 outside the map window."""
    f = (xy - grid.origin_xy) / grid.resolution_m - 0.5
    cols, rows = f[..., 0].ravel(), f[..., 1].ravel()
    window = _window(clearance_m.shape, rows, cols, 0)
    if window is None:
        return np.zeros(xy.shape[:-1])
    (r0, r1), (c0, c1) = window
    field = np.exp(-0.5 * (clearance_m[r0:r1, c0:c1] / sigma_m) ** 2)
    out = ndimage.map_coordinates(
        field, [rows - r0, cols - c0], order=1, mode="grid-constant", cval=0.0, prefilter=False
    )
    return out.reshape(xy.shape[:-1])


def sample_shifted(
    clearance_m: np.ndarray,
    sigma_m: float,
    grid: ObstacleMap,
    xy: np.ndarray,
    steps: int,
    step_m: float,
) -> np.ndarray:
    """The field at ``xy + (i, j) * step_m`` for ``i, j`` in ``-steps .. steps``.

    Args:
        clearance_m: ``(ny, nx)`` clearance of the map's cells.
        sigma_m: Width of the field.
        grid: The map (origin and resolution).
        xy: ``(K, N, 2)`` world points of ``K`` rotations.
        steps: Shifts on each side along each axis.
        step_m: Shift step.

    Returns:
        ``(K, S, N)``, ``S = (2 steps + 1)^2`` shifts ordered as
        ``meshgrid(shifts, shifts, indexing="ij")`` ravelled (``x`` shift major).
    """
    res = grid.resolution_m
    up = round(res / step_m)
    shifts = np.arange(-steps, steps + 1) * step_m
    if steps == 0 or up < 1 or not math.isclose(up * step_m, res, rel_tol=1e-9):
        sx, sy = np.meshgrid(shifts, shifts, indexing="ij")
        q = xy[:, None] + np.stack([sx.ravel(), sy.ravel()], -1)[None, :, None]
        return sample_field(clearance_m, sigma_m, grid, q)
    k, n = xy.shape[:2]
    f = (xy - grid.origin_xy) / res - 0.5
    cols, rows = f[..., 0].ravel(), f[..., 1].ravel()
    reach = steps / up + 1.0  # cells a shifted point can lie from its unshifted place
    window = _window(clearance_m.shape, rows, cols, reach)
    if window is None:
        return np.zeros((k, len(shifts) ** 2, n))
    (r0, r1), (c0, c1) = window
    field = np.exp(-0.5 * (clearance_m[r0:r1, c0:c1] / sigma_m) ** 2)
    # zero nodes around the field: a point whose patch leaves them reads zeros only
    pad = 2 * steps + up + 2
    fine = _resampled(field, up, pad)
    gr = (rows - r0) * up + pad  # fine-grid coordinates of every unshifted point
    gc = (cols - c0) * up + pad
    ir, ic = np.floor(gr).astype(np.int64), np.floor(gc).astype(np.int64)
    wr, wc = (gr - ir)[:, None, None], (gc - ic)[:, None, None]
    height, width = fine.shape
    inside = (ir >= steps) & (ir < height - steps - 1) & (ic >= steps) & (ic < width - steps - 1)
    base = np.where(inside, ir * width + ic, steps * width + steps)
    offsets = np.arange(-steps, steps + 2)
    patch = fine.ravel().take(base[:, None, None] + (offsets[:, None] * width + offsets))
    along = patch[:, :, :-1] + (patch[:, :, 1:] - patch[:, :, :-1]) * wc  # (K N, 2s+2, 2s+1)
    out = along[:, :-1] + (along[:, 1:] - along[:, :-1]) * wr  # (K N, y shift, x shift)
    out[~inside] = 0.0
    return out.reshape(k, n, -1, len(shifts)).transpose(0, 3, 2, 1).reshape(k, -1, n)


def _window(
    shape: tuple[int, ...], rows: np.ndarray, cols: np.ndarray, reach: float
) -> tuple[tuple[int, int], tuple[int, int]] | None:
    """Rows and columns ``[lo, hi)`` of the cells that points ``reach`` cells around
    ``(rows, cols)`` can read; None when there are none."""
    if not rows.size:
        return None
    ny, nx = shape
    r0, c0 = (max(math.floor(v.min() - reach), 0) for v in (rows, cols))
    r1 = min(math.floor(rows.max() + reach) + 2, ny)
    c1 = min(math.floor(cols.max() + reach) + 2, nx)
    if r1 <= r0 or c1 <= c0:
        return None
    return (r0, r1), (c0, c1)


def _resampled(field: np.ndarray, up: int, pad: int) -> np.ndarray:
    """``field``'s bilinear interpolant at every ``1/up`` cell, zero beyond the cells (as
    ``map_coordinates`` with ``grid-constant`` reads it: it falls to 0 over the cell beyond
    the last), with zero nodes around, ``pad`` in all from the first cell's node."""
    fine = np.pad(field, 1)  # the interpolant reaches 0 one cell beyond the field
    for axis in (0, 1):
        lo = np.take(fine, np.arange(fine.shape[axis] - 1), axis=axis)
        hi = np.take(fine, np.arange(1, fine.shape[axis]), axis=axis)
        parts = [lo + (hi - lo) * (t / up) for t in range(up)]
        shape = list(lo.shape)
        shape[axis] *= up
        stacked = np.stack(parts, axis=axis + 1).reshape(shape)
        last = np.take(fine, [fine.shape[axis] - 1], axis=axis)
        fine = np.concatenate([stacked, last], axis=axis)
    return np.pad(fine, pad - up)  # the first cell's node sat ``up`` nodes in
