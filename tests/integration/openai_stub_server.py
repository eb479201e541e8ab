"""A scripted OpenAI-compatible chat-completions server for the reasoner's integration tests.

Run ``python openai_stub_server.py``: it binds a free 127.0.0.1 port, prints the port on the
first line of stdout and serves until killed. Each request path is
``/<scenario>-<tag>/v1/chat/completions``; the scenario picks the behaviour, the tag keeps the
per-test request log apart. ``GET /<scenario>-<tag>/log`` returns the logged requests
(headers that matter + JSON body) of that prefix.
"""

from __future__ import annotations

import json
import sys
import threading
import time
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
from typing import Any

GOOD = {
    "target_visible": True,
    "target_box": [400, 120, 620, 940],
    "next_action": "approach_target",
    "reasoning": "An open doorway is ahead.",
}
PROSE = (
    "I can see an open doorway on the right side of the room.\n"
    "Target visible: yes\nNext action: approach the door\nBox: [520, 150, 760, 900]"
)
SLOW_S = 1.0

_lock = threading.Lock()
_log: dict[str, list[dict[str, Any]]] = {}


def _completion(content: str) -> dict[str, Any]:
    return {
        "id": "chatcmpl-stub",
        "object": "chat.completion",
        "created": int(time.time()),
        "model": "stub",
        "choices": [
            {
                "index": 0,
                "message": {"role": "assistant", "content": content},
                "finish_reason": "stop",
            }
        ],
        "usage": {"prompt_tokens": 1, "completion_tokens": 1, "total_tokens": 2},
    }


class Handler(BaseHTTPRequestHandler):
    protocol_version = "HTTP/1.1"

    def log_message(self, format: str, *args: Any) -> None:
        return

    def _send(self, status: int, body: Any, content_type: str = "application/json") -> None:
        data = body if isinstance(body, bytes) else json.dumps(body).encode()
        self.send_response(status)
        self.send_header("Content-Type", content_type)
        self.send_header("Content-Length", str(len(data)))
        self.end_headers()
        self.wfile.write(data)

    def do_GET(self) -> None:
        parts = self.path.strip("/").split("/")
        if len(parts) == 2 and parts[1] == "log":
            with _lock:
                self._send(200, _log.get(parts[0], []))
        elif parts[1:] == ["v1", "models"] and parts[0].startswith("good"):
            self._send(200, {"object": "list", "data": [{"id": "stub-model-1", "object": "model"}]})
        elif parts[1:] == ["v1", "models"]:
            self._send(200, {"object": "list", "data": []})
        else:
            self._send(404, {"error": {"message": "not found"}})

    def do_POST(self) -> None:
        parts = self.path.strip("/").split("/")
        length = int(self.headers.get("Content-Length", "0"))
        raw = self.rfile.read(length)
        if parts[1:] != ["v1", "chat", "completions"]:
            self._send(404, {"error": {"message": f"no route {self.path}"}})
            return
        prefix = parts[0]
        scenario = prefix.split("-")[0]
        body = json.loads(raw)
        with _lock:
            entries = _log.setdefault(prefix, [])
            entries.append({"authorization": self.headers.get("Authorization"), "body": body})
            n = len(entries)
        self._respond(scenario, n, body)

    def _respond(self, scenario: str, n: int, body: dict[str, Any]) -> None:
        if scenario == "good":
            self._send(200, _completion(json.dumps(GOOD)))
        elif scenario == "mark":  # set-of-marks: names mark 2 of those offered
            self._send(200, _completion(json.dumps({**GOOD, "mark": "#2"})))
        elif scenario == "fenced":
            self._send(200, _completion(f"Sure.\n```json\n{json.dumps(GOOD)}\n```"))
        elif scenario == "prose":
            self._send(200, _completion(PROSE))
        elif scenario == "garbage":
            self._send(200, _completion("%% ##\x07 lorem ipsum {{{ ]]"))
        elif scenario == "parts":
            content = [{"type": "text", "text": json.dumps(GOOD)}]
            self._send(200, {"choices": [{"message": {"role": "assistant", "content": content}}]})
        elif scenario == "pixelbox":
            reply = {**GOOD, "target_box": [224, 0, 448, 336]}
            self._send(200, _completion(json.dumps(reply)))
        elif scenario == "notjson":
            self._send(200, b"<html>hello</html>", "text/html")
        elif scenario == "nochoices":
            self._send(200, {"object": "list", "data": []})
        elif scenario == "slow":
            time.sleep(SLOW_S)
            self._send(200, _completion(json.dumps(GOOD)))
        elif scenario == "flaky":
            if n <= 2:
                self._send(500, {"error": {"message": "internal error"}})
            else:
                self._send(200, _completion(json.dumps(GOOD)))
        elif scenario == "ratelimit":
            if n == 1:
                self._send(429, {"error": {"message": "slow down"}})
            else:
                self._send(200, _completion(json.dumps(GOOD)))
        elif scenario == "down":
            self._send(503, {"error": {"message": "overloaded"}})
        elif scenario == "nors":
            if "response_format" in body:
                msg = "Unsupported parameter: 'response_format' is not supported by this model"
                self._send(400, {"error": {"message": msg, "param": "response_format"}})
            else:
                self._send(200, _completion(json.dumps(GOOD)))
        elif scenario == "auth":
            if self.headers.get("Authorization") != "Bearer s3cret":
                self._send(401, {"error": {"message": "invalid api key"}})
            else:
                self._send(200, _completion(json.dumps(GOOD)))
        elif scenario == "badrequest":
            self._send(400, {"error": {"message": "messages[1].content is invalid"}})
        else:
            self._send(404, {"error": {"message": f"unknown scenario {scenario}"}})


def main() -> None:
    server = ThreadingHTTPServer(("127.0.0.1", 0), Handler)
    server.daemon_threads = True
    sys.stdout.write(f"{server.server_address[1]}\n")
    sys.stdout.flush()
    server.serve_forever()


if __name__ == "__main__":
    main()
