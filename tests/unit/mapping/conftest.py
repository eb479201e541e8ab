"""Exact synthetic depth images of box scenes, rendered by analytic ray casting."""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
import pytest

from optisight.geometry.camera import T_world_camera_from_pose
from optisight.types import CameraIntrinsics, Observation, Pose

Box = tuple[tuple[float, float, float], tuple[float, float, float]]
"""An axis-aligned box ``((x0, y0, z0), (x1, y1, z1))`` in world metres."""


def cast_depth(
    intrinsics: CameraIntrinsics,
    T_world_camera: np.ndarray,
    boxes: Sequence[Box],
    floor: bool = True,
    far_m: float = 50.0,
) -> np.ndarray:
    """Exact z-depth of a floor plane ``z = 0`` plus axis-aligned boxes (``inf`` = no hit)."""
    vs, us = np.mgrid[0 : intrinsics.height, 0 : intrinsics.width].astype(float)
    # Camera-frame directions with z = 1, so the ray parameter IS the z-depth.
    rx = (us - intrinsics.cx) / intrinsics.fx
    ry = (vs - intrinsics.cy) / intrinsics.fy
    d_cam = np.stack([rx, ry, np.ones_like(us)], axis=-1)
    d = d_cam @ T_world_camera[:3, :3].T
    o = T_world_camera[:3, 3]
    t_best = np.full(us.shape, np.inf)
    if floor:
        with np.errstate(divide="ignore", invalid="ignore"):
            t = -o[2] / d[..., 2]
        t_best = np.where((d[..., 2] < 0) & (t > 0), t, t_best)
    for lo, hi in boxes:
        t_near = np.full(us.shape, -np.inf)
        t_far = np.full(us.shape, np.inf)
        for axis in range(3):
            with np.errstate(divide="ignore", invalid="ignore"):
                t0 = (lo[axis] - o[axis]) / d[..., axis]
                t1 = (hi[axis] - o[axis]) / d[..., axis]
            parallel = d[..., axis] == 0
            inside = (o[axis] >= lo[axis]) & (o[axis] <= hi[axis])
            t0 = np.where(parallel, np.where(inside, -np.inf, np.inf), t0)
            t1 = np.where(parallel, np.where(inside, np.inf, -np.inf), t1)
            t_near = np.maximum(t_near, np.minimum(t0, t1))
            t_far = np.minimum(t_far, np.maximum(t0, t1))
        hit = (t_near <= t_far) & (t_near > 0)
        t_best = np.where(hit & (t_near < t_best), t_near, t_best)
    t_best[t_best > far_m] = np.inf
    return t_best.astype(np.float32)


@dataclass(frozen=True)
class SyntheticCamera:
    """A head camera like the simulator's (79 deg HFOV, 1.25 m high)."""

    width: int = 320
    height: int = 240
    hfov_deg: float = 79.0
    height_m: float = 1.25

    @property
    def intrinsics(self) -> CameraIntrinsics:
        return CameraIntrinsics.from_hfov(self.hfov_deg, self.width, self.height)

    def observe(self, pose: Pose, tilt_deg: float, boxes: Sequence[Box]) -> Observation:
        """An observation of the box scene from ``pose`` with the camera at ``tilt_deg``."""
        k = self.intrinsics
        T = T_world_camera_from_pose(pose, self.height_m, math.radians(tilt_deg))
        depth = cast_depth(k, T, boxes)
        rgb = np.zeros((k.height, k.width, 3), dtype=np.uint8)
        return Observation(rgb, depth, k, T, pose, math.radians(tilt_deg), self.height_m, 0.0, 0)


def wall_box(x0: float, y0: float, x1: float, y1: float, height_m: float = 2.6) -> Box:
    """An axis-aligned wall (or any box standing on the floor) with the given footprint."""
    return ((x0, y0, 0.0), (x1, y1, height_m))


@pytest.fixture
def camera() -> SyntheticCamera:
    """A 320x240 synthetic head camera."""
    return SyntheticCamera()


@pytest.fixture
def make_box() -> Callable[..., Box]:
    """Factory for floor-standing boxes: ``make_box(x0, y0, x1, y1, height_m)``."""
    return wall_box
