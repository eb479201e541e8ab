"""Episode records under the sensor profiles: true pose for the metrics, the profile stated."""

from __future__ import annotations

import json
import os
from dataclasses import replace
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "egl")

from optisight.agent.config import AgentConfig
from optisight.evaluation.config import EVAL_SIM_CONFIG, RunConfig
from optisight.evaluation.records import config_hash
from optisight.evaluation.runner import run_episode
from optisight.scenarios.suites import get_scenario
from optisight.sim.sensors.config import SensorConfig


def test_ideal_config_records_as_before_and_realistic_states_its_profile() -> None:
    ideal = RunConfig()
    assert "sensors" not in ideal.identity()["sim_config"]
    assert config_hash(ideal.identity()) == config_hash(
        RunConfig(sim_config=replace(EVAL_SIM_CONFIG, sensors=SensorConfig())).identity()
    )
    real = RunConfig(sim_config=replace(EVAL_SIM_CONFIG, sensors="realistic"))
    d = real.to_dict()
    assert d["sim_config"]["sensors"]["name"] == "realistic"
    assert RunConfig.from_dict(json.loads(json.dumps(d))) == real  # round trip through JSON


def test_realistic_trace_keeps_the_true_pose_and_the_estimate_apart(tmp_path: Path) -> None:
    scenario = get_scenario("exit-single-obstacle-01-v1")
    sim_config = replace(EVAL_SIM_CONFIG, width=160, height=120, sensors="realistic")
    cfg = RunConfig(sim_config=sim_config, agent_config=AgentConfig(max_actions=25))
    record = run_episode(scenario, 0, cfg, out_dir=tmp_path)
    assert record.error is None and record.config["sim_config"]["sensors"]["name"] == "realistic"
    events = [json.loads(line) for line in (tmp_path / "trace.jsonl").read_text().splitlines()]
    steps = [e for e in events if e["type"] == "step"]
    moved = [e for e in steps if e["action"]["kind"] != "set_tilt"]
    assert moved and all("pose_estimate" in e for e in moved)
    assert any(e["pose_estimate"] != e["pose"] for e in moved)
    assert record.trajectory[1:] == [e["pose"] for e in steps]  # plots and metrics: true pose
    assert record.metrics is not None and record.metrics.total_steps == len(steps)
