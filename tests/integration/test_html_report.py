"""`optisight report --format html` on a real evaluation, checked in a real headless Chromium."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pytest

from optisight.cli.main import main
from optisight.evaluation.suite_runner import episode_dir, load_records

playwright_api = pytest.importorskip("playwright.sync_api")
CHROMIUM = shutil.which("chromium") or "/usr/bin/chromium"
CHROMIUM_ARGS = [
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
]
ARTEFACTS = Path(__file__).resolve().parents[2] / "outputs" / "test-artifacts"
SIZE = ["--width", "96", "--height", "72"]


@pytest.fixture(scope="module")
def report_dir(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("eval")
    assert (
        main(
            [
                "eval",
                "--suite",
                "smoke",
                "--runs",
                "1",
                "--workers",
                "1",
                "--out",
                str(out),
                "--no-progress",
                *SIZE,
            ]
        )
        == 0
    )
    video_dir = episode_dir(out, "smoke-turn-around-v1", 0)
    assert (
        main(
            [
                "run",
                "--scenario",
                "smoke-turn-around-v1",
                "--seed",
                "0",
                "--video",
                "--quiet",
                "--out",
                str(video_dir),
                *SIZE,
            ]
        )
        == 0
    )
    assert main(["report", str(out), "--format", "html", "--no-figures"]) == 0
    return out


def test_page_is_self_contained(report_dir: Path) -> None:
    page = (report_dir / "report.html").read_text()
    assert "http://" not in page and "https://" not in page
    assert page.count('src="data:image/png;base64,') == 3
    assert page.count('src="data:video/mp4;base64,') == 1
    for r in load_records(report_dir):
        assert f'id="ep-{r.scenario_id}-s{r.seed}"' in page


@pytest.mark.skipif(not Path(CHROMIUM).exists(), reason="needs Debian's chromium package")
def test_page_in_a_headless_browser(report_dir: Path, tmp_path: Path) -> None:
    records = {r.scenario_id: r for r in load_records(report_dir)}
    problems: list[str] = []
    with playwright_api.sync_playwright() as pw:
        browser = pw.chromium.launch(executable_path=CHROMIUM, args=CHROMIUM_ARGS)
        page = browser.new_page(viewport={"width": 1280, "height": 900})
        page.on(
            "console",
            lambda m: (
                problems.append(f"{m.type}: {m.text}") if m.type in ("error", "warning") else None
            ),
        )
        page.on("pageerror", lambda e: problems.append(f"page error: {e}"))
        page.on(
            "request",
            lambda r: (
                problems.append(f"request: {r.url}")
                if not r.url.startswith(("file:", "data:"))
                else None
            ),
        )
        page.goto((report_dir / "report.html").as_uri())
        page.wait_for_load_state("load")

        steps_header = page.locator("#episodes thead th", has_text="Steps")
        steps_col = "#episodes tbody tr td:nth-child(5)"
        expected = sorted(r.metrics.total_steps for r in records.values() if r.metrics)
        steps_header.click()
        assert [int(t) for t in page.locator(steps_col).all_inner_texts()] == expected
        steps_header.click()
        assert [int(t) for t in page.locator(steps_col).all_inner_texts()] == expected[::-1]
        page.locator("#episodes thead th", has_text="Scenario").click()
        names = page.locator("#episodes tbody tr td:nth-child(1)").all_inner_texts()
        assert names == sorted(records)

        details = page.locator("#ep-smoke-turn-around-v1-s0")
        assert details.get_attribute("open") is None
        page.locator('button[data-target="ep-smoke-turn-around-v1-s0"]').click()
        assert details.get_attribute("open") is not None
        assert details.locator("video").is_visible()
        assert details.locator("svg.timeline rect").count() >= 3
        assert details.locator("ol.exchanges li").count() == (
            records["smoke-turn-around-v1"].metrics.reasoner_requests  # type: ignore[union-attr]
        )
        shots = [tmp_path / "report-episode.png", tmp_path / "report-top.png"]
        page.screenshot(path=str(shots[0]))
        page.evaluate("window.scrollTo(0, 0)")
        page.screenshot(path=str(shots[1]))
        browser.close()
    assert problems == []
    ARTEFACTS.mkdir(parents=True, exist_ok=True)
    for shot in shots:
        assert shot.stat().st_size > 20_000
        shutil.copy(shot, ARTEFACTS / shot.name)
    (ARTEFACTS / "report-check.json").write_text(json.dumps({"console_problems": problems}))
