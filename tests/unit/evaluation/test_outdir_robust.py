"""One writer per evaluation folder, workers that die with their parent, episode folders that
appear only when complete, and `verify` finding damage (real episodes, real processes)."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest

from optisight.errors import EvaluationError
from optisight.evaluation.atomic import PARTIAL_MARK, sweep_partials
from optisight.evaluation.config import RunConfig
from optisight.evaluation.executors import EpisodeTask, run_process_pool
from optisight.evaluation.outdir_lock import OutDirLock
from optisight.evaluation.suite_runner import RESULTS_FILE, episode_dir, run_suite
from optisight.evaluation.verify import verify_out_dir
from optisight.scenarios.suites import get_scenario

SID = "smoke-turn-around-v1"
CFG = RunConfig(agent="oracle-path")
HERE = Path(__file__).parent


def _run(out: Path, seeds=(0,), **kw):
    return run_suite([get_scenario(SID)], list(seeds), CFG, out, workers=1, progress=False, **kw)


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    with open(f"/proc/{pid}/stat") as fh:  # a zombie is dead for our purpose
        return fh.read().split()[2] != "Z"


def test_a_second_eval_on_the_same_out_refuses_naming_the_holder(tmp_path):
    holder = subprocess.Popen(
        [
            sys.executable,
            "-c",
            "import sys, time; from optisight.evaluation.outdir_lock import "
            "OutDirLock; l = OutDirLock(sys.argv[1]); l.acquire(); print('held', flush=True); "
            "time.sleep(60)",
            str(tmp_path),
        ],
        stdout=subprocess.PIPE,
        text=True,
        env={**os.environ},
    )
    try:
        assert holder.stdout.readline().strip() == "held"
        with pytest.raises(EvaluationError, match=rf"pid {holder.pid} .*--wait"):
            _run(tmp_path)
        assert not (tmp_path / RESULTS_FILE).exists()  # nothing was written
    finally:
        holder.kill()
        holder.wait()
    assert _run(tmp_path)[0].error is None  # the kernel dropped the killed holder's lock


def test_wait_starts_when_the_holder_is_done(tmp_path):
    lock = OutDirLock(tmp_path)
    lock.acquire()
    threading.Timer(1.0, lock.release).start()
    records = _run(tmp_path, wait=True)
    assert len(records) == 1 and records[0].error is None


def test_a_killed_worker_leaves_no_episode_folder_and_resume_sweeps_it(tmp_path, monkeypatch):
    monkeypatch.syspath_prepend(str(HERE))
    import worker_hooks

    tasks = [
        EpisodeTask(
            get_scenario(SID),
            s,
            CFG,
            tmp_path / "episodes" / SID / f"seed-{s:02d}",
            worker_hooks.die_on_seed_1,
        )
        for s in (0, 1)
    ]
    got: list = []
    run_process_pool(tasks, got.append, workers=2)
    assert (tmp_path / "episodes" / SID / "seed-00" / "trace.jsonl").exists()
    assert not (tmp_path / "episodes" / SID / "seed-01").exists()
    leftovers = [p for p in (tmp_path / "episodes" / SID).iterdir() if PARTIAL_MARK in p.name]
    assert len(leftovers) == 1 and leftovers[0].name.startswith(".seed-01")
    assert not (leftovers[0] / "metrics.json").exists()  # the worker died before writing it
    assert sweep_partials(tmp_path / "episodes") == leftovers
    assert not leftovers[0].exists()


def test_workers_die_with_a_kill_9_parent(tmp_path):
    script = (
        "import sys; sys.path.insert(0, sys.argv[2]); import worker_hooks; "
        "from pathlib import Path; from optisight.evaluation.config import RunConfig; "
        "from optisight.evaluation.executors import EpisodeTask, run_process_pool; "
        "from optisight.scenarios.suites import get_scenario; "
        f"t = [EpisodeTask(get_scenario({SID!r}), s, RunConfig(agent='oracle-path'), "
        "Path(sys.argv[1]) / 'ep' / f'seed-{s}', worker_hooks.hang_after_writing_pid) "
        "for s in (0, 1)]; run_process_pool(t, print, workers=2)"
    )
    parent = subprocess.Popen([sys.executable, "-c", script, str(tmp_path), str(HERE)])
    pids: list[int] = []
    try:
        for _ in range(1200):  # both workers finish their episode and hang in the hook
            files = list(tmp_path.glob("worker-*.pid"))
            if len(files) == 2:
                pids = [int(f.read_text()) for f in files]
                break
            time.sleep(0.1)
        assert len(pids) == 2 and all(_alive(p) for p in pids)
    finally:
        os.kill(parent.pid, signal.SIGKILL)
        parent.wait()
    for _ in range(200):
        if not any(_alive(p) for p in pids):
            break
        time.sleep(0.05)
    assert not any(_alive(p) for p in pids), "a worker outlived its killed parent"


def test_verify_passes_a_clean_run_and_names_each_damage(tmp_path):
    _run(tmp_path, seeds=(0, 1))
    clean = verify_out_dir(tmp_path)
    assert clean.ok and clean.records == 2 and clean.traces_checked == 2, clean
    trace = episode_dir(tmp_path, SID, 1) / "trace.jsonl"
    data = trace.read_bytes()
    trace.write_bytes(data[: len(data) // 2])  # a torn write
    results = tmp_path / RESULTS_FILE
    lines = results.read_text().splitlines()
    results.write_text(lines[0][:40] + "\n" + lines[1] + "\n" + '{"scenario_id": "x"')
    report = verify_out_dir(tmp_path)
    assert not report.ok
    assert any("line 1: not an episode record" in d for d in report.damaged), report.damaged
    assert any(f"{SID} seed 1: trace.jsonl" in d for d in report.damaged), report.damaged
    assert any("torn last line" in n for n in report.notes)
    out = subprocess.run(
        [sys.executable, "-m", "optisight.cli.main", "verify", str(tmp_path), "--json"],
        capture_output=True,
        text=True,
        env={**os.environ},
    )
    assert out.returncode == 1 and json.loads(out.stdout)["damaged"] == report.damaged


def test_eval_cli_verifies_its_folder_and_refuses_a_held_one(tmp_path, capsys):
    from optisight.cli.main import main

    argv = [
        "eval",
        "--scenario",
        SID,
        "--runs",
        "1",
        "--agent",
        "oracle-path",
        "--workers",
        "1",
        "--no-progress",
        "--no-artefacts",
        "--out",
        str(tmp_path),
    ]
    with OutDirLock(tmp_path):
        assert main(argv) == 1
    assert "another evaluation is writing to" in capsys.readouterr().err
    assert main([*argv, "--verify", "--wait"]) == 0
    assert f"{tmp_path}: OK: 1 records, 1 traces checked" in capsys.readouterr().out
