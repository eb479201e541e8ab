"""The real app on a real uvicorn socket: keep-alive after errors, stalled bodies, load shedding
before the body is read, and work cancelled when its client goes away."""

from __future__ import annotations

import base64
import socket
import threading
import time
from collections.abc import Iterator
from contextlib import contextmanager
from typing import Any

import httpx
import pytest

from optisight.server.hostile import png_bytes, png_header_only

pytestmark = pytest.mark.torch


@contextmanager
def _serve(settings: Any) -> Iterator[tuple[str, Any]]:
    import uvicorn

    from optisight.server.app import create_app

    app = create_app(settings)
    server = uvicorn.Server(
        uvicorn.Config(app, host="127.0.0.1", port=0, log_level="warning", lifespan="on")
    )
    thread = threading.Thread(target=server.run, daemon=True)
    thread.start()
    for _ in range(600):
        if server.started:
            break
        time.sleep(0.05)
    assert server.started, "uvicorn did not start"
    port = server.servers[0].sockets[0].getsockname()[1]
    try:
        yield f"http://127.0.0.1:{port}", app
    finally:
        server.should_exit = True
        thread.join(timeout=10)


def _settings(tiny_models, **kw: Any) -> Any:
    from optisight.server.settings import ServerSettings

    base: dict[str, Any] = {
        "vlm": None,
        "detector": str(tiny_models["grounding-dino"]),
        "segmenter": None,
        "device": "cpu",
        "port": 0,
    }
    return ServerSettings(**{**base, **kw})


def _ground(image: bytes) -> dict:
    return {"image": base64.b64encode(image).decode(), "prompts": ["door"]}


def _raw_exchange(url: str, head: bytes, timeout_s: float = 20.0) -> bytes:
    """Send ``head`` and read one whole answer: the status line and headers, then as many body
    bytes as ``content-length`` says (they may arrive in separate segments)."""
    host, port = url.removeprefix("http://").split(":")
    data = b""
    with socket.create_connection((host, int(port)), timeout=timeout_s) as sock:
        sock.sendall(head)
        while b"\r\n\r\n" not in data or len(data) < _answer_length(data):
            chunk = sock.recv(65536)
            if not chunk:
                break
            data += chunk
    return data


def _answer_length(data: bytes) -> int:
    """Bytes of the whole answer once its headers are in (headers + content-length)."""
    header, _, _ = data.partition(b"\r\n\r\n")
    length = 0
    for line in header.split(b"\r\n")[1:]:
        name, _, value = line.partition(b":")
        if name.strip().lower() == b"content-length":
            length = int(value.strip())
    return len(header) + 4 + length


def test_keep_alive_connection_survives_bad_requests(tiny_models) -> None:
    with _serve(_settings(tiny_models)) as (url, _), httpx.Client(base_url=url) as client:
        ports = set()
        bad_bodies = [
            _ground(png_header_only(20_000, 20_000)),
            _ground(png_bytes(1, 4000)),
            {"image": "%%%", "prompts": ["door"]},
            {"prompts": []},
        ]
        for bad in bad_bodies:
            r = client.post("/v1/ground", json=bad)
            assert r.status_code == 422, r.text
            assert r.headers.get("connection") != "close"
            ports.add(r.extensions["network_stream"].get_extra_info("client_addr"))
            good = client.post("/v1/ground", json=_ground(png_bytes(32, 24)))
            assert good.status_code == 200, good.text
            ports.add(good.extensions["network_stream"].get_extra_info("client_addr"))
        assert len(ports) == 1  # one TCP connection carried every request


def test_stalled_body_gets_408(tiny_models) -> None:
    with _serve(_settings(tiny_models, body_timeout_s=0.5)) as (url, _):
        head = (
            b"POST /v1/ground HTTP/1.1\r\nHost: x\r\nContent-Type: application/json\r\n"
            b"Content-Length: 1000\r\n\r\n" + b'{"image": "'
        )
        reply = _raw_exchange(url, head)
    assert reply.startswith(b"HTTP/1.1 408"), reply[:200]
    assert b"stalled" in reply


def test_overload_is_shed_before_the_body_is_read(tiny_models) -> None:
    settings = _settings(tiny_models, max_concurrency=1, debug_delay_s=3.0)
    with _serve(settings) as (url, app):
        busy = threading.Thread(
            target=httpx.post,
            args=(url + "/v1/ground",),
            kwargs={
                "json": _ground(png_bytes(32, 24)),
                "headers": {"X-OptiSight-Debug-Delay": "1"},
                "timeout": 30,
            },
        )
        busy.start()
        for _ in range(200):
            if app.limiter.in_flight == 1:
                break
            time.sleep(0.02)
        assert app.limiter.in_flight == 1
        # Headers announce 5 MB, but no body byte is ever sent: the answer must not wait for it.
        head = (
            b"POST /v1/ground HTTP/1.1\r\nHost: x\r\nContent-Type: application/json\r\n"
            b"Content-Length: 5000000\r\n\r\n"
        )
        reply = _raw_exchange(url, head)
        busy.join(timeout=30)
    assert reply.startswith(b"HTTP/1.1 503"), reply[:200]
    assert b"retry-after: 1" in reply.lower()
    assert app.shed == 1


def test_work_of_a_disconnected_client_is_cancelled(tiny_models) -> None:
    settings = _settings(tiny_models, debug_delay_s=60.0, request_timeout_s=120.0)
    with _serve(settings) as (url, app):
        with pytest.raises(httpx.ReadTimeout):
            httpx.post(
                url + "/v1/ground",
                json=_ground(png_bytes(32, 24)),
                headers={"X-OptiSight-Debug-Delay": "1"},
                timeout=0.5,
            )
        for _ in range(300):
            if app.limiter.in_flight == 0:
                break
            time.sleep(0.05)
        assert app.limiter.in_flight == 0  # the 60 s job gave its slot back
        assert app.limiter.cancelled_jobs == 1
        ok = httpx.post(url + "/v1/ground", json=_ground(png_bytes(32, 24)), timeout=30)
        assert ok.status_code == 200
