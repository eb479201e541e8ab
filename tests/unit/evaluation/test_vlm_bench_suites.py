"""vlm-bench across suites: each suite's sensor profile, the frame metadata, the per-suite and
several-marks summaries, and the mirror-reflection tag (real renders of the house-smoke and smoke
suites; the mirror geometry on a hand-built camera)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from optisight.cli.main import main
from optisight.errors import ConfigError
from optisight.evaluation.vlm_bench import BenchConfig, export_dataset, render_frames, run_bench
from optisight.evaluation.vlm_bench.dataset import DEFAULT_SUITES, ViewRenderer, frame_specs
from optisight.evaluation.vlm_bench.labels import marks_and_truth, mirror_shows
from optisight.reasoning.base import make_reasoner
from optisight.types import CameraIntrinsics, Observation, OpeningTruth, Pose

MIXED = BenchConfig(suites=("house-smoke", "smoke"), seeds=(0,), frames=9, width=128, height=96)


def test_the_frames_are_split_between_the_suites_each_with_its_own_sensors() -> None:
    assert BenchConfig().suites == DEFAULT_SUITES == ("house24", "paper24")
    specs = frame_specs(MIXED)
    assert [s.suite for s in specs] == ["house-smoke"] * 5 + ["smoke"] * 4
    assert {s.sensor_profile for s in specs if s.suite == "house-smoke"} == {"realistic"}
    assert {s.sensor_profile for s in specs if s.suite == "smoke"} == {"ideal"}
    assert [s.frame_id for s in frame_specs(MIXED)] == [s.frame_id for s in specs]
    forced = frame_specs(
        BenchConfig(suites=("house-smoke",), seeds=(0,), frames=3, sensors="ideal")
    )
    assert {s.sensor_profile for s in forced} == {"ideal"}
    with pytest.raises(ConfigError, match="unknown sensor profile"):
        BenchConfig(sensors="noisy")
    with pytest.raises(ConfigError, match="named twice"):
        BenchConfig(suites=("smoke", "smoke"))


def test_a_realistic_frame_is_rendered_with_the_realistic_sensor_models() -> None:
    config = BenchConfig(suites=("house-smoke",), seeds=(0,), frames=2, width=128, height=96)
    realistic = list(render_frames(config))
    ideal = list(render_frames(BenchConfig(**{**config.to_dict(), "sensors": "ideal"})))
    assert [f.spec.frame_id for f in realistic] == [f.spec.frame_id for f in ideal]
    for r, i in zip(realistic, ideal, strict=True):
        assert r.metadata()["sensor_profile"] == "realistic"
        assert i.metadata()["sensor_profile"] == "ideal"
        assert not np.array_equal(r.observation.rgb, i.observation.rgb)  # image noise
        assert not np.array_equal(r.observation.depth_m, i.observation.depth_m)  # depth model
        # truth and marks come from the exact (ideal) view; facts from the frame's own depth
        assert r.truth == i.truth and r.tags == i.tags
        assert [m.box_xyxy for m in r.marks] == [m.box_xyxy for m in i.marks]


def test_an_opening_in_invalid_realistic_depth_is_marked_as_from_the_exact_view() -> None:
    config = BenchConfig(suites=("house-smoke",), seeds=(0,), frames=0, width=128, height=96)
    spec = next(
        s for s in frame_specs(config) if s.frame_id == "house-smoke-two-obstacles-v1_s0_p35_h3"
    )
    renderer = ViewRenderer(config)
    try:
        obs, exact = renderer.render(spec, "realistic"), renderer.render(spec, "exact")
    finally:
        renderer.close()
    from_sensor_depth, _, _ = marks_and_truth(obs)
    marks, truth, _ = marks_and_truth(obs, exact)
    # invalid (0) depth is no occluder: the frame's own depth agrees with the exact view
    assert [m.box_xyxy for m in from_sensor_depth] == [m.box_xyxy for m in marks]
    assert truth == marks_and_truth(exact)[1]
    assert [m.box_xyxy for m in marks] == [m.box_xyxy for m in marks_and_truth(exact)[0]]


def test_an_exit_behind_glass_counts_as_visible_though_the_ideal_depth_hits_the_pane() -> None:
    config = BenchConfig(suites=("paper24",), seeds=(0,), frames=0, width=128, height=96)
    spec = next(
        s for s in frame_specs(config) if s.frame_id == "exit-reflective-surface-03-v1_s0_p00_h0"
    )
    assert spec.sensor_profile == "ideal" and spec.has_glass and spec.needs_exact_view
    renderer = ViewRenderer(config)
    try:
        obs, exact = renderer.render(spec, "ideal"), renderer.render(spec, "exact")
    finally:
        renderer.close()
    assert np.isfinite(obs.depth_m).any()
    # the pane is solid in the ideal depth image, but glass pixels hide nothing
    assert marks_and_truth(obs)[1].visible
    marks, truth, _ = marks_and_truth(obs, exact)
    assert truth.visible and truth.mark in [m.id for m in marks]


def test_the_metadata_and_the_summary_split_by_suite_and_count_several_marks(
    tmp_path: Path,
) -> None:
    summary = run_bench(make_reasoner("oracle"), MIXED, tmp_path)
    rows = [json.loads(x) for x in (tmp_path / "results.jsonl").read_text().splitlines()]
    assert [r["suite"] for r in rows] == ["house-smoke"] * 5 + ["smoke"] * 4
    suites = summary["suites"]
    assert set(suites) == {"house-smoke", "smoke"}
    assert suites["house-smoke"]["sensor_profile"] == "realistic"
    assert suites["smoke"]["sensor_profile"] == "ideal"
    assert suites["house-smoke"]["frames"] == 5 and suites["smoke"]["frames"] == 4
    for name, part in suites.items():
        assert sum(c["frames"] for c in part["categories"].values()) == part["frames"]
        cats = {r["category"] for r in rows if r["suite"] == name}
        assert set(part["categories"]) == cats
    several = [r for r in rows if r["n_marks"] >= 2]
    assert summary["several_marks"]["frames"] == len(several)
    assert summary["several_marks"]["n"] == sum(len(r["correct"]) for r in several)
    rnd = run_bench(make_reasoner("random", scenario_id="vlm-bench", seed=3), MIXED, tmp_path)
    rows = [json.loads(x) for x in (tmp_path / "results.jsonl").read_text().splitlines()]
    for name, part in rnd["suites"].items():
        answers = [ok for r in rows if r["suite"] == name for ok in r["correct"].values()]
        assert part["n"] == len(answers) and part["correct"] == sum(answers)
    md = (tmp_path / "summary.md").read_text()
    for name, part in rnd["suites"].items():
        assert f"| **{name}** ({part['sensor_profile']} sensors) | {part['frames']} |" in md
        for category, c in part["categories"].items():
            assert f"| {name} / {category} | {c['frames']} |" in md
    assert "| **>= 2 marks** |" in md


def test_the_export_records_suite_scenario_seed_sensors_marks_and_truth(tmp_path: Path) -> None:
    n = export_dataset(MIXED, tmp_path)
    rows = [json.loads(x) for x in (tmp_path / "metadata.jsonl").read_text().splitlines()]
    assert n == len(rows) == 9
    for row in rows:
        assert (tmp_path / row["file_name"]).is_file()
        assert row["scenario_id"] in row["frame_id"] and row["seed"] == 0
        assert row["sensor_profile"] == ("realistic" if row["suite"] == "house-smoke" else "ideal")
        assert row["n_marks"] == len(row["marks"])
        assert row["category"] in row["tags"]
        truth = row["truth"]
        assert (truth["mark"] is None) or truth["visible"]
        assert truth["turn"] in ("left", "right")


def _camera_at_origin_looking_along_x(width: int = 160, height: int = 120) -> Observation:
    k = CameraIntrinsics.from_hfov(79.0, width, height)
    T = np.eye(4)
    T[:3, :3] = np.array([[0.0, 0.0, 1.0], [-1.0, 0.0, 0.0], [0.0, -1.0, 0.0]])
    T[:3, 3] = (0.0, 0.0, 1.25)
    return Observation(
        rgb=np.zeros((height, width, 3), np.uint8),
        depth_m=np.full((height, width), 3.0, np.float32),
        intrinsics=k,
        T_world_camera=T,
        pose=Pose(0.0, 0.0, 0.0),
        camera_tilt_rad=0.0,
        camera_height_m=1.25,
        time_s=0.0,
        step=0,
    )


def _quad(x0: float, y0: float, x1: float, y1: float, z0: float, z1: float) -> np.ndarray:
    return np.array([(x0, y0, z0), (x1, y1, z0), (x1, y1, z1), (x0, y0, z1)], dtype=float)


def test_a_mirror_shows_the_doorway_its_reflection_puts_in_its_box() -> None:
    obs = _camera_at_origin_looking_along_x()
    mirror = OpeningTruth(1, "m", "mirror", _quad(3.0, 0.6, 3.0, -0.6, 0.4, 2.0))
    box = (60.0, 35.0, 100.0, 88.0)  # where the mirror 3 m ahead appears (fx 97 px)

    def doorway(quad: np.ndarray) -> OpeningTruth:
        return OpeningTruth(2, "d", "doorway", quad)

    behind_camera = doorway(_quad(-2.0, 0.4, -2.0, -0.4, 0.0, 2.0))
    off_to_the_side = doorway(_quad(-2.0, 7.0, -2.0, 6.2, 0.0, 2.0))
    behind_the_mirror = doorway(_quad(5.0, 0.4, 5.0, -0.4, 0.0, 2.0))
    assert mirror_shows(obs, mirror, box, behind_camera)
    assert not mirror_shows(obs, mirror, box, off_to_the_side)
    assert not mirror_shows(obs, mirror, box, behind_the_mirror)


def test_cli_takes_a_sensor_profile_and_rejects_a_bad_one(tmp_path: Path, capsys) -> None:
    args = ["vlm-bench", "--suites", "house-smoke", "--seeds", "0", "--frames", "2"]
    args += ["--width", "64", "--height", "48", "--no-progress", "--out", str(tmp_path)]
    assert main([*args, "--reasoner", "oracle", "--sensors", "ideal"]) == 0
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["dataset"]["sensors"] == "ideal" and summary["accuracy"] == 1.0
    rows = [json.loads(x) for x in (tmp_path / "results.jsonl").read_text().splitlines()]
    assert {r["suite"] for r in rows} == {"house-smoke"}
    capsys.readouterr()
    with pytest.raises(SystemExit):
        main([*args, "--reasoner", "oracle", "--sensors", "noisy"])
    assert "invalid choice" in capsys.readouterr().err
