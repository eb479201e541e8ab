"""`optisight run` and `optisight demo` end to end on real MuJoCo episodes."""

from __future__ import annotations

import json
from pathlib import Path

import imageio.v2 as imageio
import pytest

from optisight.cli.main import main
from optisight.evaluation.trace import read_trace


def test_run_writes_trace_metrics_plot_and_video(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "run"
    rc = main(
        [
            "run",
            "--scenario",
            "smoke-turn-around-v1",
            "--seed",
            "2",
            "--out",
            str(out),
            "--video",
            "--quiet",
            "--width",
            "128",
            "--height",
            "96",
        ]
    )
    assert rc == 0, capsys.readouterr()
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["scenario_id"] == "smoke-turn-around-v1"
    assert metrics["seed"] == 2
    assert metrics["config"]["sim_config"]["width"] == 128
    assert metrics["config"]["grounder"] == "depth-geometry"
    assert metrics["metrics"]["success"] is True
    events = read_trace(out / "trace.jsonl")
    assert [e["seq"] for e in events] == list(range(len(events)))
    steps = [e for e in events if e["type"] == "step"]
    assert len(steps) == metrics["metrics"]["total_steps"]
    assert {e["to"] for e in events if e["type"] == "transition"} >= {"find", "scan", "navigate"}
    video = imageio.get_reader(out / "episode.mp4")
    assert video.count_frames() == len(steps)
    first = video.get_data(0)
    assert first.shape[:2] == (96, 128) and first.std() > 5
    assert (out / "trajectory.png").stat().st_size > 10_000
    printed = capsys.readouterr().out
    assert "no VLM was used" in printed and "success" in printed


def test_run_rejects_an_unknown_scenario_with_close_matches(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    assert main(["run", "--scenario", "smoke-turn-around-v9", "--out", str(tmp_path)]) == 2
    assert "smoke-turn-around-v1" in capsys.readouterr().err


def test_demo_runs_one_episode_per_category(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "demo"
    assert main(["demo", "--out", str(out), "--workers", "1"]) == 0
    printed = capsys.readouterr().out
    records = [json.loads(line) for line in (out / "results.jsonl").read_text().splitlines()]
    assert len(records) == 6
    assert len({r["category"] for r in records}) == 6
    assert f"success {sum(r['metrics']['success'] for r in records)}/6" in printed
    assert (out / "report.md").exists()
