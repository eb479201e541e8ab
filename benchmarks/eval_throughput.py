"""Evaluation throughput: episodes per minute with 1 and N workers, and the per-step time split.

    python benchmarks/eval_throughput.py --json [--suite paper24] [--scenarios 6] [--workers N]
        [--agent NAME] [--no-pool]

Runs a sample of a suite (``--suite``, default paper24; one scenario per category by default,
seed 0) with the default pipeline (``RunConfig()``: the OptiSight FSM, depth-geometry grounding,
heuristic reasoner, 320x240, and the sensor profile the suite's scenarios ask for, as
``optisight eval`` does: ``realistic`` for house24) twice through :func:`run_suite`:
in-process (1 worker) and with a process pool of N
workers (default: the number of cores). The in-process run is instrumented: the main entry
points of each part are wrapped with a nesting-aware wall-clock timer (a nested timed call is
charged to its own section, not to its caller), giving exclusive time per section:

* ``render`` — ``MujocoSimulator.observe`` (colour + depth (+ segmentation) passes, glass and
  mirror optics);
* ``sensor_model`` — the sensor models of :mod:`optisight.sim.sensors` (depth noise, flying
  pixels, shadow bands and grazing masks; RGB noise and exposure; motion noise), zero with
  ideal sensing;
* ``simulate`` — the rest of ``MujocoSimulator.step`` (collision sweeps, state updates);
* ``grounding`` — grounder ``detect`` (and depth geometry's ``detect_candidates``) calls;
* ``localization`` — the scan-to-map matching of each frame (``Localizer.correct``);
* ``reasoning`` — reasoner ``ask`` calls (the heuristic's own grounder calls count as grounding);
* ``mapping_planning`` — obstacle-map integration/marking and waypoint planning;
* ``agent`` — the rest of the policy's ``act`` (FSM logic, control);
* ``bookkeeping`` — the rest of the episode loop (trace writing, decisions, records);
* per episode, not per step: ``setup`` (scene compilation and ``reset``, oracle, policy) and
  ``metrics`` (metrics from the trace and the oracle).
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import sys
import tempfile
import time
from collections import defaultdict
from collections.abc import Callable
from dataclasses import replace
from pathlib import Path
from typing import Any

os.environ.setdefault("MUJOCO_GL", "egl")


class SectionTimer:
    """Exclusive wall time per named section; nested sections are subtracted from the parent."""

    def __init__(self) -> None:
        self.totals: dict[str, float] = defaultdict(float)
        self.calls: dict[str, int] = defaultdict(int)
        self._stack: list[list[Any]] = []

    def wrap(self, owner: Any, attr: str, section: str) -> None:
        """Replace ``owner.attr`` by a timed version."""
        inner = getattr(owner, attr)

        def timed(*args: Any, **kwargs: Any) -> Any:
            frame: list[Any] = [section, time.perf_counter(), 0.0]
            self._stack.append(frame)
            try:
                return inner(*args, **kwargs)
            finally:
                self._stack.pop()
                elapsed = time.perf_counter() - frame[1]
                self.totals[section] += elapsed - frame[2]
                self.calls[section] += 1
                if self._stack:
                    self._stack[-1][2] += elapsed

        setattr(owner, attr, timed)


def instrument(timer: SectionTimer) -> None:
    """Wrap the entry points of every part (see the module docstring)."""
    import optisight.evaluation.policies as policies
    import optisight.evaluation.runner as runner
    import optisight.sim.registry as registry
    from optisight.agent.baselines.oracle_path import OraclePathPolicy
    from optisight.agent.baselines.spin_and_go import SpinAndGoPolicy
    from optisight.agent.baselines.vlm_every_step import VlmEveryStepPolicy
    from optisight.sim.mujoco.simulator import MujocoSimulator

    timer.wrap(runner, "run_episode", "bookkeeping")
    timer.wrap(registry, "make_simulator", "setup")
    timer.wrap(runner, "make_oracle", "setup")
    timer.wrap(policies, "build_policy", "setup")
    timer.wrap(runner, "compute_metrics", "metrics")
    timer.wrap(MujocoSimulator, "observe", "render")
    timer.wrap(MujocoSimulator, "step", "simulate")
    timer.wrap(MujocoSimulator, "reset", "setup")
    _instrument_sensors(timer)
    for name in ("detect", "detect_candidates"):  # Find and the marks ask for candidates
        _wrap_optional(
            timer, "optisight.perception.depth_geometry", "DepthGeometryGrounder", name, "grounding"
        )
    _wrap_optional(timer, "optisight.mapping.localizer", "Localizer", "correct", "localization")
    _wrap_optional(
        timer, "optisight.perception.sim_semantic", "SimSemanticGrounder", "detect", "grounding"
    )
    _wrap_optional(timer, "optisight.reasoning.heuristic", "HeuristicReasoner", "ask", "reasoning")
    _wrap_optional(timer, "optisight.reasoning.openai_client", "OpenAIReasoner", "ask", "reasoning")
    for name in ("integrate", "mark_obstacle", "mark_free"):
        _wrap_optional(
            timer, "optisight.mapping.obstacle_map", "ObstacleMap", name, "mapping_planning"
        )
    _wrap_optional(
        timer, "optisight.planning.planner", "WaypointPlanner", "plan", "mapping_planning"
    )
    _wrap_optional(timer, "optisight.agent.fsm", "OptiSightAgent", "act", "agent")
    for cls in (OraclePathPolicy, SpinAndGoPolicy, VlmEveryStepPolicy):
        timer.wrap(cls, "act", "agent")


def _instrument_sensors(timer: SectionTimer) -> None:
    """Time the sensor models where the MuJoCo simulator calls them."""
    import optisight.sim.mujoco.simulator as simulator
    from optisight.sim.sensors.motion import MotionModel
    from optisight.sim.sensors.rgb import RgbSensor

    timer.wrap(simulator, "apply_depth_model", "sensor_model")
    timer.wrap(RgbSensor, "apply", "sensor_model")
    timer.wrap(MotionModel, "move", "sensor_model")
    timer.wrap(MotionModel, "turn_deg", "sensor_model")


def _wrap_optional(timer: SectionTimer, module: str, cls: str, attr: str, section: str) -> None:
    import importlib

    try:
        owner = getattr(importlib.import_module(module), cls)
    except (ImportError, AttributeError):
        return
    timer.wrap(owner, attr, section)


def _sample(suite_name: str, n: int) -> list[Any]:
    """The first ``n`` scenarios of a suite taken round-robin over its categories."""
    from optisight.scenarios.suites import get_suite

    suite = get_suite(suite_name)
    by_cat: dict[str, list[Any]] = defaultdict(list)
    for s in suite:
        by_cat[s.category.value].append(s)
    out: list[Any] = []
    i = 0
    while len(out) < min(n, len(suite)):
        for cat in by_cat.values():
            if i < len(cat) and len(out) < n:
                out.append(cat[i])
        i += 1
    return out


def _timed_run(
    scenarios: list[Any], cfg: Any, workers: int, out: Path, hook: Callable[..., Any] | None
) -> dict[str, Any]:
    from optisight.evaluation.suite_runner import run_suite

    t0 = time.perf_counter()
    recs = run_suite(scenarios, [0], cfg, out, workers=workers, progress=False, on_episode_end=hook)
    wall = time.perf_counter() - t0
    ok = [r for r in recs if r.metrics is not None]
    return {
        "workers": workers,
        "episodes": len(recs),
        "errors": sum(1 for r in recs if r.error),
        "successes": sum(1 for r in ok if r.metrics and r.metrics.success),
        "steps": sum(r.metrics.total_steps for r in ok if r.metrics),
        "wall_s": round(wall, 2),
        "episodes_per_min": round(60.0 * len(recs) / wall, 2),
        "first_error": next((r.error.strip().splitlines()[-1] for r in recs if r.error), None),
    }


def _config(scenarios: list[Any], agent: str | None) -> Any:
    """``RunConfig()`` with the scenarios' own sensor profile (as ``optisight eval`` picks it)."""
    from optisight.evaluation.config import RunConfig
    from optisight.scenarios.scenario import default_sensor_profile
    from optisight.sim.sensors.config import SensorConfig

    cfg = RunConfig() if agent is None else replace(RunConfig(), agent=agent)
    profile = default_sensor_profile(scenarios)
    if profile != "ideal":
        sensors = SensorConfig.profile(profile)
        cfg = replace(cfg, sim_config=replace(cfg.sim_config, sensors=sensors))
    return cfg


def _sensor_profile(cfg: Any) -> str:
    """The name of the sensor profile ``cfg`` uses (``custom`` if it matches none)."""
    from optisight.sim.sensors.config import PROFILES, SensorConfig

    for name in PROFILES:
        if cfg.sim_config.sensors == SensorConfig.profile(name):
            return name
    return "custom"


def main(argv: list[str] | None = None) -> int:
    """Run the benchmark and print the figures (JSON with ``--json``)."""
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.add_argument("--suite", default="paper24", help="suite to sample (default paper24)")
    p.add_argument("--scenarios", type=int, default=6, help="scenarios of the suite (seed 0)")
    p.add_argument("--workers", type=int, default=os.cpu_count() or 1, help="N for the pool run")
    p.add_argument("--agent", default=None, help="policy (default: RunConfig().agent)")
    p.add_argument("--artefacts", action="store_true", help="also draw trajectory.png")
    p.add_argument("--no-pool", action="store_true", help="only the in-process (1 worker) run")
    args = p.parse_args(argv)

    import logging

    logging.basicConfig(level=logging.ERROR)
    from optisight.errors import ConfigError

    try:
        scenarios = _sample(args.suite, args.scenarios)
    except ConfigError as exc:
        p.error(str(exc))  # exits with status 2
    cfg = _config(scenarios, args.agent)
    hook = None
    if args.artefacts:
        from optisight.reports.episode import episode_artefacts

        hook = episode_artefacts
    timer = SectionTimer()
    instrument(timer)
    with tempfile.TemporaryDirectory() as tmp:
        single = _timed_run(scenarios, cfg, 1, Path(tmp) / "w1", hook)
        pooled = (
            None
            if args.no_pool
            else _timed_run(scenarios, cfg, args.workers, Path(tmp) / "wn", hook)
        )
    steps = max(1, single["steps"])
    per_step = {
        k: round(1000.0 * v / steps, 3)
        for k, v in sorted(timer.totals.items())
        if k not in ("setup", "metrics")
    }
    result = {
        "benchmark": "eval_throughput",
        "machine": {
            "cpus": os.cpu_count(),
            "python": platform.python_version(),
            "mujoco_gl": os.environ.get("MUJOCO_GL"),
        },
        "config": {
            "agent": cfg.agent,
            "grounder": cfg.grounder,
            "reasoner": cfg.reasoner,
            "width": cfg.sim_config.width,
            "height": cfg.sim_config.height,
            "sensors": _sensor_profile(cfg),
            "artefacts": bool(hook),
        },
        "suite": args.suite,
        "scenarios": [s.id for s in scenarios],
        "seed": 0,
        "runs": [single] if pooled is None else [single, pooled],
        "speedup": None
        if pooled is None
        else round(pooled["episodes_per_min"] / max(single["episodes_per_min"], 1e-9), 2),
        "per_step_ms": per_step,
        "per_step_total_ms": round(sum(per_step.values()), 3),
        "per_episode_s": {
            k: round(timer.totals[k] / max(1, single["episodes"]), 3) for k in ("setup", "metrics")
        },
    }
    if args.json:
        print(json.dumps(result, indent=2))
    else:
        for r in result["runs"]:
            print(
                f"{r['workers']} worker(s): {r['episodes_per_min']} episodes/min "
                f"({r['episodes']} episodes, {r['wall_s']} s, {r['errors']} errors)"
            )
        print("per step [ms]:", per_step)
    return 0


if __name__ == "__main__":
    sys.exit(main())
