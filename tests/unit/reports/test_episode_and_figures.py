"""Per-episode trajectory plots, evaluation figures and the report files."""

from __future__ import annotations

import json

import numpy as np
from PIL import Image

from optisight.evaluation.aggregate import summarize
from optisight.evaluation.config import RunConfig
from optisight.evaluation.runner import EpisodeHooks, run_episode
from optisight.evaluation.suite_runner import RESULTS_FILE
from optisight.reports.episode import STATE_COLORS, episode_artefacts
from optisight.reports.figures import write_figures
from optisight.reports.report import write_report
from optisight.scenarios.suites import get_scenario


def _rgb(path):
    return np.asarray(Image.open(path).convert("RGB"))


def _has_colour(img, hex_colour, tol=20):
    target = np.array([int(hex_colour[i : i + 2], 16) for i in (1, 3, 5)])
    return bool(np.any(np.all(np.abs(img.astype(int) - target) <= tol, axis=-1)))


def test_trajectory_png_of_a_real_episode(tmp_path):
    rec = run_episode(get_scenario("smoke-turn-around-v1"), 0, RunConfig(agent="oracle-path"),
                      tmp_path, EpisodeHooks(on_end=episode_artefacts))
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
        written)
    saved = json.loads((tmp_path / "summary.json").read_text())
    expected = summarize(recs).to_dict()
    assert saved["overall"]["success_rate_pct"]["mean"] == expected["overall"][
        "success_rate_pct"]["mean"] == 75.0  # scenarios at 50 % and 100 %
    md = (tmp_path / "report.md").read_text()
    assert "Mission Success 2/2 scenarios" in md
    assert "Compared with the paper (by category and overall only)" in md
    tex = (tmp_path / "report.tex").read_text()
    assert tex.count(r"\begin{table*}") == 3 and r"\toprule" in tex
