"""Rerun recordings of real episodes, written by the CLI and read back with the Rerun SDK."""

from __future__ import annotations

import io
import json
import sys
from collections import defaultdict
from pathlib import Path
from typing import Any

import pytest
from PIL import Image

from optisight.cli.main import main
from optisight.errors import ConfigError, MissingExtraError
from optisight.evaluation.trace import read_trace
from optisight.viz.episodes import parse_episode_list

pytest.importorskip("rerun")
from rerun.chunk import RrdReader

SIZE = ["--width", "64", "--height", "48"]


def _read(path: Path) -> dict[str, dict[str, list[Any]]]:
    """entity path -> column -> values (over all chunks, in step order)."""
    out: dict[str, dict[str, list[Any]]] = defaultdict(lambda: defaultdict(list))
    rows: dict[str, list[tuple[int, dict[str, Any]]]] = defaultdict(list)
    for chunk in RrdReader(str(path)).store().stream().to_chunks():
        batch = chunk.to_record_batch()
        keep = [n for n in batch.schema.names if n not in ("log_time", "rerun.controls.RowId")]
        cols = batch.select(keep).to_pydict()
        for i in range(batch.num_rows):
            rows[chunk.entity_path].append(
                (cols.get("step", [0] * batch.num_rows)[i] or 0, {k: v[i] for k, v in cols.items()})
            )
    for entity, items in rows.items():
        for _, row in sorted(items, key=lambda t: t[0]):
            for k, v in row.items():
                out[entity][k].append(v)
    return out


def test_run_rerun_records_every_step_on_one_timeline(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    rrd = tmp_path / "ep.rrd"
    args = ["run", "--scenario", "smoke-single-obstacle-v1", "--seed", "0", "--quiet", *SIZE]
    assert main([*args, "--out", str(tmp_path / "a"), "--rerun", str(rrd), "--rerun-spawn"]) == 0
    printed = capsys.readouterr().out
    assert "no display for a viewer" in printed and f"rerun {rrd}" in printed
    assert main([*args, "--out", str(tmp_path / "b")]) == 0  # the recorder changes nothing
    metrics = [json.loads((tmp_path / d / "metrics.json").read_text())["metrics"] for d in "ab"]
    for m in metrics:
        m.pop("execution_time_wall_s")
    assert metrics[0] == metrics[1]
    steps = metrics[0]["total_steps"]
    events = read_trace(tmp_path / "a" / "trace.jsonl")

    data = _read(rrd)
    assert sorted(set(data["/camera/rgb"]["step"])) == list(range(steps + 1))
    jpeg = data["/camera/rgb"]["EncodedImage:blob"][0][0]
    assert Image.open(io.BytesIO(bytes(jpeg))).size == (64, 48)
    depth_fmt = data["/camera/depth"]["DepthImage:format"][0][0]
    assert (depth_fmt["width"], depth_fmt["height"]) == (64, 48)
    for entity in (
        "/camera/depth",
        "/camera/rgb/masks",
        "/world/camera",
        "/world/points",
        "/world/camera/image",
        "/topdown/map/structure",
        "/world/trajectory/true",
        "/topdown/trajectory/estimated",
        "/world/trajectory/estimated",
    ):
        assert entity in data, sorted(data)
    boxes = data["/camera/rgb/detections"]
    labels = [lab for row in boxes.get("Boxes2D:labels", []) if row for lab in row]
    assert labels and all(lab.startswith("[") for lab in labels)  # set-of-marks numbers
    fsm = [t[0] for t in data["/log/fsm"]["TextLog:text"]]
    assert sum(" -> " in t and "transition" not in t for t in fsm) == steps
    asked = [e for e in events if e["type"] == "reasoner_request"]
    texts = [t[0] for t in data["/log/reasoner"]["TextLog:text"]]
    assert len(texts) == 2 * len(asked) == 2 * metrics[0]["reasoner_requests"]
    assert texts[0].startswith("question") and texts[1].startswith("reply")
    true_xy = data["/world/trajectory/true"]["LineStrips3D:strips"][-1][0]
    assert len(true_xy) == steps + 1


def test_eval_rerun_dir_records_the_chosen_episodes(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out, rr_dir = tmp_path / "eval", tmp_path / "rrd"
    base = [
        "eval",
        "--scenario",
        "smoke-turn-around-v1",
        "--scenario",
        "smoke-closet-door-v1",
        "--runs",
        "1",
        "--workers",
        "1",
        "--quiet",
        "--no-artefacts",
        "--out",
        str(out),
        *SIZE,
    ]
    assert (
        main([*base, "--rerun-dir", str(rr_dir), "--rerun-episodes", "smoke-closet-door-v1:0"]) == 0
    )
    assert sorted(p.name for p in rr_dir.iterdir()) == ["smoke-closet-door-v1-seed-00.rrd"]
    (store,) = RrdReader(str(rr_dir / "smoke-closet-door-v1-seed-00.rrd")).recordings()
    assert store.recording_id == "smoke-closet-door-v1 seed 0"
    assert "rerun: " in capsys.readouterr().out
    bad = [*base, "--rerun-dir", str(rr_dir), "--rerun-episodes", "smoke-closet-door-v1:5"]
    assert main(bad) == 2
    assert "not part of this evaluation: smoke-closet-door-v1:5" in capsys.readouterr().err


def test_missing_viz_extra_names_the_pip_command(monkeypatch: pytest.MonkeyPatch) -> None:
    from optisight.viz import import_rerun

    monkeypatch.setitem(sys.modules, "rerun", None)  # what an absent package looks like
    with pytest.raises(MissingExtraError, match=r"pip install 'optisight\[viz\]'"):
        import_rerun()


def test_episode_list_errors_say_the_format() -> None:
    with pytest.raises(ConfigError, match="ID:SEED"):
        parse_episode_list("smoke-turn-around-v1")
    with pytest.raises(ConfigError, match="ID:SEED"):
        parse_episode_list("smoke-turn-around-v1:x")
