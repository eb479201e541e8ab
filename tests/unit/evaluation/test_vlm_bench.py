"""vlm-bench on real renders of the smoke suite: dataset, labels, scoring, failures, export, CLI."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from optisight.cli.main import main
from optisight.evaluation.vlm_bench import BenchConfig, export_dataset, render_frames, run_bench
from optisight.evaluation.vlm_bench.dataset import frame_specs
from optisight.reasoning.base import make_reasoner

SMALL = BenchConfig(suites=("smoke",), seeds=(0,), frames=10, width=160, height=120)


def test_the_dataset_is_a_seeded_sample_of_decision_point_views() -> None:
    ids = [s.frame_id for s in frame_specs(SMALL)]
    assert len(ids) == 10 == len(set(ids))
    assert ids == [s.frame_id for s in frame_specs(SMALL)]
    other = BenchConfig(suites=("smoke",), seeds=(0,), frames=10, seed=1)
    assert ids != [s.frame_id for s in frame_specs(other)]
    everything = frame_specs(BenchConfig(suites=("smoke",), seeds=(0,), frames=0))
    assert len(everything) == 3 * 3 * 5  # scenarios x path points x headings


def test_frames_carry_marks_and_consistent_truth() -> None:
    frames = list(
        render_frames(BenchConfig(suites=("smoke",), seeds=(0,), frames=0, width=128, height=96))
    )
    assert {f.truth.visible for f in frames} == {True, False}
    for f in frames:
        ids = [m.id for m in f.marks]
        assert ids == list(range(1, len(ids) + 1))
        if f.truth.visible:
            assert f.truth.mark in ids and "exit_visible" in f.tags
        else:
            assert f.truth.mark is None and "exit_hidden" in f.tags
            assert f.truth.turn == ("left" if f.truth.bearing_left_deg > 0 else "right")
        assert all(m.kind == "opening" and "depth_beyond_m" in m.facts for m in f.marks)
        assert f.spec.scenario.category.value in f.tags


def test_oracle_scores_everything_and_random_does_not(tmp_path: Path) -> None:
    oracle = run_bench(make_reasoner("oracle"), SMALL, tmp_path / "oracle")
    assert oracle["accuracy"] == 1.0 and oracle["errors"] == 0 and oracle["frames"] == 10
    assert oracle["reasoner"]["is_oracle"] and not oracle["reasoner"]["uses_vlm"]
    on_disk = json.loads((tmp_path / "oracle" / "summary.json").read_text())
    assert on_disk["accuracy"] == 1.0 and set(on_disk["questions"]) == {"visible", "mark", "turn"}
    lines = (tmp_path / "oracle" / "results.jsonl").read_text().splitlines()
    assert len(lines) == 10
    md = (tmp_path / "oracle" / "summary.md").read_text()
    assert "ORACLE" in md and "| **all** |" in md and "| exit_hidden |" in md
    rnd = run_bench(
        make_reasoner("random", scenario_id="vlm-bench", seed=0), SMALL, tmp_path / "random"
    )
    assert rnd["accuracy"] < 1.0 and rnd["parse_failures"] == 0
    again = run_bench(
        make_reasoner("random", scenario_id="vlm-bench", seed=0), SMALL, tmp_path / "random2"
    )
    assert again["accuracy"] == rnd["accuracy"]


def test_an_unreachable_vlm_server_is_counted_per_frame_not_a_crash(tmp_path: Path) -> None:
    import socket

    with socket.socket() as s:  # a port nobody listens on
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    vlm = make_reasoner(
        "openai", base_url=f"http://127.0.0.1:{port}/v1", model="m", max_retries=0, timeout_s=2.0
    )
    summary = run_bench(
        vlm, BenchConfig(suites=("smoke",), seeds=(0,), frames=3, width=64, height=48), tmp_path
    )
    assert summary["errors"] == 3 and summary["accuracy"] == 0.0
    assert summary["error_rate"] == 1.0 and summary["parse_failures"] == 0
    rows = [json.loads(x) for x in (tmp_path / "results.jsonl").read_text().splitlines()]
    assert all(r["error"].startswith("RemoteUnavailable") for r in rows)


def test_export_writes_an_image_folder_dataset_with_marked_images(tmp_path: Path) -> None:
    n = export_dataset(SMALL, tmp_path)
    rows = [json.loads(x) for x in (tmp_path / "metadata.jsonl").read_text().splitlines()]
    assert n == len(rows) == 10
    for row in rows:
        image = np.asarray(Image.open(tmp_path / row["file_name"]))
        assert image.shape == (120, 160, 3)
        assert {"visible", "mark", "turn"} <= set(row["truth"])
        assert row["prompt"]["id"].startswith("search@")
        for m in row["marks"]:
            assert f"mark {m['id']}: opening" in row["prompt"]["user"]
    marked = next(r for r in rows if r["marks"])
    m = marked["marks"][0]
    x0, y0 = (int(v) for v in m["box_xyxy"][:2])
    tag = np.asarray(Image.open(tmp_path / marked["file_name"]))[y0 + 1 : y0 + 4, x0 + 1 : x0 + 4]
    assert (tag == (255, 32, 32)).all(axis=-1).any()  # mark 1's colour on its tag


def test_cli_scores_and_reports_usage_errors(tmp_path: Path, capsys) -> None:
    out = tmp_path / "bench"
    args = [
        "vlm-bench",
        "--suites",
        "smoke",
        "--seeds",
        "0",
        "--frames",
        "4",
        "--width",
        "96",
        "--height",
        "72",
        "--no-progress",
    ]
    assert main([*args, "--reasoner", "heuristic", "--out", str(out)]) == 0
    printed = json.loads(capsys.readouterr().out.splitlines()[0])
    assert printed["frames"] == 4 and printed["errors"] == 0
    assert json.loads((out / "summary.json").read_text())["reasoner"]["name"] == "heuristic"
    assert main([*args, "--reasoner", "heuristic"]) == 2
    assert "needs --out" in capsys.readouterr().err
    assert main([*args, "--reasoner", "oracle", "--vlm-url", "http://x/v1", "--out", str(out)]) == 2
    with pytest.raises(SystemExit):
        main([*args, "--reasoner", "gpt"])
