"""``optisight scenarios export/validate/render`` and running files, on real MuJoCo episodes."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from optisight.cli.main import main
from optisight.evaluation.trace import read_trace
from optisight.scenarios.loading import load_scenario_file
from optisight.scenarios.suites import get_scenario, get_suite

SID = "smoke-turn-around-v1"
SMALL = ["--width", "128", "--height", "96"]


def _steps(out: Path) -> list[tuple[list[float], dict]]:
    events = read_trace(out / "trace.jsonl")
    return [(e["pose"], e["action"]) for e in events if e["type"] == "step"]


def test_export_then_validate(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["scenarios", "export", "--suite", "smoke", "--out", str(tmp_path)]) == 0
    files = sorted(tmp_path.glob("*.json"))
    assert [f.stem for f in files] == sorted(s.id for s in get_suite("smoke"))
    capsys.readouterr()
    assert main(["scenarios", "validate", *map(str, files)]) == 0
    assert capsys.readouterr().out.count(": ok\n") == 3

    doc = json.loads(files[0].read_text(encoding="utf-8"))
    doc["scene"]["plan"]["furniture"] = [{"kind": "lamp", "position": [1.0, 1.0]}]
    doc["step_budget"] = -1
    files[0].write_text(json.dumps(doc), encoding="utf-8")
    assert main(["scenarios", "validate", *map(str, files)]) == 1
    out, err = capsys.readouterr()
    assert f"{files[0]}: scene.plan.furniture.0.kind: Input should be" in out
    assert f"{files[0]}: step_budget: Input should be greater than 0" in out
    assert out.count(": ok\n") == 2 and "1 of 3 scenario files are invalid" in err


def test_running_an_exported_file_equals_running_the_id(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    main(
        [
            "scenarios",
            "export",
            "--suite",
            "smoke",
            "--out",
            str(tmp_path / "files"),
            "--format",
            "yaml",
        ]
    )
    file = tmp_path / "files" / f"{SID}.yaml"
    by_id, by_file = tmp_path / "id", tmp_path / "file"
    for ref, out in ((SID, by_id), (str(file), by_file)):
        rc = main(["run", "--scenario", ref, "--seed", "1", "--out", str(out), "--quiet", *SMALL])
        assert rc == 0, capsys.readouterr()
    a, b = (json.loads((d / "metrics.json").read_text())["metrics"] for d in (by_id, by_file))
    assert (a["outcome"], a["total_steps"]) == (b["outcome"], b["total_steps"])
    assert a["total_distance_m"] == pytest.approx(b["total_distance_m"], abs=1e-9)
    assert _steps(by_id) == _steps(by_file) and len(_steps(by_id)) > 5
    assert load_scenario_file(by_id / "scenario.json") == load_scenario_file(file)
    assert (by_file / "trajectory.png").stat().st_size > 0


def test_eval_runs_a_scenario_folder_as_a_suite(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    folder = tmp_path / "my-suite"
    main(["scenarios", "export", "--suite", "smoke", "--out", str(folder)])
    for f in folder.glob("*.json"):
        if f.stem != SID:
            f.unlink()
    out = tmp_path / "eval"
    rc = main(
        [
            "eval",
            "--scenario-dir",
            str(folder),
            "--runs",
            "1",
            "--out",
            str(out),
            "--workers",
            "1",
            "--no-progress",
            "--agent",
            "oracle-path",
            *SMALL,
        ]
    )
    assert rc == 0, capsys.readouterr()
    (line,) = (out / "results.jsonl").read_text().splitlines()
    record = json.loads(line)
    assert (record["scenario_id"], record["seed"], record["error"]) == (SID, 0, None)
    assert json.loads((out / "run.json").read_text())["suite"] == "my-suite"
    episode = out / "episodes" / SID / "seed-00"
    assert (episode / "trajectory.png").is_file()
    assert load_scenario_file(episode / "scenario.json") == get_scenario(SID)
    with pytest.raises(SystemExit):
        main(["eval", "--scenario-dir"])
    assert main(["eval", "--scenario-dir", str(folder), "--scenario", SID, "--out", str(out)]) == 2
    assert "not both" in capsys.readouterr().err


def test_render_takes_a_file(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    main(["scenarios", "export", "--suite", "smoke", "--out", str(tmp_path)])
    out = tmp_path / "render"
    assert (
        main(["scenarios", "render", str(tmp_path / f"{SID}.json"), "--no-sim", "--out", str(out)])
        == 0
    )
    assert (out / "topdown.png").stat().st_size > 0
    assert json.loads((out / "scenario.json").read_text())["scenario_id"] == SID
    assert main(["scenarios", "render", str(tmp_path / "missing.json"), "--out", str(out)]) == 2
    assert "cannot read scenario file" in capsys.readouterr().err
