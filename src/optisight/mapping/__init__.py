"""Local obstacle mapping from the agent's own depth images (layer 1; numpy/scipy only).

The map never reads simulator ground truth: only depth, intrinsics and ``T_world_camera``.
"""

from optisight.mapping.config import CellClass, ObstacleMapConfig
from optisight.mapping.evidence import FrameEvidence, frame_evidence, lift_depth
from optisight.mapping.localizer import Localizer, LocalizerConfig, MatchResult
from optisight.mapping.obstacle_map import ObstacleMap
from optisight.mapping.render import render_map

__all__ = [
    "CellClass",
    "FrameEvidence",
    "Localizer",
    "LocalizerConfig",
    "MatchResult",
    "ObstacleMap",
    "ObstacleMapConfig",
    "frame_evidence",
    "lift_depth",
    "render_map",
]
