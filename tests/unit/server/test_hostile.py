"""Fault injection in process: every hostile request gets a 4xx with a reason, never a 500.

Tiny random-weight Qwen3.5 + Grounding DINO serve the real app; the requests are raw bytes
from :mod:`optisight.server.hostile` plus targeted cases that name the limit they hit.
"""

from __future__ import annotations

import base64
import json

import numpy as np
import pytest

from optisight.server.hostile import (
    CHAT,
    GROUND,
    hostile_cases,
    png_bytes,
    png_header_only,
)

pytestmark = pytest.mark.torch

MODEL = "tiny-qwen"
BUDGET = 256


@pytest.fixture(scope="module")
def client(tiny_models):
    from starlette.testclient import TestClient

    from optisight.server.app import create_app
    from optisight.server.settings import ServerSettings

    settings = ServerSettings(
        vlm=str(tiny_models["qwen3_5"]),
        detector=str(tiny_models["grounding-dino"]),
        segmenter=None,
        served_model_name=MODEL,
        device="cpu",
        max_new_tokens=4,
        max_total_tokens=BUDGET,
    )
    with TestClient(create_app(settings), raise_server_exceptions=False) as c:
        yield c


def _post(client, path: str, body: object):
    raw = json.dumps(body, ensure_ascii=True).encode()
    return client.post(path, content=raw, headers={"Content-Type": "application/json"})


def _chat(text: str = "Where is the door?", image: bytes | None = None, **kw) -> dict:
    parts: list = [{"type": "text", "text": text}]
    if image is not None:
        url = "data:image/png;base64," + base64.b64encode(image).decode()
        parts.insert(0, {"type": "image_url", "image_url": {"url": url}})
    return {"model": MODEL, "messages": [{"role": "user", "content": parts}], **kw}


def _ground(image: bytes, prompts: list[str] | None = None) -> dict:
    return {"image": base64.b64encode(image).decode(), "prompts": prompts or ["door"]}


def test_every_hostile_case_is_refused_with_a_reason_and_no_500(client) -> None:
    cases = hostile_cases(np.random.default_rng(7), model=MODEL, budget_tokens=BUDGET, fuzz=30)
    assert len(cases) > 150
    statuses = {}
    for case in cases:
        r = client.post(case.path, content=case.body, headers={"Content-Type": case.content_type})
        statuses[case.name] = r.status_code
        assert r.status_code != 500, (case.name, r.text)
        if r.status_code >= 400:
            assert r.json()["error"]["message"], case.name
    refused = [n for n, s in statuses.items() if 400 <= s < 500]
    assert len(refused) > 120
    assert client.post(CHAT, json=_chat(max_tokens=2)).status_code == 200


def test_decompression_bomb_header_is_refused_before_decoding(client) -> None:
    bomb = png_header_only(20_000, 20_000)  # 400 M pixels declared in 57 bytes
    assert len(bomb) < 60
    for r in (_post(client, GROUND, _ground(bomb)), _post(client, CHAT, _chat(image=bomb))):
        assert r.status_code == 422, r.text
        assert "pixels" in r.json()["error"]["message"]


@pytest.mark.parametrize(
    ("w", "h", "needle"),
    [
        (1, 4000, "at least 8"),
        (400, 2, "at least 8"),
        (4000, 10, "aspect ratio"),
        (10, 900, "aspect ratio"),
    ],
)
def test_extreme_and_tiny_images_are_422_on_both_endpoints(
    client, w: int, h: int, needle: str
) -> None:
    image = png_bytes(w, h)
    for r in (_post(client, GROUND, _ground(image)), _post(client, CHAT, _chat(image=image))):
        assert r.status_code == 422 and needle in r.json()["error"]["message"], r.text


def test_detector_text_limit_is_422_naming_it(client) -> None:
    prompts = [" ".join(f"word{i}" for i in range(k, k + 10)) for k in (0, 10, 20, 30)]
    r = _post(client, GROUND, _ground(png_bytes(32, 24), prompts))
    assert r.status_code == 422, r.text
    err = r.json()["error"]
    assert "detector's limit of 32" in err["message"] and err["param"] == "prompts"


@pytest.mark.parametrize("text", ["\ud800", "door \udfff here"])
def test_lone_surrogates_are_422(client, text: str) -> None:
    r = _post(client, CHAT, _chat(text=text))
    assert r.status_code == 422 and "surrogate" in r.json()["error"]["message"], r.text


@pytest.mark.parametrize("seed", [2**63, 2**64 + 5, -1])
def test_out_of_range_seed_is_422(client, seed: int) -> None:
    r = _post(client, CHAT, _chat(seed=seed, temperature=0.5, max_tokens=2))
    assert r.status_code == 422 and r.json()["error"]["param"] == "seed", r.text
    ok = _post(client, CHAT, _chat(seed=2**63 - 1, temperature=0.5, max_tokens=2))
    assert ok.status_code == 200, ok.text


def test_self_referencing_schema_is_422_before_generation(client) -> None:
    fmt = {"type": "json_schema", "json_schema": {"name": "r", "schema": {"$ref": "#"}}}
    r = _post(client, CHAT, _chat(response_format=fmt))
    assert r.status_code == 422, r.text
    assert "refers to itself" in r.json()["error"]["message"]
    assert r.json()["error"]["param"].startswith("response_format")


def test_deeply_nested_body_is_422(client) -> None:
    deep = b'{"model": "m", "messages": ' + b"[" * 50_000 + b"]" * 50_000 + b"}"
    r = client.post(CHAT, content=deep, headers={"Content-Type": "application/json"})
    assert r.status_code == 422 and "levels deep" in r.json()["error"]["message"]


def test_token_budget_refuses_long_prompts_and_big_max_tokens_with_413(client) -> None:
    long_prompt = "door chair hallway " * 400
    r = _post(client, CHAT, _chat(text=long_prompt, max_tokens=2))
    assert r.status_code == 413, r.text
    msg = r.json()["error"]["message"]
    assert f"limit is {BUDGET} tokens" in msg and "--max-total-tokens" in msg
    r = _post(client, CHAT, _chat(max_tokens=BUDGET + 1))
    assert r.status_code == 413 and str(BUDGET) in r.json()["error"]["message"]
    assert _post(client, CHAT, _chat(max_tokens=2)).status_code == 200


def test_health_reveals_only_status(client, tiny_models) -> None:
    r = client.get("/health")
    assert r.json() == {"status": "ok"}
    assert str(tiny_models["qwen3_5"]) not in r.text
