"""Tiny checkpoints reload with the stock Auto classes, bit-identically, and deterministically."""

from __future__ import annotations

from pathlib import Path

import pytest

pytestmark = pytest.mark.torch

AUTO_CLASS = {
    "grounding-dino": "AutoModelForZeroShotObjectDetection",
    "sam": "AutoModel",
    "sam2": "AutoModel",
    "sam3": "AutoModel",
    "qwen3_5": "AutoModelForImageTextToText",
    "qwen2_5_vl": "AutoModelForImageTextToText",
    "smolvlm": "AutoModelForImageTextToText",
}


@pytest.mark.parametrize("name", sorted(AUTO_CLASS))
def test_reload_has_no_missing_keys_and_processor_loads(name: str, tiny_models) -> None:
    import transformers

    cls = getattr(transformers, AUTO_CLASS[name])
    model, info = cls.from_pretrained(tiny_models[name], output_loading_info=True)
    assert info["missing_keys"] == [] or not info["missing_keys"]
    assert not info["unexpected_keys"]
    assert sum(p.numel() for p in model.parameters()) < 500_000
    assert transformers.AutoProcessor.from_pretrained(tiny_models[name]) is not None


def test_builders_are_seeded(tmp_path: Path, tiny_models) -> None:
    import torch
    from safetensors.torch import load_file

    from optisight.server.tiny import make_tiny

    again = make_tiny(tmp_path, ["sam"])["sam"]
    a = load_file(str(tiny_models["sam"] / "model.safetensors"))
    b = load_file(str(again / "model.safetensors"))
    assert a.keys() == b.keys() and all(torch.equal(a[k], b[k]) for k in a)


def test_unknown_name_lists_the_valid_ones(tmp_path: Path) -> None:
    pytest.importorskip("torch")
    from optisight.errors import ConfigError
    from optisight.server.tiny import make_tiny

    with pytest.raises(ConfigError, match="grounding-dino"):
        make_tiny(tmp_path, ["gpt-5"])
