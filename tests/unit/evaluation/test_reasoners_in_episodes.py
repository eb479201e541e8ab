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
    requests = [e for e in events if e["type"] == "reasoner_request"]
    reasoner_calls = sum(r["grounder_calls"] for r in replies)
    # the heuristic answers from the offered marks, and asks the grounder itself only when
    # the request carried none
    unmarked = sum(1 for q in requests if not q["marks"])
    assert replies and len(requests) == len(replies) and reasoner_calls == unmarked
    assert any(q["marks"] for q in requests)
    assert all(r["api_version"] == "2" for r in replies)
    assert record.metrics.grounder_calls == fsm_calls + reasoner_calls


def test_oracle_reasoner_episodes_get_ground_truth_and_label_every_reply(tmp_path: Path) -> None:
    from optisight.reasoning.oracle import ORACLE_LABEL

    cfg = RunConfig(reasoner="oracle")
    assert cfg.resolved().sim_config.render_segmentation  # the oracle reads ground truth
    assert not RunConfig().resolved().sim_config.render_segmentation
    record = run_episode(get_scenario("smoke-turn-around-v1"), 0, cfg, tmp_path)
    assert record.error is None and record.metrics is not None
    replies = [e for e in read_trace(tmp_path / "trace.jsonl") if e["type"] == "reasoner_reply"]
    assert replies and all(r["reasoning"].startswith(ORACLE_LABEL) for r in replies)
    assert all(r["backend"] == "oracle" and not r["used_vlm"] for r in replies)


def test_random_reasoner_is_seeded_by_the_episode(tmp_path: Path) -> None:
    from dataclasses import replace

    from optisight.agent.config import AgentConfig

    cfg = RunConfig(reasoner="random", agent_config=replace(AgentConfig(), max_actions=40))
    sc = get_scenario("smoke-turn-around-v1")

    def replies(seed: int, name: str) -> list[tuple[bool, str]]:
        run_episode(sc, seed, cfg, tmp_path / name)
        events = read_trace(tmp_path / name / "trace.jsonl")
        return [
            (e["target_visible"], e["next_action"]) for e in events if e["type"] == "reasoner_reply"
        ]

    first = replies(0, "a")
    assert first and first == replies(0, "b")
    assert all(
        a["backend"] == "random"
        for a in [
            e for e in read_trace(tmp_path / "a" / "trace.jsonl") if e["type"] == "reasoner_reply"
        ]
    )


def test_run_components_seed_the_random_reasoner_unless_options_do() -> None:
    from optisight.evaluation.policies import RunComponents

    built = RunComponents(RunConfig(reasoner="random"), ("scene-x", 3)).reasoner()
    assert (built.scenario_id, built.seed) == ("scene-x", 3)  # type: ignore[attr-defined]
    fixed = RunConfig(reasoner="random", reasoner_options={"seed": 9})
    assert RunComponents(fixed, ("scene-x", 3)).reasoner().seed == 9  # type: ignore[attr-defined]
