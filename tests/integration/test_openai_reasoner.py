"""OpenAIReasoner against a real local HTTP server process (a scripted OpenAI-compatible stub)."""

from __future__ import annotations

import base64
import io
import json
import socket
import subprocess
import sys
import uuid
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import httpx
import numpy as np
import pytest
from PIL import Image

from optisight.errors import (
    ConfigError,
    RemoteAuthError,
    RemoteProtocolError,
    RemoteTimeout,
    RemoteUnavailable,
)
from optisight.reasoning.async_reasoner import AsyncReasoner
from optisight.reasoning.base import ReasonerContext, make_reasoner
from optisight.reasoning.openai_client import OpenAIReasoner, OpenAIReasonerConfig
from optisight.reasoning.prompts import render_prompt
from optisight.reasoning.schema import REPLY_JSON_SCHEMA, NextAction
from optisight.types import CameraIntrinsics, Observation, Pose

STUB = Path(__file__).with_name("openai_stub_server.py")


def _observation(width: int = 640, height: int = 480) -> Observation:
    u = np.linspace(0, 255, width)[None, :].repeat(height, 0)
    v = np.linspace(0, 255, height)[:, None].repeat(width, 1)
    rgb = np.stack([u, v, 255 - u], axis=-1).astype(np.uint8)
    return Observation(
        rgb=rgb,
        depth_m=np.full((height, width), 2.0, np.float32),
        intrinsics=CameraIntrinsics.from_hfov(79.0, width, height),
        T_world_camera=np.eye(4),
        pose=Pose(0.0, 0.0, 0.0),
        camera_tilt_rad=0.0,
        camera_height_m=1.25,
        time_s=0.0,
        step=0,
    )


@pytest.fixture(scope="module")
def stub_url() -> Iterator[str]:
    proc = subprocess.Popen(
        [sys.executable, str(STUB)], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True
    )
    try:
        assert proc.stdout is not None
        port = int(proc.stdout.readline().strip())
        yield f"http://127.0.0.1:{port}"
    finally:
        proc.terminate()
        try:
            proc.wait(timeout=5)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait(timeout=5)


class Endpoint:
    """One scenario of the stub under a fresh prefix, with its request log."""

    def __init__(self, root: str, scenario: str) -> None:
        self.prefix = f"{root}/{scenario}-{uuid.uuid4().hex[:8]}"
        self.base_url = f"{self.prefix}/v1"

    def requests(self) -> list[dict[str, Any]]:
        return httpx.get(f"{self.prefix}/log", timeout=5.0).json()  # type: ignore[no-any-return]


def _reasoner(endpoint: Endpoint, **overrides: Any) -> OpenAIReasoner:
    cfg: dict[str, Any] = {
        "base_url": endpoint.base_url,
        "model": "stub-vlm",
        "timeout_s": 0.5,
        "max_retries": 2,
        "retry_backoff_s": 0.01,
        "api_key": "",
    }
    cfg.update(overrides)
    return OpenAIReasoner(OpenAIReasonerConfig(**cfg))


def _ask(reasoner: OpenAIReasoner, state: str = "search"):  # type: ignore[no-untyped-def]
    ctx = ReasonerContext(last_actions=("turn_right",), counters={"search_turned_deg": 90})
    return reasoner.ask(state, _observation(), ctx)


def test_good_json_and_the_request_shape(stub_url: str, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.delenv("OPTISIGHT_API_KEY", raising=False)
    monkeypatch.delenv("OPENAI_API_KEY", raising=False)
    ep = Endpoint(stub_url, "good")
    with _reasoner(ep, api_key=None) as reasoner:
        reply = _ask(reasoner)
    assert (reply.parse_ok, reply.parse_mode, reply.target_visible) == (True, "json", True)
    assert reply.target_box == (400.0, 120.0, 620.0, 940.0)
    assert reply.next_action is NextAction.APPROACH_TARGET
    assert (reply.backend, reply.used_vlm, reply.attempts, reply.error) == (
        "openai:stub-vlm",
        True,
        1,
        None,
    )
    assert reply.prompt_id == render_prompt("search").prompt_id and reply.state == "search"
    assert json.loads(reply.raw_text)["reasoning"] == "An open doorway is ahead."
    assert reply.latency_s > 0.0

    [req] = ep.requests()
    assert req["authorization"] is None
    body = req["body"]
    assert (body["model"], body["temperature"], body["seed"], body["max_tokens"]) == (
        "stub-vlm",
        0.0,
        0,
        160,
    )
    assert body["response_format"] == {
        "type": "json_schema",
        "json_schema": {"name": "optisight_reply", "schema": REPLY_JSON_SCHEMA, "strict": True},
    }
    system, user = body["messages"]
    assert system["role"] == "system" and "JSON" in system["content"]
    text_part, image_part = user["content"]
    assert text_part["type"] == "text" and "1. turn_right" in text_part["text"]
    url = image_part["image_url"]["url"]
    assert image_part["type"] == "image_url" and url.startswith("data:image/jpeg;base64,")
    image = Image.open(io.BytesIO(base64.b64decode(url.split(",", 1)[1])))
    assert (image.format, image.size) == ("JPEG", (448, 336))


@pytest.mark.parametrize(
    ("scenario", "mode", "box", "action"),
    [
        ("fenced", "fenced_json", (400.0, 120.0, 620.0, 940.0), NextAction.APPROACH_TARGET),
        ("prose", "key_value", (520.0, 150.0, 760.0, 900.0), NextAction.APPROACH_TARGET),
        ("parts", "json", (400.0, 120.0, 620.0, 940.0), NextAction.APPROACH_TARGET),
        # a pixel box in the 448x336 image the server was sent, read as pixels when told so
        ("pixelbox", "json", (500.0, 0.0, 1000.0, 1000.0), NextAction.APPROACH_TARGET),
    ],
)
def test_tolerated_reply_styles(
    stub_url: str, scenario: str, mode: str, box: tuple[float, ...], action: NextAction
) -> None:
    ep = Endpoint(stub_url, scenario)
    units = "pixels" if scenario == "pixelbox" else "auto"
    with _reasoner(ep, box_units=units) as reasoner:
        reply = _ask(reasoner)
    assert (reply.parse_ok, reply.parse_mode, reply.target_box, reply.next_action) == (
        True,
        mode,
        box,
        action,
    )
    assert len(ep.requests()) == 1


def test_model_auto_uses_the_first_served_model(stub_url: str) -> None:
    ep = Endpoint(stub_url, "good")
    with _reasoner(ep, model="auto") as reasoner:
        assert reasoner.backend == "openai:auto"
        reply = _ask(reasoner)
        assert reply.backend == "openai:stub-model-1" and reply.parse_ok
    assert ep.requests()[0]["body"]["model"] == "stub-model-1"
    empty = Endpoint(stub_url, "garbage")
    with (
        _reasoner(empty, model="auto") as reasoner,
        pytest.raises(RemoteProtocolError, match="lists no model"),
    ):
        _ask(reasoner)


def test_garbage_content_is_a_fallback_reply_not_an_error(stub_url: str) -> None:
    ep = Endpoint(stub_url, "garbage")
    with _reasoner(ep, fallback_action="turn_left") as reasoner:
        reply = _ask(reasoner)
    assert (reply.parse_ok, reply.parse_mode, reply.next_action, reply.error) == (
        False,
        "fallback",
        NextAction.TURN_LEFT,
        None,
    )
    assert reply.raw_text.startswith("%% ##") and len(ep.requests()) == 1


@pytest.mark.parametrize("scenario", ["notjson", "nochoices", "badrequest"])
def test_protocol_errors_are_not_retried(stub_url: str, scenario: str) -> None:
    ep = Endpoint(stub_url, scenario)
    with _reasoner(ep) as reasoner, pytest.raises(RemoteProtocolError):
        _ask(reasoner)
    assert len(ep.requests()) == 1


def test_slow_server_times_out_after_bounded_retries(stub_url: str) -> None:
    ep = Endpoint(stub_url, "slow")
    with (
        _reasoner(ep, timeout_s=0.3, max_retries=1) as reasoner,
        pytest.raises(RemoteTimeout, match=r"did not answer within 0\.3 s"),
    ):
        _ask(reasoner)
    assert len(ep.requests()) == 2


@pytest.mark.parametrize(("scenario", "requests"), [("flaky", 3), ("ratelimit", 2)])
def test_retryable_statuses_then_success(stub_url: str, scenario: str, requests: int) -> None:
    ep = Endpoint(stub_url, scenario)
    with _reasoner(ep, max_retries=2) as reasoner:
        reply = _ask(reasoner)
    assert reply.parse_ok and reply.attempts == requests
    assert len(ep.requests()) == requests


def test_persistent_5xx_gives_up(stub_url: str) -> None:
    ep = Endpoint(stub_url, "down")
    with _reasoner(ep, max_retries=2) as reasoner, pytest.raises(RemoteProtocolError, match="503"):
        _ask(reasoner)
    assert len(ep.requests()) == 3


def test_response_format_refusal_is_remembered(stub_url: str) -> None:
    ep = Endpoint(stub_url, "nors")
    with _reasoner(ep) as reasoner:
        first = _ask(reasoner)
        assert first.parse_ok and first.attempts == 2 and not reasoner.response_format_supported
        second = _ask(reasoner)
        assert second.parse_ok and second.attempts == 1
    log = ep.requests()
    assert ["response_format" in r["body"] for r in log] == [True, False, False]


def test_auth(stub_url: str, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.delenv("OPTISIGHT_API_KEY", raising=False)
    monkeypatch.delenv("OPENAI_API_KEY", raising=False)
    ep = Endpoint(stub_url, "auth")
    with _reasoner(ep, api_key="wrong") as reasoner, pytest.raises(RemoteAuthError, match="401"):
        _ask(reasoner)
    assert len(ep.requests()) == 1
    monkeypatch.setenv("OPTISIGHT_API_KEY", "s3cret")
    with _reasoner(ep, api_key=None) as reasoner:
        assert _ask(reasoner).parse_ok
    assert ep.requests()[-1]["authorization"] == "Bearer s3cret"


def test_unreachable_server() -> None:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    cfg = OpenAIReasonerConfig(
        base_url=f"http://127.0.0.1:{port}/v1", timeout_s=0.5, max_retries=1, retry_backoff_s=0.01
    )
    with OpenAIReasoner(cfg) as reasoner, pytest.raises(RemoteUnavailable, match="cannot reach"):
        _ask(reasoner)


def test_async_wrapper_turns_remote_errors_into_replies(stub_url: str) -> None:
    ep = Endpoint(stub_url, "auth")
    with AsyncReasoner(_reasoner(ep, api_key="wrong")) as ar:
        assert ar.submit("recover", _observation(), ReasonerContext()).accepted
        reply = ar.wait(timeout_s=10.0)
    assert reply is not None and reply.error is not None and "RemoteAuthError" in reply.error
    assert (reply.parse_ok, reply.next_action, reply.backend, reply.used_vlm) == (
        False,
        NextAction.SCAN_AROUND,
        "openai:stub-vlm",
        True,
    )


def test_config_from_env_and_registry(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("OPTISIGHT_VLM_URL", "http://127.0.0.1:9/v1/")
    monkeypatch.setenv("OPTISIGHT_VLM_MODEL", "qwen3.5-2b")
    monkeypatch.setenv("OPENAI_API_KEY", "k-openai")
    monkeypatch.delenv("OPTISIGHT_API_KEY", raising=False)
    cfg = OpenAIReasonerConfig.from_env(timeout_s=3.0, max_tokens=None)
    assert (cfg.base_url, cfg.model, cfg.timeout_s, cfg.max_tokens) == (
        "http://127.0.0.1:9/v1",
        "qwen3.5-2b",
        3.0,
        160,
    )
    assert cfg.resolved_api_key() == "k-openai" and "k-openai" not in repr(cfg)
    assert "api_key" not in cfg.to_dict() and cfg.to_dict()["api_key_set"] is True
    with pytest.raises(ConfigError, match="unknown OpenAIReasonerConfig option"):
        OpenAIReasonerConfig.from_env(temprature=0.2)
    with pytest.raises(ConfigError, match="response_format"):
        OpenAIReasonerConfig(response_format="grammar")
    reasoner = make_reasoner("openai", config=cfg)
    assert isinstance(reasoner, OpenAIReasoner) and reasoner.backend == "openai:qwen3.5-2b"
    reasoner.close()
    flat = make_reasoner("openai", base_url="http://127.0.0.1:9/v1", model="m", seed=3)
    assert isinstance(flat, OpenAIReasoner) and (flat.config.model, flat.config.seed) == ("m", 3)
    flat.close()
    over = OpenAIReasoner(cfg, timeout_s=1.5)
    assert (over.config.model, over.config.timeout_s) == ("qwen3.5-2b", 1.5)
    over.close()
    with pytest.raises(ConfigError, match="unknown OpenAIReasonerConfig option"):
        OpenAIReasoner(cfg, temprature=0.2)


def test_marks_are_drawn_on_the_sent_image_offered_in_the_schema_and_read_back(
    stub_url: str,
) -> None:
    from optisight.reasoning.marks import MARK_COLOURS
    from optisight.types import Mark

    marks = (Mark(1, "opening", (40, 60, 200, 400)), Mark(2, "doorway", (300, 50, 420, 420)))
    ep = Endpoint(stub_url, "mark")
    with _reasoner(ep, image_max_side=640) as reasoner:
        reply = reasoner.ask("search", _observation(), ReasonerContext(marks=marks))
    assert reply.parse_ok and reply.mark == 2 and reply.target_visible
    assert (reply.tokens_in, reply.tokens_out) == (1, 1)
    [req] = ep.requests()
    body = req["body"]
    schema = body["response_format"]["json_schema"]["schema"]
    assert schema["properties"]["mark"]["enum"] == [0, 1, 2, None]
    assert "mark 2: doorway" in body["messages"][1]["content"][0]["text"]
    url = body["messages"][1]["content"][1]["image_url"]["url"]
    sent = np.asarray(Image.open(io.BytesIO(base64.b64decode(url.split(",", 1)[1]))))
    # mark 2's outline (right edge, mid-height) carries its colour, within JPEG error
    assert np.abs(sent[235, 420].astype(int) - MARK_COLOURS[1]).max() < 60
    plain = _observation().rgb[235, 420].astype(int)
    assert np.abs(plain - MARK_COLOURS[1]).max() > 60


def test_a_vlm_family_sets_the_image_size_sent() -> None:
    from optisight.reasoning.chat_templates import FAMILIES

    for name, fam in FAMILIES.items():
        assert OpenAIReasonerConfig(family=name).image_max_side == fam.image_max_side
    assert OpenAIReasonerConfig(family="smolvlm", image_max_side=100).image_max_side == 512
    with pytest.raises(ConfigError, match="unknown VLM family 'llava'"):
        OpenAIReasonerConfig(family="llava")
