"""The FastAPI app in process (TestClient): chat, grounding, validation and limits."""

from __future__ import annotations

import numpy as np
import pytest

pytestmark = pytest.mark.torch

RGB = np.random.default_rng(2).integers(0, 256, (60, 80, 3), dtype=np.uint8)


@pytest.fixture(scope="module")
def client(tiny_models):
    from starlette.testclient import TestClient

    from optisight.server.app import create_app
    from optisight.server.settings import ServerSettings

    settings = ServerSettings(
        vlm=str(tiny_models["qwen3_5"]),
        detector=str(tiny_models["grounding-dino"]),
        segmenter=str(tiny_models["sam"]),
        served_model_name="tiny-qwen",
        device="cpu",
        max_new_tokens=6,
    )
    with TestClient(create_app(settings)) as c:
        yield c


def _data_url(rgb: np.ndarray = RGB) -> str:
    from optisight.perception.codec import encode_image

    return "data:image/png;base64," + encode_image(rgb)


def _chat(**extra) -> dict:
    return {
        "model": "tiny-qwen",
        "messages": [
            {"role": "system", "content": "You steer a robot."},
            {
                "role": "user",
                "content": [
                    {"type": "image_url", "image_url": {"url": _data_url()}},
                    {"type": "text", "text": "Is the door visible?"},
                ],
            },
        ],
        **extra,
    }


def test_chat_completion_is_openai_shaped(client) -> None:
    r = client.post("/v1/chat/completions", json=_chat(max_tokens=5, temperature=0))
    assert r.status_code == 200, r.text
    body = r.json()
    assert body["object"] == "chat.completion" and body["model"] == "tiny-qwen"
    choice = body["choices"][0]
    assert choice["message"]["role"] == "assistant" and isinstance(
        choice["message"]["content"], str
    )
    assert choice["finish_reason"] in {"stop", "length"}
    u = body["usage"]
    assert u["total_tokens"] == u["prompt_tokens"] + u["completion_tokens"]
    assert 1 <= u["completion_tokens"] <= 5
    assert r.headers["x-optisight-validation"] == "not_requested"
    again = client.post("/v1/chat/completions", json=_chat(max_tokens=5, temperature=0)).json()
    assert again["choices"][0]["message"]["content"] == choice["message"]["content"]


def test_stop_sequences_cut_the_reply(client) -> None:
    full = client.post("/v1/chat/completions", json=_chat(max_tokens=6)).json()
    text = full["choices"][0]["message"]["content"]
    if len(text) < 3:
        pytest.skip("greedy reply too short to cut")
    cut = client.post("/v1/chat/completions", json=_chat(max_tokens=6, stop=[text[2:]])).json()
    assert cut["choices"][0]["message"]["content"] == text[:2]
    assert cut["choices"][0]["finish_reason"] == "stop"


def test_json_schema_validation_retries_once_then_flags_failure(client) -> None:
    schema = {"type": "object", "properties": {"door": {"type": "boolean"}}, "required": ["door"]}
    fmt = {"type": "json_schema", "json_schema": {"name": "reply", "schema": schema}}
    plain = client.post("/v1/chat/completions", json=_chat(max_tokens=4)).json()
    r = client.post("/v1/chat/completions", json=_chat(max_tokens=4, response_format=fmt))
    assert r.status_code == 200
    body = r.json()
    # random weights never write valid JSON: two attempts, flagged, text returned anyway
    assert r.headers["x-optisight-validation"] == "failed"
    assert body["optisight"]["validation"] == "failed" and body["optisight"]["attempts"] == 2
    assert body["optisight"]["validation_errors"]
    assert body["choices"][0]["finish_reason"] in {"stop", "length"}
    assert body["usage"]["prompt_tokens"] > 2 * plain["usage"]["prompt_tokens"] - 1
    r2 = client.post(
        "/v1/chat/completions", json=_chat(max_tokens=4, response_format={"type": "json_object"})
    )
    assert r2.json()["optisight"]["attempts"] == 2


@pytest.mark.parametrize(
    ("url", "param"),
    [
        ("https://example.com/door.png", "messages[1].content[0].image_url.url"),
        ("/home/robot/frame.png", "messages[1].content[0].image_url.url"),
        ("file:///tmp/frame.png", "messages[1].content[0].image_url.url"),
    ],
)
def test_non_data_image_urls_are_refused(client, url: str, param: str) -> None:
    body = _chat()
    body["messages"][1]["content"][0]["image_url"]["url"] = url
    r = client.post("/v1/chat/completions", json=body)
    assert r.status_code == 422
    err = r.json()["error"]
    assert err["param"] == param and "data URL" in err["message"]


@pytest.mark.parametrize(
    ("extra", "param"),
    [
        ({"stream": True}, "stream"),
        ({"n": 2}, "n"),
        ({"temperature": 5}, "temperature"),
        ({"messages": []}, "messages"),
    ],
)
def test_chat_schema_errors_name_the_field(client, extra: dict, param: str) -> None:
    r = client.post("/v1/chat/completions", json=_chat(**extra))
    assert r.status_code == 422 and r.json()["error"]["param"] == param


def test_unknown_model_and_path(client) -> None:
    r = client.post("/v1/chat/completions", json={**_chat(), "model": "gpt-4o"})
    assert r.status_code == 404 and "tiny-qwen" in r.json()["error"]["message"]
    r = client.get("/v2/nothing")
    assert r.status_code == 404 and "error" in r.json()


def test_models_health_info(client, tiny_models) -> None:
    assert [m["id"] for m in client.get("/v1/models").json()["data"]] == ["tiny-qwen"]
    health = client.get("/health").json()
    assert health == {"status": "ok"}  # no token needed, so no model ids or paths
    assert str(tiny_models["sam"]) not in client.get("/health").text
    info = client.get("/info").json()
    assert info["device"] == "cpu" and info["dtype"] == "torch.float32"
    assert {m["role"] for m in info["memory"]} == {"vlm", "detector", "segmenter"}
    assert all(m["parameter_bytes"] > 0 for m in info["memory"])
    assert info["api_version"] == "1" and info["versions"]["transformers"]


def test_http_grounder_in_process(client) -> None:
    from optisight.perception.http_client import HttpGrounder

    g = HttpGrounder(
        url="http://testserver",
        http_client=client,
        box_threshold=0.0,
        text_threshold=0.0,
        max_detections=3,
    )
    dets = g.detect_rgb(RGB, ["doorway", "chair"])
    assert 1 <= len(dets) <= 3
    for d in dets:
        assert d.mask.shape == (60, 80) and d.label in {"doorway", "chair"}
        assert 0 <= d.box_xyxy[0] <= d.box_xyxy[2] <= 80


def test_ground_rejects_corrupt_images(client) -> None:
    import base64

    bad = base64.b64encode(b"\x89PNG\r\n\x1a\n" + b"\0" * 64).decode()
    r = client.post("/v1/ground", json={"image": bad, "prompts": ["door"]})
    assert r.status_code == 422 and r.json()["error"]["param"] == "image"


def test_timeout_504_and_streamed_body_413(tiny_models) -> None:
    from starlette.testclient import TestClient

    from optisight.server.app import create_app
    from optisight.server.settings import ServerSettings

    settings = ServerSettings(
        vlm=None,
        detector=str(tiny_models["grounding-dino"]),
        segmenter=None,
        request_timeout_s=0.2,
        debug_delay_s=1.0,
        max_request_mb=0.1,
    )
    from optisight.perception.codec import encode_image

    body = {"image": encode_image(RGB), "prompts": ["door"]}
    with TestClient(create_app(settings)) as c:
        assert c.post("/v1/ground", json=body).status_code == 200  # no header: no delay
        r = c.post("/v1/ground", json=body, headers={"X-OptiSight-Debug-Delay": "1"})
        assert r.status_code == 504 and r.json()["error"]["type"] == "timeout"
        chat = c.post(
            "/v1/chat/completions",
            json={"model": "x", "messages": [{"role": "user", "content": "hi"}]},
        )
        assert chat.status_code == 404 and "--vlm none" in chat.json()["error"]["message"]
        assert c.get("/v1/models").json()["data"] == []
        chunks = iter([b"{" + b" " * 60_000, b" " * 60_000 + b"}"])  # chunked: no length
        r = c.post("/v1/ground", content=chunks, headers={"Content-Type": "application/json"})
        assert r.status_code == 413 and r.json()["error"]["type"] == "request_too_large"


def test_sam3_only_server(tiny_models) -> None:
    from starlette.testclient import TestClient

    from optisight.perception.codec import encode_image
    from optisight.server.app import create_app
    from optisight.server.settings import ServerSettings

    settings = ServerSettings(
        vlm=None, detector=None, segmenter=None, sam3=str(tiny_models["sam3"])
    )
    body = {"image": encode_image(RGB, "jpeg"), "prompts": ["door", "chair"], "box_threshold": 0.0}
    with TestClient(create_app(settings)) as c:
        out = c.post("/v1/ground", json=body).json()
    assert out["model"] == {"sam3": str(tiny_models["sam3"])} and out["detections"]
    assert all(
        d["label"] in {"door", "chair"} and d["mask"]["width"] == 80 for d in out["detections"]
    )
