"""Resume, refusal and crash handling of run_suite (real episodes where one runs)."""

from __future__ import annotations

import dataclasses
import json

import pytest

from optisight.errors import EvaluationError
from optisight.evaluation.config import RunConfig
from optisight.evaluation.records import config_hash
from optisight.evaluation.suite_runner import (
    RESULTS_FILE,
    config_diff,
    episode_dir,
    load_records,
    read_results,
    read_run_info,
    run_suite,
)
from optisight.scenarios.suites import get_scenario

SID = "smoke-turn-around-v1"  # the quickest smoke scenario (about 15 actions)
SC = get_scenario(SID)
CFG = RunConfig(agent="oracle-path")


def _finished(make, cfg: RunConfig, seed: int, **kw):
    chash = config_hash(cfg.resolved().identity())
    return dataclasses.replace(
        make(SID, seed, category="partial-observability", **kw),
        config_hash=chash,
        config=cfg.resolved().identity(),
    )


def _write(out, records):
    with (out / RESULTS_FILE).open("a") as fh:
        for r in records:
            fh.write(r.to_json() + "\n")


def test_finished_episodes_are_skipped(tmp_path, record_factory):
    _write(tmp_path, [_finished(record_factory, CFG, s, total_steps=99) for s in (0, 1)])
    out = run_suite([SC], 2, CFG, tmp_path, workers=1, progress=False, suite_name="smoke")
    assert [r.key for r in out] == [(SID, 0), (SID, 1)]
    assert [r.metrics.total_steps for r in out] == [99, 99]  # the stored ones: nothing ran
    assert len(read_results(tmp_path)) == 2
    info = read_run_info(tmp_path)
    assert info["config_hash"] == config_hash(CFG.resolved().identity())
    assert info["suite"] == "smoke" and info["scenarios"] == [SID] and info["seeds"] == [0, 1]


def test_a_config_mismatch_is_refused_with_the_differing_keys(tmp_path, record_factory):
    _write(tmp_path, [_finished(record_factory, CFG, 0)])
    run_suite([SC], [0], CFG, tmp_path, workers=1, progress=False)  # writes run.json
    other = dataclasses.replace(CFG, grounder="sim-semantic")
    with pytest.raises(EvaluationError) as exc:
        run_suite([SC], [0], other, tmp_path, workers=1, progress=False)
    msg = str(exc.value)
    assert "grounder: depth-geometry -> sim-semantic" in msg
    # CFG's agent (oracle-path) is privileged: it renders the ground truth either way.
    assert "render_segmentation" not in msg
    assert "--force-new" in msg and "--out" in msg


def test_force_new_moves_the_old_run_aside(tmp_path, record_factory):
    _write(tmp_path, [_finished(record_factory, CFG, 0)])
    other = dataclasses.replace(CFG, agent="spin-and-go")
    _write_other = _finished(record_factory, other, 0, total_steps=7)
    (tmp_path / RESULTS_FILE).unlink()
    _write(tmp_path, [_write_other])
    out = run_suite([SC], [0], CFG, tmp_path, workers=1, progress=False, force_new=True)
    archived = list(tmp_path.glob("superseded-*"))
    assert len(archived) == 1 and (archived[0] / RESULTS_FILE).exists()
    assert out[0].agent == "oracle-path" and out[0].metrics is not None  # a real new episode
    assert (episode_dir(tmp_path, SID, 0) / "trace.jsonl").exists()


def test_errors_count_as_finished_unless_retried(tmp_path, record_factory):
    _write(tmp_path, [_finished(record_factory, CFG, 0, crashed=True)])
    out = run_suite([SC], [0], CFG, tmp_path, workers=1, progress=False)
    assert out[0].metrics is None  # kept, not rerun
    out = run_suite([SC], [0], CFG, tmp_path, workers=1, progress=False, retry_errors=True)
    assert out[0].metrics is not None and out[0].error is None
    assert out[0].metrics.success  # the oracle path gets out
    assert len(read_results(tmp_path)) == 2  # the error line stays; the latest wins
    assert load_records(tmp_path)[0].metrics is not None


def test_a_crashing_episode_is_recorded_and_the_others_run(tmp_path):
    bad = dataclasses.replace(CFG, agent="no-such-agent")
    out = run_suite([SC], [0, 1], bad, tmp_path, workers=1, progress=False)
    assert len(out) == 2
    assert all(r.error and r.metrics is None for r in out)
    lines = (tmp_path / RESULTS_FILE).read_text().splitlines()
    assert [json.loads(ln)["seed"] for ln in lines] == [0, 1]


def test_a_torn_last_line_is_cut_before_appending(tmp_path, record_factory):
    good = _finished(record_factory, CFG, 0)
    (tmp_path / RESULTS_FILE).write_text(good.to_json() + "\n" + good.to_json()[:40])
    assert len(read_results(tmp_path)) == 1
    run_suite([SC], [0], CFG, tmp_path, workers=1, progress=False)
    assert (tmp_path / RESULTS_FILE).read_text().endswith("}\n")
    assert len(read_results(tmp_path)) == 1


def test_config_diff_lists_nested_keys():
    a = RunConfig().resolved().identity()
    b = dataclasses.replace(RunConfig(), reasoner="openai").resolved().identity()
    assert config_diff(a, b) == ["reasoner: heuristic -> openai"]


def test_ids_are_refused_with_the_resolver_named(tmp_path):
    with pytest.raises(EvaluationError, match="resolve_scenarios"):
        run_suite([SID], [0], CFG, tmp_path, workers=1, progress=False)
