"""The baselines on real MuJoCo episodes of the smoke suite."""

from __future__ import annotations

import json
import math
import threading
from dataclasses import replace
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer

import pytest

from optisight.agent.config import AgentConfig
from optisight.agent.registry import policy_names
from optisight.evaluation.config import EVAL_SIM_CONFIG, RunConfig
from optisight.evaluation.runner import run_episode
from optisight.evaluation.trace import read_trace
from optisight.scenarios.suites import get_scenario


def test_baselines_are_registered():
    assert {"oracle-path", "random-doorway", "spin-and-go", "vlm-every-step"} <= set(policy_names())


@pytest.mark.parametrize("sid", ["smoke-single-obstacle-v1", "smoke-turn-around-v1"])
def test_oracle_path_is_a_privileged_upper_bound(tmp_path, sid):
    rec = run_episode(get_scenario(sid), 0, RunConfig(agent="oracle-path"), tmp_path)
    m = rec.metrics
    assert rec.error is None and m is not None
    assert m.success and m.outcome == "success" and m.collisions == 0
    assert m.spl > 0.9  # near-shortest path
    plans = [e for e in read_trace(tmp_path / "trace.jsonl") if e["type"] == "plan"]
    assert plans and all(p["privileged"] and p["source"] == "oracle" for p in plans)


def test_spin_and_go_finds_the_door_and_drives_at_it(tmp_path):
    sc = get_scenario("smoke-single-obstacle-v1")
    rec = run_episode(sc, 0, RunConfig(agent="spin-and-go", grounder="sim-semantic"), tmp_path)
    events = read_trace(tmp_path / "trace.jsonl")
    doors = [e for e in events if e["type"] == "door_target"]
    assert doors, "the door in front of the start was never detected"
    centre, _, _ = sc.scene(0).exit_threshold()
    assert math.dist(doors[0]["center_xy"], centre) < 0.3  # the door, located from depth
    grounds = [e for e in events if e["type"] == "grounder_call"]
    assert rec.metrics is not None and rec.metrics.grounder_calls == len(grounds) > 0
    # No obstacle scan: the box between start and door is hit.
    assert rec.metrics.collisions > 0 and not rec.metrics.success


def test_vlm_every_step_asks_at_every_step(tmp_path):
    cfg = RunConfig(
        agent="vlm-every-step", grounder="sim-semantic", agent_config=AgentConfig(max_actions=12)
    )
    rec = run_episode(get_scenario("smoke-turn-around-v1"), 0, cfg, tmp_path)
    events = read_trace(tmp_path / "trace.jsonl")
    replies = [e for e in events if e["type"] == "reasoner_reply"]
    steps = [e for e in events if e["type"] == "step"]
    m = rec.metrics
    assert m is not None and rec.error is None
    assert len(replies) == m.reasoner_requests == len(steps) == m.total_steps
    assert all({"used_vlm", "parse_ok", "error", "latency_s"} <= set(r) for r in replies)
    assert m.vlm_requests == 0  # the heuristic reasoner is not a VLM


class _ChatHandler(BaseHTTPRequestHandler):
    """An OpenAI-compatible endpoint that always answers 'turn_left'."""

    protocol_version = "HTTP/1.1"
    requests = 0

    def log_message(self, format: str, *args: object) -> None:
        return

    def do_POST(self) -> None:
        self.rfile.read(int(self.headers.get("Content-Length", 0)))
        type(self).requests += 1
        content = json.dumps(
            {"target_visible": False, "next_action": "turn_left", "reasoning": "No door in view."}
        )
        body = json.dumps(
            {
                "id": "x",
                "object": "chat.completion",
                "created": 0,
                "model": "stub",
                "choices": [
                    {
                        "index": 0,
                        "finish_reason": "stop",
                        "message": {"role": "assistant", "content": content},
                    }
                ],
            }
        )
        data = body.encode()
        self.send_response(200)
        self.send_header("Content-Type", "application/json")
        self.send_header("Content-Length", str(len(data)))
        self.end_headers()
        self.wfile.write(data)


def test_vlm_every_step_with_a_vlm_server_counts_every_request(tmp_path):
    server = ThreadingHTTPServer(("127.0.0.1", 0), _ChatHandler)
    thread = threading.Thread(target=server.serve_forever, daemon=True)
    thread.start()
    try:
        url = f"http://127.0.0.1:{server.server_address[1]}/v1"
        cfg = RunConfig(
            agent="vlm-every-step",
            reasoner="openai",
            reasoner_options={"base_url": url, "model": "stub", "timeout_s": 5.0},
            agent_config=AgentConfig(max_actions=6),
        )
        rec = run_episode(get_scenario("smoke-turn-around-v1"), 0, cfg, tmp_path)
    finally:
        server.shutdown()
        server.server_close()
    m = rec.metrics
    assert rec.error is None and m is not None and rec.used_vlm
    assert m.vlm_requests == m.reasoner_requests == m.total_steps == 6 == _ChatHandler.requests
    steps = [e for e in read_trace(tmp_path / "trace.jsonl") if e["type"] == "step"]
    assert all(s["action"]["kind"] == "turn_left" for s in steps)


def test_random_doorway_picks_one_of_the_doorways_it_saw_and_is_reproducible(tmp_path):
    sc = get_scenario("smoke-single-obstacle-v1")
    cfg = RunConfig(agent="random-doorway", agent_config=AgentConfig(max_actions=80))
    runs = []
    for k in range(2):
        rec = run_episode(sc, 0, cfg, tmp_path / str(k))
        assert rec.error is None and rec.metrics is not None
        events = read_trace(tmp_path / str(k) / "trace.jsonl")
        doors = [e for e in events if e["type"] == "door_target" and "choice" in e]
        assert doors, "no doorway was chosen after the spin"
        assert 0 <= doors[0]["choice"] < doors[0]["of"]
        runs.append((doors[0]["center_xy"], rec.metrics.total_steps, rec.metrics.outcome))
    centre, _, _ = sc.scene(0).exit_threshold()
    assert math.dist(runs[0][0], centre) < 0.3  # the only doorway of the scene, from depth
    assert runs[0] == runs[1]  # seeded from the first frame: the same run twice


def test_random_doorway_claims_past_the_first_threshold_it_drives_through(tmp_path):
    sc = get_scenario("house-smoke-semantic-disambiguation-v2")  # seed 11 draws dead ends
    cfg = RunConfig(
        sim_config=replace(EVAL_SIM_CONFIG, sensors="realistic"),
        agent="random-doorway",
        agent_config=AgentConfig(max_actions=200),
    )
    rec = run_episode(sc, 11, cfg, tmp_path)
    events = read_trace(tmp_path / "trace.jsonl")
    doors = [e for e in events if e["type"] == "door_target" and "choice" in e]
    centre, _, width_m = sc.scene(11).exit_threshold()
    assert all(math.dist(d["center_xy"], centre) > width_m for d in doors)  # never the way out
    assert not [e for e in events if e["type"] == "dead_end_check"]  # no look beyond
    # the closet is too shallow to stand the claim margin past its threshold: where the FSM
    # gives it up, the baseline, having driven through its doorway, claims there
    assert all("no way through" in e["reason"] for e in events if e["type"] == "dead_end")
    last = [e for e in events if e["type"] == "decision"][-1]
    assert last["reason"].startswith("through the chosen doorway")
    assert rec.metrics is not None and rec.metrics.claimed_success
    assert rec.metrics.outcome == "false_claim"


def test_oracle_path_follows_the_true_pose_under_realistic_sensing(tmp_path):
    from dataclasses import replace

    from optisight.evaluation.config import EVAL_SIM_CONFIG

    sim = replace(EVAL_SIM_CONFIG, sensors="realistic")
    cfg = RunConfig(agent="oracle-path", sim_config=sim)
    assert cfg.resolved().sim_config.render_segmentation  # the true pose comes with the truth
    rec = run_episode(get_scenario("house-smoke-semantic-disambiguation-v2"), 0, cfg, tmp_path)
    m = rec.metrics
    assert rec.error is None and m is not None
    assert m.success and m.outcome == "success"  # odometry drift does not mislead it
