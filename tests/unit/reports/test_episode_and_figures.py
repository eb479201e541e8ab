"""Per-episode trajectory plots, evaluation figures and the report files."""

from __future__ import annotations

import json

import numpy as np
from PIL import Image

from optisight.evaluation.aggregate import summarize
from optisight.evaluation.config import RunConfig
from optisight.evaluation.runner import EpisodeHooks, run_episode
from optisight.evaluation.suite_runner import RESULTS_FILE
from optisight.evaluation.trace import read_trace
from optisight.reports.episode import (
    STATE_COLORS,
    episode_artefacts,
    episode_scenario,
    save_trajectory,
)
from optisight.reports.figures import write_figures
from optisight.reports.report import write_report
from optisight.scenarios.suites import get_scenario


def _rgb(path):
    return np.asarray(Image.open(path).convert("RGB"))


def _has_colour(img, hex_colour, tol=20):
    target = np.array([int(hex_colour[i : i + 2], 16) for i in (1, 3, 5)])
    return bool(np.any(np.all(np.abs(img.astype(int) - target) <= tol, axis=-1)))


def test_trajectory_png_of_a_real_episode(tmp_path):
    rec = run_episode(
        get_scenario("smoke-turn-around-v1"),
        0,
        RunConfig(agent="oracle-path"),
        tmp_path,
        EpisodeHooks(on_end=episode_artefacts),
    )
    assert rec.artefacts["trajectory"] == "trajectory.png"
    img = _rgb(tmp_path / "trajectory.png")
    assert img.shape[0] > 200 and img.shape[1] > 200 and img.std() > 10
    assert _has_colour(img, STATE_COLORS["navigate"])  # the path, coloured by its state
    saved = json.loads((tmp_path / "metrics.json").read_text())
    assert saved["metrics"]["success"] is True


def _records(make):
    sid = "smoke-single-obstacle-v1"
    return [
        make(sid, 0, success=True, vlm_requests=2, execution_time_wall_s=12.0),
        make(sid, 1, success=False, vlm_requests=5, execution_time_wall_s=30.0),
        make("smoke-closet-door-v1", 0, category="semantic-disambiguation", success=True),
    ]


def test_figures_are_written(tmp_path, record_factory):
    recs = _records(record_factory)
    figs = write_figures(summarize(recs), recs, tmp_path)
    assert set(figs) == {"success_by_category", "trajectories", "distributions"}
    for path in figs.values():
        img = _rgb(path)
        assert img.std() > 5, path


def test_report_numbers_equal_the_aggregate(tmp_path, record_factory):
    recs = _records(record_factory)
    (tmp_path / RESULTS_FILE).write_text("".join(r.to_json() + "\n" for r in recs))
    written = write_report(tmp_path, formats=["latex", "csv"], compare_paper=True, figures=False)
    assert {"report.md", "summary.json", "report.tex", "report.csv", "report_paper.csv"} <= set(
        written
    )
    saved = json.loads((tmp_path / "summary.json").read_text())
    expected = summarize(recs).to_dict()
    assert (
        saved["overall"]["success_rate_pct"]["mean"]
        == expected["overall"]["success_rate_pct"]["mean"]
        == 75.0
    )  # scenarios at 50 % and 100 %
    md = (tmp_path / "report.md").read_text()
    assert "Mission Success 2/2 scenarios" in md
    assert "Compared with the paper (by category and overall only)" in md
    tex = (tmp_path / "report.tex").read_text()
    assert tex.count(r"\begin{table*}") == 3 and r"\toprule" in tex


def _oracle_episode(tmp_path):
    out = tmp_path / "episode"
    rec = run_episode(
        get_scenario("smoke-turn-around-v1"),
        0,
        RunConfig(agent="oracle-path"),
        out,
        EpisodeHooks(on_end=episode_artefacts),
    )
    return rec, read_trace(out / "trace.jsonl"), out


def test_an_old_record_is_drawn_with_the_scene_saved_beside_it(tmp_path):
    rec, events, out = _oracle_episode(tmp_path)
    saved = episode_scenario(rec, out)
    assert saved == get_scenario("smoke-turn-around-v1")
    # the scenario changed after the record was written: the record keeps its own scene
    doc = json.loads((out / "scenario.json").read_text())
    doc["scene"]["plan"]["furniture"] = [{"kind": "wardrobe", "position": [0.8, 2.2]}]
    (out / "scenario.json").write_text(json.dumps(doc))
    drawn = episode_scenario(rec, out)
    assert [o.kind for o in drawn.scene(rec.seed).objects] == ["wardrobe"]
    before = _rgb(out / "trajectory.png")
    save_trajectory(out / "trajectory.png", rec, events)
    after = _rgb(out / "trajectory.png")
    assert before.shape != after.shape or np.any(before != after)
    (out / "scenario.json").unlink()  # a record from before scenarios were saved
    assert episode_scenario(rec, out) == get_scenario("smoke-turn-around-v1")


def test_an_external_scenario_gets_a_trajectory_from_its_success_region(tmp_path):
    """A Habitat-reference scenario has no spec: the plot shows its region and the path."""
    rec, events, out = _oracle_episode(tmp_path)
    corridor = get_scenario("smoke-turn-around-v1").scene(0).rooms[1].polygon
    (out / "data").mkdir()
    (out / "data" / "flat.glb").write_bytes(b"glTF")
    doc = {
        "format_version": 1,
        "id": rec.scenario_id,
        "category": rec.category,
        "title": "t",
        "start": {"x_m": 1.5, "y_m": 1.6, "yaw_deg": 90.0},
        "success": {"kind": "region", "polygon": [list(p) for p in corridor]},
        "scene": {"kind": "habitat", "scene": "data/flat.glb"},
    }
    (out / "scenario.json").write_text(json.dumps(doc))
    assert episode_scenario(rec, out).external is not None
    assert episode_artefacts(rec, events, out) == {"trajectory": "trajectory.png"}
    img = _rgb(out / "trajectory.png")
    assert _has_colour(img, STATE_COLORS["navigate"])  # the path
    assert _has_colour(img, "#cae7ca", tol=6)  # the success region: 25 % green on white
