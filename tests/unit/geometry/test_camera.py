"""Camera geometry: round trips, extrinsics with yaw and tilt, perspective-correct bearings."""

from __future__ import annotations

import math

import numpy as np
import pytest

from optisight.geometry import (
    T_world_camera_from_pose,
    bearing_in_base,
    bearing_of_pixel,
    bearing_of_point,
    depth_points_world,
    invert_transform,
    pixel_grid,
    pixel_to_world,
    project,
    unproject,
    world_rays,
    world_to_pixel,
)
from optisight.types import CameraIntrinsics, Pose

K = CameraIntrinsics.from_hfov(79.0, 640, 480)


def test_intrinsics_from_hfov_reproduce_the_field_of_view() -> None:
    assert K.hfov_deg == pytest.approx(79.0, abs=1e-9)
    assert K.fx == pytest.approx(320.0 / math.tan(math.radians(39.5)))
    assert K.vfov_deg == pytest.approx(2 * math.degrees(math.atan(240.0 / K.fy)))


def test_project_unproject_round_trip_is_below_a_micro_pixel() -> None:
    rng = np.random.default_rng(0)
    uv = rng.uniform([0, 0], [640, 480], size=(5000, 2))
    depth = rng.uniform(0.05, 30.0, size=5000)
    back, behind = project(K, unproject(K, uv, depth))
    assert not behind.any()
    assert np.abs(back - uv).max() < 1e-6


@pytest.mark.parametrize("yaw_deg", [0.0, 37.0, -120.0, 180.0])
@pytest.mark.parametrize("tilt_deg", [0.0, -40.0, 15.0])
def test_world_round_trip_with_yaw_and_tilt(yaw_deg: float, tilt_deg: float) -> None:
    pose = Pose(1.3, -0.7, math.radians(yaw_deg))
    T = T_world_camera_from_pose(pose, 1.25, math.radians(tilt_deg), camera_forward_m=0.1)
    assert np.allclose(T[:3, :3] @ T[:3, :3].T, np.eye(3), atol=1e-12)
    assert np.linalg.det(T[:3, :3]) == pytest.approx(1.0)
    rng = np.random.default_rng(1)
    uv = rng.uniform([0, 0], [640, 480], size=(500, 2))
    depth = rng.uniform(0.3, 10.0, size=500)
    world = pixel_to_world(K, T, uv, depth)
    back, behind = world_to_pixel(K, T, world)
    assert not behind.any()
    assert np.abs(back - uv).max() < 1e-6
    assert np.allclose(invert_transform(T) @ T, np.eye(4), atol=1e-12)


def test_tilt_down_points_the_optical_axis_below_the_horizon() -> None:
    T = T_world_camera_from_pose(Pose(0.0, 0.0, 0.0), 1.25, math.radians(-40.0))
    axis = T[:3, :3] @ np.array([0.0, 0.0, 1.0])
    assert axis == pytest.approx([math.cos(math.radians(40)), 0.0, -math.sin(math.radians(40))])
    # The centre ray meets the floor 1.25 / tan(40 deg) ahead.
    hit = pixel_to_world(K, T, np.array([K.cx, K.cy]), 1.25 / math.sin(math.radians(40)))
    assert hit == pytest.approx([1.25 / math.tan(math.radians(40)), 0.0, 0.0], abs=1e-9)


def test_points_behind_the_camera_are_flagged() -> None:
    _, behind = project(K, np.array([[0.0, 0.0, -1.0], [0.0, 0.0, 2.0]]))
    assert behind.tolist() == [True, False]


def test_bearing_of_a_known_world_point_is_exact() -> None:
    pose = Pose(2.0, 1.0, math.radians(30.0))
    T = T_world_camera_from_pose(pose, 1.25)
    # A point 3 m ahead and 1 m to the robot's right, at camera height.
    c, s_ = math.cos(pose.yaw_rad), math.sin(pose.yaw_rad)
    ahead, left = 3.0, -1.0
    target = np.array([pose.x_m + c * ahead - s_ * left, pose.y_m + s_ * ahead + c * left, 1.25])
    p_cam = invert_transform(T)[:3, :3] @ target + invert_transform(T)[:3, 3]
    theta, alpha = bearing_of_point(p_cam)
    assert float(theta) == pytest.approx(math.atan2(1.0, 3.0), abs=1e-12)  # right is positive
    assert float(alpha) == pytest.approx(0.0, abs=1e-12)
    assert float(bearing_in_base(pose, target[:2])) == pytest.approx(-math.atan2(1.0, 3.0))
    uv, _ = world_to_pixel(K, T, target)
    theta_px, _ = bearing_of_pixel(K, uv)
    assert float(theta_px) == pytest.approx(float(theta), abs=1e-12)


def test_bearing_is_perspective_correct_not_linear() -> None:
    # Halfway between the centre and the right edge is NOT half the half-FOV.
    u = K.cx + 0.5 * (K.width / 2)
    theta, _ = bearing_of_pixel(K, np.array([u, K.cy]))
    assert math.degrees(float(theta)) == pytest.approx(
        math.degrees(math.atan(0.5 * math.tan(math.radians(39.5)))), abs=1e-9
    )
    assert abs(math.degrees(float(theta)) - 79.0 / 4) > 1.0


def test_elevation_of_a_point_above_the_axis_is_positive() -> None:
    _, alpha = bearing_of_point(np.array([0.0, -1.0, 1.0]))
    assert math.degrees(float(alpha)) == pytest.approx(45.0)


def test_whole_image_lifting_agrees_with_pixel_to_world() -> None:
    rng = np.random.default_rng(3)
    T = T_world_camera_from_pose(Pose(0.4, -2.0, 1.1), 1.25, math.radians(-40.0))
    small = CameraIntrinsics.from_hfov(79.0, 64, 48)
    depth = rng.uniform(0.3, 6.0, size=(48, 64)).astype(np.float32)
    depth[4, 6], depth[8, 2] = np.inf, 0.0  # no hit, invalid: never lifted
    us, vs = pixel_grid(small, stride=2)
    expected = pixel_to_world(small, T, np.stack([us, vs], axis=-1), depth[::2, ::2])
    valid = np.isfinite(depth[::2, ::2]) & (depth[::2, ::2] > 0)
    origin, rays = world_rays(small, T, us, vs)
    lifted = origin + depth[::2, ::2, None] * rays
    assert np.allclose(lifted[valid], expected[valid], atol=1e-9)
    points = depth_points_world(depth, small, T, stride=2)
    assert points.shape == (int(valid.sum()), 3) == (24 * 32 - 2, 3)
    assert np.allclose(points, expected[valid], atol=1e-9)
    keep = np.zeros_like(valid)
    keep[0, :3] = True
    assert np.allclose(depth_points_world(depth, small, T, stride=2, keep=keep), expected[0, :3])
