"""benchmarks/compare_records.py: the refactor check (same outcome, steps, distance)."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

SCRIPT = Path(__file__).parents[3] / "benchmarks" / "compare_records.py"


def _write(path: Path, records) -> Path:
    path.write_text("".join(r.to_json() + "\n" for r in records), encoding="utf-8")
    return path


def _compare(a: Path, b: Path, *extra: str) -> tuple[int, dict]:
    proc = subprocess.run(
        [sys.executable, str(SCRIPT), str(a), str(b), *extra],
        capture_output=True,
        text=True,
        timeout=60,
        check=False,
    )
    return proc.returncode, json.loads(proc.stdout)


def test_identical_files_exit_0(tmp_path, record_factory):
    recs = [record_factory("smoke-turn-around-v1", s, total_distance_m=1.0 + s) for s in range(3)]
    a = _write(tmp_path / "a.jsonl", recs)
    b = _write(tmp_path / "b.jsonl", recs[::-1])  # order does not matter
    rc, out = _compare(a, b)
    assert rc == 0 and out["same"] is True
    assert (out["identical"], out["different"], out["differences"]) == (3, 0, [])


def test_each_kind_of_difference_is_listed(tmp_path, record_factory):
    sid = "smoke-turn-around-v1"
    a = _write(
        tmp_path / "a.jsonl",
        [
            record_factory(sid, 0, total_distance_m=2.0),
            record_factory(sid, 1, total_steps=40),
            record_factory(sid, 2, total_distance_m=3.0),
            record_factory(sid, 3),
            record_factory(sid, 4),
        ],
    )
    b = _write(
        tmp_path / "b.jsonl",
        [
            record_factory(sid, 0, total_distance_m=2.0 + 5e-7),  # within 1e-6 m
            record_factory(sid, 1, total_steps=41),
            record_factory(sid, 2, total_distance_m=3.0 + 2e-6),
            record_factory(sid, 3, crashed=True),
            record_factory(sid, 5),
        ],
    )
    rc, out = _compare(a, b)
    assert rc == 1 and out["same"] is False
    assert out["identical"] == 1 and out["different"] == 3
    assert {d["seed"] for d in out["differences"]} == {1, 2, 3}
    by_seed = {d["seed"]: d for d in out["differences"]}
    assert (by_seed[1]["a"]["steps"], by_seed[1]["b"]["steps"]) == (40, 41)
    assert by_seed[3]["b"]["outcome"] == "error"
    assert out["only_in_a"] == [[sid, 4]] and out["only_in_b"] == [[sid, 5]]
    rc, out = _compare(a, b, "--tolerance-m", "1e-5")
    assert out["different"] == 2


def test_a_retried_episode_counts_by_its_latest_record(tmp_path, record_factory):
    sid = "smoke-turn-around-v1"
    a = _write(tmp_path / "a.jsonl", [record_factory(sid, 0, crashed=True), record_factory(sid, 0)])
    b = _write(tmp_path / "b.jsonl", [record_factory(sid, 0)])
    assert _compare(a, b)[0] == 0


def test_an_unreadable_file_exits_2(tmp_path, record_factory):
    a = _write(tmp_path / "a.jsonl", [record_factory()])
    (tmp_path / "bad.jsonl").write_text("{oops\n", encoding="utf-8")
    rc, out = _compare(a, tmp_path / "bad.jsonl")
    assert rc == 2 and "line 1 is not an episode record" in out["error"]
    rc, out = _compare(a, tmp_path / "missing.jsonl")
    assert rc == 2 and "missing.jsonl" in out["error"]
