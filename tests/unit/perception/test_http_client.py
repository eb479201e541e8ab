"""HttpGrounder error mapping and retries against a real scripted HTTP server on loopback.

The server below is a real ``http.server`` that answers each request from a script, so the
client's transport, retry and error-mapping code runs unchanged. The grounder against the real
perception server is tested in ``tests/integration/test_server.py``.
"""

from __future__ import annotations

import json
import threading
import time
from collections.abc import Iterator
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer

import numpy as np
import pytest

from optisight.errors import (
    ConfigError,
    RemoteAuthError,
    RemoteProtocolError,
    RemoteTimeout,
    RemoteUnavailable,
)
from optisight.perception.base import Grounder
from optisight.perception.http_client import HttpGrounder, HttpGrounderConfig
from optisight.perception.server_process import free_port
from optisight.perception.wire import WireMask

RGB = np.zeros((6, 8, 3), np.uint8)


def _ok_body(version: str = "1", h: int = 6, w: int = 8) -> dict:
    mask = np.zeros((h, w), bool)
    mask[1:3, 2:5] = True
    return {
        "api_version": version,
        "detections": [
            {
                "label": "doorway",
                "score": 0.9,
                "box_xyxy": [2, 1, 5, 3],
                "mask": WireMask.from_array(mask).model_dump(),
            }
        ],
        "image_size": {"width": w, "height": h},
        "timings_ms": {"total": 1.0},
        "model": {"detector": "x"},
    }


class _Script:
    """Responses to give, in order (the last one repeats), plus a log of requests."""

    def __init__(self) -> None:
        self.responses: list[tuple[int, bytes, dict[str, str], float]] = []
        self.requests: list[dict] = []

    def set(self, *responses: tuple) -> None:
        self.responses = [
            (
                r[0],
                r[1] if isinstance(r[1], bytes) else json.dumps(r[1]).encode(),
                r[2] if len(r) > 2 else {},
                r[3] if len(r) > 3 else 0.0,
            )
            for r in responses
        ]
        self.requests.clear()


@pytest.fixture(scope="module")
def scripted() -> Iterator[tuple[str, _Script]]:
    script = _Script()

    class Handler(BaseHTTPRequestHandler):
        def log_message(self, *args: object) -> None:
            pass

        def do_POST(self) -> None:
            n = int(self.headers.get("Content-Length", "0"))
            body = json.loads(self.rfile.read(n) or b"{}")
            script.requests.append({"auth": self.headers.get("Authorization"), "body": body})
            idx = min(len(script.requests), len(script.responses)) - 1
            status, data, headers, delay = script.responses[idx]
            if delay:
                time.sleep(delay)
            self.send_response(status)
            self.send_header("Content-Type", "application/json")
            self.send_header("Content-Length", str(len(data)))
            for k, v in headers.items():
                self.send_header(k, v)
            self.end_headers()
            self.wfile.write(data)

    server = ThreadingHTTPServer(("127.0.0.1", 0), Handler)
    thread = threading.Thread(target=server.serve_forever, daemon=True)
    thread.start()
    yield f"http://127.0.0.1:{server.server_address[1]}", script
    server.shutdown()
    server.server_close()


def _grounder(url: str, **kw: object) -> HttpGrounder:
    return HttpGrounder(url=url, backoff_s=0.01, timeout_s=5.0, **kw)


def test_success_decodes_detections_and_sends_the_wire_request(scripted) -> None:
    url, script = scripted
    script.set((200, _ok_body()))
    with _grounder(url, api_key="s3cret") as g:
        assert isinstance(g, Grounder) and g.name == "remote" and not g.is_oracle
        dets = g.detect_rgb(RGB, ["doorway", "chair"])
    assert [d.label for d in dets] == ["doorway"]
    assert dets[0].mask.shape == (6, 8) and dets[0].mask.sum() == 6
    sent = script.requests[0]
    assert sent["auth"] == "Bearer s3cret"
    assert sent["body"]["prompts"] == ["doorway", "chair"] and sent["body"]["api_version"] == "1"
    assert not sent["body"]["image"].startswith(("data:", "/"))


def test_api_key_is_read_from_the_environment(scripted, monkeypatch) -> None:
    url, script = scripted
    monkeypatch.setenv("OPTISIGHT_API_KEY", "from-env")
    script.set((200, _ok_body()))
    _grounder(url).detect_rgb(RGB, ["doorway"])
    assert script.requests[0]["auth"] == "Bearer from-env"
    assert "from-env" not in repr(HttpGrounderConfig(api_key="from-env"))


def test_retries_5xx_and_429_then_succeeds(scripted) -> None:
    url, script = scripted
    busy = {"error": {"message": "busy"}}
    script.set((503, busy, {"Retry-After": "0"}), (429, busy), (200, _ok_body()))
    assert len(_grounder(url, max_retries=2).detect_rgb(RGB, ["doorway"])) == 1
    assert len(script.requests) == 3


@pytest.mark.parametrize(
    ("status", "error", "needle"),
    [
        (503, RemoteUnavailable, "busy"),
        (504, RemoteTimeout, "ran out of time"),
        (401, RemoteAuthError, "api_key"),
        (403, RemoteAuthError, "HTTP 403"),
        (422, RemoteProtocolError, "prompts: bad"),
        (500, RemoteProtocolError, "HTTP 500"),
    ],
)
def test_status_codes_map_to_errors(scripted, status, error, needle) -> None:
    url, script = scripted
    script.set((status, {"error": {"message": "prompts: bad" if status == 422 else "busy"}}))
    with pytest.raises(error, match=needle):
        _grounder(url, max_retries=1).detect_rgb(RGB, ["doorway"])
    retried = status in (503, 504)
    assert len(script.requests) == (2 if retried else 1)


@pytest.mark.parametrize(
    ("body", "needle"),
    [
        (b"<html>oops</html>", "not JSON"),
        (_ok_body(version="2"), "api_version '2'"),
        ({"api_version": "1", "detections": "nope"}, "malformed"),
        (_ok_body(h=5), "5 image but"),
        ([1, 2], "JSON object"),
    ],
)
def test_garbage_answers_raise_protocol_errors(scripted, body, needle) -> None:
    url, script = scripted
    script.set((200, body))
    with pytest.raises(RemoteProtocolError, match=needle):
        _grounder(url).detect_rgb(RGB, ["doorway"])


def test_read_timeout_raises_remote_timeout(scripted) -> None:
    url, script = scripted
    script.set((200, _ok_body(), {}, 1.5))
    with pytest.raises(RemoteTimeout, match="timeout_s"):
        HttpGrounder(url=url, timeout_s=0.2, max_retries=0).detect_rgb(RGB, ["doorway"])


def test_connection_refused_raises_remote_unavailable() -> None:
    url = f"http://127.0.0.1:{free_port()}"
    with pytest.raises(RemoteUnavailable, match="cannot reach"):
        HttpGrounder(url=url, max_retries=1, backoff_s=0.01).detect_rgb(RGB, ["doorway"])


def test_bad_config_and_prompts_raise_config_errors() -> None:
    with pytest.raises(ConfigError, match="http"):
        HttpGrounderConfig(url="127.0.0.1:8000")
    with pytest.raises(ConfigError, match="image_format"):
        HttpGrounderConfig(image_format="gif")
    with pytest.raises(ConfigError, match="prompts"):
        HttpGrounder(url="http://127.0.0.1:1").detect_rgb(RGB, [])
