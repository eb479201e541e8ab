"""grounder_calls counts the reasoner's own grounder calls too (from the trace)."""

from __future__ import annotations

from pathlib import Path

from optisight.evaluation.config import RunConfig
from optisight.evaluation.runner import run_episode
from optisight.evaluation.trace import read_trace
from optisight.scenarios.suites import get_scenario


def test_the_heuristic_reasoners_grounder_calls_are_counted(tmp_path: Path) -> None:
    record = run_episode(get_scenario("smoke-single-obstacle-v1"), 0, RunConfig(), tmp_path)
    assert record.error is None and record.metrics is not None
    events = read_trace(tmp_path / "trace.jsonl")
    fsm_calls = sum(1 for e in events if e["type"] == "grounder_call")
    replies = [e for e in events if e["type"] == "reasoner_reply"]
    reasoner_calls = sum(r["grounder_calls"] for r in replies)
    assert replies and reasoner_calls == len(replies)  # the heuristic asks once per reply
    assert all(r["api_version"] == "2" for r in replies)
    assert record.metrics.grounder_calls == fsm_calls + reasoner_calls
