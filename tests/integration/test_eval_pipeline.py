"""End to end: `optisight eval` in a real process, interrupted and resumed, on both executors,
then `optisight report`; the report's numbers must equal those computed from the records."""

from __future__ import annotations

import csv
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from optisight.evaluation.suite_runner import RESULTS_FILE, episode_dir, load_records, read_results

SCENARIOS = ("smoke-single-obstacle-v1", "smoke-turn-around-v1")
KEYS = {(s, seed) for s in SCENARIOS for seed in (0, 1)}


def _env() -> dict[str, str]:
    env = dict(os.environ)
    env.update(MUJOCO_GL="egl", RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER="0", RAY_USAGE_STATS_ENABLED="0")
    return env


def _cmd(out: Path, *extra: str) -> list[str]:
    cmd = [
        sys.executable,
        "-m",
        "optisight.cli.main",
        "eval",
        "--runs",
        "2",
        "--out",
        str(out),
        "--agent",
        "oracle-path",
        "--no-progress",
    ]
    for s in SCENARIOS:
        cmd += ["--scenario", s]
    return cmd + list(extra)


def _run(cmd: list[str], timeout: float = 120) -> subprocess.CompletedProcess[str]:
    return subprocess.run(cmd, env=_env(), capture_output=True, text=True, timeout=timeout)


def _lines(out: Path) -> int:
    path = out / RESULTS_FILE
    return len(path.read_text().splitlines()) if path.exists() else 0


def _default_sigint() -> None:
    # a shell that starts the test run in the background (``make test &``) ignores SIGINT, and
    # an ignored signal stays ignored across exec: give the eval the ^C of a terminal
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def _interrupt_after_first_record(out: Path) -> int:
    proc = subprocess.Popen(
        _cmd(out, "--workers", "2"),
        env=_env(),
        text=True,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        preexec_fn=_default_sigint,
    )
    try:
        deadline = time.monotonic() + 90
        while _lines(out) < 1 and proc.poll() is None and time.monotonic() < deadline:
            time.sleep(0.05)
        proc.send_signal(signal.SIGINT)  # ^C
        proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
    return proc.returncode


def test_eval_interrupt_resume_refuse_ray_and_report(tmp_path):
    local = tmp_path / "local"
    rc = _interrupt_after_first_record(local)
    first = read_results(local)
    assert rc == 130, "^C must stop cleanly with exit code 130"
    assert 1 <= len(first) < len(KEYS)
    kept = {r.key: (episode_dir(local, *r.key) / "trace.jsonl").stat().st_mtime_ns for r in first}

    done = _run(_cmd(local, "--workers", "2"))
    assert done.returncode == 0, done.stderr
    records = read_results(local)
    assert len(records) == len(KEYS) and {r.key for r in records} == KEYS  # none ran twice
    for key, mtime in kept.items():  # finished episodes were not rerun
        assert (episode_dir(local, *key) / "trace.jsonl").stat().st_mtime_ns == mtime
    assert all((episode_dir(local, *k) / "trajectory.png").exists() for k in KEYS)
    assert "success rate 100.0%" in done.stdout

    refused = _run(_cmd(local, "--grounder", "sim-semantic"))
    assert refused.returncode == 1
    assert "grounder: depth-geometry -> sim-semantic" in refused.stderr
    assert _lines(local) == len(KEYS)

    ray_dir = tmp_path / "ray"
    pytest.importorskip("ray")
    by_ray = _run(_cmd(ray_dir, "--executor", "ray", "--workers", "2", "--no-artefacts"))
    assert by_ray.returncode == 0, by_ray.stderr
    ray_records = {r.key: r for r in read_results(ray_dir)}
    assert set(ray_records) == KEYS
    for r in records:  # the same deterministic episodes, whichever executor ran them
        other = ray_records[r.key]
        assert other.trajectory == r.trajectory
        assert other.metrics.total_steps == r.metrics.total_steps
        assert other.config_hash == r.config_hash

    rep = _run(
        [
            sys.executable,
            "-m",
            "optisight.cli.main",
            "report",
            str(local),
            "--format",
            "csv",
            "--compare-paper",
        ]
    )
    assert rep.returncode == 0, rep.stderr
    recs = load_records(local)
    rows = {row[0]: row[1:] for row in csv.reader((local / "report.csv").open())}
    header = rows.pop("metric")
    for sid in SCENARIOS:
        mine = [r for r in recs if r.scenario_id == sid]
        rate = 100.0 * sum(r.metrics.success for r in mine) / len(mine)
        steps = sum(r.metrics.total_steps for r in mine) / len(mine)
        col = header.index(sid)
        assert float(rows["Success Rate"][col]) == pytest.approx(rate)
        assert float(rows["Total Steps"][col]) == pytest.approx(steps)
    summary = json.loads((local / "summary.json").read_text())
    assert summary["overall"]["n_runs"] == len(KEYS)
    assert (local / "figures" / "trajectories.png").exists()


def test_the_default_pipeline_runs_through_run_suite(tmp_path):
    """RunConfig() (the OptiSight FSM, depth-geometry, heuristic) end to end, in-process."""
    from optisight.evaluation.config import RunConfig
    from optisight.evaluation.suite_runner import run_suite
    from optisight.evaluation.trace import read_trace
    from optisight.scenarios.suites import get_scenario

    (rec,) = run_suite(
        [get_scenario(SCENARIOS[0])], [0], RunConfig(), tmp_path, workers=1, progress=False
    )
    assert rec.error is None, rec.error
    assert rec.agent == "optisight" and rec.metrics is not None
    events = read_trace(episode_dir(tmp_path, SCENARIOS[0], 0) / "trace.jsonl")
    assert any(e["type"] == "transition" for e in events)
    assert rec.metrics.grounder_calls > 0
