"""What one step looks like in Rerun: camera image with detections and marks, depth, the 3D
camera with its frustum and lifted points, the agent's obstacle map, plan and trajectories.

Entity layout (all on the ``step`` timeline)::

    camera/rgb               the head camera image
    camera/rgb/detections    boxes labelled with set-of-marks numbers "[k] label score"
    camera/rgb/masks         instance masks as a segmentation image (mark k = class id k)
    camera/depth             z-depth (stored in millimetres, shown in metres; 0 = no return)
    world/...                3D, z up: camera (pinhole frustum + image), lifted points,
                             trajectories (estimated, true), plan, collisions
    topdown/...              the same from above in 2D (x right, y up): obstacle map cells,
                             trajectories, plan, door target
    log/fsm, log/reasoner    text: the FSM decision per step, every question and reply
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from optisight.geometry.camera import pixel_grid, world_rays
from optisight.types import Detection, Observation

POINT_STRIDE_PX = 4
"""Every this many pixels (both axes) of the depth image are lifted into the 3D point cloud."""

MAX_POINT_DEPTH_M = 8.0
"""Lifted points beyond this depth are left out (far walls clutter the 3D view)."""

JPEG_QUALITY = 85
"""JPEG quality of the logged camera images (raw frames would make recordings ~10x larger)."""

MAP_COLOURS = {"structure": (90, 90, 90), "obstacle": (200, 60, 40)}
"""Top-down colour of the obstacle map's cell classes."""


def topdown_xy(xy: Any) -> np.ndarray:
    """World ``(..., 2)`` metres to Rerun's 2D view, whose y axis points down: ``(x, -y)``."""
    p = np.asarray(xy, dtype=float).reshape(-1, 2)
    return np.stack([p[:, 0], -p[:, 1]], axis=-1)


def marks(detections: Sequence[Detection]) -> list[str]:
    """Set-of-marks labels ``[k] label score`` (k from 1) of the detections."""
    return [f"[{k}] {d.label} {d.score:.2f}" for k, d in enumerate(detections, start=1)]


def log_camera(rr: Any, rec: Any, obs: Observation, detections: Sequence[Detection]) -> None:
    """RGB (JPEG), detections (boxes + marks), masks and depth (millimetres) of one observation."""
    rec.log("camera/rgb", rr.Image(obs.rgb).compress(jpeg_quality=JPEG_QUALITY))
    if detections:
        rec.log(
            "camera/rgb/detections",
            rr.Boxes2D(
                array=np.array([d.box_xyxy for d in detections], dtype=float),
                array_format=rr.Box2DFormat.XYXY,
                labels=marks(detections),
                class_ids=np.arange(1, len(detections) + 1),
            ),
        )
    else:
        rec.log("camera/rgb/detections", rr.Clear(recursive=False))
    seg = np.zeros(obs.depth_m.shape, dtype=np.uint8)
    for k, d in enumerate(detections[:255], start=1):
        if d.mask is not None and d.mask.shape == seg.shape:
            seg[d.mask & (seg == 0)] = k
    rec.log("camera/rgb/masks", rr.SegmentationImage(seg, opacity=0.45))
    depth_mm = np.where(np.isfinite(obs.depth_m), obs.depth_m * 1000.0, 0.0)
    depth_mm = np.clip(np.rint(depth_mm), 0, np.iinfo(np.uint16).max).astype(np.uint16)
    rec.log("camera/depth", rr.DepthImage(depth_mm, meter=1000.0))


def log_camera_3d(rr: Any, rec: Any, obs: Observation) -> None:
    """The camera pose with its frustum and image, and the depth lifted to world points."""
    T = obs.T_world_camera
    k = obs.intrinsics
    rec.log("world/camera", rr.Transform3D(translation=T[:3, 3], mat3x3=T[:3, :3]))
    rec.log(
        "world/camera",
        rr.Pinhole(
            focal_length=[k.fx, k.fy],
            principal_point=[k.cx, k.cy],
            width=k.width,
            height=k.height,
            camera_xyz=rr.ViewCoordinates.RDF,
            image_plane_distance=0.4,
        ),
    )
    rec.log("world/camera/image", rr.Image(obs.rgb).compress(jpeg_quality=JPEG_QUALITY))
    origin, rays = world_rays(k, T, *pixel_grid(k, POINT_STRIDE_PX))
    sub_depth_m = np.asarray(obs.depth_m, dtype=float)[::POINT_STRIDE_PX, ::POINT_STRIDE_PX]
    near = np.isfinite(sub_depth_m) & (sub_depth_m > 0) & (sub_depth_m < MAX_POINT_DEPTH_M)
    colours = obs.rgb[::POINT_STRIDE_PX, ::POINT_STRIDE_PX][near]
    world = origin + sub_depth_m[near][:, None] * rays[near]
    rec.log("world/points", rr.Points3D(world, colors=colours, radii=0.015))


def log_paths(
    rr: Any,
    rec: Any,
    estimated_xy: Sequence[Sequence[float]],
    true_xy: Sequence[Sequence[float]],
    plan_xy: Any,
) -> None:
    """The estimated and true trajectories and the remaining plan, in 3D and top-down."""
    lines = {
        "trajectory/estimated": (np.asarray(estimated_xy, dtype=float), (40, 110, 220)),
        "trajectory/true": (np.asarray(true_xy, dtype=float), (30, 160, 60)),
    }
    plan = np.asarray(plan_xy, dtype=float).reshape(-1, 2)
    if len(plan) and len(estimated_xy):
        plan = np.vstack([np.asarray(estimated_xy[-1], dtype=float)[None, :2], plan])
    lines["plan"] = (plan, (220, 90, 200))
    for name, (xy, colour) in lines.items():
        if len(xy) < 2:
            rec.log(f"world/{name}", rr.Clear(recursive=False))
            rec.log(f"topdown/{name}", rr.Clear(recursive=False))
            continue
        xyz = np.column_stack([xy[:, :2], np.full(len(xy), 0.02)])
        rec.log(f"world/{name}", rr.LineStrips3D([xyz], colors=[colour], radii=0.015))
        rec.log(f"topdown/{name}", rr.LineStrips2D([topdown_xy(xy[:, :2])], colors=[colour]))


def log_map(rr: Any, rec: Any, obstacle_map: Any) -> None:
    """The agent's obstacle map: structure and obstacle cells as top-down boxes."""
    res = float(obstacle_map.resolution_m)
    for name in ("structure", "obstacle"):
        iy, ix = np.nonzero(np.asarray(getattr(obstacle_map, name)))
        centres = obstacle_map.cell_to_world(np.stack([ix, iy], axis=-1))
        rec.log(
            f"topdown/map/{name}",
            rr.Boxes2D(
                centers=topdown_xy(centres),
                half_sizes=np.full((len(ix), 2), res / 2.0),
                colors=[MAP_COLOURS[name]],
            ),
        )


def log_door(rr: Any, rec: Any, door: Any) -> None:
    """The believed door target, when the policy has one (top-down and 3D)."""
    xy = getattr(door, "center_xy", None)
    if xy is None:
        xy = getattr(door, "xy", None)
    if xy is None:
        return
    p = np.asarray(xy, dtype=float).reshape(2)
    rec.log("topdown/door", rr.Points2D(topdown_xy(p), radii=0.08, colors=[(230, 180, 0)]))
    rec.log("world/door", rr.Points3D([[p[0], p[1], 1.0]], radii=0.08, colors=[(230, 180, 0)]))
