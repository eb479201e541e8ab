"""The failure-cause diagnosis on real episodes of the homes suite."""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from optisight.agent.config import AgentConfig
from optisight.evaluation.config import RunConfig
from optisight.evaluation.runner import run_episode
from optisight.evaluation.trace import read_trace
from optisight.reports.failures import diagnose, failure_table, regions
from optisight.scenarios.suites import get_scenario
from optisight.sim.oracle import Oracle

SID = "house-smoke-semantic-disambiguation-v2"


def _dead_end_point(scenario, seed: int) -> np.ndarray:
    """A free point beyond the start room that is neither out nor near the exit."""
    scene = scenario.scene(seed)
    oracle = Oracle(scene, success_margin_m=scenario.success_margin_m)
    centre, _, width_m = scene.exit_threshold()
    x0, y0, x1, y1 = scene.bounds()
    for x in np.arange(x0, x1, 0.1):
        for y in np.arange(y0, y1, 0.1):
            p = np.array([x, y])
            far = np.linalg.norm(p - centre) > width_m / 2 + scenario.success_margin_m + 0.36
            beyond = oracle.is_free(p) and not scene.start_room.contains(p)
            if far and beyond and not oracle.is_success(p):
                return p
    raise AssertionError("the semantic-disambiguation home has no dead end")


def test_a_success_has_no_cause_and_a_short_budget_is_budget(tmp_path):
    sc = get_scenario(SID)
    ok = run_episode(sc, 0, RunConfig(agent="oracle-path"), tmp_path / "ok")
    where = regions(ok, sc)
    assert where[0] == "room" and where[-1] == "out"
    got = diagnose(ok, read_trace(tmp_path / "ok" / "trace.jsonl"), where)
    assert got.cause is None and got.dead_end_entries == 0
    short = RunConfig(agent_config=AgentConfig(max_actions=3))
    rec = run_episode(sc, 0, short, tmp_path / "short")
    assert rec.metrics is not None and rec.metrics.outcome == "truncated"
    got = diagnose(rec, read_trace(tmp_path / "short" / "trace.jsonl"), regions(rec, sc))
    assert got.cause == "budget"
    table = failure_table([ok, rec], [diagnose(ok, [], where), got])
    budget = next(r for r in table.rows if r.label == "budget")
    assert [c.value for c in budget.cells] == [1.0, 1.0]  # one category, overall


def test_ending_in_a_dead_end_is_a_wrong_doorway_when_claimed(tmp_path):
    sc = get_scenario(SID)
    rec = run_episode(sc, 0, RunConfig(agent="oracle-path"), tmp_path)
    assert rec.metrics is not None
    p = _dead_end_point(sc, 0)
    into = replace(rec, trajectory=[*rec.trajectory[:1], [float(p[0]), float(p[1]), 0.0]])
    where = regions(into, sc)
    assert where == ["room", "dead end"]
    claimed = replace(into, metrics=replace(rec.metrics, success=False, outcome="false_claim"))
    assert diagnose(claimed, [], where).cause == "wrong doorway"
    assert diagnose(claimed, [], where).dead_end_entries == 1
    stuck = replace(
        into,
        metrics=replace(rec.metrics, success=False, claimed_success=False, outcome="truncated"),
    )
    assert diagnose(stuck, [], where).cause == "dead end"
