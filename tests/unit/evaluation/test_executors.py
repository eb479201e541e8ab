"""The local process pool: same records as in-process, dead workers, ^C."""

from __future__ import annotations

import multiprocessing as mp
from pathlib import Path

import pytest

from optisight.errors import ConfigError
from optisight.evaluation.config import RunConfig
from optisight.evaluation.executors import EpisodeTask, make_executor, run_inline, run_process_pool

SID = "smoke-turn-around-v1"
CFG = RunConfig(agent="oracle-path")


def _tasks(tmp: Path, seeds, on_end=None) -> list[EpisodeTask]:
    return [EpisodeTask(SID, s, CFG, tmp / f"seed-{s}", "partial-observability", on_end)
            for s in seeds]


def test_pool_matches_inline_and_survives_a_dead_worker(tmp_path, monkeypatch):
    monkeypatch.syspath_prepend(str(Path(__file__).parent))
    import worker_hooks

    inline: list = []
    run_inline(_tasks(tmp_path / "inline", [0, 2]), inline.append)
    pooled: list = []
    run_process_pool(_tasks(tmp_path / "pool", [0, 1, 2], worker_hooks.die_on_seed_1),
                     pooled.append, workers=2)
    by_seed = {r.seed: r for r in pooled}
    assert sorted(by_seed) == [0, 1, 2]
    assert by_seed[1].metrics is None
    assert f"exit code {worker_hooks.DEATH_EXIT_CODE}" in by_seed[1].error
    for r in inline:  # deterministic episodes: identical apart from wall time
        p = by_seed[r.seed]
        assert p.error is None and p.trajectory == r.trajectory
        assert (p.metrics.success, p.metrics.total_steps, p.metrics.spl) == (
            r.metrics.success, r.metrics.total_steps, r.metrics.spl)
    assert mp.active_children() == []


def test_interrupt_terminates_the_workers(tmp_path):
    got: list = []

    def sink(record):
        got.append(record)
        raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        run_process_pool(_tasks(tmp_path, [0, 1, 2]), sink, workers=2)
    assert len(got) == 1
    assert mp.active_children() == []


def test_make_executor_validates():
    assert make_executor("local", 1) is run_inline
    with pytest.raises(ConfigError, match="choose one of: local, ray"):
        make_executor("dask", 2)
    with pytest.raises(ConfigError, match="at least 1"):
        make_executor("local", 0)
