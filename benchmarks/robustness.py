"""Fault injection, the long version: hostile requests, fuzzed replies, killed and racing evals.

Three parts, each against the real thing:

* **server**: ``optisight serve`` in a child process (tiny random-weight Qwen3.5 + Grounding
  DINO, token read from a file). Every case of :func:`optisight.server.hostile.hostile_cases`
  plus auth variants goes over ONE keep-alive client, each followed by a good request on the
  same client; then stalled bodies, overload shed before the body, and a disconnected client's
  slot. A response of 500, an answer slower than ``--hang-s``, or a reset connection counts.
* **parser**: fuzzed replies (repeated unclosed tags, nested braces, fences) through
  :func:`optisight.reasoning.parse.parse_reply`; a parse slower than ``--hang-s`` is a hang.
* **eval**: ``optisight eval`` killed with ``kill -9`` mid-run (its workers must die too),
  resumed while a second eval races for the same ``--out`` (it must refuse), then a torn
  ``results.jsonl`` tail and a left-over partial folder; ``verify`` must find nothing damaged,
  no record lost and none duplicated.

Usage: ``python benchmarks/robustness.py --json [--fuzz 200] [--parser-n 3000]``. With
``--json`` it prints one object with the integer fields ``inputs_tried``, ``server_500``,
``hangs`` and ``records_damaged`` (plus details per part).
"""

from __future__ import annotations

import argparse
import contextlib
import json
import logging
import os
import signal
import socket
import subprocess
import sys
import tempfile
import threading
import time
from collections import Counter
from pathlib import Path
from typing import Any

import httpx
import numpy as np

TOKEN = "robustness-bench-token"
MODEL = "tiny"
BUDGET = 1024
SCENARIO = "smoke-turn-around-v1"
_GROUND_HEAD = (
    b"POST /v1/ground HTTP/1.1\r\nHost: x\r\nContent-Type: application/json\r\n"
    + f"Authorization: Bearer {TOKEN}\r\n".encode()
)
CHILD_ENV = {"HF_HUB_OFFLINE": "1", "OMP_NUM_THREADS": "1", "MUJOCO_GL": "egl"}


def _auth_cases() -> list[tuple[str, str, dict[str, str]]]:
    variants = {
        "none": {},
        "wrong": {"Authorization": "Bearer nope"},
        "lowercase": {"Authorization": f"bearer {TOKEN}"},
        "basic": {"Authorization": f"Basic {TOKEN}"},
        "prefix": {"Authorization": f"Bearer {TOKEN[:-1]}"},
        "long": {"Authorization": "Bearer " + "x" * 8000},
    }
    paths = ["/v1/chat/completions", "/v1/ground", "/info", "/v1/models"]
    cases = [(f"auth/{n}{p}", p, h) for n, h in variants.items() for p in paths]
    cases += [(f"auth/query{p}", f"{p}?token={TOKEN}", {}) for p in paths]
    return cases


def _send(client: httpx.Client, method: str, path: str, **kw: Any) -> tuple[int | None, float]:
    t0 = time.perf_counter()
    try:
        status: int | None = client.request(method, path, **kw).status_code
    except httpx.HTTPError:
        status = None
    return status, time.perf_counter() - t0


def _hostile_requests(url: str, hang_s: float, fuzz: int) -> dict[str, Any]:
    from optisight.server.hostile import hostile_cases

    cases = hostile_cases(np.random.default_rng(14), model=MODEL, budget_tokens=BUDGET, fuzz=fuzz)
    auth = {"Authorization": f"Bearer {TOKEN}"}
    statuses: Counter[str] = Counter()
    slow: list[str] = []
    fivehundreds: list[str] = []
    resets: list[str] = []
    keepalive_failures = 0
    with httpx.Client(base_url=url, timeout=60.0) as client:
        jobs = [(c.name, c.path, {**auth, "Content-Type": c.content_type}, c.body) for c in cases]
        jobs += [(n, p, h, b"{}") for n, p, h in _auth_cases()]
        for name, path, headers, body in jobs:
            method = "GET" if path.split("?")[0] in ("/info", "/v1/models") else "POST"
            status, took = _send(client, method, path, headers=headers, content=body)
            statuses[str(status)] += 1
            if status is None:
                resets.append(name)
            if status == 500:
                fivehundreds.append(name)
            if took > hang_s:
                slow.append(f"{name} ({took:.1f} s)")
            good, _ = _send(client, "GET", "/v1/models", headers=auth)
            keepalive_failures += good != 200
    return {
        "inputs": len(jobs),
        "statuses": dict(sorted(statuses.items())),
        "server_500": len(fivehundreds),
        "server_500_cases": fivehundreds,
        "hangs": len(slow),
        "slow_cases": slow,
        "connection_resets": len(resets),
        "reset_cases": resets,
        "keepalive_failures": keepalive_failures,
    }


def _raw(url: str, head: bytes, timeout_s: float) -> tuple[bytes, float]:
    host, port = url.removeprefix("http://").split(":")
    t0 = time.perf_counter()
    with socket.create_connection((host, int(port)), timeout=timeout_s) as sock:
        sock.sendall(head)
        try:
            data = sock.recv(4096)
        except TimeoutError:
            data = b""
    return data, time.perf_counter() - t0


def _expect(out: dict[str, Any], what: str, reply: bytes, took: float, limit_s: float,
            status: bytes) -> None:  # fmt: skip
    out["inputs"] += 1
    out["hangs"] += took > limit_s
    if not reply.startswith(b"HTTP/1.1 " + status):
        out["unexpected"].append(f"{what}: {reply[:40]!r}")


def _raw_cases(url: str, out: dict[str, Any], hang_s: float, body_timeout_s: float) -> None:
    """Stalled uploads (408) and header values an HTTP client refuses to send (401)."""
    head = _GROUND_HEAD + b"Content-Length: 500\r\n\r\n"
    for i in range(5):
        reply, took = _raw(url, head + b"{" * i, 10.0)
        _expect(out, f"stall {i}", reply, took, body_timeout_s + hang_s, b"408")
    token = TOKEN.encode()
    # Surrounding whitespace is not part of an HTTP header value (RFC 9110 OWS): accepted.
    variants = [
        (b"Bearer ", b"401"),
        (b"Bearer \xff\xfe", b"401"),
        (b"Bearer " + token + b"\x00", b"400"),  # not a legal header byte: h11 refuses it
        (b"Bearer " + token + b" ", b"200"),
    ]
    for value, status in variants:
        req = b"GET /info HTTP/1.1\r\nHost: x\r\nAuthorization: " + value + b"\r\n\r\n"
        reply, took = _raw(url, req, 10.0)
        _expect(out, f"auth {value!r}", reply, took, hang_s, status)


def _load_cases(url: str, out: dict[str, Any], hang_s: float) -> None:
    """Overload shed before the body (503), then the slot of a client that gave up."""
    body = json.dumps({"image": _tiny_png_b64(), "prompts": ["door"]})
    plain = {"Authorization": f"Bearer {TOKEN}", "Content-Type": "application/json"}
    delayed = {**plain, "X-OptiSight-Debug-Delay": "1"}
    busy = threading.Thread(
        target=lambda: httpx.post(url + "/v1/ground", content=body, headers=delayed, timeout=30)
    )
    busy.start()
    time.sleep(0.5)
    for i in range(20):  # headers only, 5 MB announced: must be shed without reading it
        reply, took = _raw(url, _GROUND_HEAD + b"Content-Length: 5000000\r\n\r\n", 10.0)
        _expect(out, f"shed {i}", reply, took, hang_s, b"503")
        if b"retry-after" not in reply.lower():
            out["unexpected"].append(f"shed {i}: no Retry-After")
    busy.join()
    with contextlib.suppress(httpx.TimeoutException):  # a client that gives up
        httpx.post(url + "/v1/ground", content=body, headers=delayed, timeout=0.5)
    time.sleep(0.5)
    after = httpx.post(url + "/v1/ground", content=body, headers=plain, timeout=30)
    out["inputs"] += 1
    out["slot_freed_after_disconnect"] = after.status_code == 200
    if after.status_code != 200:
        out["unexpected"].append(f"after disconnect: {after.status_code}")


def _edge_cases(url: str, hang_s: float, body_timeout_s: float) -> dict[str, Any]:
    """Raw-socket cases and load cases; counts inputs, hangs and unexpected answers."""
    out: dict[str, Any] = {"inputs": 0, "hangs": 0, "unexpected": []}
    _raw_cases(url, out, hang_s, body_timeout_s)
    _load_cases(url, out, hang_s)
    return out


def _tiny_png_b64() -> str:
    import base64

    from optisight.server.hostile import png_bytes

    return base64.b64encode(png_bytes(32, 24, np.random.default_rng(0))).decode()


def server_part(hang_s: float, fuzz: int) -> dict[str, Any]:
    """Start the real server on tiny models and throw everything at it."""
    from optisight.perception.server_process import ServerProcess
    from optisight.server.tiny import make_tiny

    with tempfile.TemporaryDirectory() as tmp:
        tiny = make_tiny(tmp, ["qwen3_5", "grounding-dino"])
        token_file = Path(tmp) / "token"
        token_file.write_text(TOKEN + "\n")
        args = [
            "--vlm", str(tiny["qwen3_5"]), "--served-model-name", MODEL,
            "--detector", str(tiny["grounding-dino"]), "--segmenter", "none",
            "--device", "cpu", "--threads", "1", "--token-file", str(token_file),
            "--max-new-tokens", "4", "--max-total-tokens", str(BUDGET),
            "--max-concurrency", "1", "--body-timeout-s", "1", "--debug-delay-s", "3",
        ]  # fmt: skip
        with ServerProcess(args, env=CHILD_ENV, startup_timeout_s=600) as server:
            hostile = _hostile_requests(server.url, hang_s, fuzz)
            edge = _edge_cases(server.url, hang_s, 1.0)
            alive = httpx.get(server.url + "/health", timeout=5).json() == {"status": "ok"}
    return {"hostile": hostile, "edge": edge, "server_alive_at_end": alive}


def _fuzz_replies(rng: np.random.Generator, n: int) -> list[str]:
    frags = [
        "<think>",
        "</think>",
        "<box>",
        "</box>",
        "<cmd>",
        "<action>",
        "{",
        "}",
        "[",
        "]",
        '"next_action": "',
        "```json\n",
        "```",
        "target_visible: ",
        "box: [",
        "yes",
        "(1,2),(3,4)",
        "turn left",
        "\n",
        " ",
        '"',
        "'",
        ":",
        ",",
        "\\",
    ]
    out = []
    for i in range(n):
        if i % 10 == 0:  # the worst case: one fragment repeated up to the parse limit
            frag = frags[int(rng.integers(0, len(frags)))]
            out.append(frag * (20_000 // len(frag)))
            continue
        k = int(rng.integers(1, 2000))
        out.append("".join(frags[j] for j in rng.integers(0, len(frags), k)))
    return out


def parser_part(hang_s: float, n: int) -> dict[str, Any]:
    """Time the reply parser on fuzzed replies."""
    from optisight.reasoning.parse import parse_reply

    logging.getLogger("optisight.reasoning.parse").setLevel(logging.ERROR)
    worst, hangs = 0.0, 0
    for text in _fuzz_replies(np.random.default_rng(16015), n):
        t0 = time.perf_counter()
        parse_reply(text)
        took = time.perf_counter() - t0
        worst, hangs = max(worst, took), hangs + (took > hang_s)
    return {"inputs": n, "hangs": hangs, "max_parse_s": round(worst, 4)}


def _eval_cmd(out: Path, runs: int, *extra: str) -> list[str]:
    return [sys.executable, "-m", "optisight.cli.main", "eval", "--scenario", SCENARIO,
            "--runs", str(runs), "--agent", "oracle-path", "--workers", "2", "--no-progress",
            "--no-artefacts", "--out", str(out), *extra]  # fmt: skip


def _children(pid: int) -> list[int]:
    kids = []
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        if int(fields[1]) == pid:
            kids.append(int(stat.parent.name))
    return kids


def _alive(pid: int) -> bool:
    try:
        return Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0] != "Z"
    except OSError:
        return False


def _kill_mid_run(out: Path, runs: int) -> int:
    """Start an eval, ``kill -9`` it after its first record; return workers that outlived it."""
    env = {**os.environ, **CHILD_ENV}
    proc = subprocess.Popen(_eval_cmd(out, runs), env=env, stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL)  # fmt: skip
    results = out / "results.jsonl"
    deadline = time.monotonic() + 300
    while time.monotonic() < deadline and not (results.exists() and results.read_bytes()):
        time.sleep(0.1)
    workers = _children(proc.pid)
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait()
    time.sleep(3.0)
    return sum(_alive(p) for p in workers)


def _race(out: Path, runs: int) -> tuple[bool, int]:
    """Resume, and start a second eval on the same folder; True when the second refused."""
    env = {**os.environ, **CHILD_ENV}
    first = subprocess.Popen(_eval_cmd(out, runs), env=env, stdout=subprocess.DEVNULL,
                             stderr=subprocess.DEVNULL)  # fmt: skip
    time.sleep(2.0)
    second = subprocess.run(_eval_cmd(out, runs), env=env, capture_output=True, text=True)
    first.wait(timeout=600)
    refused = second.returncode == 1 and "another evaluation is writing" in second.stderr
    return refused, first.returncode


def eval_part(runs: int) -> dict[str, Any]:
    """kill -9, a racing second writer, a torn tail; then verify the folder."""
    from optisight.evaluation.suite_runner import load_records, read_results
    from optisight.evaluation.verify import verify_out_dir

    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "eval"
        orphans = _kill_mid_run(out, runs)
        refused, first_rc = _race(out, runs)
        with (out / "results.jsonl").open("a") as fh:  # a torn write
            fh.write('{"scenario_id": "' + SCENARIO + '", "seed": 0, "categ')
        partial = out / "episodes" / SCENARIO / ".seed-09.partial-1-deadbeef"
        partial.mkdir(parents=True)
        (partial / "trace.jsonl").write_text('{"seq": 0, "type": "episode_start"}\n{"seq": 1')
        resumed = subprocess.run(_eval_cmd(out, runs), env={**os.environ, **CHILD_ENV},
                                 capture_output=True, text=True)  # fmt: skip
        report = verify_out_dir(out)
        records = read_results(out)
        keys = Counter(r.key for r in records if r.error is None)
        lost = runs - len({r.key for r in load_records(out) if r.error is None})
        duplicated = sum(n - 1 for n in keys.values())
        return {
            "inputs": 4,
            "workers_outliving_kill_9": orphans,
            "second_writer_refused": refused,
            "resume_exit_codes": [first_rc, resumed.returncode],
            "partial_swept": not partial.exists(),
            "damaged": report.damaged,
            "notes": report.notes,
            "records_lost": lost,
            "records_duplicated": duplicated,
            "records_damaged": len(report.damaged) + lost + duplicated,
        }


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    parser.add_argument("--fuzz", type=int, default=200, help="random JSON bodies")
    parser.add_argument("--parser-n", type=int, default=3000, help="fuzzed replies")
    parser.add_argument("--runs", type=int, default=4, help="episodes per eval run")
    parser.add_argument("--hang-s", type=float, default=2.0, help="slower than this: a hang")
    args = parser.parse_args(argv)
    for key, value in CHILD_ENV.items():
        os.environ.setdefault(key, value)
    t0 = time.perf_counter()
    server = server_part(args.hang_s, args.fuzz)
    parse = parser_part(args.hang_s, args.parser_n)
    evals = eval_part(args.runs)
    hostile, edge = server["hostile"], server["edge"]
    result = {
        "inputs_tried": hostile["inputs"] + edge["inputs"] + parse["inputs"] + evals["inputs"],
        "server_500": hostile["server_500"],
        "hangs": hostile["hangs"] + edge["hangs"] + parse["hangs"],
        "records_damaged": evals["records_damaged"],
        "server": server,
        "parser": parse,
        "eval": evals,
        "wall_s": round(time.perf_counter() - t0, 1),
    }
    print(json.dumps(result, indent=None if args.json else 2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
