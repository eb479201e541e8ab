"""Latency of the perception server with tiny random-weight models: server time vs round trip.

Starts ``optisight serve`` in a child process on a free loopback port (tiny Qwen3.5 + Grounding
DINO + SAM 2 on the CPU, one torch thread), warms it up, then times ``POST /v1/ground`` and
``POST /v1/chat/completions``. Server-side time is the response's own ``timings_ms.total``
(``optisight.timings_ms.total`` for chat); round trip is measured by the client around the HTTP
call, so the difference is HTTP + JSON + base64 overhead. Tiny models make the model time small,
so this mostly measures the serving overhead.

Usage: ``python benchmarks/server_latency.py --json [--n 50] [--size 640x480]``
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import sys
import tempfile
import time
from typing import Any

import httpx
import numpy as np


def _pct(values: list[float]) -> dict[str, float]:
    a = np.asarray(values, dtype=float)
    return {
        "p50_ms": round(float(np.percentile(a, 50)), 2),
        "p95_ms": round(float(np.percentile(a, 95)), 2),
        "mean_ms": round(float(a.mean()), 2),
        "n": int(a.size),
    }


def _time_calls(client: httpx.Client, path: str, body: dict[str, Any], n: int, server_key: Any):
    rtt, server = [], []
    for _ in range(n):
        t0 = time.perf_counter()
        r = client.post(path, json=body)
        rtt.append((time.perf_counter() - t0) * 1000.0)
        r.raise_for_status()
        server.append(float(server_key(r.json())))
    return {"server": _pct(server), "round_trip": _pct(rtt)}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    parser.add_argument("--n", type=int, default=50, help="timed requests per endpoint")
    parser.add_argument("--size", default="640x480", help="image WxH in pixels")
    parser.add_argument("--image-format", choices=["png", "jpeg"], default="png")
    parser.add_argument("--max-tokens", type=int, default=16)
    args = parser.parse_args(argv)
    os.environ.setdefault("HF_HUB_OFFLINE", "1")
    os.environ.setdefault("OMP_NUM_THREADS", "1")

    from optisight.perception.codec import encode_image
    from optisight.perception.server_process import ServerProcess
    from optisight.server.tiny import make_tiny

    w, h = (int(v) for v in args.size.lower().split("x"))
    rgb = np.random.default_rng(0).integers(0, 256, (h, w, 3), dtype=np.uint8)
    image = encode_image(rgb, args.image_format)  # type: ignore[arg-type]
    mime = "png" if args.image_format == "png" else "jpeg"
    with tempfile.TemporaryDirectory() as tmp:
        tiny = make_tiny(tmp, ["qwen3_5", "grounding-dino", "sam2"])
        serve_args = [
            "--vlm",
            str(tiny["qwen3_5"]),
            "--served-model-name",
            "tiny",
            "--detector",
            str(tiny["grounding-dino"]),
            "--segmenter",
            str(tiny["sam2"]),
            "--device",
            "cpu",
            "--threads",
            "1",
            "--max-concurrency",
            "1",
        ]
        t0 = time.perf_counter()
        with ServerProcess(
            serve_args, env={"HF_HUB_OFFLINE": "1", "OMP_NUM_THREADS": "1"}, startup_timeout_s=600
        ) as server:
            startup_s = time.perf_counter() - t0
            ground = {
                "image": image,
                "prompts": ["doorway", "chair", "table"],
                "box_threshold": 0.0,
                "text_threshold": 0.0,
                "max_detections": 8,
            }
            chat = {
                "model": "tiny",
                "max_tokens": args.max_tokens,
                "temperature": 0,
                "messages": [
                    {
                        "role": "user",
                        "content": [
                            {"type": "text", "text": "Where is the door?"},
                            {
                                "type": "image_url",
                                "image_url": {"url": f"data:image/{mime};base64,{image}"},
                            },
                        ],
                    }
                ],
            }
            with httpx.Client(base_url=server.url, timeout=120.0) as client:
                for _ in range(3):  # warm-up
                    client.post("/v1/ground", json=ground).raise_for_status()
                    client.post("/v1/chat/completions", json=chat).raise_for_status()
                results = {
                    "ground": _time_calls(
                        client, "/v1/ground", ground, args.n, lambda b: b["timings_ms"]["total"]
                    ),
                    "chat": _time_calls(
                        client,
                        "/v1/chat/completions",
                        chat,
                        args.n,
                        lambda b: b["optisight"]["timings_ms"]["total"],
                    ),
                }
    out = {
        "benchmark": "server_latency",
        "models": "tiny random-weight qwen3_5 + grounding-dino + sam2 (cpu, 1 thread)",
        "image": {"width": w, "height": h, "format": args.image_format, "base64_bytes": len(image)},
        "chat_max_tokens": args.max_tokens,
        "startup_s": round(startup_s, 2),
        "results": results,
        "python": platform.python_version(),
        "cpu_count": os.cpu_count(),
    }
    if args.json:
        print(json.dumps(out, indent=2))
    else:
        for name, r in results.items():
            print(
                f"{name:6s} server p50 {r['server']['p50_ms']:8.2f} ms  p95 "
                f"{r['server']['p95_ms']:8.2f} ms | round trip p50 "
                f"{r['round_trip']['p50_ms']:8.2f} ms  p95 {r['round_trip']['p95_ms']:8.2f} ms"
            )
    return 0


if __name__ == "__main__":
    sys.exit(main())
