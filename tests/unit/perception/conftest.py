"""Exact synthetic RGB-D + ground truth of box scenes, rendered by analytic ray casting.

A scene is a list of axis-aligned boxes (each with an instance id) plus the floor ``z = 0``.
The factories build a room wall at ``y = 3`` (thickness 0.12 m, facing -y, i.e. the robot at
the origin looking along +y sees it) with a doorway, a window, a closet door, a door painting
or a mirror, and a corridor wall behind it at ``y = 5``.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from types import SimpleNamespace

import numpy as np
import pytest

from optisight.geometry.camera import T_world_camera_from_pose
from optisight.types import (
    CameraIntrinsics,
    GroundTruth,
    InstanceInfo,
    Observation,
    OpeningTruth,
    Pose,
    SemanticClass,
)

Vec3 = tuple[float, float, float]

WALL_Y = 3.0
WALL_T = 0.12
WALL_H = 2.6
FLOOR_ID, WALL_ID, OPENING_ID, CORRIDOR_ID, CEILING_ID = 0, 1, 2, 3, 4


@dataclass(frozen=True)
class Box:
    lo: Vec3
    hi: Vec3
    instance_id: int


@dataclass
class BoxScene:
    """Boxes + instance table + opening quads."""

    boxes: list[Box] = field(default_factory=list)
    instances: dict[int, InstanceInfo] = field(default_factory=dict)
    openings: list[OpeningTruth] = field(default_factory=list)

    def add(self, lo: Vec3, hi: Vec3, iid: int) -> None:
        self.boxes.append(Box(lo, hi, iid))


def cast(
    k: CameraIntrinsics, T: np.ndarray, boxes: Sequence[Box], far_m: float = 30.0
) -> tuple[np.ndarray, np.ndarray]:
    """Exact z-depth and instance id per pixel (floor = FLOOR_ID, ``inf``/-1 = no hit)."""
    vs, us = np.mgrid[0 : k.height, 0 : k.width].astype(float)
    d = np.stack([(us - k.cx) / k.fx, (vs - k.cy) / k.fy, np.ones_like(us)], axis=-1)
    d = d @ T[:3, :3].T
    o = T[:3, 3]
    best = np.full(us.shape, np.inf)
    ids = np.full(us.shape, -1, dtype=np.int32)
    with np.errstate(divide="ignore", invalid="ignore"):
        t = -o[2] / d[..., 2]
    floor = (d[..., 2] < 0) & (t > 0)
    best = np.where(floor, t, best)
    ids[floor] = FLOOR_ID
    for b in boxes:
        t_near = np.full(us.shape, -np.inf)
        t_far = np.full(us.shape, np.inf)
        for a in range(3):
            with np.errstate(divide="ignore", invalid="ignore"):
                t0 = (b.lo[a] - o[a]) / d[..., a]
                t1 = (b.hi[a] - o[a]) / d[..., a]
            par = d[..., a] == 0
            ins = (o[a] >= b.lo[a]) & (o[a] <= b.hi[a])
            t0 = np.where(par, np.where(ins, -np.inf, np.inf), t0)
            t1 = np.where(par, np.where(ins, np.inf, -np.inf), t1)
            t_near = np.maximum(t_near, np.minimum(t0, t1))
            t_far = np.minimum(t_far, np.maximum(t0, t1))
        hit = (t_near <= t_far) & (t_near > 0) & (t_near < best)
        best = np.where(hit, t_near, best)
        ids[hit] = b.instance_id
    ids[best > far_m] = -1
    best[best > far_m] = np.inf
    return best.astype(np.float32), ids


def wall_with_hole(
    scene: BoxScene, x0: float, x1: float, z0: float, z1: float, frame_id: int | None
) -> None:
    """The room wall (x in [-3, 3]) with a rectangular hole, optional casing of ``frame_id``."""
    y0, y1 = WALL_Y, WALL_Y + WALL_T
    c = 0.05 if frame_id is not None else 0.0  # casing width
    hx0, hx1 = x0 - c, x1 + c
    hz1 = z1 + c
    hz0 = z0 - c if z0 > 0 else 0.0
    scene.add((-3.0, y0, 0.0), (hx0, y1, WALL_H), WALL_ID)
    scene.add((hx1, y0, 0.0), (3.0, y1, WALL_H), WALL_ID)
    scene.add((hx0, y0, hz1), (hx1, y1, WALL_H), WALL_ID)
    if hz0 > 0:
        scene.add((hx0, y0, 0.0), (hx1, y1, hz0), WALL_ID)
    if frame_id is not None:  # casing proud of both faces by 2 cm, lining the hole
        fy0, fy1 = y0 - 0.02, y1 + 0.02
        scene.add((hx0, fy0, hz0), (x0, fy1, hz1), frame_id)
        scene.add((x1, fy0, hz0), (hx1, fy1, hz1), frame_id)
        scene.add((hx0, fy0, z1), (hx1, fy1, hz1), frame_id)
        if z0 > 0:
            scene.add((hx0, fy0, hz0), (hx1, fy1, z0), frame_id)


def base_scene() -> BoxScene:
    scene = BoxScene()
    scene.instances[FLOOR_ID] = InstanceInfo(FLOOR_ID, "floor", "floor", SemanticClass.FLOOR)
    scene.instances[WALL_ID] = InstanceInfo(WALL_ID, "wall", "wall", SemanticClass.WALL)
    scene.instances[CORRIDOR_ID] = InstanceInfo(
        CORRIDOR_ID, "corridor_wall", "wall", SemanticClass.WALL
    )
    scene.instances[CEILING_ID] = InstanceInfo(
        CEILING_ID, "ceiling", "ceiling", SemanticClass.CEILING
    )
    scene.add((-3.0, 5.0, 0.0), (3.0, 5.12, WALL_H), CORRIDOR_ID)
    for x in (-3.12, 3.0):  # side walls of the room and the corridor
        scene.add((x, -1.0, 0.0), (x + 0.12, 5.12, WALL_H), WALL_ID)
    scene.add((-3.2, -1.2, WALL_H), (3.2, 5.2, WALL_H + 0.1), CEILING_ID)
    return scene


def quad(x0: float, x1: float, z0: float, z1: float, y: float) -> np.ndarray:
    """Corners BL, BR, TR, TL as seen from the room (looking +y: left is -x)."""
    return np.array([(x0, y, z0), (x1, y, z0), (x1, y, z1), (x0, y, z1)], dtype=float)


def doorway_scene(x0: float = -0.45, x1: float = 0.45, top: float = 2.1) -> BoxScene:
    scene = base_scene()
    wall_with_hole(scene, x0, x1, 0.0, top, OPENING_ID)
    scene.instances[OPENING_ID] = InstanceInfo(
        OPENING_ID, "exit", "doorway", SemanticClass.DOORWAY, is_exit=True
    )
    scene.openings.append(
        OpeningTruth(
            OPENING_ID, "exit", "doorway", quad(x0, x1, 0.0, top, WALL_Y + WALL_T / 2), is_exit=True
        )
    )
    return scene


def window_scene() -> BoxScene:
    scene = base_scene()
    wall_with_hole(scene, -0.6, 0.6, 0.9, 2.0, OPENING_ID)
    scene.instances[OPENING_ID] = InstanceInfo(OPENING_ID, "window", "window", SemanticClass.WINDOW)
    scene.openings.append(
        OpeningTruth(OPENING_ID, "window", "window", quad(-0.6, 0.6, 0.9, 2.0, WALL_Y + 0.06))
    )
    return scene


def flat_panel_scene(kind: str, proud_m: float = 0.02) -> BoxScene:
    """A solid wall with a door-sized flat item on its face: ``closet_door``, ``door_painting``
    or ``mirror`` (depth sees the surface in every case)."""
    scene = base_scene()
    scene.add((-3.0, WALL_Y, 0.0), (3.0, WALL_Y + WALL_T, WALL_H), WALL_ID)
    z0 = 0.0 if kind == "closet_door" else 0.3
    scene.add((-0.45, WALL_Y - proud_m, z0), (0.45, WALL_Y, 2.05), OPENING_ID)
    cls = {
        "closet_door": SemanticClass.CLOSET_DOOR,
        "door_painting": SemanticClass.PAINTING,
        "mirror": SemanticClass.MIRROR,
    }[kind]
    scene.instances[OPENING_ID] = InstanceInfo(OPENING_ID, kind, kind.replace("_", " "), cls)
    scene.openings.append(
        OpeningTruth(OPENING_ID, kind, kind, quad(-0.45, 0.45, z0, 2.05, WALL_Y - proud_m))
    )
    return scene


FACING_WALL = Pose(0.0, 0.0, math.pi / 2)
"""The robot at the origin looking along +y at the wall."""


def observe(
    scene: BoxScene,
    pose: Pose = FACING_WALL,
    tilt_deg: float = 0.0,
    width: int = 320,
    height: int = 240,
    hfov_deg: float = 79.0,
    camera_height_m: float = 1.25,
) -> Observation:
    """Render ``scene`` from ``pose`` into an Observation with ground truth."""
    k = CameraIntrinsics.from_hfov(hfov_deg, width, height)
    T = T_world_camera_from_pose(pose, camera_height_m, math.radians(tilt_deg))
    depth, ids = cast(k, T, scene.boxes)
    rgb = np.zeros((height, width, 3), dtype=np.uint8)
    rgb[..., 0] = (ids.astype(np.int64) * 47 % 256).astype(np.uint8)
    gt = GroundTruth(ids, dict(scene.instances), tuple(scene.openings))
    return Observation(rgb, depth, k, T, pose, math.radians(tilt_deg), camera_height_m, 0.0, 0, gt)


@pytest.fixture
def synth() -> SimpleNamespace:
    """The scene factories and constants of this module (tests cannot import conftest)."""
    return SimpleNamespace(
        doorway=doorway_scene,
        window=window_scene,
        panel=flat_panel_scene,
        base=base_scene,
        observe=observe,
        OPENING_ID=OPENING_ID,
        WALL_Y=WALL_Y,
        WALL_T=WALL_T,
    )
