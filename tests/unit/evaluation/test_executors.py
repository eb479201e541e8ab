"""The local process pool: same records as in-process, dead workers, ^C, scenario values."""

from __future__ import annotations

import multiprocessing as mp
from pathlib import Path

import pytest

from optisight.errors import ConfigError
from optisight.evaluation.config import RunConfig
from optisight.evaluation.executors import EpisodeTask, make_executor, run_inline, run_process_pool
from optisight.scenarios.loading import dump_scenario, load_scenario_file
from optisight.scenarios.suites import get_scenario

SID = "smoke-turn-around-v1"
CFG = RunConfig(agent="oracle-path")


def _tasks(tmp: Path, seeds, on_end=None, scenario=None) -> list[EpisodeTask]:
    sc = scenario if scenario is not None else get_scenario(SID)
    return [EpisodeTask(sc, s, CFG, tmp / f"seed-{s}", on_end) for s in seeds]


def test_pool_matches_inline_and_survives_a_dead_worker(tmp_path, monkeypatch):
    monkeypatch.syspath_prepend(str(Path(__file__).parent))
    import worker_hooks

    inline: list = []
    run_inline(_tasks(tmp_path / "inline", [0, 2]), inline.append)
    pooled: list = []
    run_process_pool(
        _tasks(tmp_path / "pool", [0, 1, 2], worker_hooks.die_on_seed_1), pooled.append, workers=2
    )
    by_seed = {r.seed: r for r in pooled}
    assert sorted(by_seed) == [0, 1, 2]
    assert by_seed[1].metrics is None
    assert f"exit code {worker_hooks.DEATH_EXIT_CODE}" in by_seed[1].error
    for r in inline:  # deterministic episodes: identical apart from wall time
        p = by_seed[r.seed]
        assert p.error is None and p.trajectory == r.trajectory
        assert (p.metrics.success, p.metrics.total_steps, p.metrics.spl) == (
            r.metrics.success,
            r.metrics.total_steps,
            r.metrics.spl,
        )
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


def test_workers_run_the_scenario_value_they_are_given(tmp_path):
    """A scenario no id resolves to (read from a file, renamed, one seed) runs in the pool."""
    data = get_scenario(SID).to_file().model_copy(update={"id": "file-only-turn-v1", "seeds": (5,)})
    path = tmp_path / "file-only-turn-v1.json"
    path.write_text(data.model_dump_json(), encoding="utf-8")
    scenario = load_scenario_file(path)
    got: list = []
    run_process_pool(_tasks(tmp_path / "pool", [5, 6], scenario=scenario), got.append, workers=2)
    assert sorted((r.scenario_id, r.seed) for r in got) == [
        ("file-only-turn-v1", 5),
        ("file-only-turn-v1", 6),
    ]
    assert all(r.error is None and r.metrics.success for r in got), [r.error for r in got]
    saved = load_scenario_file(tmp_path / "pool" / "seed-5" / "scenario.json")
    assert saved == scenario and saved.id == "file-only-turn-v1"
    assert mp.active_children() == []


def test_tasks_pickle_with_their_scenario(tmp_path):
    import pickle

    (task,) = _tasks(tmp_path, [0], scenario=get_scenario("exit-two-obstacles-04-v1"))
    back = pickle.loads(pickle.dumps(task))
    assert back == task and back.scenario.scene(3) == task.scenario.scene(3)
    assert back.category == "two-obstacles" and back.key == ("exit-two-obstacles-04-v1", 0)
    dump_scenario(back.scenario, tmp_path / "s.yaml")
    assert load_scenario_file(tmp_path / "s.yaml") == task.scenario
