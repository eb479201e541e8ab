"""``optisight perceive``: run one grounder on a scenario's start view and show what it found.

``optisight perceive --scenario ID [--seed N] [--grounder NAME] [--tilt-deg T] --out DIR``

The robot is reset to the scenario's start pose; the door is looked for in the view at
``--tilt-deg`` (level by default) and the local obstacle map is built from that view plus the
Scan view tilted to -40 deg. Writes:

* ``overlay.png`` — the door view with masks, boxes and labels, the localized door target (its
  threshold, opening and goal) and the planned waypoints projected back into the image;
* ``overlay_scan.png`` — the same for the tilted Scan view with the obstacle detections;
* ``topdown.png`` — the scene outline, the agent's local obstacle map, the plan to the door goal
  and the door target;
* ``detections.json`` — every detection, every door target and the chosen one, the plan, the
  scenario id, seed, configuration and whether the grounder is an oracle.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import logging
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np

from optisight.cli.choices import grounder_names
from optisight.cli.config_layers import SECRET_KEYS
from optisight.cli.options import (
    add_config_options,
    add_token_option,
    print_config_if_asked,
    resolve_config,
)
from optisight.errors import ConfigError, PlanningError
from optisight.evaluation.config import RunConfig
from optisight.sim.base import SimConfig

log = logging.getLogger(__name__)

SCAN_TILT_DEG = -40.0
PERCEIVE_CONFIG = RunConfig(sim_config=SimConfig(width=640, height=480))
"""perceive's defaults: the run defaults, at 640x480 (a closer look than an episode's 320x240)."""
_PALETTE = [
    (255, 64, 200),
    (0, 220, 255),
    (255, 200, 0),
    (120, 255, 80),
    (255, 120, 60),
    (160, 120, 255),
]


def register(subparsers: Any) -> None:
    """Add the ``perceive`` command."""
    p = subparsers.add_parser(
        "perceive", help="detect and localize the door (and obstacles) in a scenario's start view"
    )
    p.add_argument(
        "--scenario",
        required=True,
        help="scenario id (see 'optisight scenarios list') or scenario file",
    )
    p.add_argument("--seed", type=int, default=0, help="run seed (default 0)")
    p.add_argument(
        "--grounder",
        default=None,
        choices=grounder_names(),
        help="grounder backend (default depth-geometry; sim-semantic is the ORACLE)",
    )
    p.add_argument(
        "--grounder-url", default=None, help="perception server URL (implies --grounder remote)"
    )
    p.add_argument(
        "--tilt-deg",
        type=float,
        default=0.0,
        help="camera tilt of the door view in degrees (negative looks down)",
    )
    p.add_argument("--width", type=int, default=None, help="image width in pixels (default 640)")
    p.add_argument("--height", type=int, default=None, help="image height in pixels (default 480)")
    p.add_argument("--out", type=Path, default=None, help="output folder (required to run)")
    add_config_options(p)
    add_token_option(p)
    p.set_defaults(func=_perceive)


def _perceive(args: argparse.Namespace) -> int:
    cfg = resolve_config(args, base=PERCEIVE_CONFIG).config
    if print_config_if_asked(args, cfg):
        return 0
    if args.out is None:
        raise ConfigError("perceive needs --out DIR")
    result = perceive(
        args.scenario,
        args.seed,
        cfg.grounder,
        args.tilt_deg,
        args.out,
        cfg.sim_config.width,
        cfg.sim_config.height,
        run_config=cfg,
    )
    chosen = result["target"]
    where = "none" if chosen is None else f"centre {np.round(chosen['center_xy'], 3).tolist()}"
    print(f"{args.out}: {len(result['detections'])} detections, door target {where}")
    return 0


def perceive(
    scenario_id: str,
    seed: int,
    grounder_name: str,
    tilt_deg: float,
    out_dir: Path,
    width: int = 640,
    height: int = 480,
    *,
    run_config: RunConfig | None = None,
) -> dict[str, Any]:
    """Run the perception pipeline once and write the outputs (see the module docstring).

    ``run_config`` (when given) supplies the grounder options, the simulator and all its
    settings; ``grounder_name``, ``width`` and ``height`` then must match it.

    Returns:
        The content of ``detections.json``.
    """
    from optisight.mapping import ObstacleMap
    from optisight.perception.base import DOOR_PROMPTS, OBSTACLE_PROMPTS, make_grounder
    from optisight.perception.localization import localize_door
    from optisight.planning import WaypointPlanner
    from optisight.scenarios.loading import resolve_scenario
    from optisight.sim.registry import make_simulator
    from optisight.types import Action

    if width < 16 or height < 16:
        raise ConfigError(f"--width/--height must be at least 16, got {width}x{height}")
    scenario = resolve_scenario(scenario_id)
    if run_config is None:
        run_config = replace(
            PERCEIVE_CONFIG,
            grounder=grounder_name,
            sim_config=SimConfig(width=width, height=height),
        )
    run_config = run_config.resolved()
    grounder = make_grounder(run_config.grounder, **run_config.grounder_options)
    sim_config = run_config.sim_config
    sim = make_simulator(run_config.sim, scenario, sim_config)
    try:
        sim.reset(seed=seed)
        door_view = sim.step(Action.tilt(tilt_deg)).observation
        scan_view = sim.step(Action.tilt(SCAN_TILT_DEG)).observation
    finally:
        sim.close()
    doors = grounder.detect(door_view, DOOR_PROMPTS)
    obstacles = grounder.detect(scan_view, OBSTACLE_PROMPTS)
    targets = [localize_door(d, door_view) for d in doors]
    valid = [(i, t) for i, t in enumerate(targets) if t is not None]
    chosen = max(valid, key=lambda it: it[1].confidence)[1] if valid else None

    obstacle_map = ObstacleMap(center_xy=door_view.pose.xy)
    obstacle_map.integrate(door_view)
    obstacle_map.integrate(scan_view)
    plan, plan_error = None, None
    if chosen is not None:
        try:
            plan = WaypointPlanner().plan(door_view.pose.xy, chosen.goal_xy, obstacle_map)
        except PlanningError as exc:
            plan_error = str(exc)
    waypoints = None if plan is None else plan.path_xy

    out_dir.mkdir(parents=True, exist_ok=True)
    _save_overlay(out_dir / "overlay.png", door_view, doors, chosen, waypoints)
    _save_overlay(out_dir / "overlay_scan.png", scan_view, obstacles, None, waypoints)
    _save_topdown(
        out_dir / "topdown.png",
        scenario.scene(seed),
        door_view.pose,
        obstacle_map,
        chosen,
        waypoints,
        f"{scenario.id} seed {seed} - {grounder_name}",
    )

    centre, _, _ = scenario.scene(seed).exit_threshold()
    result: dict[str, Any] = {
        "scenario": scenario.id,
        "seed": seed,
        "grounder": grounder_name,
        "oracle": bool(getattr(grounder, "is_oracle", False)),
        "config": {
            "sim": dataclasses.asdict(sim_config),
            "grounder": _config_dict(grounder),
            "door_view_tilt_deg": tilt_deg,
            "scan_tilt_deg": SCAN_TILT_DEG,
            "run_config": run_config.to_dict(),
        },
        "pose": door_view.pose.to_dict(),
        "detections": [_detection_dict(d, "door") for d in doors]
        + [_detection_dict(d, "obstacle") for d in obstacles],
        "door_targets": [None if t is None else t.to_dict() for t in targets],
        "target": None if chosen is None else chosen.to_dict(),
        "plan": None if plan is None else plan.to_dict(),
        "plan_error": plan_error,
        "evaluation": {
            "exit_center_xy": [float(v) for v in centre],
            "target_center_error_m": None
            if chosen is None
            else round(float(np.linalg.norm(chosen.center_xy - centre)), 4),
        },
    }
    (out_dir / "detections.json").write_text(json.dumps(result, indent=2, default=_json_default))
    return result


def _config_dict(grounder: Any) -> dict[str, Any]:
    cfg = getattr(grounder, "config", None)
    if cfg is not None and dataclasses.is_dataclass(cfg) and not isinstance(cfg, type):
        return {k: v for k, v in dataclasses.asdict(cfg).items() if k not in SECRET_KEYS}
    return {}


def _json_default(o: Any) -> Any:
    if isinstance(o, np.generic):
        return o.item()
    if isinstance(o, np.ndarray):
        return o.tolist()
    raise TypeError(f"not JSON serializable: {type(o).__name__}")


def _detection_dict(d: Any, role: str) -> dict[str, Any]:
    return {
        "role": role,
        "label": d.label,
        "score": round(float(d.score), 4),
        "box_xyxy": [float(v) for v in d.box_xyxy],
        "source": d.source,
        "mask_pixels": None if d.mask is None else int(d.mask.sum()),
        "attributes": d.attributes,
    }


def _save_overlay(
    path: Path, obs: Any, detections: list[Any], target: Any, waypoints_xy: Any
) -> None:
    from PIL import Image, ImageDraw

    from optisight.geometry.camera import world_to_pixel

    img = obs.rgb.astype(float)
    for i, d in enumerate(detections):
        if d.mask is not None:
            tint = np.array(_PALETTE[i % len(_PALETTE)], dtype=float)
            img[d.mask] = 0.55 * img[d.mask] + 0.45 * tint
    pil = Image.fromarray(img.clip(0, 255).astype(np.uint8))
    draw = ImageDraw.Draw(pil)
    for i, d in enumerate(detections):
        colour = _PALETTE[i % len(_PALETTE)]
        draw.rectangle(d.box_xyxy, outline=colour, width=2)
        draw.text((d.box_xyxy[0] + 3, d.box_xyxy[1] + 2), f"{d.label} {d.score:.2f}", fill=colour)
    k, T = obs.intrinsics, obs.T_world_camera

    def polyline(points_world: np.ndarray, colour: tuple[int, int, int], width: int) -> None:
        uv, behind = world_to_pixel(k, T, points_world)
        for a, b, ba, bb in zip(uv[:-1], uv[1:], behind[:-1], behind[1:], strict=True):
            if not (ba or bb):
                draw.line([tuple(a), tuple(b)], fill=colour, width=width)

    if waypoints_xy is not None:
        wp = np.c_[np.asarray(waypoints_xy), np.zeros(len(waypoints_xy))]
        polyline(wp, (20, 230, 60), 3)
        uv, behind = world_to_pixel(k, T, wp)
        for (u, v), b in zip(uv, behind, strict=True):
            if not b:
                draw.ellipse([u - 4, v - 4, u + 4, v + 4], outline=(20, 230, 60), width=2)
    if target is not None:
        along = np.array([target.normal_xy[1], -target.normal_xy[0]]) * target.width_m / 2
        c = target.center_xy
        quad = np.array(
            [
                [*(c - along), 0.0],
                [*(c + along), 0.0],
                [*(c + along), target.height_m],
                [*(c - along), target.height_m],
                [*(c - along), 0.0],
            ]
        )
        polyline(quad, (255, 255, 255), 2)
        polyline(quad[:2], (255, 40, 40), 4)  # the threshold
        goal = np.array([[*target.goal_xy, 0.0]])
        uv, behind = world_to_pixel(k, T, goal)
        if not behind[0]:
            u, v = uv[0]
            draw.ellipse([u - 6, v - 6, u + 6, v + 6], outline=(255, 40, 40), width=3)
            draw.text((u + 8, v - 6), "goal", fill=(255, 40, 40))
    pil.save(path)


def _save_topdown(
    path: Path,
    spec: Any,
    pose: Any,
    obstacle_map: Any,
    target: Any,
    waypoints_xy: Any,
    title: str,
) -> None:
    from matplotlib.figure import Figure

    from optisight.mapping import render_map
    from optisight.reports.topdown import draw_pose, draw_scene

    x0, y0, x1, y1 = spec.bounds(0.4)
    scale = 6.5 / max(x1 - x0, y1 - y0)
    fig = Figure(figsize=(max(5.0, (x1 - x0) * scale + 1.2), max(3.0, (y1 - y0) * scale + 0.8)))
    ax = fig.add_subplot()
    mx0, my0, mx1, my1 = obstacle_map.bounds()
    ax.imshow(
        render_map(obstacle_map, scale=1),
        extent=(mx0, mx1, my0, my1),
        origin="upper",
        alpha=0.55,
        zorder=1,
        interpolation="nearest",
    )
    draw_scene(ax, spec, labels=True, legend=True)
    if waypoints_xy is not None:
        p = np.asarray(waypoints_xy)
        ax.plot(p[:, 0], p[:, 1], "-o", color="#14c83c", ms=3, lw=1.5, zorder=9, label="plan")
    if target is not None:
        c, n = target.center_xy, target.normal_xy
        along = np.array([n[1], -n[0]]) * target.width_m / 2
        ax.plot(
            [c[0] - along[0], c[0] + along[0]],
            [c[1] - along[1], c[1] + along[1]],
            color="#ff2828",
            lw=3,
            zorder=10,
            label="door target",
        )
        ax.annotate(
            "",
            xy=tuple(target.goal_xy),
            xytext=tuple(c),
            zorder=10,
            arrowprops={"arrowstyle": "->", "color": "#ff2828", "lw": 1.5},
        )
    draw_pose(ax, pose, hfov_deg=None, label="robot")
    ax.set_xlim(x0, x1)
    ax.set_ylim(y0, y1)
    ax.set_title(title, fontsize=9)
    if ax.get_legend_handles_labels()[0]:  # nothing labelled when no door was found
        ax.legend(loc="upper right", fontsize=6)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    log.info(
        "wrote %s (map %s, %d frames)", path, obstacle_map.shape, obstacle_map.frames_integrated
    )
