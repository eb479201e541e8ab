"""VLM backends: Qwen3.5, Qwen2.5-VL and SmolVLM generate through their real processors."""

from __future__ import annotations

import json

import numpy as np
import pytest

pytestmark = pytest.mark.torch


def _messages(rgb: np.ndarray) -> list[dict]:
    return [
        {"role": "system", "content": [{"type": "text", "text": "You steer a robot."}]},
        {
            "role": "user",
            "content": [
                {"type": "image", "image": rgb},
                {"type": "text", "text": "Where is the door?"},
            ],
        },
    ]


@pytest.mark.parametrize("name", ["qwen3_5", "qwen2_5_vl", "smolvlm"])
def test_generate_greedy_and_seeded(name: str, tiny_models) -> None:
    from optisight.server.models.vlm import Generation, VlmBackend, VlmConfig

    vlm = VlmBackend(VlmConfig(model=str(tiny_models[name]), device="cpu", max_image_side=64))
    rgb = np.random.default_rng(1).integers(0, 256, (120, 160, 3), dtype=np.uint8)
    first = vlm.generate(_messages(rgb), max_new_tokens=6)
    assert isinstance(first, Generation) and isinstance(first.text, str)
    assert 1 <= first.completion_tokens <= 6 and first.prompt_tokens > 6
    assert first.finish_reason in {"stop", "length"}
    assert vlm.generate(_messages(rgb), max_new_tokens=6) == first  # greedy is deterministic
    a = vlm.generate(_messages(rgb), max_new_tokens=6, temperature=1.0, seed=3)
    b = vlm.generate(_messages(rgb), max_new_tokens=6, temperature=1.0, seed=3)
    assert a == b
    assert vlm.memory()["parameters"] > 0 and vlm.kind == name


def test_image_is_shrunk_before_the_processor() -> None:
    from optisight.server.models.vlm import shrink_image

    img = shrink_image(np.zeros((300, 900, 3), np.uint8), 90)
    assert img.size == (90, 30)
    assert shrink_image(np.zeros((20, 30, 3), np.uint8), 90).size == (30, 20)


def test_moondream_needs_trust_remote_code(tmp_path) -> None:
    from optisight.errors import ConfigError
    from optisight.server.models.vlm import VlmBackend, VlmConfig

    ckpt = tmp_path / "moondream2"
    ckpt.mkdir()
    (ckpt / "config.json").write_text(
        json.dumps({"model_type": "moondream1", "auto_map": {"AutoConfig": "hf.Cfg"}})
    )
    with pytest.raises(ConfigError, match=r"--trust-remote-code.*Ollama"):
        VlmBackend(VlmConfig(model=str(ckpt), device="cpu"))


def test_unknown_model_type_without_remote_code(tmp_path) -> None:
    from optisight.errors import ConfigError
    from optisight.server.models.vlm import VlmBackend, VlmConfig

    (tmp_path / "config.json").write_text(json.dumps({"model_type": "brand_new_vlm"}))
    with pytest.raises(ConfigError, match="brand_new_vlm"):
        VlmBackend(VlmConfig(model=str(tmp_path), device="cpu"))
