"""Turn one depth image into per-cell evidence on a floor grid (pure numpy).

Each valid depth pixel (subsampled by ``depth_stride``) is lifted into the world with the
observation's own ``T_world_camera``. By its height ``z`` above the floor a point is:

* floor (``|z| <= floor_tolerance_m``): its cell is seen free, and so are the cells just before
  it along the ray, where the ray runs lower than ``carve_below_m`` (a ray higher up may pass
  over a low obstacle, so it proves nothing about the floor beneath it);
* obstacle (``min_obstacle_height_m <= z <= max_obstacle_height_m``): its cell is hit;
* tall (``structure_height_m < z <= ceiling_height_m``): its cell is marked as having shown
  structure-height points (a wall or tall furniture once the cell is also occupied);
* wall-high (``wall_height_m < z <= ceiling_height_m``): its cell is marked as having shown
  points above door height (a wall, not furniture).

Cells never reached by any of these stay unknown; in particular nothing is carved behind a
hit, and the floor hidden under the camera's field of view stays unknown.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from optisight.geometry.camera import depth_points_world
from optisight.mapping.config import ObstacleMapConfig
from optisight.types import CameraIntrinsics


@dataclass(frozen=True)
class FrameEvidence:
    """Evidence from one frame on a grid of ``n x n`` cells (flat indices ``iy * n + ix``).

    Attributes:
        hit: ``(n*n,) bool`` cells with obstacle-band points.
        free: ``(n*n,) bool`` cells seen free (never also hit in the same frame).
        tall: ``(n*n,) bool`` cells with points above the structure height.
        wall: ``(n*n,) bool`` cells with points above the wall height.
        height_idx: Flat cell index of every non-floor point kept, ``(M,)`` int.
        height_z_m: Its height above the floor in metres, ``(M,)`` float.
        points_used: Number of depth samples that produced any evidence.
    """

    hit: np.ndarray
    free: np.ndarray
    tall: np.ndarray
    wall: np.ndarray
    height_idx: np.ndarray
    height_z_m: np.ndarray
    points_used: int


def flying_pixels(
    depth_m: np.ndarray,
    jump_rel: float,
    stride: int = 1,
    min_support: int = 0,
    surface_rel: float = 0.0,
) -> np.ndarray:
    """``(H, W) bool``: depth pixels that are not samples of a surface.

    A pixel is flagged when any of these holds:

    * it lies strictly between a nearer and a farther pixel on opposite sides along a row or a
      column (offsets 1-1, 1-2 and 2-1, so a pair of adjacent mixed pixels is caught too), more
      than ``jump_rel`` of its own depth from both: a mix of the two sides of a depth edge;
    * fewer than ``min_support`` of the 24 other pixels in its 5 x 5 neighbourhood lie within
      ``jump_rel`` of its depth (invalid pixels support nothing). A surface seen at least two
      pixels wide has 8 or more such neighbours even at a corner, while a mixed pixel at an
      edge, whose neighbours are the two sides, other mixes of random weight and the invalid
      shadow band the emitter cannot see, has few: this catches the mixed pixels the first
      test misses because a neighbour reads nothing;
    * (with ``surface_rel > 0``) it borders a depth edge (its neighbour on one side differs by
      more than ``jump_rel``) and lies more than ``surface_rel`` of its depth off the surface
      on its other side, extrapolated linearly in inverse depth (a plane is linear in inverse
      depth along a row) from the two pixels there, which agree within ``jump_rel``. A mix
      weighted towards one side is too close to it for the first test, yet off that surface:
      seen at a grazing angle through a doorway it lands in the opening, behind the jamb along
      the ray. The last sample of a surface at an edge lies on its extrapolation and stays.

    With ``stride > 1`` only every ``stride``-th pixel in both directions is tested (against
    its full-resolution neighbours): the result equals ``flying_pixels(depth_m,
    jump_rel, 1, min_support)[::stride, ::stride]``, at a fraction of the cost.

    >>> flying_pixels(np.array([[1.0, 1.0, 1.5, 2.2, 3.0, 3.0]]), 0.1).astype(int).tolist()
    [[0, 0, 1, 1, 0, 0]]
    >>> flying_pixels(np.array([[1.0, 1.0, 1.5, 2.2, 3.0, 3.0]]), 0.1, 2).astype(int).tolist()
    [[0, 1, 0]]
    >>> flying_pixels(np.array([[1.0, 1.0, 1.0, 2.2, 0.0, 3.0]]), 0.1, min_support=2).astype(int)
    array([[0, 0, 0, 1, 0, 1]])
    """
    if stride < 1:
        raise ValueError(f"flying_pixels: stride must be >= 1, got {stride}")
    if not 0 <= min_support <= 24:
        raise ValueError(f"flying_pixels: min_support must be in [0, 24], got {min_support}")
    d_full = np.asarray(depth_m, dtype=np.float64)
    h, w = d_full.shape
    pad = np.pad(d_full, 2, mode="edge")
    d = d_full[::stride, ::stride]
    out = np.zeros(d.shape, dtype=bool)
    if jump_rel <= 0:
        return out

    def shifted(dy: int, dx: int) -> np.ndarray:
        return pad[2 + dy : 2 + dy + h : stride, 2 + dx : 2 + dx + w : stride]

    tol = jump_rel * d
    with np.errstate(invalid="ignore", divide="ignore"):
        for back, ahead in ((1, 1), (1, 2), (2, 1)):
            for dy, dx in ((0, 1), (1, 0)):
                a = shifted(-back * dy, -back * dx)
                b = shifted(ahead * dy, ahead * dx)
                out |= ((a - d > tol) & (d - b > tol)) | ((b - d > tol) & (d - a > tol))
        if surface_rel > 0:
            out |= _off_surface_at_edge(shifted, d, jump_rel, surface_rel)
        if min_support > 0:
            support = np.zeros(d.shape, dtype=np.int32)
            pad_inner = np.pad(d_full, 2, mode="constant", constant_values=np.nan)
            for dy in range(-2, 3):
                for dx in range(-2, 3):
                    if dy or dx:
                        n = pad_inner[2 + dy : 2 + dy + h : stride, 2 + dx : 2 + dx + w : stride]
                        support += (np.abs(n - d) <= tol) & (n > 0)
            out |= (support < min_support) & (d > 0) & np.isfinite(d)
    return out


def _off_surface_at_edge(
    shifted: Callable[[int, int], np.ndarray], d: np.ndarray, jump_rel: float, surface_rel: float
) -> np.ndarray:
    """The third test of :func:`flying_pixels` (``shifted(dy, dx)`` is the neighbour image)."""
    out = np.zeros(d.shape, dtype=bool)
    valid_d = np.isfinite(d) & (d > 0)
    for dy, dx in ((0, 1), (1, 0), (0, -1), (-1, 0)):
        a1, a2, b = shifted(dy, dx), shifted(2 * dy, 2 * dx), shifted(-dy, -dx)
        ok = valid_d & (a1 > 0) & (a2 > 0) & (b > 0) & np.isfinite(a1 + a2 + b)
        smooth = np.abs(a1 - a2) <= jump_rel * np.minimum(a1, a2)
        edge = np.abs(b - d) > jump_rel * np.minimum(b, d)
        expected_inv = 2.0 / a1 - 1.0 / a2
        off = np.abs(1.0 / d - expected_inv) * d > surface_rel
        out |= ok & smooth & edge & off
    return out


def lift_depth(
    depth_m: np.ndarray,
    intrinsics: CameraIntrinsics,
    T_world_camera: np.ndarray,
    stride: int,
    flying_jump_rel: float = 0.0,
    flying_min_support: int = 0,
    flying_surface_rel: float = 0.0,
) -> np.ndarray:
    """World points ``(K, 3)`` of the finite, positive depth samples (every ``stride`` pixel),
    flying pixels (see :func:`flying_pixels`) left out when ``flying_jump_rel > 0``.

    """
    keep = None
    if flying_jump_rel > 0:
        keep = ~flying_pixels(
            depth_m, flying_jump_rel, stride, flying_min_support, flying_surface_rel
        )
    return depth_points_world(depth_m, intrinsics, T_world_camera, stride, keep)


def frame_evidence(
    depth_m: np.ndarray,
    intrinsics: CameraIntrinsics,
    T_world_camera: np.ndarray,
    origin_xy: np.ndarray,
    n_cells: int,
    config: ObstacleMapConfig,
) -> FrameEvidence:
    """Per-cell evidence of one depth image.

    Args:
        depth_m: ``(H, W) float32`` z-depth in metres (``inf`` = no hit).
        intrinsics: The camera intrinsics.
        T_world_camera: ``(4, 4)`` camera-to-world transform.
        origin_xy: World ``(x, y)`` of the grid's lower-left corner, metres.
        n_cells: Cells along each grid edge.
        config: The map settings (height bands, range, stride, carving).

    Returns:
        The frame's evidence.
    """
    res = config.resolution_m
    n2 = n_cells * n_cells
    hit = np.zeros(n2, dtype=bool)
    free = np.zeros(n2, dtype=bool)
    tall = np.zeros(n2, dtype=bool)
    wall = np.zeros(n2, dtype=bool)

    p = lift_depth(
        depth_m,
        intrinsics,
        T_world_camera,
        config.depth_stride,
        config.flying_pixel_jump_rel,
        config.flying_pixel_min_support,
        config.flying_pixel_surface_rel,
    )
    cam = np.asarray(T_world_camera, dtype=np.float64)[:3, 3]
    dx, dy = p[:, 0] - cam[0], p[:, 1] - cam[1]
    in_range = dx * dx + dy * dy <= config.max_range_m**2
    p, dx, dy = p[in_range], dx[in_range], dy[in_range]
    z = p[:, 2]

    def cells(x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        ix = np.floor((x - origin_xy[0]) / res).astype(np.int64)
        iy = np.floor((y - origin_xy[1]) / res).astype(np.int64)
        inside = (ix >= 0) & (ix < n_cells) & (iy >= 0) & (iy < n_cells)
        return iy[inside] * n_cells + ix[inside], inside

    is_floor = np.abs(z) <= config.floor_tolerance_m
    is_obstacle = (z >= config.min_obstacle_height_m) & (z <= config.max_obstacle_height_m)
    is_tall = (z > config.structure_height_m) & (z <= config.ceiling_height_m)
    keeps_height = (z >= config.min_obstacle_height_m) & (z <= config.ceiling_height_m)

    idx, _ = cells(p[is_obstacle, 0], p[is_obstacle, 1])
    hit[idx] = True
    idx, _ = cells(p[is_tall, 0], p[is_tall, 1])
    tall[idx] = True
    is_wall = is_tall & (z > config.wall_height_m)
    idx, _ = cells(p[is_wall, 0], p[is_wall, 1])
    wall[idx] = True
    height_idx, inside = cells(p[keeps_height, 0], p[keeps_height, 1])
    height_z = z[keeps_height][inside].astype(np.float32)

    # Floor points and the low tail of their rays.
    fx, fy = p[is_floor, 0], p[is_floor, 1]
    idx, _ = cells(fx, fy)
    free[idx] = True
    cam_h = float(cam[2])
    if cam_h > config.carve_below_m and fx.size:
        dist = np.hypot(dx[is_floor], dy[is_floor])
        carve_len = dist * (config.carve_below_m / cam_h)
        with np.errstate(invalid="ignore", divide="ignore"):
            ux = np.where(dist > 0, dx[is_floor] / dist, 0.0)
            uy = np.where(dist > 0, dy[is_floor] / dist, 0.0)
        steps = math.ceil(config.max_range_m * config.carve_below_m / cam_h / res)
        for k in range(1, steps + 1):
            back = k * res
            keep = carve_len >= back
            if not keep.any():
                break
            idx, _ = cells(fx[keep] - back * ux[keep], fy[keep] - back * uy[keep])
            free[idx] = True
    free &= ~hit
    used = int(is_floor.sum() + keeps_height.sum())
    return FrameEvidence(hit, free, tall, wall, height_idx, height_z, used)
