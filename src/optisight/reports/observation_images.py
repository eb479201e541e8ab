"""Picture files of one observation: colour-mapped depth with a scale, instance colours with
a legend. Matplotlib without pyplot state."""

from __future__ import annotations

import colorsys
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib import colormaps
from matplotlib.figure import Figure
from matplotlib.patches import Patch


def instance_color(instance_id: int) -> tuple[float, float, float]:
    """A stable, well-spread RGB colour in ``[0, 1]`` for an instance id (golden-ratio hues).

    >>> instance_color(3) == instance_color(3), instance_color(1) != instance_color(2)
    (True, True)
    """
    hue = (instance_id * 0.618033988749895) % 1.0
    sat = 0.55 + 0.35 * ((instance_id * 7) % 3) / 2.0
    value = 0.95 if instance_id % 2 == 0 else 0.7
    return colorsys.hsv_to_rgb(hue, sat, value)


def colorize_instances(instance_ids: np.ndarray) -> np.ndarray:
    """``(H, W) int`` ids -> ``(H, W, 3) uint8`` colours; background (``-1``) is black."""
    ids = np.asarray(instance_ids)
    out = np.zeros((*ids.shape, 3), dtype=np.uint8)
    for i in np.unique(ids):
        if i < 0:
            continue
        out[ids == i] = np.round(np.asarray(instance_color(int(i))) * 255).astype(np.uint8)
    return out


def _figure_for(width: int, height: int, extra_w_in: float) -> tuple[Figure, float]:
    dpi = 100.0
    return Figure(figsize=(width / dpi + extra_w_in, height / dpi + 0.4), dpi=dpi), dpi


def save_depth_png(path: str | Path, depth_m: np.ndarray, max_m: float | None = None) -> Path:
    """Write a depth image colour-mapped (near = dark) with a colour bar in metres.

    Args:
        path: Output PNG.
        depth_m: ``(H, W) float32`` z-depth in metres, ``inf`` for no hit (drawn white).
        max_m: Top of the colour scale (default: the largest finite depth).

    Returns:
        The written path.
    """
    depth = np.asarray(depth_m, dtype=float)
    finite = np.isfinite(depth)
    top = float(max_m) if max_m is not None else float(depth[finite].max()) if finite.any() else 1.0
    h, w = depth.shape
    fig, dpi = _figure_for(w, h, 1.2)
    ax = fig.add_axes((0.02, 0.04, w / dpi / fig.get_figwidth() - 0.02, 0.92))
    masked = np.ma.masked_invalid(depth)
    cmap = colormaps["viridis"].with_extremes(bad="white")
    im = ax.imshow(masked, cmap=cmap, vmin=0.0, vmax=max(top, 1e-3), interpolation="nearest")
    ax.set_axis_off()
    cax = fig.add_axes((w / dpi / fig.get_figwidth() + 0.03, 0.1, 0.03, 0.8))
    fig.colorbar(im, cax=cax, label="depth [m]")
    out = Path(path)
    fig.savefig(out, dpi=dpi)
    return out


def save_semantic_png(
    path: str | Path, instance_ids: np.ndarray, instances: Mapping[int, Any]
) -> Path:
    """Write the instance segmentation in stable colours with a legend of visible instances.

    Args:
        path: Output PNG.
        instance_ids: ``(H, W) int`` instance id per pixel, ``-1`` for background.
        instances: Id -> :class:`~optisight.types.InstanceInfo` (anything with ``name`` and
            ``semantic_class``); unknown ids are labelled by number.

    Returns:
        The written path.
    """
    ids = np.asarray(instance_ids)
    h, w = ids.shape
    visible = [int(i) for i in np.unique(ids) if i >= 0]
    fig, dpi = _figure_for(w, h, 2.4)
    frac = w / dpi / fig.get_figwidth()
    ax = fig.add_axes((0.01, 0.04, frac - 0.01, 0.92))
    ax.imshow(colorize_instances(ids), interpolation="nearest")
    ax.set_axis_off()
    handles = []
    for i in visible[:30]:
        info = instances.get(i)
        cls = getattr(getattr(info, "semantic_class", None), "value", "")
        name = f"{info.name} ({cls})" if info is not None else f"id {i}"
        handles.append(Patch(color=instance_color(i), label=name))
    if len(visible) > 30:
        handles.append(Patch(color="white", label=f"... {len(visible) - 30} more"))
    fig.legend(
        handles=handles, loc="center left", bbox_to_anchor=(frac, 0.5), fontsize=6, frameon=False
    )
    out = Path(path)
    fig.savefig(out, dpi=dpi)
    return out
