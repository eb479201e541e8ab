"""grounder_errors counts only the calls that reached (and failed at) the primary grounder.

The primary is a real HttpGrounder against a real loopback HTTP server that counts every
request and answers 500; the fallback is the weight-free depth-geometry grounder.
"""

from __future__ import annotations

import json
import threading
from collections.abc import Iterator
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer

import pytest

from optisight.perception.base import make_grounder
from optisight.perception.fallback import FallbackGrounder
from optisight.perception.http_client import HttpGrounder


@pytest.fixture
def failing_server() -> Iterator[tuple[str, list[str]]]:
    seen: list[str] = []

    class Handler(BaseHTTPRequestHandler):
        def log_message(self, *args: object) -> None:
            pass

        def do_POST(self) -> None:
            self.rfile.read(int(self.headers.get("Content-Length", 0)))
            seen.append(self.path)
            body = json.dumps({"error": {"message": "model failed", "type": "server_error"}})
            self.send_response(500)
            self.send_header("Content-Type", "application/json")
            self.send_header("Content-Length", str(len(body)))
            self.end_headers()
            self.wfile.write(body.encode())

    server = ThreadingHTTPServer(("127.0.0.1", 0), Handler)
    thread = threading.Thread(target=server.serve_forever, daemon=True)
    thread.start()
    yield f"http://127.0.0.1:{server.server_address[1]}", seen
    server.shutdown()
    server.server_close()


def test_cooldown_calls_are_not_counted_as_primary_errors(failing_server, synth) -> None:
    url, seen = failing_server
    primary = HttpGrounder(url=url, max_retries=0, timeout_s=5.0)
    grounder = FallbackGrounder(primary, make_grounder("depth-geometry"), cooldown_calls=5)
    obs = synth.observe(synth.doorway())
    errors = 0
    for _ in range(20):
        grounder.detect(obs, ["doorway"])
        errors += grounder.last_error is not None
    assert len(seen) == grounder.primary_calls == 5  # calls 1, 2, 8, 14, 20 reach the server
    assert errors == len(seen) == len(grounder.failures)
    assert grounder.skipped_calls == 15
