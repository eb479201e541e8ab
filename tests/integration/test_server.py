"""The real perception server as a subprocess on a free loopback port, with tiny models.

One server serves the whole module. It requires a token, accepts at most 1 MiB bodies and one
model request at a time, and has the debug delay hook on (only requests carrying the header
``X-OptiSight-Debug-Delay: 1`` are delayed).
"""

from __future__ import annotations

import os
import threading
import time

import httpx
import numpy as np
import pytest

from optisight.errors import RemoteAuthError, RemoteUnavailable
from optisight.perception.codec import encode_image
from optisight.perception.http_client import HttpGrounder
from optisight.perception.server_process import ServerProcess
from optisight.server.settings import DEFAULT_DETECTOR, DEFAULT_SEGMENTER
from optisight.types import CameraIntrinsics, Observation, Pose

pytestmark = pytest.mark.torch

TOKEN = "test-token-5b1c"
AUTH = {"Authorization": f"Bearer {TOKEN}"}
RGB = np.random.default_rng(4).integers(0, 256, (72, 96, 3), dtype=np.uint8)
CHILD_ENV = {"HF_HUB_OFFLINE": "1", "OMP_NUM_THREADS": "1"}


@pytest.fixture(scope="module")
def tiny(tmp_path_factory):
    os.environ.setdefault("HF_HUB_OFFLINE", "1")
    torch = pytest.importorskip("torch")
    pytest.importorskip("transformers")
    torch.set_num_threads(1)
    from optisight.server.tiny import make_tiny

    return make_tiny(tmp_path_factory.mktemp("tiny"), ["qwen3_5", "grounding-dino", "sam2"])


def _plant_hub_cache(cache, repo_id: str, checkpoint) -> None:
    """Make ``repo_id`` resolve offline to ``checkpoint`` (the Hub cache layout)."""
    import shutil

    commit = "0" * 40
    repo = cache / ("models--" + repo_id.replace("/", "--"))
    shutil.copytree(checkpoint, repo / "snapshots" / commit)
    (repo / "refs").mkdir(parents=True)
    (repo / "refs" / "main").write_text(commit)


@pytest.fixture(scope="module")
def server(tiny, tmp_path_factory):
    # The detector and segmenter are left at their defaults (the real Hub ids), which resolve
    # offline to the tiny checkpoints planted in a private Hub cache.
    cache = tmp_path_factory.mktemp("hub")
    _plant_hub_cache(cache, DEFAULT_DETECTOR, tiny["grounding-dino"])
    _plant_hub_cache(cache, DEFAULT_SEGMENTER, tiny["sam2"])
    args = [
        "--vlm",
        str(tiny["qwen3_5"]),
        "--served-model-name",
        "tiny-qwen",
        "--device",
        "cpu",
        "--threads",
        "1",
        "--token",
        TOKEN,
        "--max-request-mb",
        "1",
        "--max-concurrency",
        "1",
        "--debug-delay-s",
        "3",
        "--max-new-tokens",
        "6",
    ]
    env = {**CHILD_ENV, "HF_HUB_CACHE": str(cache)}
    with ServerProcess(args, env=env, startup_timeout_s=300) as proc:
        yield proc
    assert not proc.running


@pytest.fixture()
def http(server):
    with httpx.Client(base_url=server.url, timeout=60.0) as client:
        yield client


def _ground_body(**kw) -> dict:
    return {
        "image": encode_image(RGB),
        "prompts": ["doorway", "chair"],
        "box_threshold": 0.0,
        "text_threshold": 0.0,
        **kw,
    }


def test_health_is_open_but_only_the_token_shows_the_models(http, tiny) -> None:
    health = http.get("/health")
    assert health.json() == {"status": "ok"} and str(tiny["qwen3_5"]) not in health.text
    body = http.get("/info", headers=AUTH).json()
    assert body["api_version"] == "1"
    assert body["models"] == {
        "vlm": str(tiny["qwen3_5"]),
        "detector": DEFAULT_DETECTOR,
        "segmenter": DEFAULT_SEGMENTER,
        "sam3": None,
    }


@pytest.mark.parametrize(
    ("method", "path"),
    [
        ("GET", "/info"),
        ("GET", "/v1/models"),
        ("POST", "/v1/ground"),
        ("POST", "/v1/chat/completions"),
    ],
)
def test_every_other_endpoint_needs_the_token(http, method: str, path: str) -> None:
    for headers in ({}, {"Authorization": "Bearer wrong"}, {"Authorization": TOKEN}):
        r = http.request(method, path, headers=headers, json={})
        assert r.status_code == 401, (headers, r.text)
        assert r.json()["error"]["type"] == "authentication_error"
        assert r.headers["www-authenticate"] == "Bearer"


def test_info_and_models(http) -> None:
    info = http.get("/info", headers=AUTH).json()
    assert info["device"] == "cpu" and info["limits"]["max_concurrency"] == 1
    assert info["limits"]["max_request_bytes"] == 1024 * 1024 and info["limits"]["auth"]
    assert sorted(m["role"] for m in info["memory"]) == ["detector", "segmenter", "vlm"]
    assert set(info["versions"]) >= {"torch", "transformers", "optisight"}
    models = http.get("/v1/models", headers=AUTH).json()
    assert models["object"] == "list" and models["data"][0]["id"] == "tiny-qwen"


def test_ground_returns_the_wire_schema(http) -> None:
    r = http.post("/v1/ground", headers=AUTH, json=_ground_body(max_detections=3))
    assert r.status_code == 200, r.text
    body = r.json()
    assert body["api_version"] == "1" and body["image_size"] == {"width": 96, "height": 72}
    assert 1 <= len(body["detections"]) <= 3
    for det in body["detections"]:
        assert det["label"] in {"doorway", "chair"}
        assert det["mask"]["height"] == 72 and sum(det["mask"]["counts"]) == 72 * 96
    assert body["timings_ms"]["total"] >= body["timings_ms"]["detector"] > 0
    boxes_only = http.post("/v1/ground", headers=AUTH, json=_ground_body(return_masks=False))
    assert all(d["mask"] is None for d in boxes_only.json()["detections"])


def test_oversized_body_gets_413(http) -> None:
    big = np.random.default_rng(0).integers(0, 256, (700, 700, 3), dtype=np.uint8)
    body = _ground_body(image=encode_image(big))
    r = http.post("/v1/ground", headers=AUTH, json=body)
    assert r.status_code == 413
    assert "--max-request-mb" in r.json()["error"]["message"]
    assert http.get("/health").status_code == 200  # the server is still up


@pytest.mark.parametrize(
    ("change", "param"),
    [
        ({"prompts": []}, "prompts"),
        ({"box_threshold": 2}, "box_threshold"),
        ({"image": "frames/0001.png"}, "image"),
        ({"api_version": "9"}, "api_version"),
    ],
)
def test_schema_errors_are_422_naming_the_field(http, change: dict, param: str) -> None:
    r = http.post("/v1/ground", headers=AUTH, json=_ground_body(**change))
    assert r.status_code == 422
    err = r.json()["error"]
    assert err["param"] == param and err["message"].startswith(param)


def test_chat_completion_is_openai_shaped(http) -> None:
    from optisight.perception.codec import encode_image as enc

    url = "data:image/jpeg;base64," + enc(RGB, "jpeg")
    r = http.post(
        "/v1/chat/completions",
        headers=AUTH,
        json={
            "model": "tiny-qwen",
            "temperature": 0,
            "max_tokens": 5,
            "seed": 1,
            "messages": [
                {
                    "role": "user",
                    "content": [
                        {"type": "text", "text": "Where is the door?"},
                        {"type": "image_url", "image_url": {"url": url, "detail": "low"}},
                    ],
                }
            ],
        },
    )
    assert r.status_code == 200, r.text
    body = r.json()
    assert body["id"].startswith("chatcmpl-") and body["object"] == "chat.completion"
    assert body["choices"][0]["message"]["role"] == "assistant"
    assert isinstance(body["choices"][0]["message"]["content"], str)
    assert body["usage"]["completion_tokens"] <= 5


def test_http_grounder_against_the_server(server) -> None:
    obs = Observation(
        rgb=RGB,
        depth_m=np.ones((72, 96), np.float32),
        intrinsics=CameraIntrinsics.from_hfov(90.0, 96, 72),
        T_world_camera=np.eye(4),
        pose=Pose(0, 0, 0),
        camera_tilt_rad=0.0,
        camera_height_m=1.2,
        time_s=0.0,
        step=0,
    )
    with HttpGrounder(
        url=server.url, api_key=TOKEN, box_threshold=0.0, text_threshold=0.0, image_format="jpeg"
    ) as g:
        dets = g.detect(obs, ["doorway", "open door"])
        assert dets and all(d.mask.shape == (72, 96) and d.source == "remote" for d in dets)
        assert g.health()["status"] == "ok" and g.info()["api_version"] == "1"
    with pytest.raises(RemoteAuthError), HttpGrounder(url=server.url, api_key="nope") as bad:
        bad.detect(obs, ["doorway"])


def test_concurrency_limit_gives_503_without_queueing(http, server) -> None:
    results: dict[str, httpx.Response] = {}

    def slow() -> None:
        with httpx.Client(base_url=server.url, timeout=60.0) as c:
            results["slow"] = c.post(
                "/v1/ground", json=_ground_body(), headers={**AUTH, "X-OptiSight-Debug-Delay": "1"}
            )

    thread = threading.Thread(target=slow)
    thread.start()
    deadline = time.monotonic() + 30.0
    while http.get("/info", headers=AUTH).json()["in_flight"] < 1:
        assert time.monotonic() < deadline, "the delayed request never started"
        time.sleep(0.05)
    busy = http.post("/v1/ground", headers=AUTH, json=_ground_body())
    thread.join(timeout=60.0)
    assert busy.status_code == 503 and busy.headers["retry-after"] == "1"
    assert busy.json()["error"]["type"] == "overloaded"
    assert results["slow"].status_code == 200


def test_openai_reasoner_client_talks_to_the_server(server) -> None:
    client = pytest.importorskip("optisight.reasoning.openai_client")
    from optisight.reasoning.base import ReasonerContext

    obs = Observation(
        rgb=RGB,
        depth_m=np.ones((72, 96), np.float32),
        intrinsics=CameraIntrinsics.from_hfov(90.0, 96, 72),
        T_world_camera=np.eye(4),
        pose=Pose(0, 0, 0),
        camera_tilt_rad=0.0,
        camera_height_m=1.2,
        time_s=0.0,
        step=0,
    )
    cfg = client.OpenAIReasonerConfig(base_url=server.url + "/v1", api_key=TOKEN, max_tokens=6)
    with client.OpenAIReasoner(cfg) as reasoner:
        reply = reasoner.ask("search", obs, ReasonerContext())
    # The server answered (no error, at least one HTTP attempt) through the VLM path ...
    assert reply.used_vlm and reply.error is None and reply.attempts >= 1
    assert reply.state == "search" and reply.backend and isinstance(reply.raw_text, str)
    # ... and random weights produce text the parser rejects or accepts, never both ways.
    if not reply.parse_ok:
        assert reply.next_action is cfg.fallback_action


def test_startup_errors_surface_with_the_log() -> None:
    with pytest.raises(RemoteUnavailable, match=r"(?s)exited with code 2.*without --token"):
        ServerProcess(["--vlm", "none"], host="0.0.0.0", startup_timeout_s=60).start()
