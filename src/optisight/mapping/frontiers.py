"""Frontiers of the agent's own map: where known-free space meets unknown space (as in
frontier-based exploration, Yamauchi 1997, and VLFM).

A frontier cell is a FREE cell, with an UNKNOWN 8-neighbour, where the robot fits (clearance to
the nearest occupied cell at least the robot radius). Frontier cells are grouped into
8-connected clusters; clusters smaller than the robot's diameter are noise (a missing depth
pixel) and are dropped.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy import ndimage

from optisight.mapping.obstacle_map import ObstacleMap


@dataclass(frozen=True)
class Frontier:
    """One frontier cluster.

    Attributes:
        centroid_xy: Mean of its cell centres (world, metres).
        goal_xy: Its cell nearest to the centroid (a point the robot fits at), world metres.
        size_m: Its extent: cell count times the cell size, metres.
        distance_m: Straight-line distance from the robot to ``goal_xy``, metres.
        bearing_rad: Heading from the robot to ``goal_xy`` relative to the robot's heading,
            radians in ``(-pi, pi]``.
    """

    centroid_xy: np.ndarray
    goal_xy: np.ndarray
    size_m: float
    distance_m: float
    bearing_rad: float


def find_frontiers(
    obstacle_map: ObstacleMap, robot_xy: np.ndarray, robot_yaw_rad: float
) -> list[Frontier]:
    """The frontier clusters of ``obstacle_map`` as seen from the robot, unsorted."""
    m = obstacle_map
    fits = m.clearance_m("any") >= m.config.robot_radius_m
    near_unknown = ndimage.binary_dilation(m.unknown, structure=np.ones((3, 3), dtype=bool))
    cells = m.free & near_unknown & fits
    labels, n = ndimage.label(cells, structure=np.ones((3, 3), dtype=bool))
    min_cells = max(1, math.ceil(2 * m.config.robot_radius_m / m.resolution_m))
    out: list[Frontier] = []
    robot = np.asarray(robot_xy, dtype=float)
    for k in range(1, n + 1):
        rows, cols = np.nonzero(labels == k)
        if rows.size < min_cells:
            continue
        xy = m.cell_to_world(np.stack([cols, rows], axis=1))
        centroid = xy.mean(axis=0)
        goal = xy[int(np.argmin(np.linalg.norm(xy - centroid, axis=1)))]
        delta = goal - robot
        bearing = math.atan2(float(delta[1]), float(delta[0])) - robot_yaw_rad
        bearing = math.atan2(math.sin(bearing), math.cos(bearing))
        out.append(
            Frontier(
                centroid,
                goal,
                rows.size * m.resolution_m,
                float(np.linalg.norm(delta)),
                bearing,
            )
        )
    return out
