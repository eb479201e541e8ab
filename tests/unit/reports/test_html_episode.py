"""The per-episode parts of the HTML report, from real episode traces."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

from optisight.agent.config import AgentConfig
from optisight.evaluation.config import RunConfig
from optisight.evaluation.runner import run_episode
from optisight.evaluation.trace import read_trace
from optisight.reports.html_episode import (
    exchanges_html,
    failure_cause,
    media_html,
    state_segments,
    timeline_svg,
)
from optisight.scenarios.suites import get_scenario
from optisight.sim.base import SimConfig

SMALL = RunConfig(sim_config=SimConfig(width=64, height=48))


def test_a_truncated_episode_reads_as_the_step_budget(tmp_path: Path) -> None:
    cfg = replace(SMALL, agent_config=AgentConfig(max_actions=6))
    record = run_episode(get_scenario("smoke-turn-around-v1"), 0, cfg, tmp_path)
    events = read_trace(tmp_path / "trace.jsonl")
    assert record.metrics is not None and record.metrics.outcome == "truncated"
    assert failure_cause(record, events) == "step budget used up"
    runs = state_segments(events)
    assert runs[0][1] == 1 and runs[-1][2] == 6
    assert sum(b - a + 1 for _, a, b in runs) == 6
    svg = timeline_svg(events)
    assert svg.count("<rect") == len(runs) and "step 1 to 6" in svg
    crashed = replace(record, error="Traceback (most recent call last):\n  ...\nValueError: boom\n")
    assert failure_cause(crashed, events) == "crashed: ValueError: boom"
    assert "no trajectory plot or video" in media_html(record, tmp_path / "missing")


def test_a_success_has_no_cause_and_lists_every_exchange(tmp_path: Path) -> None:
    record = run_episode(get_scenario("smoke-turn-around-v1"), 0, SMALL, tmp_path)
    events = read_trace(tmp_path / "trace.jsonl")
    assert record.metrics is not None and record.metrics.success
    assert failure_cause(record, events) == ""
    page = exchanges_html(events)
    assert page.count("<li>") == record.metrics.reasoner_requests >= 1
    assert "next action:" in page
    assert "the reasoner was not asked" in exchanges_html([])


def test_reasoner_text_is_escaped() -> None:
    events = [
        {"type": "reasoner_request", "step": 3, "state": "scan", "turned_deg": 40},
        {
            "type": "reasoner_reply",
            "step": 3,
            "state": "scan",
            "backend": "openai",
            "reasoning": "<b>door</b>",
            "raw_text": "<script>alert(1)</script>",
        },
        {"type": "reasoner_request", "step": 9, "state": "find"},
    ]
    page = exchanges_html(events)
    assert "<script>" not in page and "&lt;script&gt;" in page
    assert "turned_deg=40" in page and "no reply before the episode ended" in page
