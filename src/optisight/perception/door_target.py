"""The localized door: a frozen value shared by localization, fusion and the agent."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from typing import Any

import numpy as np


@dataclass(frozen=True)
class DoorTarget:
    """A localized doorway on the floor, in the world frame.

    Attributes:
        center_xy: ``(2,)`` threshold centre on the floor, in the wall's mid-plane, metres.
        normal_xy: ``(2,)`` unit normal pointing THROUGH the doorway, away from the robot's side.
        width_m: Clear width, jamb to jamb (a lower bound when ``partial``).
        height_m: Clear height (a lower bound when the top was not seen).
        goal_xy: ``center_xy + goal_offset_m * normal_xy``, the point to drive to.
        confidence: In ``[0, 1]``.
        n_inliers: Plane inliers behind the estimate.
        source: What produced it (``"sim-semantic/oracle:mask"``, ``"fused:3/3"`` ...).
        partial: True if the opening touches the image's left or right edge.
        attributes: JSON-ready extras (plane point, sill, counts).
    """

    center_xy: np.ndarray
    normal_xy: np.ndarray
    width_m: float
    height_m: float
    goal_xy: np.ndarray
    confidence: float
    n_inliers: int
    source: str
    partial: bool = False
    attributes: dict[str, Any] = field(default_factory=dict, compare=False)

    def reversed(self) -> DoorTarget:
        """The same doorway approached from its other side (normal and goal mirrored)."""
        return dataclasses.replace(
            self, normal_xy=-self.normal_xy, goal_xy=2.0 * self.center_xy - self.goal_xy
        )

    def to_dict(self) -> dict[str, Any]:
        """A JSON-ready dict."""
        return {
            "center_xy": [float(v) for v in self.center_xy],
            "normal_xy": [float(v) for v in self.normal_xy],
            "width_m": float(self.width_m),
            "height_m": float(self.height_m),
            "goal_xy": [float(v) for v in self.goal_xy],
            "confidence": float(self.confidence),
            "n_inliers": int(self.n_inliers),
            "source": self.source,
            "partial": bool(self.partial),
            "attributes": self.attributes,
        }
