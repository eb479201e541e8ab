"""Prompt handling for the grounding backends (no torch)."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any


def clean_prompts(prompts: Sequence[str]) -> list[str]:
    """Strip, drop ``.`` (the label separator), collapse spaces and de-duplicate, in order.

    >>> clean_prompts([" door. frame ", "chair", "chair", "Chair"])
    ['door frame', 'chair', 'Chair']
    """
    out: list[str] = []
    for p in prompts:
        c = " ".join(p.replace(".", " ").split())
        if c and c not in out:
            out.append(c)
    return out


def prompt_spans(input_ids: list[int], tokenizer: Any, n_prompts: int) -> list[list[int]]:
    """Token positions of each prompt in ``"p1. p2. ..."``, split at the ``.`` token."""
    special = {tokenizer.cls_token_id, tokenizer.sep_token_id, tokenizer.pad_token_id}
    period = tokenizer.convert_tokens_to_ids(".")
    spans: list[list[int]] = [[] for _ in range(n_prompts)]
    k = 0
    for pos, tid in enumerate(input_ids):
        if tid in special:
            continue
        if tid == period:
            k += 1
            continue
        if k < n_prompts:
            spans[k].append(pos)
    return spans
