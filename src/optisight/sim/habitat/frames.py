"""Exact frame conversion between the OptiSight world and Habitat-Sim's. Pure numpy.

**OptiSight** (see :mod:`optisight.types`): world Z up, yaw counter-clockwise from +X; camera
frame OpenCV (+X right, +Y down, +Z forward); depth is the camera-frame Z.

**Habitat**: world Y up (gravity ``-Y``); an agent with the identity rotation looks along
``-Z``; a camera node has +X right, +Y up and looks along ``-Z``; depth images hold z-depth
(the distance along the optical axis), ``0`` where nothing was hit.

The axis mapping, stated once::

    habitat (X, Y, Z) = (x_ours, z_ours, -y_ours)        ours (x, y, z) = (X_hab, -Z_hab, Y_hab)

It is a proper rotation (a -90 deg turn about X, ``det = +1``) and the same one Habitat itself
applies to Z-up assets (``up = [0, 0, 1]``, ``front = [0, 1, 0]``). Our yaw is a rotation about
our +Z, which is Habitat's +Y; since Habitat's identity heading (-Z) is our +Y (``yaw = pi/2``),
the agent's rotation is the turn ``yaw_rad - pi/2`` about +Y. Habitat's ``turn_left`` is a
positive turn about +Y, i.e. the same sense as ours.

Quaternions here are ``(w, x, y, z)`` numpy arrays (numpy-quaternion's
``as_float_array`` order); the simulator converts them at the habitat boundary.

>>> p = point_to_habitat(np.array([1.0, 2.0, 3.0]))
>>> p.tolist()
[1.0, 3.0, -2.0]
>>> point_from_habitat(p).tolist()
[1.0, 2.0, 3.0]
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from optisight.geometry.camera import wrap_angle
from optisight.types import Pose

R_HAB_OURS = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, -1.0, 0.0]])
"""Rotation taking OptiSight world coordinates to Habitat world coordinates."""

R_OURS_HAB = R_HAB_OURS.T
"""Rotation taking Habitat world coordinates to OptiSight world coordinates."""

R_HCAM_CV = np.diag([1.0, -1.0, -1.0])
"""Rotation taking OpenCV camera coordinates to Habitat camera coordinates (its own inverse)."""

_YAW_OFFSET_RAD = math.pi / 2.0
"""Our yaw of Habitat's identity heading (-Z_hab is our +Y)."""


# ---- points -------------------------------------------------------------------------------


def point_to_habitat(p_ours: Any) -> np.ndarray:
    """OptiSight world points ``(..., 3)`` to Habitat world points ``(..., 3)``."""
    p = np.asarray(p_ours, dtype=float)
    return np.stack([p[..., 0], p[..., 2], -p[..., 1]], axis=-1)


def point_from_habitat(p_hab: Any) -> np.ndarray:
    """Habitat world points ``(..., 3)`` to OptiSight world points ``(..., 3)``."""
    p = np.asarray(p_hab, dtype=float)
    return np.stack([p[..., 0], -p[..., 2], p[..., 1]], axis=-1)


def xy_to_habitat(xy: Any, floor_height_m: float = 0.0) -> np.ndarray:
    """Floor points ``(..., 2)`` (our x, y in metres) to Habitat points ``(..., 3)`` at the
    Habitat height ``floor_height_m`` (Habitat's Y)."""
    q = np.asarray(xy, dtype=float)
    y_hab = np.full(q.shape[:-1], float(floor_height_m))
    return np.stack([q[..., 0], y_hab, -q[..., 1]], axis=-1)


def xy_from_habitat(p_hab: Any) -> np.ndarray:
    """Habitat points ``(..., 3)`` to our floor coordinates ``(..., 2)`` (height dropped)."""
    p = np.asarray(p_hab, dtype=float)
    return np.stack([p[..., 0], -p[..., 2]], axis=-1)


# ---- quaternions --------------------------------------------------------------------------


def quat_about_y(angle_rad: float) -> np.ndarray:
    """The unit quaternion ``(w, x, y, z)`` of a rotation by ``angle_rad`` about +Y."""
    return np.array([math.cos(angle_rad / 2.0), 0.0, math.sin(angle_rad / 2.0), 0.0])


def quat_about_x(angle_rad: float) -> np.ndarray:
    """The unit quaternion ``(w, x, y, z)`` of a rotation by ``angle_rad`` about +X."""
    return np.array([math.cos(angle_rad / 2.0), math.sin(angle_rad / 2.0), 0.0, 0.0])


def quat_multiply(q1: Any, q2: Any) -> np.ndarray:
    """Hamilton product ``q1 * q2`` of ``(w, x, y, z)`` quaternions (apply ``q2`` first)."""
    w1, x1, y1, z1 = np.asarray(q1, dtype=float)
    w2, x2, y2, z2 = np.asarray(q2, dtype=float)
    return np.array(
        [
            w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2,
            w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
            w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2,
            w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2,
        ]
    )


def quat_to_matrix(q: Any) -> np.ndarray:
    """3x3 rotation matrix of a ``(w, x, y, z)`` quaternion (normalised first)."""
    w, x, y, z = np.asarray(q, dtype=float) / np.linalg.norm(q)
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
        ]
    )


def matrix_to_quat(R: Any) -> np.ndarray:
    """The ``(w, x, y, z)`` unit quaternion (``w >= 0``) of a 3x3 rotation matrix."""
    m = np.asarray(R, dtype=float)
    tr = m[0, 0] + m[1, 1] + m[2, 2]
    if tr > 0.0:
        s = 2.0 * math.sqrt(1.0 + tr)
        q = [0.25 * s, (m[2, 1] - m[1, 2]) / s, (m[0, 2] - m[2, 0]) / s, (m[1, 0] - m[0, 1]) / s]
    elif m[0, 0] > m[1, 1] and m[0, 0] > m[2, 2]:
        s = 2.0 * math.sqrt(1.0 + m[0, 0] - m[1, 1] - m[2, 2])
        q = [(m[2, 1] - m[1, 2]) / s, 0.25 * s, (m[0, 1] + m[1, 0]) / s, (m[0, 2] + m[2, 0]) / s]
    elif m[1, 1] > m[2, 2]:
        s = 2.0 * math.sqrt(1.0 + m[1, 1] - m[0, 0] - m[2, 2])
        q = [(m[0, 2] - m[2, 0]) / s, (m[0, 1] + m[1, 0]) / s, 0.25 * s, (m[1, 2] + m[2, 1]) / s]
    else:
        s = 2.0 * math.sqrt(1.0 + m[2, 2] - m[0, 0] - m[1, 1])
        q = [(m[1, 0] - m[0, 1]) / s, (m[0, 2] + m[2, 0]) / s, (m[1, 2] + m[2, 1]) / s, 0.25 * s]
    out = np.asarray(q, dtype=float)
    out /= np.linalg.norm(out)
    return out if out[0] >= 0.0 else -out


# ---- planar poses -------------------------------------------------------------------------


def yaw_to_habitat_quat(yaw_rad: float) -> np.ndarray:
    """Our heading to the Habitat agent rotation ``(w, x, y, z)`` (a turn about +Y).

    >>> np.round(yaw_to_habitat_quat(math.pi / 2), 12).tolist()   # facing our +Y = habitat -Z
    [1.0, 0.0, 0.0, 0.0]
    """
    return quat_about_y(yaw_rad - _YAW_OFFSET_RAD)


def habitat_quat_to_yaw(q_hab: Any) -> float:
    """The heading (our yaw, wrapped to ``[-pi, pi)``) of a Habitat agent rotation.

    Uses the rotated forward axis, so a rotation with a small tilt still gives its heading.
    """
    forward_hab = quat_to_matrix(q_hab) @ np.array([0.0, 0.0, -1.0])
    fx, fy = forward_hab[0], -forward_hab[2]
    return float(wrap_angle(math.atan2(fy, fx)))


def pose_to_habitat(pose: Pose, floor_height_m: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
    """Our planar pose to a Habitat agent state ``(position (3,), rotation (w, x, y, z))``."""
    return xy_to_habitat(pose.xy, floor_height_m), yaw_to_habitat_quat(pose.yaw_rad)


def pose_from_habitat(position_hab: Any, rotation_hab: Any) -> Pose:
    """A Habitat agent state back to our planar pose (the height is dropped)."""
    x, y = xy_from_habitat(position_hab)
    return Pose(float(x), float(y), habitat_quat_to_yaw(rotation_hab))


# ---- camera transforms --------------------------------------------------------------------


def _homogeneous(R: np.ndarray, t: np.ndarray) -> np.ndarray:
    T = np.eye(4)
    T[:3, :3] = R
    T[:3, 3] = t
    return T


def T_world_camera_from_habitat(  # noqa: N802 - frame names are the convention
    T_hab_sensor: Any,
) -> np.ndarray:
    """A Habitat sensor-to-world transform to our ``T_world_camera`` (OpenCV camera axes).

    ``T_world_camera = A^T @ T_hab_sensor @ B`` with ``A`` the world axis mapping and ``B`` the
    camera axis flip ``diag(1, -1, -1)``.
    """
    T = np.asarray(T_hab_sensor, dtype=float)
    R = R_OURS_HAB @ T[:3, :3] @ R_HCAM_CV
    return _homogeneous(R, R_OURS_HAB @ T[:3, 3])


def T_habitat_sensor_from_world_camera(  # noqa: N802
    T_world_camera: Any,
) -> np.ndarray:
    """Inverse of :func:`T_world_camera_from_habitat`."""
    T = np.asarray(T_world_camera, dtype=float)
    R = R_HAB_OURS @ T[:3, :3] @ R_HCAM_CV
    return _homogeneous(R, R_HAB_OURS @ T[:3, 3])


def T_world_camera_from_sensor_state(  # noqa: N802
    position_hab: Any, rotation_hab: Any
) -> np.ndarray:
    """Our ``T_world_camera`` from a Habitat sensor's world position and ``(w, x, y, z)``
    rotation (what ``agent.get_state().sensor_states[uuid]`` holds)."""
    T_hab = _homogeneous(quat_to_matrix(rotation_hab), np.asarray(position_hab, dtype=float))
    return T_world_camera_from_habitat(T_hab)


def sensor_local_rotation(tilt_rad: float) -> np.ndarray:
    """The sensor node's rotation relative to the agent for a camera tilt (negative looks
    down): a turn about the agent's +X (Habitat's pitch axis; positive pitches the -Z view up)."""
    return quat_about_x(tilt_rad)


def sensor_world_state(
    pose: Pose,
    camera_height_m: float,
    tilt_rad: float = 0.0,
    camera_forward_m: float = 0.0,
    floor_height_m: float = 0.0,
) -> tuple[np.ndarray, np.ndarray]:
    """World position and ``(w, x, y, z)`` rotation of the head camera in Habitat's frame.

    The same camera as :func:`optisight.geometry.camera.T_world_camera_from_pose`:
    ``camera_height_m`` above the floor, ``camera_forward_m`` ahead of the robot centre.
    """
    q_agent = yaw_to_habitat_quat(pose.yaw_rad)
    offset_local = np.array([0.0, camera_height_m, -camera_forward_m])
    position = xy_to_habitat(pose.xy, floor_height_m) + quat_to_matrix(q_agent) @ offset_local
    return position, quat_multiply(q_agent, sensor_local_rotation(tilt_rad))


def tilt_from_sensor_rotation(rotation_hab: Any, agent_rotation_hab: Any) -> float:
    """The camera tilt (radians, negative looks down) of a sensor given both world rotations."""
    R_rel = quat_to_matrix(agent_rotation_hab).T @ quat_to_matrix(rotation_hab)
    forward = R_rel @ np.array([0.0, 0.0, -1.0])
    return math.atan2(forward[1], -forward[2])


# ---- images -------------------------------------------------------------------------------


def rgb_from_habitat(color: Any) -> np.ndarray:
    """Habitat's RGBA (or RGB) colour image to ``(H, W, 3) uint8`` RGB."""
    img = np.asarray(color)
    if img.ndim != 3 or img.shape[2] not in (3, 4):
        raise ValueError(f"expected an (H, W, 3|4) colour image, got shape {img.shape}")
    if img.dtype != np.uint8:
        img = np.clip(img, 0, 255).astype(np.uint8)
    return np.ascontiguousarray(img[..., :3])


def depth_from_habitat(depth: Any, far_m: float) -> np.ndarray:
    """Habitat's depth image to ours: ``(H, W) float32`` z-depth metres, ``inf`` for no hit.

    Habitat writes ``0`` where nothing was hit; values at or beyond ``far_m`` (the far clip)
    and non-finite values are no-hits too.

    >>> depth_from_habitat(np.array([[0.0, 1.5, 30.0]]), far_m=20.0).tolist()
    [[inf, 1.5, inf]]
    """
    d = np.asarray(depth, dtype=np.float32)
    if d.ndim == 3 and d.shape[2] == 1:
        d = d[..., 0]
    if d.ndim != 2:
        raise ValueError(f"expected an (H, W) depth image, got shape {d.shape}")
    invalid = ~np.isfinite(d) | (d <= 0.0) | (d >= np.float32(far_m))
    return np.where(invalid, np.float32(np.inf), d).astype(np.float32)
