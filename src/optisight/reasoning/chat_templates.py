"""The supported VLM families: their chat format, the image size sent, and its token cost.

Each :class:`VlmFamily` holds a Jinja chat template written from the family's documented prompt
format (not copied from any checkpoint), the longest image side the ``openai`` reasoner sends
(``OpenAIReasonerConfig(family=...)`` picks it), the processor settings that size assumes, and
:func:`image_token_count` reproduces the family's image preprocessing to count the image tokens.

| family | format | image sent (longest side) | image tokens at 448x336 / sent size |
|---|---|---|---|
| ``qwen3_5`` (Qwen3.5) | ChatML, ``<|vision_start|><|image_pad|><|vision_end|>``, empty think block | 448 px | 140 (16 px patches, 2x2 merge) |
| ``qwen3_vl`` (Qwen3-VL) | ChatML, same vision tokens | 448 px | 140 (16 px patches, 2x2 merge) |
| ``qwen2_5_vl`` (Qwen2.5-VL) | ChatML, same vision tokens | 448 px | 192 (14 px patches, 2x2 merge) |
| ``smolvlm`` (SmolVLM) | ``<|im_start|>User:<image>...<end_of_utterance>`` | 512 px | 64 (one 512 px tile; server processor ``size.longest_edge=512``) |
| ``moondream`` (Moondream 2) | ``\\n\\nQuestion: ...\\n\\nAnswer:``, no system role | 378 px | 729 (one 378 px crop, 14 px patches) |

The Qwen image processor resizes to multiples of ``patch * merge`` within a pixel budget
(``smart_resize``); SmolVLM resizes the longest edge to ``size_longest_edge``, pads to whole
tiles of ``max_image_size`` and adds a global image when it splits; Moondream encodes one
378 x 378 crop when the image fits it. Templates take the Hugging Face message format
(``{"role": ..., "content": [{"type": "image"}, {"type": "text", "text": ...}]}``); render them
with ``tokenizer.apply_chat_template(messages, chat_template=family.chat_template)``.
"""  # noqa: E501

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

from optisight.errors import ConfigError
from optisight.reasoning.prompts import RenderedPrompt

_CHATML = (
    "{% for message in messages %}{{ '<|im_start|>' + message['role'] + '\\n' }}"
    "{% if message['content'] is string %}{{ message['content'] }}{% else %}"
    "{% for c in message['content'] %}{% if c['type'] == 'image' %}"
    "{{ '<|vision_start|><|image_pad|><|vision_end|>' }}"
    "{% elif c['type'] == 'text' %}{{ c['text'] }}{% endif %}{% endfor %}{% endif %}"
    "{{ '<|im_end|>\\n' }}{% endfor %}"
    "{% if add_generation_prompt %}{{ '<|im_start|>assistant\\n' }}"
)
QWEN_TEMPLATE = _CHATML + "{% endif %}"
"""ChatML with Qwen's vision tokens (Qwen2.5-VL, Qwen3-VL)."""

QWEN3_5_TEMPLATE = (
    _CHATML + "{% if not enable_thinking | default(false) %}{{ '<think>\\n\\n</think>\\n\\n' }}"
    "{% endif %}{% endif %}"
)
"""ChatML as for Qwen3-VL; with thinking off (the default here) the generation prompt carries
the empty think block the Qwen3 family documents for non-thinking answers."""

SMOLVLM_TEMPLATE = (
    "{{ '<|im_start|>' }}{% for message in messages %}{{ message['role'] | capitalize }}"
    "{% if message['content'] is string %}{{ ': ' + message['content'] }}{% else %}"
    "{% if message['content'][0]['type'] == 'image' %}{{ ':' }}{% else %}{{ ': ' }}{% endif %}"
    "{% for c in message['content'] %}{% if c['type'] == 'image' %}{{ '<image>' }}"
    "{% elif c['type'] == 'text' %}{{ c['text'] }}{% endif %}{% endfor %}{% endif %}"
    "{{ '<end_of_utterance>\\n' }}{% endfor %}"
    "{% if add_generation_prompt %}{{ 'Assistant:' }}{% endif %}"
)
"""SmolVLM's format: one ``<|im_start|>``, ``Role: text<end_of_utterance>`` turns, ``<image>``."""

MOONDREAM_TEMPLATE = (
    "{% for message in messages %}{% if message['content'] is string %}"
    "{{ '\\n\\nQuestion: ' + message['content'] }}{% else %}{{ '\\n\\nQuestion: ' }}"
    "{% for c in message['content'] %}{% if c['type'] == 'text' %}{{ c['text'] }}{% endif %}"
    "{% endfor %}{% endif %}{% endfor %}{% if add_generation_prompt %}{{ '\\n\\nAnswer:' }}"
    "{% endif %}"
)
"""Moondream 2's question/answer format; the image is encoded apart (no placeholder token)."""


@dataclass(frozen=True)
class VlmFamily:
    """One supported VLM family.

    Attributes:
        name: Registry name (``qwen3_5`` ...).
        title: In words.
        chat_template: Jinja template (Hugging Face message format).
        image_token: The placeholder token repeated per image token, or ``None`` (Moondream).
        image_max_side: Longest image side in pixels the client sends.
        supports_system: False when the system prompt must be folded into the user turn.
        processor: The image-processor settings :func:`image_token_count` assumes.
    """

    name: str
    title: str
    chat_template: str
    image_token: str | None
    image_max_side: int
    supports_system: bool = True
    processor: dict[str, Any] = field(default_factory=dict)


_QWEN3_PROC = {
    "kind": "qwen",
    "patch_px": 16,
    "merge": 2,
    "min_pixels": 65536,
    "max_pixels": 16777216,
}
FAMILIES: dict[str, VlmFamily] = {
    "qwen3_5": VlmFamily(
        "qwen3_5", "Qwen3.5", QWEN3_5_TEMPLATE, "<|image_pad|>", 448, processor=dict(_QWEN3_PROC)
    ),
    "qwen3_vl": VlmFamily(
        "qwen3_vl", "Qwen3-VL", QWEN_TEMPLATE, "<|image_pad|>", 448, processor=dict(_QWEN3_PROC)
    ),
    "qwen2_5_vl": VlmFamily(
        "qwen2_5_vl",
        "Qwen2.5-VL",
        QWEN_TEMPLATE,
        "<|image_pad|>",
        448,
        processor={
            "kind": "qwen",
            "patch_px": 14,
            "merge": 2,
            "min_pixels": 3136,
            "max_pixels": 12845056,
        },
    ),
    "smolvlm": VlmFamily(
        "smolvlm",
        "SmolVLM",
        SMOLVLM_TEMPLATE,
        "<image>",
        512,
        processor={
            "kind": "smolvlm",
            "size_longest_edge": 512,
            "max_image_size": 512,
            "image_seq_len": 64,
            "do_image_splitting": True,
        },
    ),
    "moondream": VlmFamily(
        "moondream",
        "Moondream 2",
        MOONDREAM_TEMPLATE,
        None,
        378,
        supports_system=False,
        processor={"kind": "moondream", "crop_px": 378, "patch_px": 14},
    ),
}
"""The supported families by name (see the module table)."""


def family(name: str) -> VlmFamily:
    """The family called ``name``; an unknown name lists the valid ones."""
    try:
        return FAMILIES[name]
    except KeyError:
        raise ConfigError(
            f"unknown VLM family {name!r}; choose one of: {', '.join(sorted(FAMILIES))}"
        ) from None


def chat_messages(prompt: RenderedPrompt, fam: VlmFamily) -> list[dict[str, Any]]:
    """The prompt as Hugging Face chat messages for ``fam`` (image first in the user turn)."""
    user_text = prompt.user if fam.supports_system else f"{prompt.system}\n\n{prompt.user}"
    user = {"role": "user", "content": [{"type": "image"}, {"type": "text", "text": user_text}]}
    if not fam.supports_system:
        return [user]
    return [{"role": "system", "content": [{"type": "text", "text": prompt.system}]}, user]


def sent_image_size(fam: VlmFamily, width: int, height: int) -> tuple[int, int]:
    """``(width, height)`` of the image sent: scaled down to ``fam.image_max_side``.

    >>> sent_image_size(FAMILIES["qwen3_5"], 640, 480)
    (448, 336)
    """
    scale = fam.image_max_side / max(width, height)
    if scale >= 1.0:
        return width, height
    return max(1, round(width * scale)), max(1, round(height * scale))


def qwen_resized(
    height: int, width: int, factor: int, min_pixels: int, max_pixels: int
) -> tuple[int, int]:
    """Qwen's ``smart_resize``: both sides multiples of ``factor`` within the pixel budget.

    >>> qwen_resized(120, 160, 32, 1024, 4096)
    (32, 64)
    """
    h_bar = max(factor, round(height / factor) * factor)
    w_bar = max(factor, round(width / factor) * factor)
    if h_bar * w_bar > max_pixels:
        beta = math.sqrt(height * width / max_pixels)
        h_bar = max(factor, math.floor(height / beta / factor) * factor)
        w_bar = max(factor, math.floor(width / beta / factor) * factor)
    elif h_bar * w_bar < min_pixels:
        beta = math.sqrt(min_pixels / (height * width))
        h_bar = math.ceil(height * beta / factor) * factor
        w_bar = math.ceil(width * beta / factor) * factor
    return h_bar, w_bar


def _smolvlm_tokens(width: int, height: int, p: dict[str, Any]) -> int:
    longest, tile, seq = p["size_longest_edge"], p["max_image_size"], p["image_seq_len"]
    scale = longest / max(width, height)
    w, h = round(width * scale), round(height * scale)
    w, h = w + w % 2, h + h % 2  # the processor keeps even sides
    if not p.get("do_image_splitting", True):
        return seq
    aspect = w / h
    if w >= h:
        w = math.ceil(w / tile) * tile
        h = math.ceil(int(w / aspect) / tile) * tile
    else:
        h = math.ceil(h / tile) * tile
        w = math.ceil(int(h * aspect) / tile) * tile
    if w <= tile and h <= tile:
        return seq
    return (math.ceil(h / tile) * math.ceil(w / tile) + 1) * seq


def image_token_count(fam: VlmFamily, width: int, height: int, **processor: Any) -> int:
    """Image tokens of one ``width x height`` image (as received by the processor).

    Args:
        fam: The family.
        width: Image width in pixels.
        height: Image height in pixels.
        **processor: Overrides of ``fam.processor`` (e.g. a tiny test checkpoint's settings).

    >>> image_token_count(FAMILIES["qwen3_5"], 448, 336)
    140
    >>> image_token_count(FAMILIES["qwen2_5_vl"], 448, 336)
    192
    >>> image_token_count(FAMILIES["smolvlm"], 512, 384), image_token_count(FAMILIES["moondream"], 378, 284)
    (64, 729)
    """  # noqa: E501
    p = {**fam.processor, **processor}
    if p["kind"] == "qwen":
        factor = p["patch_px"] * p["merge"]
        h, w = qwen_resized(height, width, factor, p["min_pixels"], p["max_pixels"])
        return (h // p["patch_px"]) * (w // p["patch_px"]) // (p["merge"] ** 2)
    if p["kind"] == "smolvlm":
        return _smolvlm_tokens(width, height, p)
    return (p["crop_px"] // p["patch_px"]) ** 2
