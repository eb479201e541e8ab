"""Pinhole camera geometry and planar polygons (pure numpy, layer 0)."""

from optisight.geometry.camera import (
    T_world_camera_from_pose,
    base_to_world,
    bearing_in_base,
    bearing_of_pixel,
    bearing_of_point,
    invert_transform,
    pixel_ray,
    pixel_to_world,
    project,
    transform_points,
    unproject,
    unproject_depth,
    world_to_base,
    world_to_pixel,
    wrap_angle,
)
from optisight.geometry.polygon import point_in_polygon, points_in_polygon, polygon_area

__all__ = [
    "T_world_camera_from_pose",
    "base_to_world",
    "bearing_in_base",
    "bearing_of_pixel",
    "bearing_of_point",
    "invert_transform",
    "pixel_ray",
    "pixel_to_world",
    "point_in_polygon",
    "points_in_polygon",
    "polygon_area",
    "project",
    "transform_points",
    "unproject",
    "unproject_depth",
    "world_to_base",
    "world_to_pixel",
    "wrap_angle",
]
