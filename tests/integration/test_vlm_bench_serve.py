"""vlm-bench with the ``openai`` reasoner against a real ``optisight serve`` subprocess that
serves a tiny random-weight Qwen3.5 (the plumbing: every frame answered or counted, no crash)."""

from __future__ import annotations

import json
import os
from pathlib import Path

import pytest

from optisight.cli.main import main
from optisight.perception.server_process import ServerProcess

pytestmark = pytest.mark.torch

TOKEN = "vlm-bench-token-7c"


@pytest.fixture(scope="module")
def server(tmp_path_factory):
    os.environ.setdefault("HF_HUB_OFFLINE", "1")
    torch = pytest.importorskip("torch")
    pytest.importorskip("transformers")
    torch.set_num_threads(1)
    from optisight.server.tiny import make_tiny

    tiny = make_tiny(tmp_path_factory.mktemp("tiny"), ["qwen3_5"])
    args = ["--vlm", str(tiny["qwen3_5"]), "--detector", "none", "--segmenter", "none"]
    args += ["--served-model-name", "tiny-qwen", "--device", "cpu", "--threads", "1"]
    args += ["--token", TOKEN, "--max-new-tokens", "8"]
    env = {"HF_HUB_OFFLINE": "1", "OMP_NUM_THREADS": "1"}
    with ServerProcess(args, env=env, startup_timeout_s=300) as proc:
        yield proc
    assert not proc.running


def test_every_frame_is_answered_or_counted_and_the_summary_splits_by_suite(
    server, tmp_path: Path, capsys
) -> None:
    out = tmp_path / "bench"
    args = ["vlm-bench", "--reasoner", "openai", "--vlm-url", server.url + "/v1"]
    args += ["--vlm-model", "tiny-qwen", "--vlm-family", "qwen3_5", "--token", TOKEN]
    args += ["--suites", "house-smoke,smoke", "--seeds", "0", "--frames", "4"]
    args += ["--width", "96", "--height", "72", "--no-progress", "--out", str(out)]
    assert main(args) == 0
    printed = json.loads(capsys.readouterr().out.splitlines()[0])
    summary = json.loads((out / "summary.json").read_text())
    rows = [json.loads(x) for x in (out / "results.jsonl").read_text().splitlines()]
    assert printed["frames"] == summary["frames"] == len(rows) == 4
    assert summary["errors"] == 0  # the server answered every request
    parsed = sum(r["parse_ok"] for r in rows)
    assert summary["parse_failures"] == 4 - parsed  # unparsed replies are counted, not dropped
    assert all(r["tokens_in"] and r["tokens_in"] > 0 for r in rows)
    assert summary["reasoner"]["uses_vlm"] and not summary["reasoner"]["is_oracle"]
    assert {s: p["frames"] for s, p in summary["suites"].items()} == {"house-smoke": 2, "smoke": 2}
    assert summary["suites"]["house-smoke"]["sensor_profile"] == "realistic"
    for r in rows:
        if not r["parse_ok"]:
            assert not any(r["correct"].values())
