"""Tiny factories for the reasoning tests: observations and a scripted grounder."""

from __future__ import annotations

import threading
from collections.abc import Callable, Sequence

import numpy as np
import pytest

from optisight.types import CameraIntrinsics, Detection, Observation, Pose


def make_observation(width: int = 64, height: int = 48, depth_m: float = 3.0) -> Observation:
    """A level camera at the origin seeing a colour gradient and a flat depth of ``depth_m``."""
    k = CameraIntrinsics.from_hfov(79.0, width, height)
    u = np.linspace(0, 255, width, dtype=np.float64)[None, :].repeat(height, 0)
    v = np.linspace(0, 255, height, dtype=np.float64)[:, None].repeat(width, 1)
    rgb = np.stack([u, v, 255 - u], axis=-1).astype(np.uint8)
    depth = np.full((height, width), depth_m, dtype=np.float32)
    return Observation(
        rgb=rgb,
        depth_m=depth,
        intrinsics=k,
        T_world_camera=np.eye(4),
        pose=Pose(0.0, 0.0, 0.0),
        camera_tilt_rad=0.0,
        camera_height_m=1.25,
        time_s=0.0,
        step=0,
    )


class ScriptedGrounder:
    """A test double of the grounder role: returns fixed detections, records the prompts.

    If ``gate`` is given, ``detect`` first waits (up to ``gate_timeout_s``) for it to be set and
    records whether it was; if ``error`` is given, ``detect`` raises it.
    """

    name = "scripted"
    is_oracle = False

    def __init__(
        self,
        detections: Sequence[Detection] = (),
        *,
        gate: threading.Event | None = None,
        gate_timeout_s: float = 5.0,
        error: Exception | None = None,
    ) -> None:
        self.detections = list(detections)
        self.gate = gate
        self.gate_timeout_s = gate_timeout_s
        self.error = error
        self.calls: list[tuple[str, ...]] = []
        self.gate_was_open: list[bool] = []

    def detect(self, observation: Observation, prompts: Sequence[str]) -> list[Detection]:
        self.calls.append(tuple(prompts))
        if self.gate is not None:
            self.gate_was_open.append(self.gate.wait(self.gate_timeout_s))
        if self.error is not None:
            raise self.error
        return list(self.detections)


@pytest.fixture
def obs_factory() -> Callable[..., Observation]:
    return make_observation


@pytest.fixture
def grounder_factory() -> Callable[..., ScriptedGrounder]:
    return ScriptedGrounder
