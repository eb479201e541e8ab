"""Pinhole camera geometry and planar polygons (pure numpy, layer 0)."""

from optisight.geometry.camera import (
    T_world_camera_from_pose,
    bearing_in_base,
    bearing_of_pixel,
    bearing_of_point,
    depth_points_world,
    invert_transform,
    pixel_grid,
    pixel_to_world,
    project,
    transform_points,
    unproject,
    world_rays,
    world_to_pixel,
    wrap_angle,
)
from optisight.geometry.polygon import point_in_polygon, points_in_polygon, polygon_area

__all__ = [
    "T_world_camera_from_pose",
    "bearing_in_base",
    "bearing_of_pixel",
    "bearing_of_point",
    "depth_points_world",
    "invert_transform",
    "pixel_grid",
    "pixel_to_world",
    "point_in_polygon",
    "points_in_polygon",
    "polygon_area",
    "project",
    "transform_points",
    "unproject",
    "world_rays",
    "world_to_pixel",
    "wrap_angle",
]
