"""Pinhole camera geometry: extrinsics, (un)projection and bearing angles. Pure numpy.

Frames follow :mod:`optisight.types`: world Z up; camera frame OpenCV (X right, Y down,
Z forward); depth is the camera-frame Z.

Bearings are perspective-correct (never linear in the pixel offset):

* ``theta`` — horizontal bearing from the optical axis, **positive to the right** (image +u),
  ``theta = atan2(x_c, z_c)``.
* ``alpha`` — vertical elevation from the optical axis, **positive up**,
  ``alpha = atan2(-y_c, hypot(x_c, z_c))``.

For steering the robot, :func:`bearing_in_base` gives the angle of a world point in the robot's
own horizontal frame (positive left, counter-clockwise), independent of the camera tilt.
"""

from __future__ import annotations

import functools
import math

import numpy as np

from optisight.types import CameraIntrinsics, Pose

# Rotation taking OpenCV camera axes to a "body" frame with X forward, Y left, Z up.
_R_BODY_CV = np.array(
    [
        [0.0, 0.0, 1.0],  # body X (forward) = camera Z
        [-1.0, 0.0, 0.0],  # body Y (left)    = -camera X
        [0.0, -1.0, 0.0],  # body Z (up)      = -camera Y
    ]
)


def rot_z(yaw_rad: float) -> np.ndarray:
    """3x3 rotation about world Z (counter-clockwise)."""
    c, s = math.cos(yaw_rad), math.sin(yaw_rad)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def rot_y(angle_rad: float) -> np.ndarray:
    """3x3 rotation about Y."""
    c, s = math.cos(angle_rad), math.sin(angle_rad)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def T_world_camera_from_pose(  # noqa: N802 - frame names are part of the convention
    pose: Pose,
    camera_height_m: float,
    tilt_rad: float = 0.0,
    camera_forward_m: float = 0.0,
) -> np.ndarray:
    """Camera-to-world transform of a head camera on a planar robot.

    The camera sits ``camera_forward_m`` ahead of the robot centre at ``camera_height_m``,
    its pan fixed to the body, pitched by ``tilt_rad`` (negative looks down).

    >>> T = T_world_camera_from_pose(Pose(1.0, 2.0, 0.0), 1.25)
    >>> np.round(T @ [0, 0, 1, 1], 6).tolist()   # a point 1 m along the optical axis
    [2.0, 2.0, 1.25, 1.0]
    """
    # Pitch about body Y (left axis): a positive rotation about +Y tips +X (forward) toward -Z,
    # i.e. looks down; our convention has negative tilt looking down, hence the minus sign.
    R_world_body = rot_z(pose.yaw_rad) @ rot_y(-tilt_rad)
    T = np.eye(4)
    T[:3, :3] = R_world_body @ _R_BODY_CV
    forward = np.array([math.cos(pose.yaw_rad), math.sin(pose.yaw_rad)])
    T[:2, 3] = pose.xy + camera_forward_m * forward
    T[2, 3] = camera_height_m
    return T


def invert_transform(T: np.ndarray) -> np.ndarray:
    """Inverse of a rigid 4x4 transform."""
    R, t = T[:3, :3], T[:3, 3]
    Ti = np.eye(4)
    Ti[:3, :3] = R.T
    Ti[:3, 3] = -R.T @ t
    return Ti


def transform_points(T: np.ndarray, points: np.ndarray) -> np.ndarray:
    """Apply a 4x4 transform to ``(..., 3)`` points."""
    p = np.asarray(points, dtype=float)
    return p @ T[:3, :3].T + T[:3, 3]


def unproject(intrinsics: CameraIntrinsics, uv: np.ndarray, depth_m: np.ndarray) -> np.ndarray:
    """Lift pixels with z-depth into the camera frame.

    Args:
        intrinsics: Camera intrinsics.
        uv: ``(..., 2)`` pixel coordinates (column, row).
        depth_m: ``(...)`` z-depth per pixel.

    Returns:
        ``(..., 3)`` camera-frame points.
    """
    uv = np.asarray(uv, dtype=float)
    z = np.asarray(depth_m, dtype=float)
    x = (uv[..., 0] - intrinsics.cx) / intrinsics.fx * z
    y = (uv[..., 1] - intrinsics.cy) / intrinsics.fy * z
    return np.stack([x, y, z], axis=-1)


def project(
    intrinsics: CameraIntrinsics, p_camera: np.ndarray, min_depth_m: float = 1e-6
) -> tuple[np.ndarray, np.ndarray]:
    """Project camera-frame points to pixels.

    Returns:
        ``(uv, behind)``: ``(..., 2)`` pixels and a ``(...)`` flag for points at or behind the
        camera plane (``z < min_depth_m``); their ``uv`` is computed with ``z = min_depth_m`` so
        it still gives the direction, but must not be drawn as a visible point.
    """
    p = np.asarray(p_camera, dtype=float)
    z = p[..., 2]
    behind = z < min_depth_m
    zs = np.where(behind, min_depth_m, z)
    u = intrinsics.fx * p[..., 0] / zs + intrinsics.cx
    v = intrinsics.fy * p[..., 1] / zs + intrinsics.cy
    return np.stack([u, v], axis=-1), behind


def world_to_pixel(
    intrinsics: CameraIntrinsics, T_world_camera: np.ndarray, p_world: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Project world points into the image: ``(uv, behind)`` as in :func:`project`."""
    return project(intrinsics, transform_points(invert_transform(T_world_camera), p_world))


def pixel_to_world(
    intrinsics: CameraIntrinsics, T_world_camera: np.ndarray, uv: np.ndarray, depth_m: np.ndarray
) -> np.ndarray:
    """Lift pixels with z-depth into the world frame."""
    return transform_points(T_world_camera, unproject(intrinsics, uv, depth_m))


def bearing_of_point(p_camera: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Perspective-correct bearings ``(theta, alpha)`` in radians of camera-frame points.

    >>> t, a = bearing_of_point(np.array([1.0, -1.0, 1.0]))
    >>> round(math.degrees(float(t)), 6), round(math.degrees(float(a)), 4)
    (45.0, 35.2644)
    """
    p = np.asarray(p_camera, dtype=float)
    theta = np.arctan2(p[..., 0], p[..., 2])
    alpha = np.arctan2(-p[..., 1], np.hypot(p[..., 0], p[..., 2]))
    return theta, alpha


def bearing_of_pixel(intrinsics: CameraIntrinsics, uv: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Bearings ``(theta, alpha)`` of pixels (depth-independent).

    >>> k = CameraIntrinsics.from_hfov(90.0, 640, 480)
    >>> t, _ = bearing_of_pixel(k, np.array([k.cx + k.fx, k.cy]))
    >>> round(math.degrees(float(t)), 6)   # one focal length right of the axis
    45.0
    """
    return bearing_of_point(unproject(intrinsics, uv, np.ones(np.shape(uv)[:-1])))


def bearing_in_base(pose: Pose, p_world: np.ndarray) -> np.ndarray:
    """Horizontal bearing of world points in the robot frame: positive left (CCW), radians.

    This is the steering angle: it does not depend on the camera tilt. For a level camera it
    equals ``-theta`` of :func:`bearing_of_point`.
    """
    p = np.asarray(p_world, dtype=float)
    ang = np.arctan2(p[..., 1] - pose.y_m, p[..., 0] - pose.x_m) - pose.yaw_rad
    return (ang + np.pi) % (2.0 * np.pi) - np.pi


def wrap_angle(angle_rad: float | np.ndarray) -> float | np.ndarray:
    """Wrap to ``[-pi, pi)``.

    >>> round(wrap_angle(3 * math.pi / 2), 6)
    -1.570796
    """
    return (angle_rad + np.pi) % (2.0 * np.pi) - np.pi


def pixel_grid(intrinsics: CameraIntrinsics, stride: int = 1) -> tuple[np.ndarray, np.ndarray]:
    """Pixel coordinates ``(us, vs)`` of a (subsampled) image, each ``(h, w)`` float."""
    vs, us = np.mgrid[0 : intrinsics.height : stride, 0 : intrinsics.width : stride]
    return us.astype(float), vs.astype(float)


def world_rays(
    intrinsics: CameraIntrinsics, T_world_camera: np.ndarray, us: np.ndarray, vs: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """World-frame viewing rays of pixels, scaled so that the ray parameter is z-depth.

    A pixel with z-depth ``d`` lifts to ``origin + d * dir``: the world point of
    :func:`pixel_to_world`, as rays, for tests against planes and for whole images.

    Returns:
        ``(origin_world (3,), dir_world (..., 3))``.
    """
    d_cam = np.stack(
        [
            (us - intrinsics.cx) / intrinsics.fx,
            (vs - intrinsics.cy) / intrinsics.fy,
            np.ones_like(us),
        ],
        axis=-1,
    )
    return T_world_camera[:3, 3].copy(), d_cam @ T_world_camera[:3, :3].T


@functools.lru_cache(maxsize=16)
def _normalized_rays(intrinsics: CameraIntrinsics, stride: int) -> tuple[np.ndarray, np.ndarray]:
    """``(x/z, y/z)`` of the subsampled pixel grid, cached per camera and stride."""
    us = np.arange(0, intrinsics.width, stride, dtype=np.float64)
    vs = np.arange(0, intrinsics.height, stride, dtype=np.float64)
    rx = (us - intrinsics.cx) / intrinsics.fx
    ry = (vs - intrinsics.cy) / intrinsics.fy
    rx_grid, ry_grid = np.meshgrid(rx, ry)
    rx_grid.setflags(write=False)
    ry_grid.setflags(write=False)
    return rx_grid, ry_grid


def depth_points_world(
    depth_m: np.ndarray,
    intrinsics: CameraIntrinsics,
    T_world_camera: np.ndarray,
    stride: int = 1,
    keep: np.ndarray | None = None,
) -> np.ndarray:
    """World points ``(K, 3)`` of the finite, positive depth samples of every ``stride``-th
    pixel (and, with ``keep``, only where that strided ``(h, w)`` mask is True).

    The transform of :func:`pixel_to_world`, written out per component for whole images: a
    ``(K, 3) @ (3, 3)`` matmul is many times slower for large ``K``.
    """
    d = np.asarray(depth_m)[::stride, ::stride]
    rx, ry = _normalized_rays(intrinsics, stride)
    valid = np.isfinite(d) & (d > 0)
    if keep is not None:
        valid &= keep
    z = d[valid].astype(np.float64)
    x, y = rx[valid] * z, ry[valid] * z
    T = np.asarray(T_world_camera, dtype=np.float64)
    out = np.empty((z.size, 3))
    for row in range(3):
        out[:, row] = T[row, 0] * x + T[row, 1] * y + T[row, 2] * z + T[row, 3]
    return out
