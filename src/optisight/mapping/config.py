"""Configuration and cell classes of the local obstacle map."""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass

from optisight.errors import ConfigError


class CellClass(enum.IntEnum):
    """What the map believes about one floor cell.

    ``OBSTACLE`` is furniture-like (never seen taller than the structure height), ``STRUCTURE``
    is a wall or tall furniture (points seen above the structure height).
    """

    UNKNOWN = 0
    FREE = 1
    OBSTACLE = 2
    STRUCTURE = 3


@dataclass(frozen=True)
class ObstacleMapConfig:
    """Settings of :class:`~optisight.mapping.obstacle_map.ObstacleMap`.

    Attributes:
        resolution_m: Edge of one square cell in metres.
        size_m: Edge of the square, robot-centred window in metres.
        recenter_margin_m: The window is re-centred on the robot once the robot comes closer
            than this to a window edge (the data is shifted, not discarded).
        floor_tolerance_m: Points with ``|z|`` below this are floor (free evidence).
        min_obstacle_height_m: Lowest point height that counts as an obstacle.
        max_obstacle_height_m: Highest point height that counts as an obstacle (the robot's
            own height plus a margin; higher points are overhangs such as a door lintel).
        structure_height_m: Cells that ever showed an occupied-cell point above this height are
            STRUCTURE (walls, tall furniture) rather than OBSTACLE.
        structure_neighbourhood_m: An occupied cell is STRUCTURE if structure-height points
            were seen within this distance of it: a wall face falls on two cells where it lies
            on a cell boundary, and a wall seen up close (its top out of view) from the far
            side, e.g. after passing a doorway, lies a wall thickness away from the face whose
            top was seen.
        wall_height_m: STRUCTURE cells with points seen above this height (within
            ``structure_neighbourhood_m``) are walls and get the wall margin; other STRUCTURE
            is tall furniture (a 2 m wardrobe, a shelf) and keeps the furniture margin, unless
            it is long (``wall_min_length_m``). A level camera sees this height on walls from
            about 1.4 m away.
        wall_min_length_m: STRUCTURE cells in a connected occupied region at least this long
            along its main axis are wall too, whatever height was seen (door jambs seen from
            close by, where the top of the wall is out of view, belong to such a region).
            Occupied cells within ``structure_neighbourhood_m`` of a wall are wall as well.
        ceiling_height_m: Points above this are ignored entirely (ceiling, lamps), so a ceiling
            seen above a table does not turn the table into structure or wall.
        max_range_m: Points farther than this (horizontally, from the camera) are ignored.
        depth_stride: Use every ``depth_stride``-th pixel in both directions.
        flying_pixel_jump_rel: A depth pixel that lies between its two neighbours along a row
            (or a column) and differs from both by more than this fraction of its depth is a
            flying pixel (a mix of the two sides of a depth edge, as time-of-flight and stereo
            sensors report them) and is ignored; 0 keeps every pixel. A rendered (ideal) depth
            edge has no such pixels: each pixel lies on one side.
        flying_pixel_min_support: A pixel with fewer than this many of the 24 others in its
            5 x 5 neighbourhood within ``flying_pixel_jump_rel`` of its depth is ignored too (a
            mixed pixel beside the invalid shadow band has no nearer and farther neighbour to
            be caught by); 0 turns this test off. Any surface seen two pixels wide keeps 8.
        flying_pixel_surface_rel: A pixel beside a depth edge that lies more than this fraction
            of its depth off the surface on its other side (extrapolated from the two pixels
            there) is a mix weighted towards that surface and is ignored too; 0 turns this test
            off. On the realistic camera the extrapolation spreads by 1.2 % of the depth at
            2.5 m and 2.5 % at the map's 5 m range (axial noise 4 cm and a 0.11 m disparity
            step there), so the default keeps a surface's last pixel at an edge but at the
            farthest ranges, where losing an edge pixel costs the map nothing.
        carve_below_m: Free space is carved along a ray only where the ray runs lower than
            this above the floor: a higher ray may pass over a low obstacle, so it proves
            nothing about the floor beneath it.
        robot_radius_m: Radius of the robot footprint.
        safety_margin_m: Extra clearance kept from furniture (OBSTACLE cells and compact
            STRUCTURE regions), robot surface to furniture.
        wall_margin_m: Extra clearance kept from walls (so doorways stay passable).
        log_odds_hit: Log-odds added to a cell with obstacle points in one frame.
        log_odds_miss: Log-odds added (negative) to a cell seen free in one frame.
        log_odds_min: Lower clamp of the log-odds.
        log_odds_max: Upper clamp of the log-odds (how long an obstacle is remembered).
        occupied_log_odds: A cell is occupied while its log-odds exceed this.
    """

    resolution_m: float = 0.05
    size_m: float = 10.0
    recenter_margin_m: float = 3.0
    floor_tolerance_m: float = 0.03
    min_obstacle_height_m: float = 0.05
    max_obstacle_height_m: float = 1.5
    structure_height_m: float = 1.6
    structure_neighbourhood_m: float = 0.20
    wall_height_m: float = 2.05
    wall_min_length_m: float = 1.6
    ceiling_height_m: float = 2.4
    max_range_m: float = 5.0
    depth_stride: int = 2
    flying_pixel_jump_rel: float = 0.1
    flying_pixel_min_support: int = 6
    flying_pixel_surface_rel: float = 0.03
    carve_below_m: float = 0.05
    robot_radius_m: float = 0.18
    safety_margin_m: float = 0.50
    wall_margin_m: float = 0.07
    log_odds_hit: float = 0.85
    log_odds_miss: float = -0.4
    log_odds_min: float = -2.0
    log_odds_max: float = 3.5
    occupied_log_odds: float = 0.5

    def __post_init__(self) -> None:
        if self.resolution_m <= 0 or self.size_m < 10 * self.resolution_m:
            raise ConfigError(
                f"need resolution_m > 0 and size_m >= 10 cells, got resolution_m="
                f"{self.resolution_m}, size_m={self.size_m}"
            )
        if not 0 <= self.recenter_margin_m < self.size_m / 2:
            raise ConfigError(
                f"recenter_margin_m must be in [0, size_m/2), got {self.recenter_margin_m}"
            )
        if not (
            0 <= self.floor_tolerance_m <= self.min_obstacle_height_m < self.max_obstacle_height_m
        ):
            raise ConfigError(
                "need 0 <= floor_tolerance_m <= min_obstacle_height_m < max_obstacle_height_m"
            )
        if not self.structure_height_m < self.wall_height_m < self.ceiling_height_m:
            raise ConfigError("need structure_height_m < wall_height_m < ceiling_height_m")
        if self.flying_pixel_jump_rel < 0:
            raise ConfigError(
                f"flying_pixel_jump_rel must be >= 0, got {self.flying_pixel_jump_rel}"
            )
        if self.flying_pixel_surface_rel < 0:
            raise ConfigError(
                f"flying_pixel_surface_rel must be >= 0, got {self.flying_pixel_surface_rel}"
            )
        if not 0 <= self.flying_pixel_min_support <= 24:
            raise ConfigError(
                f"flying_pixel_min_support must be in [0, 24], got {self.flying_pixel_min_support}"
            )
        if self.depth_stride < 1:
            raise ConfigError(f"depth_stride must be >= 1, got {self.depth_stride}")
        if self.log_odds_hit <= 0 or self.log_odds_miss >= 0:
            raise ConfigError("log_odds_hit must be > 0 and log_odds_miss < 0")
        if not self.log_odds_min < self.occupied_log_odds < self.log_odds_max:
            raise ConfigError("need log_odds_min < occupied_log_odds < log_odds_max")

    @property
    def cells(self) -> int:
        """Number of cells along each window edge."""
        return round(self.size_m / self.resolution_m)

    @property
    def obstacle_inflation_m(self) -> float:
        """Robot-centre keep-out radius around furniture cells."""
        return self.robot_radius_m + self.safety_margin_m

    @property
    def structure_inflation_m(self) -> float:
        """Robot-centre keep-out radius around wall cells."""
        return self.robot_radius_m + self.wall_margin_m

    @property
    def furniture_floor_m(self) -> float:
        """The closest the robot centre may come to a furniture cell, whatever the margins:
        the robot radius plus half a cell diagonal. Clearance is measured between cell
        centres, and the surface that put a cell on the map can lie that much nearer. The
        forward guard stops a move at it, so the planner's keep-out never shrinks below it
        (a route the guard refuses would be replanned into the same stop)."""
        return self.robot_radius_m + self.resolution_m / math.sqrt(2.0)
