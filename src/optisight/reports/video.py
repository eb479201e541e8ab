"""``episode.mp4``: the robot's RGB view with masks, boxes, waypoints, state and reasoning drawn on.

Use :class:`VideoRecorder` as the runner's ``on_step`` hook and call :meth:`VideoRecorder.write`
when the episode ends.
"""

from __future__ import annotations

import importlib.util
import textwrap
from pathlib import Path
from typing import Any

import numpy as np
from PIL import Image, ImageDraw

from optisight.agent.base import Decision
from optisight.errors import MissingExtraError
from optisight.geometry.camera import world_to_pixel
from optisight.types import Observation, StepResult

STATE_RGB: dict[str, tuple[int, int, int]] = {
    "search": (31, 119, 180),
    "find": (148, 103, 189),
    "scan": (255, 127, 14),
    "navigate": (44, 160, 44),
    "recover": (214, 39, 40),
    "done": (127, 127, 127),
}


def annotate(obs: Observation, decision: Decision, overlay: dict[str, Any]) -> np.ndarray:
    """The observation's RGB with the policy's overlay and the decision drawn on it."""
    rgb = obs.rgb.copy()
    fresh = overlay.get("detections_step", obs.step) == obs.step  # drawn only on their own frame
    detections = overlay.get("detections", []) if fresh else []
    for det in detections:
        if det.mask is not None and det.mask.shape == rgb.shape[:2]:
            rgb[det.mask] = (0.55 * rgb[det.mask] + 0.45 * np.array([255, 0, 200])).astype(np.uint8)
    img = Image.fromarray(rgb)
    draw = ImageDraw.Draw(img)
    for det in detections:
        draw.rectangle(det.box_xyxy, outline=(255, 0, 200), width=2)
        draw.text(
            (det.box_xyxy[0] + 2, det.box_xyxy[1] + 2),
            f"{det.label} {det.score:.2f}",
            fill=(255, 255, 255),
        )
    pts = (
        [np.asarray(overlay["waypoints_xy"], dtype=float).reshape(-1, 2)]
        if len(overlay.get("waypoints_xy", []))
        else []
    )
    door = overlay.get("door")
    if door is not None:
        pts.append(np.asarray([door.center_xy, door.goal_xy], dtype=float))
    for k, xy in enumerate(pts):
        world = np.column_stack([xy, np.zeros(len(xy))])
        uv, behind = world_to_pixel(obs.intrinsics, obs.T_world_camera, world)
        color = (0, 255, 255) if (k == 0 and len(pts) > 1) or door is None else (255, 255, 0)
        visible = [tuple(p) for p, b in zip(uv, behind, strict=True) if not b]
        if len(visible) > 1:
            draw.line(visible, fill=color, width=2)
        for u, v in visible:
            draw.ellipse((u - 3, v - 3, u + 3, v + 3), outline=color, width=2)
    state = decision.state.value
    draw.rectangle((0, 0, img.width, 14), fill=STATE_RGB.get(state, (0, 0, 0)))
    draw.text(
        (3, 1), f"{state.upper()}  step {obs.step}  {decision.action or ''}", fill=(255, 255, 255)
    )
    width = max(20, img.width // 7)
    lines = textwrap.wrap(decision.reason, width=width)[:2]
    if overlay.get("reasoning"):
        lines = textwrap.wrap(f"reasoner: {overlay['reasoning']}", width=width)[:2] + lines
    y = img.height - 12 * len(lines) - 2
    for line in lines:
        draw.text((3, y), line, fill=(255, 255, 255), stroke_width=1, stroke_fill=(0, 0, 0))
        y += 12
    return np.asarray(img)


class VideoRecorder:
    """Collects annotated frames during an episode and writes them as MP4.

    Args:
        fps: Frames per second of the video (one frame per executed action).

    Raises:
        MissingExtraError: The ``video`` extra (``imageio-ffmpeg``) is not installed; raised on
            construction, before the episode runs, so nothing computed is lost.
    """

    def __init__(self, fps: float = 5.0) -> None:
        require_video()
        self.fps = fps
        self.frames: list[np.ndarray] = []

    def __call__(
        self, obs: Observation, decision: Decision, result: StepResult, overlay: dict[str, Any]
    ) -> None:
        """The runner's ``on_step`` hook."""
        self.frames.append(annotate(obs, decision, overlay))

    def write(self, path: Path) -> Path | None:
        """Write the frames to ``path`` (H.264 MP4); returns None when there are no frames."""
        if not self.frames:
            return None
        import imageio.v2 as imageio

        h, w = self.frames[0].shape[:2]
        pad_h, pad_w = (-h) % 16, (-w) % 16  # codec-friendly sizes
        with imageio.get_writer(
            path, fps=self.fps, codec="libx264", quality=7, macro_block_size=1
        ) as writer:
            for f in self.frames:
                writer.append_data(np.pad(f, ((0, pad_h), (0, pad_w), (0, 0))))  # type: ignore[attr-defined]
        return path


def require_video() -> None:
    """Raise :class:`MissingExtraError` unless the MP4 writer (``imageio-ffmpeg``) is installed."""
    for module in ("imageio", "imageio_ffmpeg"):
        if importlib.util.find_spec(module) is None:
            raise MissingExtraError("video", f"writing episode.mp4 ({module!r} is missing)")
