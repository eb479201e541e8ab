"""Top-down drawings and observation pictures: real PNGs with the expected content."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib.figure import Figure
from PIL import Image

from optisight.reports.observation_images import (
    colorize_instances,
    save_depth_png,
    save_semantic_png,
)
from optisight.reports.topdown import OPENING_COLORS, draw_pose, draw_scene, save_topdown
from optisight.scenarios.suites import get_scenario
from optisight.sim.oracle import Oracle
from optisight.types import InstanceInfo, Pose, SemanticClass


def _rgb(path: Path) -> np.ndarray:
    return np.asarray(Image.open(path).convert("RGB")).astype(int)


def _has_color(img: np.ndarray, hex_color: str, tol: int = 12) -> bool:
    target = np.array([int(hex_color[i : i + 2], 16) for i in (1, 3, 5)])
    return bool((np.abs(img - target).max(axis=2) <= tol).any())


def test_save_topdown_draws_exit_closet_and_success_region(tmp_path: Path) -> None:
    scenario = get_scenario("exit-semantic-disambiguation-01-v1")
    spec = scenario.scene(0)
    oracle = Oracle(spec)
    pose = scenario.start_pose(0)
    out = save_topdown(
        tmp_path / "t.png",
        spec,
        pose,
        oracle,
        title=scenario.id,
        path_xy=oracle.shortest_path(pose.xy),
    )
    img = _rgb(out)
    assert img.shape[0] > 200 and img.shape[1] > 200 and img.std() > 10
    assert _has_color(img, OPENING_COLORS["exit"])
    assert _has_color(img, OPENING_COLORS["closet_door"])
    assert not _has_color(img, OPENING_COLORS["mirror"], tol=3)


def test_draw_scene_is_reusable_under_other_artists() -> None:
    spec = get_scenario("smoke-single-obstacle-v1").scene(0)
    fig = Figure()
    ax = fig.add_subplot()
    draw_scene(ax, spec, legend=False)
    n = len(ax.patches)
    draw_pose(ax, Pose(2.0, 1.0, 1.0), hfov_deg=79.0, label="robot")
    ax.plot([2.0, 2.0], [1.0, 3.0])
    assert len(ax.patches) > n and ax.get_aspect() == 1.0
    x0, x1 = ax.get_xlim()
    assert x0 < 0.0 and x1 > 4.0


def test_depth_and_semantic_pictures(tmp_path: Path) -> None:
    depth = np.tile(np.linspace(0.5, 4.0, 64, dtype=np.float32), (48, 1))
    depth[:5, :5] = np.inf
    img = _rgb(save_depth_png(tmp_path / "d.png", depth))
    assert img.shape[0] >= 48 and img.shape[1] > 64 and img.std() > 10
    ids = np.full((48, 64), -1, dtype=np.int32)
    ids[:, 10:30], ids[:, 30:] = 1, 2
    colors = colorize_instances(ids)
    assert (colors[:, :10] == 0).all() and not np.array_equal(colors[0, 15], colors[0, 40])
    infos = {
        1: InstanceInfo(1, "wall_n", "wall", SemanticClass.WALL),
        2: InstanceInfo(2, "exit", "doorway", SemanticClass.DOORWAY, is_exit=True),
    }
    sem = _rgb(save_semantic_png(tmp_path / "s.png", ids, infos))
    assert sem.shape[1] > 64 and sem.std() > 10
