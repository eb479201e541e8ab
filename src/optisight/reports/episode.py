"""Per-episode artefacts, written by the episode runner's ``on_end`` hook.

:func:`episode_artefacts` draws ``trajectory.png``: the scene from above (rooms, walls,
openings, furniture), the path coloured by FSM state, collisions, the plans (waypoints) and door
targets from the trace events of type ``plan`` / ``door_target``, and start/end markers. Use it
as ``EpisodeHooks(on_end=episode_artefacts)`` or pass it to ``run_suite(on_episode_end=...)``.

The scene is the one the episode ran: the ``scenario.json`` saved in its folder (so an old record
is drawn with its own scene, even after the built-in scenario changed). A scenario on an external
Habitat scene has no scene spec: its plot shows the success region and the path only.
"""

from __future__ import annotations

import logging
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from matplotlib.axes import Axes
from matplotlib.collections import LineCollection
from matplotlib.figure import Figure
from matplotlib.lines import Line2D

from optisight.evaluation.records import EpisodeRecord
from optisight.types import Pose

if TYPE_CHECKING:
    from optisight.scenarios.scenario import Scenario

log = logging.getLogger(__name__)

STATE_COLORS: dict[str, str] = {
    "search": "#1f77b4",
    "find": "#9467bd",
    "scan": "#ff7f0e",
    "navigate": "#2ca02c",
    "recover": "#d62728",
    "done": "#7f7f7f",
}
"""Path colour per FSM state."""

TRAJECTORY_PNG = "trajectory.png"


def _waypoints(event: dict[str, Any]) -> np.ndarray:
    pts = event.get("waypoints_xy", event.get("waypoints"))
    arr = np.asarray(pts if pts else [], dtype=float)
    return arr.reshape(-1, 2) if arr.size else np.zeros((0, 2))


def draw_episode(ax: Axes, events: Sequence[dict[str, Any]], radius_m: float = 0.18) -> None:
    """Overlay one episode's trace on axes that already show its scene.

    Args:
        ax: Axes with the scene drawn (see :func:`optisight.reports.topdown.draw_scene`).
        events: The episode's trace events.
        radius_m: Robot radius for the start/end footprints.
    """
    from optisight.reports.topdown import draw_odometry, draw_pose

    steps = [e for e in events if e.get("type") == "step"]
    draw_odometry(ax, events)  # the agent's own pose estimate, when odometry is noisy
    segs = [[e["prev_pose"][:2], e["pose"][:2]] for e in steps if "prev_pose" in e]
    colors = [STATE_COLORS.get(e.get("state", ""), "#333333") for e in steps if "prev_pose" in e]
    if segs:
        ax.add_collection(LineCollection(segs, colors=colors, linewidths=2.2, zorder=9))
    hits = np.array([e["pose"][:2] for e in steps if e.get("collided")], dtype=float)
    if len(hits):
        ax.plot(hits[:, 0], hits[:, 1], "x", color="#d62728", ms=8, mew=2, zorder=10)
    plans = [p for p in (_waypoints(e) for e in events if e.get("type") == "plan") if len(p)]
    for i, wp in enumerate(plans):
        last = i == len(plans) - 1
        ax.plot(
            wp[:, 0],
            wp[:, 1],
            "--o",
            color="#e377c2",
            ms=3 if last else 2,
            lw=1.2 if last else 0.6,
            alpha=1.0 if last else 0.35,
            zorder=8,
        )
    for e in (e for e in events if e.get("type") == "door_target"):
        for key, marker in (("center_xy", "*"), ("goal_xy", "P")):
            if e.get(key) is not None:
                x, y = e[key][:2]
                ax.plot(
                    x,
                    y,
                    marker,
                    color="#bcbd22",
                    ms=12 if marker == "*" else 8,
                    mec="#333333",
                    zorder=11,
                )
    start = next((e for e in events if e.get("type") == "episode_start"), None)
    if start is not None:
        draw_pose(ax, Pose(*map(float, start["start_pose"])), radius_m, label="start")
    if steps:
        end = Pose(*map(float, steps[-1]["pose"]))
        draw_pose(ax, end, radius_m, color="#d62728", label="end")


def _legend(ax: Axes, events: Sequence[dict[str, Any]]) -> None:
    states = sorted({e.get("state", "") for e in events if e.get("type") == "step"})
    handles = [
        Line2D([], [], color=STATE_COLORS[s], lw=2.2, label=s) for s in states if s in STATE_COLORS
    ]
    if any(e.get("type") == "plan" for e in events):
        handles.append(Line2D([], [], color="#e377c2", ls="--", marker="o", ms=3, label="plan"))
    if any(e.get("type") == "door_target" for e in events):
        handles.append(
            Line2D(
                [],
                [],
                color="#bcbd22",
                marker="*",
                ls="",
                ms=10,
                mec="#333333",
                label="door target",
            )
        )
    if any("pose_estimate" in e for e in events if e.get("type") == "step"):
        handles.append(Line2D([], [], color="#555555", ls="--", lw=1.2, label="odometry"))
    if any(e.get("collided") for e in events if e.get("type") == "step"):
        handles.append(Line2D([], [], color="#d62728", marker="x", ls="", ms=8, label="collision"))
    ax.legend(handles=handles, loc="lower right", fontsize=7, framealpha=0.8)


def episode_scenario(record: EpisodeRecord, out_dir: Path) -> Scenario:
    """The scenario an episode ran: its saved ``scenario.json``, else (a record written before
    scenarios were saved) the built-in scenario of that id.

    Raises:
        ConfigError: Neither exists.
    """
    from optisight.evaluation.runner import SCENARIO_FILE
    from optisight.scenarios.loading import load_scenario_file

    saved = Path(out_dir) / SCENARIO_FILE
    if saved.is_file():
        return load_scenario_file(saved, check_paths=False)
    from optisight.scenarios.suites import get_scenario

    log.info("%s has no %s: drawing the built-in %s", out_dir, SCENARIO_FILE, record.scenario_id)
    return get_scenario(record.scenario_id)


def _figure(bounds: tuple[float, float, float, float]) -> tuple[Figure, Axes]:
    x0, y0, x1, y1 = bounds
    scale = 6.0 / max(x1 - x0, y1 - y0, 1e-3)
    fig = Figure(figsize=(max(5.0, (x1 - x0) * scale + 1.2), max(3.5, (y1 - y0) * scale + 1.0)))
    return fig, fig.add_subplot()


def _draw_external(scenario: Scenario, events: Sequence[dict[str, Any]]) -> tuple[Figure, Axes]:
    """Axes for a scene without a spec: the success region and the path's extent."""
    from optisight.reports.topdown import draw_region

    pts = [e["pose"][:2] for e in events if e.get("type") == "step"]
    pts += [e["start_pose"][:2] for e in events if e.get("type") == "episode_start"]
    region = np.asarray(scenario.exit_region or [], dtype=float).reshape(-1, 2)
    allpts = np.vstack([np.asarray(pts, dtype=float).reshape(-1, 2), region])
    lo, hi = allpts.min(axis=0) - 0.6, allpts.max(axis=0) + 0.6
    fig, ax = _figure((float(lo[0]), float(lo[1]), float(hi[0]), float(hi[1])))
    if len(region):
        draw_region(ax, region)
    ax.set_xlim(lo[0], hi[0])
    ax.set_ylim(lo[1], hi[1])
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.grid(True, lw=0.3, alpha=0.5)
    return fig, ax


def save_trajectory(
    path: Path,
    record: EpisodeRecord,
    events: Sequence[dict[str, Any]],
    dpi: int = 100,
    scenario: Scenario | None = None,
) -> Path:
    """Write the top-down trajectory plot of one episode.

    Args:
        path: Output PNG.
        record: The episode's record.
        events: Its trace events.
        dpi: Resolution.
        scenario: The scenario it ran (default: :func:`episode_scenario` of ``path``'s folder).
    """
    from optisight.reports.topdown import draw_scene

    sc = scenario if scenario is not None else episode_scenario(record, Path(path).parent)
    if sc.external is None:
        spec = sc.scene(record.seed)
        fig, ax = _figure(spec.bounds(0.4))
        draw_scene(ax, spec, None, labels=True, legend=False)
    else:
        fig, ax = _draw_external(sc, events)
    radius = float(record.config.get("sim_config", {}).get("robot_radius_m", 0.18))
    draw_episode(ax, events, radius)
    _legend(ax, events)
    m = record.metrics
    verdict = (
        f"{m.outcome}, {m.total_steps} steps, {m.total_distance_m:.2f} m, SPL {m.spl:.2f}"
        if m
        else "error"
    )
    ax.set_title(f"{record.scenario_id} seed {record.seed} [{record.agent}]: {verdict}", fontsize=8)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=dpi)
    return path


def episode_artefacts(
    record: EpisodeRecord, events: list[dict[str, Any]], out_dir: Path
) -> dict[str, str]:
    """The runner's ``on_end`` hook: write ``trajectory.png`` into the episode folder.

    Returns:
        ``{"trajectory": "trajectory.png"}`` (paths relative to ``out_dir``); empty when the
        episode has no pose to draw.
    """
    if not any(e.get("type") == "episode_start" for e in events):
        return {}
    save_trajectory(Path(out_dir) / TRAJECTORY_PNG, record, events)
    return {"trajectory": TRAJECTORY_PNG}
