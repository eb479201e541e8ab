"""Is the space beyond a doorway a dead end? A flood fill over the agent's own map.

The space the robot reached through a doorway is *enclosed* when the connected region of cells
the robot can occupy, on the far side of the doorway's threshold line, is bounded by observed
obstacles: with unknown space counted as passable, it does not reach the edge of the map window
(the unseen world beyond every wall that was not observed). An exit into a hallway, which leads
on through openings into space never seen, stays open; an open closet or a bathroom whose walls
were all seen is enclosed, even where its floor was not seen (a head camera does not see the
floor within about a metre of the robot, so in a closet it sees almost none of it). The cells
of the region next to unknown space are still counted (``frontier_cells``) for the traces.

Cells count as blocked for the robot when an occupied cell lies within the robot radius
(``clearance < robot_radius_m``): a gap narrower than the robot does not connect two spaces.

A doorway is an opening *in a wall*: :func:`open_beside` asks whether the map shows open floor
along the threshold's line beside the opening, as it does beside a gap between two pieces of
furniture in the middle of a room.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import ndimage

from optisight.mapping.obstacle_map import ObstacleMap


@dataclass(frozen=True)
class Enclosure:
    """The region beyond a threshold that the robot stands in.

    Attributes:
        enclosed: Bounded by observed obstacles on every side (a dead end), unknown space
            inside the walls included.
        area_m2: Area of the region, square metres (unknown cells included).
        frontier_cells: Cells of the region next to unknown space (0 when enclosed).
        touches_window: The region reaches the edge of the map window.
    """

    enclosed: bool
    area_m2: float
    frontier_cells: int
    touches_window: bool


def region_beyond(
    obstacle_map: ObstacleMap, robot_xy: np.ndarray, center_xy: np.ndarray, normal_xy: np.ndarray
) -> Enclosure:
    """The enclosure of the region containing ``robot_xy`` beyond the line through
    ``center_xy`` with outward unit normal ``normal_xy`` (world metres).

    Returns:
        The region; ``enclosed`` is False when the robot is not beyond the line or stands in
        a blocked cell.
    """
    m = obstacle_map
    ny, nx = m.shape
    cols, rows = np.meshgrid(np.arange(nx), np.arange(ny))
    centres = m.cell_to_world(np.stack([cols.ravel(), rows.ravel()], axis=1)).reshape(ny, nx, 2)
    beyond = (centres - np.asarray(center_xy, dtype=float)) @ np.asarray(normal_xy, dtype=float)
    passable = (m.clearance_m("any") >= m.config.robot_radius_m) & (beyond > 0)
    cell = m.world_to_cell(np.asarray(robot_xy, dtype=float)[None])[0]
    col, row = int(cell[0]), int(cell[1])
    if not (0 <= row < ny and 0 <= col < nx) or not passable[row, col]:
        return Enclosure(False, 0.0, 0, False)
    labels, _ = ndimage.label(passable)
    region = labels == labels[row, col]
    edge = bool(region[0].any() or region[-1].any() or region[:, 0].any() or region[:, -1].any())
    # Unknown space on the room side of the line is the room, not a way onwards.
    unknown_beyond = m.unknown & (beyond > 0)
    near_unknown = ndimage.binary_dilation(unknown_beyond, structure=np.ones((3, 3), dtype=bool))
    frontier = int(np.count_nonzero(region & near_unknown))
    area = float(np.count_nonzero(region)) * m.resolution_m**2
    return Enclosure(not edge, area, frontier, edge)


def open_beside(
    obstacle_map: ObstacleMap,
    center_xy: np.ndarray,
    normal_xy: np.ndarray,
    width_m: float,
    reach_m: float = 0.8,
    band_m: float = 0.1,
) -> bool:
    """Whether the map shows open floor, not wall, along the threshold's line beside the
    opening: on either side, from 0.1 m past the jamb out to ``reach_m`` beyond it.

    Each position along the line is *wall* when an occupied cell lies within ``band_m`` across
    the line (the wall's thickness and the line's own error), *floor* when every cell there is
    observed free, and unknown otherwise. Floor before the first wall position belongs to the
    opening itself (its centre estimated off along the wall). Past that jamb, a side is open when
    at least 0.2 m of it is floor and floor outnumbers wall there.
    """
    m = obstacle_map
    n = np.asarray(normal_xy, dtype=float)
    along = np.array([-n[1], n[0]])
    lateral = np.arange(width_m / 2 + 0.1, width_m / 2 + reach_m, m.resolution_m / 2)
    across = np.arange(-band_m, band_m + 1e-9, m.resolution_m / 2)
    min_floor = int(np.ceil(0.2 / (m.resolution_m / 2)))
    for side in (-1.0, 1.0):
        pts = (
            np.asarray(center_xy, dtype=float)
            + side * lateral[:, None, None] * along
            + across[None, :, None] * n
        )
        wall = np.asarray(np.asarray(m.sample(m.occupied, pts, outside=False)).any(axis=1))
        seen_free = np.asarray(m.sample(m.free, pts, outside=False)).all(axis=1)
        floor = np.asarray(seen_free & ~wall)
        first = int(np.argmax(wall)) if wall.any() else len(wall)
        wall, floor = wall[first:], floor[first:]  # what precedes the jamb is the opening
        if floor.sum() >= min_floor and floor.sum() > wall.sum():
            return True
    return False
