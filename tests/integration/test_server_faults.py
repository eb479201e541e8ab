"""Whole MuJoCo episodes against the REAL perception server (tiny random-weight models), and
what happens when that server dies mid-episode.

The server runs as a child process (:class:`ServerProcess`); the tiny checkpoints are built in
another child so torch never enters this (rendering) process. Requests are counted on the wire
by a small loopback proxy. Success is not expected from random weights — except with the
weight-free fallback grounder once the server is gone.
"""

from __future__ import annotations

import importlib.util
import os
import subprocess
import sys
import threading
from collections import Counter
from collections.abc import Iterator
from dataclasses import replace
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
from pathlib import Path
from typing import Any

import httpx
import pytest

from optisight.agent.config import AgentConfig
from optisight.evaluation.config import RunConfig
from optisight.evaluation.runner import EpisodeHooks, run_episode
from optisight.evaluation.trace import read_trace
from optisight.perception.server_process import ServerProcess
from optisight.scenarios.suites import get_scenario
from optisight.sim.base import SimConfig

pytestmark = [
    pytest.mark.torch,
    pytest.mark.skipif(
        importlib.util.find_spec("torch") is None
        or importlib.util.find_spec("transformers") is None,
        reason="needs torch + transformers (the server extra)",
    ),
]

TOKEN = "fault-test-token"
MODEL = "tiny-qwen"
SCENARIO = "smoke-single-obstacle-v1"
SIM = SimConfig(width=160, height=120)
CHILD_ENV = {"HF_HUB_OFFLINE": "1", "TRANSFORMERS_OFFLINE": "1", "OMP_NUM_THREADS": "1"}
BUILD = (
    "import sys, torch; torch.set_num_threads(1); from optisight.server.tiny import make_tiny; "
    "make_tiny(sys.argv[1], ['qwen3_5', 'grounding-dino', 'sam2'])"
)


@pytest.fixture(scope="module")
def tiny(tmp_path_factory: pytest.TempPathFactory) -> Path:
    root = tmp_path_factory.mktemp("tiny")
    env = {**os.environ, **CHILD_ENV}
    subprocess.run([sys.executable, "-c", BUILD, str(root)], check=True, env=env, timeout=300)
    return root


def _server(tiny: Path) -> ServerProcess:
    args = [
        "--vlm", str(tiny / "qwen3_5"),
        "--detector", str(tiny / "grounding-dino"),
        "--segmenter", str(tiny / "sam2"),
        "--served-model-name", MODEL,
        "--device", "cpu",
        "--threads", "1",
        "--token", TOKEN,
        "--max-new-tokens", "6",
    ]  # fmt: skip
    return ServerProcess(args, env=CHILD_ENV, startup_timeout_s=300)


@pytest.fixture(scope="module")
def server_process(tiny: Path) -> Iterator[ServerProcess]:
    proc = _server(tiny)
    yield proc
    proc.close()


@pytest.fixture()
def server(server_process: ServerProcess) -> ServerProcess:
    """The module's server, started again only if an earlier test killed it."""
    if not server_process.running:
        server_process.start()
    return server_process


class CountingProxy:
    """A loopback HTTP proxy in front of ``upstream`` that counts ``(method, path, status)``."""

    def __init__(self, upstream: str) -> None:
        self.counts: Counter[tuple[str, str, int]] = Counter()
        client = httpx.Client(base_url=upstream, timeout=60.0)
        proxy = self

        class Handler(BaseHTTPRequestHandler):
            protocol_version = "HTTP/1.1"

            def log_message(self, format: str, *args: Any) -> None:
                return

            def _forward(self) -> None:
                body = self.rfile.read(int(self.headers.get("Content-Length", "0")))
                keep = ("Authorization", "Content-Type", "Accept")
                headers = {k: v for k, v in self.headers.items() if k in keep}
                r = client.request(self.command, self.path, content=body, headers=headers)
                proxy.counts[(self.command, self.path, r.status_code)] += 1
                self.send_response(r.status_code)
                self.send_header("Content-Type", r.headers.get("content-type", "text/plain"))
                self.send_header("Content-Length", str(len(r.content)))
                self.end_headers()
                self.wfile.write(r.content)

            def do_GET(self) -> None:
                self._forward()

            def do_POST(self) -> None:
                self._forward()

        self._client = client
        self._httpd = ThreadingHTTPServer(("127.0.0.1", 0), Handler)
        self.url = f"http://127.0.0.1:{self._httpd.server_address[1]}"
        self._thread = threading.Thread(target=self._httpd.serve_forever, daemon=True)
        self._thread.start()

    def close(self) -> None:
        self._httpd.shutdown()
        self._httpd.server_close()
        self._client.close()


def _config(url: str, reasoner: str = "openai", **agent: Any) -> RunConfig:
    return RunConfig(
        grounder="remote",
        grounder_options={"url": url, "api_key": TOKEN, "timeout_s": 20.0, "max_retries": 0},
        reasoner=reasoner,
        reasoner_options={}
        if reasoner == "heuristic"
        else {
            "base_url": f"{url}/v1",
            "model": MODEL,
            "api_key": TOKEN,
            "timeout_s": 20.0,
            "max_retries": 0,
            "max_tokens": 6,
        },
        sim_config=SIM,
        agent_config=AgentConfig(**agent),
    )


def _of(events: list[dict[str, Any]], kind: str) -> list[dict[str, Any]]:
    return [e for e in events if e["type"] == kind]


def _kill_after(server: ServerProcess, step: int) -> EpisodeHooks:
    """A hook that terminates the server process right after action ``step``."""

    def on_step(obs: Any, decision: Any, result: Any, overlay: Any) -> None:
        if result.observation.step == step:
            server.close()
            assert not server.running

    return EpisodeHooks(on_step=on_step)


def test_episode_through_the_real_server_counts_every_request(
    server: ServerProcess, tmp_path: Path
) -> None:
    proxy = CountingProxy(server.url)
    try:
        cfg = _config(proxy.url, max_actions=24)
        record = run_episode(get_scenario(SCENARIO), 0, cfg, out_dir=tmp_path)
    finally:
        proxy.close()
    assert record.error is None and record.metrics is not None
    m = record.metrics
    assert m.outcome in ("truncated", "stopped", "false_claim", "success")
    assert m.total_steps <= 24 and m.grounder_errors == 0 and m.reasoner_errors == 0
    events = read_trace(tmp_path / "trace.jsonl")
    replies = _of(events, "reasoner_reply")
    assert m.grounder_calls >= 1 and m.reasoner_requests >= 1
    assert proxy.counts == Counter(
        {
            ("POST", "/v1/ground", 200): m.grounder_calls,
            ("POST", "/v1/chat/completions", 200): m.reasoner_requests,
        }
    )
    assert sum(r["attempts"] for r in replies) == m.reasoner_requests
    assert all(r["used_vlm"] and r["backend"] == f"openai:{MODEL}" for r in replies)
    # Random weights answer noise: it is kept in the trace, mapped to the fallback, never run.
    failed = [r for r in replies if not r["parse_ok"]]
    assert m.parse_failures == len(failed) >= 1
    assert all(r["next_action"] == "scan_around" and not r["target_visible"] for r in failed)
    assert all(r["raw_text"] for r in replies)


def test_killing_the_server_mid_episode_is_recorded_and_the_episode_completes(
    server: ServerProcess, tmp_path: Path
) -> None:
    cfg = _config(server.url, max_actions=24, search_ask_every_sweep=True)
    record = run_episode(
        get_scenario(SCENARIO), 0, cfg, out_dir=tmp_path, hooks=_kill_after(server, 4)
    )
    assert record.error is None and record.metrics is not None
    m = record.metrics
    assert m.total_steps == 24 and m.outcome == "truncated"
    events = read_trace(tmp_path / "trace.jsonl")
    calls, replies = _of(events, "grounder_call"), _of(events, "reasoner_reply")
    before = [c for c in calls if c["step"] < 4] + [r for r in replies if r["step"] < 4]
    after_calls = [c for c in calls if c["step"] >= 4]
    after_replies = [r for r in replies if r["step"] >= 4]
    assert before and all(e["error"] is None for e in before)
    assert after_calls and all("RemoteUnavailable" in c["error"] for c in after_calls)
    assert after_replies and all("RemoteUnavailable" in r["error"] for r in after_replies)
    assert m.grounder_errors == len(after_calls) and m.reasoner_errors == len(after_replies)


def test_fallback_grounder_reaches_the_exit_after_the_server_dies(
    server: ServerProcess, tmp_path: Path
) -> None:
    cfg = replace(_config(server.url, reasoner="heuristic"), fallback_grounder="depth-geometry")
    record = run_episode(
        get_scenario(SCENARIO), 0, cfg, out_dir=tmp_path, hooks=_kill_after(server, 1)
    )
    assert record.error is None and record.metrics is not None
    assert record.metrics.success and record.metrics.outcome == "success"
    events = read_trace(tmp_path / "trace.jsonl")
    calls = _of(events, "grounder_call")
    assert {c["backend"] for c in calls} == {"remote+fallback:depth-geometry"}
    after = [c for c in calls if c["step"] >= 1]
    failed = [c for c in after if c["error"]]  # calls that reached the dead primary
    assert failed and all("RemoteUnavailable" in c["error"] for c in failed)
    # during a cool-down the fallback answers without trying the server: not an error
    assert record.metrics.grounder_errors == len(failed) <= len(after)
