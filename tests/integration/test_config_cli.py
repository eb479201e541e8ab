"""One configuration end to end: replay from metrics.json, no secret in any output, versions in
the records, and the documented exit codes — on real MuJoCo episodes and real subprocesses."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path
from typing import Any

import pytest

from optisight.cli.main import main
from optisight.evaluation.trace import read_trace

SCENARIO = "smoke-turn-around-v1"
SMALL = ("--width", "128", "--height", "96", "--no-progress")
SECRET = "sk-test-7f3a9c-never-in-outputs"
TIMING_KEYS = {"t_wall_s", "latency_s", "requested_at_s", "responded_at_s"}


def _decisions(trace: Path) -> list[dict[str, Any]]:
    return [
        {k: v for k, v in e.items() if k not in TIMING_KEYS}
        for e in read_trace(trace)
        if e["type"] in ("decision", "step", "transition", "reasoner_reply")
    ]


def _cli(*argv: str, env: dict[str, str] | None = None) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "optisight.cli.main", *argv],
        capture_output=True,
        text=True,
        timeout=300,
        env={**os.environ, "PYTHONPATH": os.pathsep.join(sys.path), **(env or {})},
        check=False,
    )


def test_replay_from_metrics_json_is_identical(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.delenv("OPTISIGHT_API_KEY", raising=False)
    first, again = tmp_path / "first", tmp_path / "again"
    rc = main(
        [
            "run",
            "--scenario",
            SCENARIO,
            "--seed",
            "3",
            "--out",
            str(first),
            *SMALL,
            "--set",
            "agent_config.map.safety_margin_m=0.45",
            "--set",
            "agent_config.search_turn_deg=15",
            "--token",
            SECRET,
        ]
    )
    assert rc == 0, capsys.readouterr()
    recorded = json.loads((first / "metrics.json").read_text())
    assert recorded["config"]["agent_config"]["map"]["safety_margin_m"] == 0.45
    assert recorded["config"]["agent_config"]["search_turn_deg"] == 15.0

    assert (
        main(["run", "--config", str(first / "metrics.json"), "--out", str(again), "--no-progress"])
        == 0
    )
    replayed = json.loads((again / "metrics.json").read_text())
    assert (replayed["scenario_id"], replayed["seed"]) == (SCENARIO, 3)
    assert replayed["config"] == recorded["config"]
    assert replayed["config_hash"] == recorded["config_hash"]
    wall = "execution_time_wall_s"
    assert {k: v for k, v in replayed["metrics"].items() if k != wall} == {
        k: v for k, v in recorded["metrics"].items() if k != wall
    }
    assert _decisions(again / "trace.jsonl") == _decisions(first / "trace.jsonl")
    assert len(_decisions(first / "trace.jsonl")) > 10

    # The token went to the environment for the servers, and into no output.
    for path in first.iterdir():
        assert SECRET.encode() not in path.read_bytes(), path.name
    versions = recorded["versions"]
    assert {"numpy", "mujoco", "scipy", "scikit-image", "pillow", "python"} <= set(versions)
    assert "torch" not in versions  # the default pipeline does not use it


def test_eval_results_hold_no_secret_and_the_versions(tmp_path: Path) -> None:
    out = tmp_path / "eval"
    done = _cli(
        "eval",
        "--scenario",
        SCENARIO,
        "--runs",
        "1",
        "--workers",
        "1",
        "--out",
        str(out),
        "--no-artefacts",
        "--max-actions",
        "40",
        *SMALL,
        env={"OPTISIGHT_API_KEY": SECRET},
    )
    assert done.returncode == 0, done.stderr
    for path in out.rglob("*"):
        if path.is_file():
            assert SECRET.encode() not in path.read_bytes(), path
    record = json.loads((out / "results.jsonl").read_text().splitlines()[0])
    assert {"scipy", "scikit-image", "pillow"} <= set(record["versions"])


def test_versions_are_read_without_importing_torch() -> None:
    code = (
        "import json, sys; from optisight.evaluation.records import package_versions; "
        "v = package_versions({'grounder': 'grounded-sam'}); "
        "print(json.dumps([sorted(v), 'torch' in sys.modules]))"
    )
    done = subprocess.run(
        [sys.executable, "-c", code],
        capture_output=True,
        text=True,
        timeout=120,
        check=True,
        env={**os.environ, "PYTHONPATH": os.pathsep.join(sys.path)},
    )
    names, torch_imported = json.loads(done.stdout)
    assert not torch_imported
    pytest.importorskip("torch")
    assert {"torch", "transformers", "scipy"} <= set(names)


def test_exit_codes(tmp_path: Path) -> None:
    short = ("run", "--scenario", SCENARIO, "--max-actions", "2", *SMALL)
    ran = _cli(*short, "--out", str(tmp_path / "a"))
    assert ran.returncode == 0, ran.stderr  # an unsuccessful episode is an outcome
    assert "truncated" in ran.stdout
    strict = _cli(*short, "--out", str(tmp_path / "b"), "--strict")
    assert strict.returncode == 3, strict.stderr
    usage = _cli("run", "--scenario", SCENARIO, "--out", str(tmp_path / "c"), "--agent", "nope")
    assert usage.returncode == 2 and "invalid choice: 'nope'" in usage.stderr
    config = _cli(*short, "--out", str(tmp_path / "d"), "--set", "sim_config.widht=9")
    assert config.returncode == 2 and "unknown key 'sim_config.widht'" in config.stderr
    missing = _cli("run", "--scenario", SCENARIO)
    assert missing.returncode == 2 and "--out DIR" in missing.stderr
    (tmp_path / "empty").mkdir()
    failed = _cli("report", str(tmp_path / "empty"))
    assert failed.returncode == 1 and "no episode records" in failed.stderr
    helped = _cli("--help")
    assert helped.returncode == 0 and "3    --strict only" in helped.stdout


def test_perceive_takes_the_same_config_layers(tmp_path: Path) -> None:
    cfg_file = tmp_path / "perceive.toml"
    cfg_file.write_text('grounder = "sim-semantic"\n[sim_config]\nwidth = 120\nheight = 90\n')
    out = tmp_path / "p"
    assert (
        main(
            [
                "perceive",
                "--scenario",
                SCENARIO,
                "--config",
                str(cfg_file),
                "--set",
                "sim_config.height=72",
                "--out",
                str(out),
            ]
        )
        == 0
    )
    data = json.loads((out / "detections.json").read_text())
    run_config = data["config"]["run_config"]
    assert run_config["grounder"] == "sim-semantic" and data["oracle"] is True
    assert (run_config["sim_config"]["width"], run_config["sim_config"]["height"]) == (120, 72)
    assert run_config["sim_config"]["render_segmentation"] is True  # the oracle needs it
    from PIL import Image

    assert Image.open(out / "overlay.png").size == (120, 72)
