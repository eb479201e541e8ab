"""Whole OptiSight episodes through ``run_episode``: real MuJoCo rendering, real perception and
planning, the default RunConfig (320 x 240) on the ``smoke`` suite; the outputs' contract."""

from __future__ import annotations

import json
from dataclasses import replace
from pathlib import Path
from typing import Any

import pytest

from optisight.evaluation.config import RunConfig
from optisight.evaluation.runner import EpisodeHooks, run_episode
from optisight.evaluation.trace import read_trace
from optisight.scenarios.suites import get_scenario, get_suite

SMOKE = [s.id for s in get_suite("smoke")]
TIMING_KEYS = {"t_wall_s", "latency_ms", "latency_s", "requested_at_s", "responded_at_s"}


def _untimed(o: Any) -> Any:
    """``o`` without wall-clock fields (at any depth)."""
    if isinstance(o, dict):
        return {k: _untimed(v) for k, v in o.items() if k not in TIMING_KEYS}
    if isinstance(o, list):
        return [_untimed(v) for v in o]
    return o


@pytest.mark.parametrize("grounder", ["depth-geometry", "sim-semantic"])
@pytest.mark.parametrize("scenario_id", SMOKE)
def test_smoke_suite_succeeds_with_the_heuristic_reasoner(scenario_id, grounder) -> None:
    record = run_episode(get_scenario(scenario_id), 0, RunConfig(grounder=grounder))
    assert record.error is None
    m = record.metrics
    assert m is not None
    assert (m.outcome, m.success, m.claimed_success) == ("success", True, True)
    assert m.reasoner_requests >= 1 and m.vlm_requests == 0 and not record.used_vlm
    assert m.grounder_calls >= 1 and m.grounder_errors == 0 and m.reasoner_errors == 0
    assert record.grounder_is_oracle is (grounder == "sim-semantic")
    assert m.total_steps == len(record.trajectory) - 1 <= 300


def test_same_scenario_seed_and_config_give_the_same_episode(tmp_path: Path) -> None:
    scenario = get_scenario("smoke-turn-around-v1")
    runs = []
    for name, seed in (("a", 1), ("b", 1), ("other-seed", 2)):
        record = run_episode(scenario, seed, RunConfig(), out_dir=tmp_path / name)
        runs.append((record, read_trace(tmp_path / name / "trace.jsonl")))
    (rec_a, trace_a), (rec_b, trace_b), (rec_c, trace_c) = runs
    assert _untimed(trace_a) == _untimed(trace_b)
    metrics_a, metrics_b = rec_a.to_dict()["metrics"], rec_b.to_dict()["metrics"]
    metrics_a.pop("execution_time_wall_s"), metrics_b.pop("execution_time_wall_s")
    assert metrics_a == metrics_b
    assert rec_a.trajectory == rec_b.trajectory and rec_a.config_hash == rec_b.config_hash
    assert rec_c.trajectory[0] != rec_a.trajectory[0]  # the seed picks the start pose
    assert _untimed(trace_c) != _untimed(trace_a)


def test_trace_is_flushed_json_lines_with_reasons_and_metrics_hold_the_config(
    tmp_path: Path,
) -> None:
    scenario = get_scenario("smoke-single-obstacle-v1")
    cfg = RunConfig(agent_config=replace(RunConfig().agent_config, rescan_every_steps=10))
    path = tmp_path / "trace.jsonl"
    seen: list[tuple[int, dict[str, Any]]] = []

    def on_step(obs: Any, decision: Any, result: Any, overlay: Any) -> None:
        lines = path.read_text(encoding="utf-8").splitlines()
        seen.append((result.observation.step, json.loads(lines[-1])))

    record = run_episode(scenario, 3, cfg, out_dir=tmp_path, hooks=EpisodeHooks(on_step=on_step))
    assert record.metrics is not None and record.metrics.success
    # Flushed per event: during the episode the file already ends with the step just taken.
    assert seen and all(ev["type"] == "step" and ev["step"] == n for n, ev in seen)

    events = [json.loads(line) for line in path.read_text(encoding="utf-8").splitlines()]
    assert [e["seq"] for e in events] == list(range(len(events)))
    assert events[0]["type"] == "episode_start" and events[-1]["type"] == "episode_end"
    assert (events[0]["scenario_id"], events[0]["seed"]) == (scenario.id, 3)
    transitions = [e for e in events if e["type"] == "transition"]
    assert all(t["reason"] and t["from"] != t["to"] for t in transitions)
    pairs = [(t["from"], t["to"]) for t in transitions]
    for pair in [("search", "find"), ("find", "scan"), ("scan", "navigate"), ("navigate", "done")]:
        assert pair in pairs
    assert pairs[-1] == ("navigate", "done")
    assert any(t["reason"] == "periodic re-scan after 10 steps" for t in transitions)
    steps = [e for e in events if e["type"] == "step"]
    assert len(steps) == record.metrics.total_steps

    saved = json.loads((tmp_path / "metrics.json").read_text(encoding="utf-8"))
    assert (saved["scenario_id"], saved["seed"]) == (scenario.id, 3)
    assert saved["config"] == json.loads(json.dumps(cfg.resolved().to_dict()))
    assert saved["config"]["agent_config"]["rescan_every_steps"] == 10
    assert RunConfig.from_dict(saved["config"]) == cfg.resolved()
    assert saved["metrics"] == record.to_dict()["metrics"] and saved["error"] is None
    assert record.artefacts == {
        "scenario": "scenario.json",
        "trace": "trace.jsonl",
        "metrics": "metrics.json",
    }
