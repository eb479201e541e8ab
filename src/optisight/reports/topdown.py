"""Top-down drawings of a scene (matplotlib, no pyplot state), reusable under trajectory plots.

:func:`draw_scene` draws rooms, walls, openings coloured by kind, objects with labels, mirrors,
glass, and (given an :class:`~optisight.sim.oracle.Oracle`) the success region; callers add
paths, waypoints and detections on the same axes. World metres on both axes, +Y up.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Circle, Polygon

from optisight.scenarios.footprint import door_leaf_segment, footprint_shapes
from optisight.scenarios.spec import SceneSpec
from optisight.types import Pose

if TYPE_CHECKING:
    from optisight.sim.oracle import Oracle

OPENING_COLORS: dict[str, str] = {
    "exit": "#2ca02c",
    "doorway": "#98df8a",
    "window": "#1f77b4",
    "closet_door": "#d62728",
    "door_painting": "#ff7f0e",
    "painting": "#bcbd22",
    "mirror": "#17becf",
}
"""Line colour per opening/decor kind (``exit`` for the exit doorway)."""

_ROOM_FILL = "#f4f1ea"
_START_FILL = "#fbf6e3"
_WALL_COLOR = "#444444"
_OBJECT_COLOR = "#8c6d4f"
_GLASS_COLOR = "#5fb3d9"
_SUCCESS_COLOR = "#2ca02c"


def draw_scene(
    ax: Axes,
    spec: SceneSpec,
    oracle: Oracle | None = None,
    labels: bool = True,
    legend: bool = True,
) -> None:
    """Draw a scene from above onto ``ax``.

    Args:
        ax: Matplotlib axes (made equal-aspect).
        spec: The scene.
        oracle: If given, shade its success region and name the threshold.
        labels: Write object labels.
        legend: Add a legend of opening kinds.
    """
    for room in spec.rooms:
        ax.add_patch(
            Polygon(
                np.asarray(room.polygon),
                closed=True,
                facecolor=_START_FILL if room.is_start else _ROOM_FILL,
                edgecolor="none",
                zorder=0,
            )
        )
    if oracle is not None:
        _draw_success(ax, oracle)
    for shape in footprint_shapes(spec):
        if shape.kind == "object":
            continue
        color = {"wall": _WALL_COLOR, "glass": _GLASS_COLOR, "door_leaf": "#9467bd"}[shape.kind]
        ax.add_patch(
            Polygon(
                shape.corners(), closed=True, facecolor=color, edgecolor=color, lw=0.5, zorder=3
            )
        )
    _draw_openings(ax, spec)
    _draw_objects(ax, spec, labels)
    centre, normal, _ = spec.exit_threshold()
    ax.annotate(
        "",
        xy=tuple(centre + normal * 0.6),
        xytext=tuple(centre),
        arrowprops={"arrowstyle": "->", "color": _SUCCESS_COLOR, "lw": 1.5},
        zorder=6,
    )
    x0, y0, x1, y1 = spec.bounds(0.4)
    ax.set_xlim(x0, x1)
    ax.set_ylim(y0, y1)
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.grid(True, lw=0.3, alpha=0.5)
    if legend:
        used = _used_kinds(spec)
        handles = [
            Line2D([], [], color=OPENING_COLORS[k], lw=3, label=k.replace("_", " "))
            for k in OPENING_COLORS
            if k in used
        ]
        if oracle is not None:
            handles.append(
                Line2D([], [], color=_SUCCESS_COLOR, lw=6, alpha=0.25, label="success region")
            )
        if spec.glass:
            handles.append(Line2D([], [], color=_GLASS_COLOR, lw=3, label="glass"))
        ax.legend(handles=handles, loc="upper left", fontsize=7, framealpha=0.8)


def draw_region(ax: Axes, polygon_xy: Any, label: str = "success region") -> None:
    """Shade a success polygon (world metres), e.g. an external scene's exit region.

    Args:
        ax: Matplotlib axes.
        polygon_xy: ``(N, 2)`` vertices in metres.
        label: Legend label.
    """
    ax.add_patch(
        Polygon(
            np.asarray(polygon_xy, dtype=float),
            closed=True,
            facecolor=_SUCCESS_COLOR,
            alpha=0.25,
            edgecolor=_SUCCESS_COLOR,
            lw=1.0,
            zorder=1,
            label=label,
        )
    )


def _used_kinds(spec: SceneSpec) -> set[str]:
    kinds = {"exit" if o.is_exit else o.kind for w in spec.walls for o in w.openings}
    return kinds | {d.kind for d in spec.decor}


def _draw_success(ax: Axes, oracle: Oracle) -> None:
    mask = oracle.success_region_mask(free_only=False)
    rows, cols = mask.shape
    x0, y0 = oracle.origin_xy
    extent = (x0, x0 + cols * oracle.resolution_m, y0, y0 + rows * oracle.resolution_m)
    rgba = np.zeros((rows, cols, 4))
    rgba[mask] = (0.17, 0.63, 0.17, 0.25)
    ax.imshow(rgba, origin="lower", extent=extent, interpolation="nearest", zorder=1)


def _draw_openings(ax: Axes, spec: SceneSpec) -> None:
    walls = {w.name: w for w in spec.walls}
    for wall in spec.walls:
        for o in wall.openings:
            a = wall.point_at(o.center_m - o.width_m / 2.0)
            b = wall.point_at(o.center_m + o.width_m / 2.0)
            color = OPENING_COLORS["exit" if o.is_exit else o.kind]
            ax.plot([a[0], b[0]], [a[1], b[1]], color=color, lw=4, solid_capstyle="butt", zorder=4)
            if o.kind == "doorway" and o.leaf != "none":
                hinge, tip = door_leaf_segment(wall, o)
                ang = np.linspace(0.0, math.radians(o.leaf_angle_deg), 16)
                closed = (b - a) / np.linalg.norm(b - a)
                if np.linalg.norm(hinge - b) < np.linalg.norm(hinge - a):
                    closed = -closed
                radial = tip - hinge
                start = math.atan2(closed[1], closed[0])
                end = math.atan2(radial[1], radial[0])
                sweep = (end - start + math.pi) % (2 * math.pi) - math.pi
                arc = np.linspace(start, start + sweep, len(ang))
                r = o.width_m
                ax.plot(
                    hinge[0] + r * np.cos(arc),
                    hinge[1] + r * np.sin(arc),
                    ls=":",
                    color="#9467bd",
                    lw=0.8,
                    zorder=4,
                )
    for d in spec.decor:
        wall = walls[d.wall]
        off = wall.left_normal * (wall.thickness_m / 2.0 + 0.03)
        if d.side == "right":
            off = -off
        a = wall.point_at(d.center_m - d.width_m / 2.0) + off
        b = wall.point_at(d.center_m + d.width_m / 2.0) + off
        ax.plot(
            [a[0], b[0]],
            [a[1], b[1]],
            color=OPENING_COLORS[d.kind],
            lw=3,
            solid_capstyle="butt",
            zorder=5,
        )


def _draw_objects(ax: Axes, spec: SceneSpec, labels: bool) -> None:
    for shape, obj in zip(
        [s for s in footprint_shapes(spec) if s.kind == "object"], spec.objects, strict=True
    ):
        color = tuple(float(c) for c in obj.color)
        if shape.is_circle:
            patch: Any = Circle(shape.center_xy, shape.half_extents_m[0])
        else:
            patch = Polygon(shape.corners(), closed=True)
        patch.set_facecolor(color)
        patch.set_edgecolor(_OBJECT_COLOR)
        patch.set_zorder(3)
        ax.add_patch(patch)
        if labels:
            ax.text(
                *shape.center_xy,
                obj.label,
                ha="center",
                va="center",
                fontsize=7,
                zorder=7,
                bbox={"boxstyle": "round,pad=0.15", "fc": "white", "alpha": 0.7, "lw": 0},
            )


def draw_pose(
    ax: Axes,
    pose: Pose,
    radius_m: float = 0.18,
    color: str = "#1f3a93",
    label: str | None = None,
    hfov_deg: float | None = None,
    view_range_m: float = 1.5,
) -> None:
    """Draw the robot footprint with a heading arrow (and optionally its field of view).

    Args:
        ax: Matplotlib axes.
        pose: The robot pose.
        radius_m: Footprint radius.
        color: Line colour.
        label: Text written beside the robot.
        hfov_deg: If given, shade the horizontal field of view as a wedge.
        view_range_m: Length of the field-of-view wedge.
    """
    x, y, yaw = pose.x_m, pose.y_m, pose.yaw_rad
    ax.add_patch(Circle((x, y), radius_m, facecolor="none", edgecolor=color, lw=1.5, zorder=8))
    ax.annotate(
        "",
        xy=(x + 0.45 * math.cos(yaw), y + 0.45 * math.sin(yaw)),
        xytext=(x, y),
        arrowprops={"arrowstyle": "->", "color": color, "lw": 1.5},
        zorder=8,
    )
    if hfov_deg is not None:
        half = math.radians(hfov_deg) / 2.0
        angles = np.linspace(yaw - half, yaw + half, 24)
        pts = np.vstack(
            [[x, y], np.c_[x + view_range_m * np.cos(angles), y + view_range_m * np.sin(angles)]]
        )
        ax.add_patch(
            Polygon(pts, closed=True, facecolor=color, alpha=0.12, edgecolor="none", zorder=2)
        )
    if label:
        ax.text(x + radius_m, y - radius_m, label, fontsize=7, color=color, zorder=8)


def save_topdown(
    path: str | Path,
    spec: SceneSpec,
    start_pose: Pose | None = None,
    oracle: Oracle | None = None,
    title: str | None = None,
    hfov_deg: float | None = 79.0,
    path_xy: Any = None,
    dpi: int = 110,
) -> Path:
    """Write a PNG top-down view of a scene with the start pose.

    Args:
        path: Output file.
        spec: The scene.
        start_pose: The robot's start pose (drawn with its field of view).
        oracle: Shade the success region (and nothing else is read from it).
        title: Figure title.
        hfov_deg: Field of view to draw at the start (``None`` = none).
        path_xy: Optional ``(N, 2)`` path to overlay (e.g. the oracle's shortest path).
        dpi: Resolution.

    Returns:
        The written path.
    """
    x0, y0, x1, y1 = spec.bounds(0.4)
    scale = 6.5 / max(x1 - x0, y1 - y0)
    fig = Figure(figsize=(max(5.0, (x1 - x0) * scale + 1.2), max(3.0, (y1 - y0) * scale + 0.8)))
    ax = fig.add_subplot()
    draw_scene(ax, spec, oracle)
    if path_xy is not None and len(path_xy):
        p = np.asarray(path_xy)
        ax.plot(p[:, 0], p[:, 1], "--", color="#e377c2", lw=1.2, zorder=7, label="shortest path")
    if start_pose is not None:
        draw_pose(ax, start_pose, hfov_deg=hfov_deg, label="start")
    if title:
        ax.set_title(title, fontsize=9)
    fig.tight_layout()
    out = Path(path)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=dpi)
    return out


def draw_odometry(ax: Axes, events: Sequence[dict[str, Any]]) -> bool:
    """Draw the agent's dead-reckoned path (``pose_estimate`` of the step events) as a dashed
    line beside the true one; returns False when the trace has no estimate (exact odometry).

    Args:
        ax: Axes with the scene (and usually the true trajectory) drawn.
        events: The episode's trace events.
    """
    steps = [e for e in events if e.get("type") == "step"]
    if not any("pose_estimate" in e for e in steps):
        return False
    start = next((e for e in events if e.get("type") == "episode_start"), None)
    pts = [start["start_pose"][:2]] if start is not None else []
    pts += [e.get("pose_estimate", e["pose"])[:2] for e in steps]
    xy = np.asarray(pts, dtype=float)
    ax.plot(xy[:, 0], xy[:, 1], "--", color="#555555", lw=1.2, zorder=9, label="odometry")
    return True
