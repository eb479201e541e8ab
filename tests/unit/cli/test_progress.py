"""Progress output of `run` and `eval`: one redrawn line on a terminal, plain lines otherwise."""

from __future__ import annotations

import io
import subprocess
import sys
from itertools import pairwise
from pathlib import Path

from optisight.cli.progress import PLAIN_EVERY_STEPS, EvalProgress, RunProgress
from optisight.evaluation.config import RunConfig
from optisight.evaluation.runner import EpisodeHooks, run_episode
from optisight.evaluation.suite_runner import run_suite
from optisight.scenarios.suites import get_scenario
from optisight.sim.base import SimConfig

SMALL = RunConfig(sim_config=SimConfig(width=64, height=48))


def _run_with(progress: RunProgress) -> int:
    def on_step(obs, decision, result, overlay) -> None:  # type: ignore[no-untyped-def]
        progress(decision, result)

    record = run_episode(
        get_scenario("smoke-turn-around-v1"), 0, SMALL, None, EpisodeHooks(on_step=on_step)
    )
    progress.end()
    assert record.metrics is not None
    return record.metrics.total_steps


def test_run_progress_plain_lines_name_each_state_change() -> None:
    out = io.StringIO()
    steps = _run_with(RunProgress(out, tty=False))
    lines = out.getvalue().splitlines()
    assert "\r" not in out.getvalue()
    parsed = [(ln.split()[0], int(ln.split()[2])) for ln in lines]
    assert parsed[0] == ("search", 1) and "navigate" in {s for s, _ in parsed}
    for (s0, n0), (s1, n1) in pairwise(parsed):
        assert s0 != s1 or n1 - n0 >= PLAIN_EVERY_STEPS  # a state change or the periodic line
    assert len(lines) < steps  # not one line per step


def test_run_progress_on_a_terminal_redraws_one_line() -> None:
    out = io.StringIO()
    steps = _run_with(RunProgress(out, tty=True))
    text = out.getvalue()
    assert text.count("\r") == steps and text.endswith("\n") and text.count("\n") == 1


def test_eval_progress_counts_success_per_category_and_resumes(tmp_path: Path) -> None:
    ids = [get_scenario("smoke-turn-around-v1"), get_scenario("smoke-single-obstacle-v1")]
    first = io.StringIO()
    bar = EvalProgress(2, first, tty=False)
    run_suite(ids[:1], 1, SMALL, tmp_path, workers=1, progress=False, on_progress=bar)
    line = first.getvalue().strip()
    assert line.startswith("[1/2] smoke-turn-around-v1 seed 0: success")
    assert "success 1/1 | part-obse 1/1" in line and "ETA" in line

    again = io.StringIO()
    bar = EvalProgress(2, again, tty=False)
    run_suite(ids, 1, SMALL, tmp_path, workers=1, progress=False, on_progress=bar)
    assert bar.resumed == 1 and bar.finished == 1
    (line,) = again.getvalue().strip().splitlines()  # the resumed episode prints no line
    assert line.startswith("[2/2] smoke-single-obstacle-v1 seed 0: ")
    assert "part-obse 1/1" in line and "sing-obst " in line and line.endswith("ETA 0s")


def test_cli_quiet_prints_no_progress(tmp_path: Path) -> None:
    cmd = [
        sys.executable,
        "-m",
        "optisight.cli.main",
        "eval",
        "--scenario",
        "smoke-turn-around-v1",
        "--runs",
        "1",
        "--workers",
        "1",
        "--width",
        "64",
        "--height",
        "48",
        "--no-artefacts",
        "--out",
        str(tmp_path / "e"),
    ]
    quiet = subprocess.run([*cmd, "--quiet"], capture_output=True, text=True, timeout=300)
    assert quiet.returncode == 0, quiet.stderr
    assert "[1/1]" not in quiet.stderr
    loud = subprocess.run([*cmd, "--force-new"], capture_output=True, text=True, timeout=300)
    assert "[1/1] smoke-turn-around-v1 seed 0: success" in loud.stderr  # stdout is a pipe


def test_eval_progress_bar_on_a_terminal_shows_categories(tmp_path: Path) -> None:
    out = io.StringIO()
    bar = EvalProgress(2, out, tty=True)
    ids = [get_scenario("smoke-turn-around-v1"), get_scenario("smoke-closet-door-v1")]
    run_suite(ids, 1, SMALL, tmp_path, workers=1, progress=False, on_progress=bar)
    bar.close()
    text = out.getvalue()
    assert "2/2" in text and "success 2/2 | part-obse 1/1 sema-disa 1/1" in text
    assert "\r" in text and "[1/2]" not in text  # a redrawn bar, not plain lines
