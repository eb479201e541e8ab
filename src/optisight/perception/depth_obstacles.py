"""Obstacle detection from depth: points above the floor, off the walls, clustered on the floor."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import ndimage

from optisight.perception.depth_frame import DepthFrame
from optisight.perception.masks import box_from_mask
from optisight.perception.planes import WallLine
from optisight.types import Detection

SOURCE = "depth-geometry"


@dataclass(frozen=True)
class ObstacleClusterConfig:
    """Thresholds of :func:`cluster_obstacles` (metres).

    Attributes:
        max_range_m: Points farther than this from the camera are ignored.
        obstacle_height_m: Height band ``(lo, hi)`` of obstacle points.
        obstacle_cell_m: Floor grid cell for clustering.
        min_obstacle_points: Fewest (subsampled) points of an obstacle.
        wall_tol_m: Points within twice this of a fitted wall are wall.
        max_top_m: Clusters reaching higher are structure (a wall seen edge-on), not furniture.
    """

    max_range_m: float = 6.0
    obstacle_height_m: tuple[float, float] = (0.05, 1.5)
    obstacle_cell_m: float = 0.05
    min_obstacle_points: int = 25
    wall_tol_m: float = 0.03
    max_top_m: float = 2.3


def cluster_obstacles(
    frame: DepthFrame, walls: list[WallLine], label: str, config: ObstacleClusterConfig
) -> list[Detection]:
    """Obstacle detections: points in the height band off the walls, clustered on the floor.

    Args:
        frame: The lifted observation.
        walls: Fitted walls; points on them are not obstacles.
        label: The label every detection gets.
        config: Thresholds.
    """
    cfg = config
    p = frame.pts
    z = p[..., 2]
    rng_m = np.linalg.norm(p[..., :2] - frame.camera_xy, axis=-1)
    cand = (
        frame.valid
        & (z > cfg.obstacle_height_m[0])
        & (z < cfg.obstacle_height_m[1])
        & (rng_m < cfg.max_range_m)
    )
    for wall in walls:
        cand &= np.abs((p[..., :2] - wall.point_xy) @ wall.normal_xy) > 2 * cfg.wall_tol_m
    if cand.sum() < cfg.min_obstacle_points:
        return []
    xy = p[cand][:, :2]
    lo = xy.min(axis=0)
    cells = np.floor((xy - lo) / cfg.obstacle_cell_m).astype(int)
    shape = tuple(cells.max(axis=0) + 1)
    grid = np.zeros(shape, dtype=bool)
    grid[cells[:, 0], cells[:, 1]] = True
    grid = ndimage.binary_closing(grid, iterations=1) | grid
    labels, n = ndimage.label(grid, structure=np.ones((3, 3)))
    point_label = labels[cells[:, 0], cells[:, 1]]
    # the tallest point (any height) seen per component's cells tells structure apart
    all_ok = frame.valid & (rng_m < cfg.max_range_m)
    all_cells = np.floor((p[all_ok][:, :2] - lo) / cfg.obstacle_cell_m).astype(int)
    inside = np.all((all_cells >= 0) & (all_cells < np.array(shape)), axis=1)
    lab_all = np.zeros(len(all_cells), dtype=int)
    lab_all[inside] = labels[all_cells[inside, 0], all_cells[inside, 1]]
    z_all = p[all_ok][:, 2]
    dets = []
    pix_label = np.zeros(cand.shape, dtype=int)
    pix_label[cand] = point_label
    for k in range(1, n + 1):
        sel = point_label == k
        n_pts = int(sel.sum())
        if n_pts < cfg.min_obstacle_points:
            continue
        top = float(z_all[lab_all == k].max())
        if top > cfg.max_top_m:
            continue  # reaches the ceiling: a wall seen edge-on, not furniture
        mask = frame.upsample(pix_label == k)
        box = box_from_mask(mask)
        if box is None:
            continue
        pts_k = xy[sel]
        score = float(0.5 + 0.4 * min(1.0, n_pts / 200.0))
        dets.append(
            Detection(
                label,
                score,
                box,
                mask,
                SOURCE,
                {
                    "oracle": False,
                    "footprint_min_xy": [float(v) for v in pts_k.min(axis=0)],
                    "footprint_max_xy": [float(v) for v in pts_k.max(axis=0)],
                    "centroid_xy": [float(v) for v in pts_k.mean(axis=0)],
                    "max_height_m": round(top, 4),
                    "n_points": n_pts,
                },
            )
        )
    return dets
