"""Frame conversion OptiSight <-> Habitat: exact both ways, consistent with geometry.camera."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from optisight.geometry.camera import T_world_camera_from_pose, wrap_angle
from optisight.sim.habitat import frames
from optisight.types import Pose

coord = st.floats(min_value=-50.0, max_value=50.0, allow_nan=False)
angle = st.floats(min_value=-math.pi, max_value=math.pi, allow_nan=False, exclude_max=True)
tilt = st.floats(min_value=-1.5, max_value=1.5, allow_nan=False)
height = st.floats(min_value=0.1, max_value=2.5, allow_nan=False)


def test_axis_mapping_is_the_documented_one() -> None:
    # habitat (X, Y, Z) = (x, z, -y): up is up, our +Y is habitat -Z (its forward)
    assert frames.point_to_habitat([0.0, 0.0, 1.0]).tolist() == [0.0, 1.0, 0.0]
    assert frames.point_to_habitat([0.0, 1.0, 0.0]).tolist() == [0.0, 0.0, -1.0]
    assert frames.point_to_habitat([1.0, 0.0, 0.0]).tolist() == [1.0, 0.0, 0.0]
    assert np.linalg.det(frames.R_HAB_OURS) == pytest.approx(1.0)


@given(coord, coord, coord)
def test_points_round_trip_exactly_both_ways(x: float, y: float, z: float) -> None:
    p = np.array([x, y, z])
    assert np.array_equal(frames.point_from_habitat(frames.point_to_habitat(p)), p)
    assert np.array_equal(frames.point_to_habitat(frames.point_from_habitat(p)), p)
    assert np.allclose(frames.point_to_habitat(p), frames.R_HAB_OURS @ p, atol=0.0)


@given(coord, coord, coord)
def test_floor_points_round_trip(x: float, y: float, h: float) -> None:
    p = frames.xy_to_habitat([x, y], floor_height_m=h)
    assert p[1] == h
    assert np.array_equal(frames.xy_from_habitat(p), [x, y])


@given(coord, coord, angle, coord)
def test_poses_round_trip_both_ways(x: float, y: float, yaw: float, h: float) -> None:
    pose = Pose(x, y, yaw)
    position, rotation = frames.pose_to_habitat(pose, h)
    back = frames.pose_from_habitat(position, rotation)
    assert (back.x_m, back.y_m) == (x, y)
    assert abs(wrap_angle(back.yaw_rad - yaw)) < 1e-12
    # and habitat -> ours -> habitat gives the same quaternion (up to sign)
    q = frames.yaw_to_habitat_quat(back.yaw_rad)
    assert min(np.abs(q - rotation).max(), np.abs(q + rotation).max()) < 1e-12


@given(angle)
def test_agent_forward_is_our_heading(yaw: float) -> None:
    # the Habitat agent looks along its local -Z; in our frame that must be (cos yaw, sin yaw, 0)
    R = frames.quat_to_matrix(frames.yaw_to_habitat_quat(yaw))
    forward_ours = frames.point_from_habitat(R @ np.array([0.0, 0.0, -1.0]))
    assert np.allclose(forward_ours, [math.cos(yaw), math.sin(yaw), 0.0], atol=1e-12)


def test_habitat_turn_left_is_our_counter_clockwise_turn() -> None:
    q0 = frames.yaw_to_habitat_quat(0.3)
    q_turned = frames.quat_multiply(q0, frames.quat_about_y(math.radians(10.0)))
    assert frames.habitat_quat_to_yaw(q_turned) == pytest.approx(0.3 + math.radians(10.0))


@given(angle, tilt)
def test_quaternion_matrix_round_trip(a: float, b: float) -> None:
    q = frames.quat_multiply(frames.quat_about_y(a), frames.quat_about_x(b))
    q = q if q[0] >= 0 else -q
    assert np.allclose(frames.matrix_to_quat(frames.quat_to_matrix(q)), q, atol=1e-12)


@settings(max_examples=200)
@given(coord, coord, angle, tilt, height, st.floats(-0.5, 0.5), st.floats(-3.0, 3.0))
def test_sensor_state_gives_the_camera_of_geometry_camera(
    x: float, y: float, yaw: float, t: float, h: float, fwd: float, floor: float
) -> None:
    pose = Pose(x, y, yaw)
    pos, rot = frames.sensor_world_state(pose, h, t, fwd, floor_height_m=floor)
    T = frames.T_world_camera_from_sensor_state(pos, rot)
    T[2, 3] -= floor
    want = T_world_camera_from_pose(pose, h, t, fwd)
    assert np.allclose(T, want, atol=1e-9)
    # the tilt is recoverable from the sensor and agent rotations
    assert frames.tilt_from_sensor_rotation(rot, frames.yaw_to_habitat_quat(yaw)) == (
        pytest.approx(t, abs=1e-9)
    )


@given(coord, coord, angle, tilt, height)
def test_camera_transforms_round_trip(x: float, y: float, yaw: float, t: float, h: float) -> None:
    T = T_world_camera_from_pose(Pose(x, y, yaw), h, t)
    T_hab = frames.T_habitat_sensor_from_world_camera(T)
    assert np.allclose(frames.T_world_camera_from_habitat(T_hab), T, atol=1e-12)
    # the Habitat camera looks along its -Z and has +Y up (no roll for a level camera)
    view_hab = T_hab[:3, :3] @ np.array([0.0, 0.0, -1.0])
    assert np.allclose(frames.point_from_habitat(view_hab), T[:3, 2], atol=1e-12)


def test_negative_tilt_looks_down_in_habitat() -> None:
    _, rot = frames.sensor_world_state(Pose(0.0, 0.0, 0.0), 1.25, math.radians(-40.0))
    view = frames.quat_to_matrix(rot) @ np.array([0.0, 0.0, -1.0])
    assert view[1] == pytest.approx(-math.sin(math.radians(40.0)))


def test_depth_conversion_marks_misses_inf() -> None:
    raw = np.array([[0.0, 1.5, 19.99], [20.0, np.nan, -1.0]], dtype=np.float32)
    d = frames.depth_from_habitat(raw[..., None], far_m=20.0)
    assert d.dtype == np.float32 and d.shape == (2, 3)
    assert d[0, 1] == np.float32(1.5) and d[0, 2] == np.float32(19.99)
    assert np.isinf(d[0, 0]) and np.isinf(d[1]).all()


def test_rgba_becomes_contiguous_rgb() -> None:
    rgba = np.arange(2 * 3 * 4, dtype=np.uint8).reshape(2, 3, 4)
    rgb = frames.rgb_from_habitat(rgba)
    assert rgb.shape == (2, 3, 3) and rgb.flags.c_contiguous
    assert np.array_equal(rgb, rgba[..., :3])
    with pytest.raises(ValueError, match="colour image"):
        frames.rgb_from_habitat(np.zeros((2, 3)))
