"""Run one episode: the composition root of simulator, oracle, policy and trace.

With an output folder, the scenario the episode ran is saved beside its record as
``scenario.json`` (the scenario file format), so that reports draw an old record with its own
scene. Trace event types written by this module: ``episode_start``, ``decision``, ``transition``,
``step``, ``episode_end``; policies add their own (``reasoner_request``, ``reasoner_reply``,
``grounder_call``, ``recovery``, ``plan`` ...).
"""

from __future__ import annotations

import json
import logging
import time
import traceback
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from optisight.agent.base import Decision, Policy
from optisight.errors import ConfigError, OptiSightError
from optisight.evaluation.config import RunConfig
from optisight.evaluation.metrics import MetricsOracle, compute_metrics
from optisight.evaluation.records import EpisodeRecord, config_hash, package_versions
from optisight.evaluation.trace import TraceWriter
from optisight.scenarios.scenario import Scenario
from optisight.sim.base import Simulator
from optisight.types import Observation, Pose, StepResult

log = logging.getLogger(__name__)

SCENARIO_FILE = "scenario.json"
"""The scenario an episode ran, saved in its folder (see :func:`save_scenario`)."""

MAX_IDLE_DECISIONS = 64
"""Consecutive decisions without an action before the loop declares the policy stuck."""


class PolicyStuckError(OptiSightError, RuntimeError):
    """The policy made too many decisions in a row without acting."""


@dataclass
class EpisodeHooks:
    """Optional callbacks for outputs the evaluation layer does not draw itself.

    Attributes:
        on_step: Called after each executed action with (observation before the action, the
            decision, the step result, the policy's overlay — ``policy.overlay()`` if it has one:
            detections, waypoints and target for drawing).
        on_end: Called once with (record, trace events, output folder) to write artefacts;
            returns a mapping of artefact name -> path relative to the folder.
        on_start: Called once after the policy's reset with (simulator, policy), for observers
            that read live state (the true pose, the policy's map); they must not change it.
    """

    on_step: Callable[[Observation, Decision, StepResult, dict[str, Any]], None] | None = None
    on_end: Callable[[EpisodeRecord, list[dict[str, Any]], Path], dict[str, str]] | None = None
    on_start: Callable[[Simulator, Policy], None] | None = None


def make_oracle(scenario: Scenario, seed: int, sim: Simulator) -> MetricsOracle:
    """The oracle for metrics: the navmesh oracle of the simulator for external Habitat scenes,
    else the occupancy-grid oracle of the scenario's scene."""
    if getattr(scenario, "external", None) is not None:
        return sim.navmesh_oracle()  # type: ignore[attr-defined, no-any-return]
    from optisight.sim.oracle import Oracle

    return Oracle(
        scenario.scene(seed),
        robot_radius_m=sim.config.robot_radius_m,
        success_margin_m=scenario.success_margin_m,
    )


def save_scenario(scenario: Scenario, out_dir: Path) -> Path:
    """Write ``scenario`` as ``out_dir/scenario.json`` (read back by the reports)."""
    from optisight.scenarios.loading import dump_scenario

    Path(out_dir).mkdir(parents=True, exist_ok=True)
    return dump_scenario(scenario, Path(out_dir) / SCENARIO_FILE)


def versions(config: dict[str, Any] | None = None) -> dict[str, str]:
    """Versions that matter for reproducing a run (see :func:`records.package_versions`)."""
    return package_versions(config)


def run_episode(
    scenario: Scenario,
    seed: int,
    config: RunConfig | None = None,
    out_dir: Path | None = None,
    hooks: EpisodeHooks | None = None,
) -> EpisodeRecord:
    """Run one episode and return its record.

    Writes ``scenario.json`` (the scenario as a file), ``trace.jsonl`` (flushed per event) and
    ``metrics.json`` into ``out_dir`` when given. A crash inside the episode is caught and
    recorded (with its traceback); the metrics are still computed from the partial trace.
    """
    from optisight.evaluation.policies import RunComponents, build_policy
    from optisight.sim.registry import make_simulator

    cfg = (config or RunConfig()).resolved()
    identity = cfg.identity()
    chash = config_hash(identity)
    hooks = hooks or EpisodeHooks()
    if out_dir is not None:
        save_scenario(scenario, out_dir)
    trace = TraceWriter(out_dir / "trace.jsonl" if out_dir else None)
    sim: Simulator | None = None
    policy: Policy | None = None
    components: RunComponents | None = None
    oracle: MetricsOracle | None = None
    error: str | None = None
    outcome = "truncated"
    t0 = time.monotonic()
    try:
        sim = make_simulator(cfg.sim, scenario, cfg.sim_config)
        obs, _ = sim.reset(seed=seed)
        oracle = make_oracle(scenario, seed, sim)
        policy, components = build_policy(cfg, scenario, seed, oracle)
        trace(
            {
                "type": "episode_start",
                "scenario_id": scenario.id,
                "seed": seed,
                "config_hash": chash,
                "instruction": scenario.instruction,
                "start_pose": _pose_list(sim.pose),  # true pose: the metrics read it
                "agent": cfg.agent,
                "grounder": cfg.grounder,
                "reasoner": cfg.reasoner,
            }
        )
        policy.reset(obs, scenario.instruction, trace)
        if hooks.on_start is not None:
            hooks.on_start(sim, policy)
        outcome = _loop(sim, policy, obs, scenario, cfg, trace, hooks)
    except ConfigError:
        trace.close()
        raise  # bad input (unknown backend, missing extra): say what to change, record nothing
    except Exception:  # a crashed episode is a record, not a crash of the run
        error = traceback.format_exc()
        outcome = "error"
        log.error("episode %s seed %d crashed:\n%s", scenario.id, seed, error)
    finally:
        for closer in (policy, sim):
            if closer is not None:
                try:
                    closer.close()
                except Exception:
                    log.exception("close failed")
    wall = time.monotonic() - t0

    metrics = None
    if oracle is not None and any(e["type"] == "episode_start" for e in trace.events):
        try:
            metrics = compute_metrics(trace.events, oracle, wall_time_s=wall, outcome_hint=outcome)
        except Exception:
            error = (error or "") + traceback.format_exc()
    trace({"type": "episode_end", "outcome": metrics.outcome if metrics else "error"})
    trace.close()
    record = EpisodeRecord(
        scenario_id=scenario.id,
        category=scenario.category.value,
        seed=seed,
        config=identity,
        config_hash=chash,
        agent=cfg.agent,
        grounder=cfg.grounder,
        grounder_is_oracle=components is not None and components.grounder_is_oracle,
        reasoner=cfg.reasoner,
        used_vlm=any(e.get("used_vlm") for e in trace.events if e["type"] == "reasoner_reply"),
        metrics=metrics,
        trajectory=[
            list(map(float, e["start_pose" if e["type"] == "episode_start" else "pose"]))
            for e in trace.events
            if e["type"] in ("episode_start", "step")
        ],
        error=error,
        versions=versions(identity),
    )
    if out_dir is not None:
        artefacts = {"scenario": SCENARIO_FILE, "trace": "trace.jsonl", "metrics": "metrics.json"}
        if hooks.on_end is not None:
            try:
                artefacts.update(hooks.on_end(record, trace.events, out_dir))
            except Exception:
                log.exception("writing artefacts for %s seed %d failed", scenario.id, seed)
        record = _with_artefacts(record, artefacts)
        (out_dir / "metrics.json").write_text(
            json.dumps(
                {
                    "scenario_id": scenario.id,
                    "seed": seed,
                    "config": cfg.to_dict(),
                    "config_hash": chash,
                    "metrics": record.to_dict()["metrics"],
                    "error": error,
                    "versions": record.versions,
                },
                indent=2,
                sort_keys=True,
            )
        )
    return record


def _loop(
    sim: Simulator,
    policy: Policy,
    obs: Observation,
    scenario: Scenario,
    cfg: RunConfig,
    trace: TraceWriter,
    hooks: EpisodeHooks,
) -> str:
    budget = min(scenario.step_budget, cfg.agent_config.max_actions)
    steps = idle = 0
    last: StepResult | None = None
    while steps < budget:
        decision = policy.act(obs, last)
        trace({"type": "decision", "step": steps, **decision.to_dict()})
        if decision.next_state != decision.state:
            trace(
                {
                    "type": "transition",
                    "step": steps,
                    "from": decision.state.value,
                    "to": decision.next_state.value,
                    "reason": decision.reason,
                }
            )
        if decision.action is None:
            if decision.done:
                return "stopped"
            last = None  # the policy has seen that step's result; do not hand it over again
            idle += 1
            if idle > MAX_IDLE_DECISIONS:
                raise PolicyStuckError(f"{idle} decisions in a row without an action")
            continue
        idle = 0
        prev = sim.pose
        result = sim.step(decision.action)
        steps += 1
        pose = sim.pose  # the TRUE pose, for metrics and plots; the agent saw the estimate
        event: dict[str, Any] = {
            "type": "step",
            "step": steps,
            "state": decision.state.value,
            "action": decision.action.to_dict(),
            "pose": [pose.x_m, pose.y_m, pose.yaw_rad],
            "prev_pose": [prev.x_m, prev.y_m, prev.yaw_rad],
            "collided": result.collided,
            "t_sim_s": result.observation.time_s,
            "dt_sim_s": result.observation.time_s - obs.time_s,
            "tilt_rad": result.observation.camera_tilt_rad,
        }
        if result.observation.pose != pose:  # noisy odometry: record what the agent believed
            event["pose_estimate"] = _pose_list(result.observation.pose)
        trace(event)
        if hooks.on_step is not None:
            overlay = getattr(policy, "overlay", None)
            hooks.on_step(obs, decision, result, overlay() if callable(overlay) else {})
        obs, last = result.observation, result
        if decision.done or result.terminated:
            return "stopped"
        if result.truncated:
            return "truncated"
    return "truncated"


def _pose_list(pose: Pose) -> list[float]:
    return [pose.x_m, pose.y_m, pose.yaw_rad]


def _with_artefacts(record: EpisodeRecord, artefacts: dict[str, str]) -> EpisodeRecord:
    from dataclasses import replace

    return replace(record, artefacts=artefacts)
