"""The ``openai`` reasoner driving whole MuJoCo episodes against a real local HTTP server.

The server is ``openai_stub_server.py`` (a scripted OpenAI-compatible chat-completions server in
a child process on a free loopback port). Each behaviour runs as its own episode on a smoke
scenario; the trace's counts must match what the server saw.
"""

from __future__ import annotations

import subprocess
import sys
import uuid
from collections.abc import Iterator
from dataclasses import replace
from pathlib import Path
from typing import Any

import httpx
import pytest

from optisight.evaluation.config import RunConfig
from optisight.evaluation.runner import run_episode
from optisight.evaluation.trace import read_trace
from optisight.scenarios.suites import get_scenario

STUB = Path(__file__).with_name("openai_stub_server.py")
GARBAGE = "%% ##\x07 lorem ipsum {{{ ]]"  # what the stub's "garbage" behaviour answers
MAX_RETRIES = 1


@pytest.fixture(scope="module")
def stub_root() -> Iterator[str]:
    proc = subprocess.Popen(
        [sys.executable, str(STUB)], stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True
    )
    try:
        assert proc.stdout is not None
        yield f"http://127.0.0.1:{int(proc.stdout.readline().strip())}"
    finally:
        proc.terminate()
        try:
            proc.wait(timeout=5)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait(timeout=5)


def _episode(root: str, behaviour: str, max_actions: int, out: Path) -> tuple[Any, list, list]:
    """One episode against ``behaviour``: the record, the requests the server saw, the trace."""
    prefix = f"{root}/{behaviour}-{uuid.uuid4().hex[:8]}"
    base = RunConfig()
    cfg = RunConfig(
        reasoner="openai",
        reasoner_options={
            "base_url": f"{prefix}/v1",
            "model": "stub-vlm",
            "timeout_s": 0.5,
            "max_retries": MAX_RETRIES,
            "retry_backoff_s": 0.0,
            "image_max_side": 96,
        },
        agent_config=replace(base.agent_config, max_actions=max_actions),
    )
    record = run_episode(get_scenario("smoke-single-obstacle-v1"), 0, cfg, out_dir=out)
    seen = httpx.get(f"{prefix}/log", timeout=5.0).json()
    return record, seen, read_trace(out / "trace.jsonl")


def _replies(record: Any) -> int:
    assert record.error is None, record.error
    assert record.metrics is not None
    return record.metrics.reasoner_requests


def _of(events: list[dict[str, Any]], kind: str) -> list[dict[str, Any]]:
    return [e for e in events if e["type"] == kind]


def test_good_replies_drive_the_episode_to_the_exit(stub_root: str, tmp_path: Path) -> None:
    record, seen, events = _episode(stub_root, "good", 150, tmp_path)
    n = _replies(record)
    m = record.metrics
    assert (m.outcome, m.success) == ("success", True)
    assert n >= 1 and m.vlm_requests == n and record.used_vlm
    assert (m.parse_failures, m.reasoner_errors) == (0, 0)
    assert len(seen) == n  # one HTTP request per reply, no retries
    body = seen[0]["body"]
    assert body["model"] == "stub-vlm" and body["response_format"]["type"] == "json_schema"
    image = body["messages"][1]["content"][1]["image_url"]["url"]
    assert image.startswith("data:image/jpeg;base64,")
    first = _of(events, "reasoner_reply")[0]
    assert (first["state"], first["target_visible"], first["parse_ok"]) == ("search", True, True)
    assert first["backend"] == "openai:stub-vlm" and first["attempts"] == 1
    assert ("search", "find") in [(t["from"], t["to"]) for t in _of(events, "transition")]


def test_malformed_replies_are_parse_failures_and_the_episode_completes(
    stub_root: str, tmp_path: Path
) -> None:
    record, seen, events = _episode(stub_root, "garbage", 40, tmp_path)
    n = _replies(record)
    m = record.metrics
    assert n >= 1 and m.parse_failures == n and m.reasoner_errors == 0
    assert len(seen) == n
    assert not m.success and m.outcome == "truncated" and m.total_steps == 40
    replies = _of(events, "reasoner_reply")
    assert all(r["raw_text"] == GARBAGE and r["error"] is None for r in replies)
    assert all(r["next_action"] == "scan_around" for r in replies)
    assert all("lorem" not in d["reason"] for d in _of(events, "decision"))
    assert {s["state"] for s in _of(events, "step")} == {"search"}  # never believed it saw it


@pytest.mark.parametrize(("behaviour", "error"), [("slow", "RemoteTimeout"), ("down", "503")])
def test_failing_server_counts_each_error_with_its_retries(
    stub_root: str, behaviour: str, error: str, tmp_path: Path
) -> None:
    record, seen, events = _episode(stub_root, behaviour, 30, tmp_path)
    n = _replies(record)
    m = record.metrics
    assert n >= 1 and m.reasoner_errors == n and m.parse_failures == 0
    assert len(seen) == n * (1 + MAX_RETRIES)
    assert not m.success and m.total_steps == 30
    assert all(error in r["error"] for r in _of(events, "reasoner_reply"))


def test_a_server_that_recovers_after_500s(stub_root: str, tmp_path: Path) -> None:
    # "flaky" answers HTTP 500 to its first two requests, then good replies.
    record, seen, events = _episode(stub_root, "flaky", 150, tmp_path)
    n = _replies(record)
    m = record.metrics
    assert m.reasoner_errors == 1 and m.parse_failures == 0
    assert len(seen) == (1 + MAX_RETRIES) + (n - 1)
    assert m.success
    first, *rest = _of(events, "reasoner_reply")
    assert "500" in first["error"] and all(r["error"] is None for r in rest)
