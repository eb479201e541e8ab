"""Our prompts through each family's chat template, with the tiny models' real processors."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from optisight.reasoning.base import ReasonerContext
from optisight.reasoning.chat_templates import (
    FAMILIES,
    chat_messages,
    family,
    image_token_count,
    sent_image_size,
)
from optisight.reasoning.prompts import render_prompt
from optisight.types import Mark

pytestmark = pytest.mark.torch

TINY = {"qwen3_5": "qwen3_5", "qwen2_5_vl": "qwen2_5_vl", "smolvlm": "smolvlm"}
"""Family -> tiny checkpoint that shares its processor and template format."""


@pytest.fixture(scope="module")
def tiny_dir(tmp_path_factory: pytest.TempPathFactory) -> Path:
    from optisight.server.tiny import make_tiny

    out = tmp_path_factory.mktemp("tiny-vlms")
    make_tiny(out, which=list(TINY.values()))
    return out


def _prompt():
    marks = (Mark(1, "opening", (10, 20, 60, 200)), Mark(2, "opening", (200, 30, 260, 210)))
    return render_prompt("search", ReasonerContext(marks=marks, image_size=(320, 240)))


def _processor(tiny_dir: Path, name: str, fam_name: str):
    from transformers import AutoProcessor

    proc = AutoProcessor.from_pretrained(tiny_dir / TINY[name])
    proc.chat_template = FAMILIES[fam_name].chat_template
    return proc


def _qwen_params(proc) -> dict[str, int]:
    ip = proc.image_processor
    return {
        "patch_px": ip.patch_size,
        "merge": ip.merge_size,
        "min_pixels": ip.size["shortest_edge"],
        "max_pixels": ip.size["longest_edge"],
    }


@pytest.mark.parametrize(
    ("name", "fam_name"),
    [("qwen3_5", "qwen3_5"), ("qwen3_5", "qwen3_vl"), ("qwen2_5_vl", "qwen2_5_vl")],
)
def test_qwen_families_render_chatml_with_the_counted_image_tokens(
    tiny_dir: Path, name: str, fam_name: str
) -> None:
    fam = family(fam_name)
    proc = _processor(tiny_dir, name, fam_name)
    prompt = _prompt()
    messages = chat_messages(prompt, fam)
    text = proc.apply_chat_template(messages, add_generation_prompt=True, tokenize=False)
    assert text.startswith("<|im_start|>system\n" + prompt.system + "<|im_end|>\n")
    assert "<|im_start|>user\n<|vision_start|><|image_pad|><|vision_end|>" + prompt.user in text
    tail = "<|im_start|>assistant\n" + ("<think>\n\n</think>\n\n" if fam_name == "qwen3_5" else "")
    assert text.endswith(tail)
    w, h = sent_image_size(fam, 640, 480)
    image = np.zeros((h, w, 3), dtype=np.uint8)
    inputs = proc(text=[text], images=[image], return_tensors="pt")
    pad_id = proc.tokenizer.convert_tokens_to_ids("<|image_pad|>")
    n_image = int((inputs["input_ids"][0] == pad_id).sum())
    assert n_image == image_token_count(fam, w, h, **_qwen_params(proc)) > 0
    # the processor's own grid agrees with our count of the real family at the sent size
    assert image_token_count(fam, w, h) == (140 if fam_name != "qwen2_5_vl" else 192)


def test_smolvlm_renders_its_turns_and_tiles_as_counted(tiny_dir: Path) -> None:
    fam = family("smolvlm")
    proc = _processor(tiny_dir, "smolvlm", "smolvlm")
    prompt = _prompt()
    text = proc.apply_chat_template(
        chat_messages(prompt, fam), add_generation_prompt=True, tokenize=False
    )
    assert text.startswith("<|im_start|>System: " + prompt.system + "<end_of_utterance>\n")
    assert "User:<image>" + prompt.user + "<end_of_utterance>\n" in text
    assert text.endswith("Assistant:") and text.count("<|im_start|>") == 1
    ip = proc.image_processor
    params = {
        "size_longest_edge": ip.size["longest_edge"],
        "max_image_size": ip.max_image_size["longest_edge"],
        "image_seq_len": proc.image_seq_len,
        "do_image_splitting": ip.do_image_splitting,
    }
    image_id = proc.tokenizer.convert_tokens_to_ids("<image>")
    for w, h in ((320, 240), (240, 320), (30, 20)):
        inputs = proc(
            text=[text], images=[[np.zeros((h, w, 3), dtype=np.uint8)]], return_tensors="pt"
        )
        n_image = int((inputs["input_ids"][0] == image_id).sum())
        assert n_image == image_token_count(fam, w, h, **params), (w, h)


def test_moondream_folds_the_system_prompt_into_its_question(tiny_dir: Path) -> None:
    from transformers import AutoTokenizer

    fam = family("moondream")
    tok = AutoTokenizer.from_pretrained(tiny_dir / "qwen3_5")
    prompt = _prompt()
    messages = chat_messages(prompt, fam)
    assert [m["role"] for m in messages] == ["user"]
    text = tok.apply_chat_template(
        messages, chat_template=fam.chat_template, add_generation_prompt=True, tokenize=False
    )
    assert text == f"\n\nQuestion: {prompt.system}\n\n{prompt.user}\n\nAnswer:"
    assert image_token_count(fam, *sent_image_size(fam, 640, 480)) == 729


def test_every_family_is_documented_and_unknown_names_list_the_valid_ones() -> None:
    from optisight.errors import ConfigError

    assert set(FAMILIES) == {"qwen3_5", "qwen3_vl", "qwen2_5_vl", "smolvlm", "moondream"}
    with pytest.raises(ConfigError, match="moondream, qwen2_5_vl"):
        family("llava")
