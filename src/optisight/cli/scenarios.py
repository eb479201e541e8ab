"""``optisight scenarios``: list, export, validate and render scenarios.

* ``optisight scenarios list [--suite paper24] [--format table|json]``
* ``optisight scenarios export --suite paper24 --out DIR [--format json|yaml]`` (one file per
  scenario, ``DIR/<id>.json``; running a file gives the records of running its id)
* ``optisight scenarios validate FILE... [--allow-any-path]`` (each problem with its field path;
  exit 1 if any file is invalid)
* ``optisight scenarios render ID|FILE [--seed N] --out DIR [--width W --height H]``
* ``optisight scenarios render --suite paper24 --out DIR`` (one sub-folder per scenario)

``render`` writes ``topdown.png`` (walls, openings, objects, start pose, success region),
``rgb.png``, ``depth.png`` (colour-mapped, with a metre scale), ``semantic.png`` (instance
colours with a legend) of the first observation, and ``scenario.json`` (id, seed, config).
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import logging
import sys
from pathlib import Path
from typing import Any

import numpy as np

from optisight.errors import ConfigError
from optisight.scenarios.loading import export_scenarios, resolve_scenario, scenario_problems
from optisight.scenarios.scenario import Category, Scenario
from optisight.scenarios.suites import SUITES, get_suite

log = logging.getLogger(__name__)


def register(subparsers: Any) -> None:
    """Add the ``scenarios`` command and its ``list`` / ``export`` / ``validate`` / ``render``
    actions."""
    p = subparsers.add_parser("scenarios", help="list, export, validate or render scenarios")
    sub = p.add_subparsers(dest="action", metavar="ACTION")
    sub.required = True

    lp = sub.add_parser("list", help="list the scenarios of a suite")
    lp.add_argument("--suite", default="paper24", help=f"one of: {', '.join(SUITES)}")
    lp.add_argument("--format", choices=("table", "json"), default="table")
    lp.set_defaults(func=_list)

    ep = sub.add_parser("export", help="write every scenario of a suite as a scenario file")
    ep.add_argument("--suite", default="paper24", help=f"one of: {', '.join(SUITES)}")
    ep.add_argument("--out", required=True, type=Path, help="output folder")
    ep.add_argument("--format", choices=("json", "yaml"), default="json", help="file format")
    ep.set_defaults(func=_export)

    vp = sub.add_parser("validate", help="check scenario files; print each problem")
    vp.add_argument("files", nargs="+", type=Path, metavar="FILE", help="scenario files")
    vp.add_argument(
        "--allow-any-path",
        action="store_true",
        help="let files reference scenes outside their own folder tree",
    )
    vp.set_defaults(func=_validate)

    rp = sub.add_parser("render", help="render a scenario's top-down map and first observation")
    rp.add_argument(
        "scenario_id",
        nargs="?",
        metavar="SCENARIO",
        help="a scenario id or scenario file (or use --suite)",
    )
    rp.add_argument(
        "--allow-any-path",
        action="store_true",
        help="let a scenario file reference scenes outside its own folder tree",
    )
    rp.add_argument("--suite", help="render every scenario of this suite instead")
    rp.add_argument("--seed", type=int, default=0, help="run seed (default 0)")
    rp.add_argument("--out", required=True, type=Path, help="output folder")
    rp.add_argument("--width", type=int, default=640, help="image width in pixels")
    rp.add_argument("--height", type=int, default=480, help="image height in pixels")
    rp.add_argument("--no-sim", action="store_true", help="write only the top-down map")
    rp.set_defaults(func=_render)


def _list(args: argparse.Namespace) -> int:
    scenarios = get_suite(args.suite)
    rows = [_row(s) for s in scenarios]
    if args.format == "json":
        json.dump(rows, sys.stdout, indent=2)
        sys.stdout.write("\n")
        return 0
    id_w = max(len("id"), *(len(r["id"]) for r in rows))
    cat_w = max(len(c.value) for c in Category)
    print(f"{'id':<{id_w}}  {'category':<{cat_w}}  {'room [m]':<9}  seeds  title")
    for r in rows:
        room = "x".join(f"{v:g}" for v in r["room_size_m"])
        print(
            f"{r['id']:<{id_w}}  {r['category']:<{cat_w}}  {room:<9}  {len(r['seeds']):>5}  "
            f"{r['title']}"
        )
    return 0


def _export(args: argparse.Namespace) -> int:
    for path in export_scenarios(get_suite(args.suite), args.out, args.format):
        print(path)
    return 0


def _validate(args: argparse.Namespace) -> int:
    """Print ``FILE: field.path: message`` per problem; 1 if any file is invalid."""
    invalid = 0
    for path in args.files:
        problems = scenario_problems(path, allow_outside_root=args.allow_any_path)
        for problem in problems:
            print(f"{path}: {problem}")
        if problems:
            invalid += 1
        else:
            print(f"{path}: ok")
    if invalid:
        print(f"{invalid} of {len(args.files)} scenario files are invalid", file=sys.stderr)
    return 1 if invalid else 0


def _row(s: Scenario) -> dict[str, Any]:
    row = s.summary()
    x0, y0, x1, y1 = _room_bounds(s)
    row["room_size_m"] = [round(x1 - x0, 2), round(y1 - y0, 2)]
    return row


def _room_bounds(s: Scenario) -> tuple[float, float, float, float]:
    poly = np.asarray(s.scene(0).start_room.polygon)
    lo, hi = poly.min(axis=0), poly.max(axis=0)
    return float(lo[0]), float(lo[1]), float(hi[0]), float(hi[1])


def _render(args: argparse.Namespace) -> int:
    if (args.scenario_id is None) == (args.suite is None):
        raise ConfigError(
            "give either a scenario ID or FILE, or --suite NAME to 'scenarios render'"
        )
    if args.width < 16 or args.height < 16:
        raise ConfigError(f"--width/--height must be at least 16, got {args.width}x{args.height}")
    if args.suite is not None:
        for s in get_suite(args.suite):
            out = render_scenario(
                s, args.seed, args.out / s.id, args.width, args.height, with_sim=not args.no_sim
            )
            print(out)
        return 0
    scenario = resolve_scenario(args.scenario_id, allow_outside_root=args.allow_any_path)
    out = render_scenario(
        scenario, args.seed, args.out, args.width, args.height, with_sim=not args.no_sim
    )
    print(out)
    return 0


def render_scenario(
    scenario: Scenario,
    seed: int,
    out_dir: Path,
    width: int = 640,
    height: int = 480,
    with_sim: bool = True,
) -> Path:
    """Write the top-down map, the first observation and ``scenario.json`` of one scenario.

    Args:
        scenario: The scenario.
        seed: Run seed.
        out_dir: Output folder (created).
        width: Image width in pixels.
        height: Image height in pixels.
        with_sim: Also render the first observation with the MuJoCo simulator.

    Returns:
        ``out_dir``.
    """
    from optisight.reports.topdown import save_topdown
    from optisight.sim.base import SimConfig
    from optisight.sim.oracle import Oracle

    out_dir.mkdir(parents=True, exist_ok=True)
    spec = scenario.scene(seed)
    config = SimConfig(width=width, height=height)
    start = scenario.start_pose(seed, config.robot_radius_m)
    oracle = Oracle(
        spec, robot_radius_m=config.robot_radius_m, success_margin_m=scenario.success_margin_m
    )
    save_topdown(
        out_dir / "topdown.png",
        spec,
        start,
        oracle,
        title=f"{scenario.id} (seed {seed})",
        hfov_deg=config.hfov_deg,
        path_xy=oracle.shortest_path(start.xy),
    )
    meta: dict[str, Any] = {
        "scenario_id": scenario.id,
        "seed": seed,
        "config": dataclasses.asdict(config),
        "start_pose": start.to_dict(),
        "start_tilt_deg": scenario.start_tilt_deg,
        "geodesic_distance_m": oracle.geodesic_distance_m(start.xy),
        "scenario": scenario.summary(),
    }
    if with_sim:
        from optisight.sim.registry import make_simulator

        sim = make_simulator("mujoco", scenario, config)
        try:
            obs, _ = sim.reset(seed=seed)
        finally:
            sim.close()
        _save_observation(out_dir, obs)
        meta["observation"] = {
            "pose": obs.pose.to_dict(),
            "tilt_rad": obs.camera_tilt_rad,
            "intrinsics": obs.intrinsics.to_dict(),
        }
    (out_dir / "scenario.json").write_text(json.dumps(meta, indent=2) + "\n")
    return out_dir


def _save_observation(out_dir: Path, obs: Any) -> None:
    from PIL import Image

    from optisight.reports.observation_images import save_depth_png, save_semantic_png

    Image.fromarray(obs.rgb).save(out_dir / "rgb.png")
    save_depth_png(out_dir / "depth.png", obs.depth_m)
    if obs.ground_truth is not None:
        save_semantic_png(
            out_dir / "semantic.png", obs.ground_truth.instance_ids, obs.ground_truth.instances
        )
    else:
        log.warning("the simulator attached no ground truth; semantic.png not written")
