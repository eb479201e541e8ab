"""Prompt handling and box post-processing for the grounding backends (numpy only)."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np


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


def nms_per_label(
    boxes: np.ndarray, scores: np.ndarray, labels: np.ndarray, iou_threshold: float
) -> np.ndarray:
    """Indices kept by greedy per-label non-maximum suppression, best score first.

    >>> b = np.array([[0, 0, 10, 10], [1, 1, 10, 10], [20, 20, 30, 30]], float)
    >>> nms_per_label(b, np.array([0.9, 0.8, 0.7]), np.array([0, 0, 0]), 0.5).tolist()
    [0, 2]
    """
    order = np.argsort(-scores, kind="stable")
    keep: list[int] = []
    area = np.clip(boxes[:, 2] - boxes[:, 0], 0, None) * np.clip(boxes[:, 3] - boxes[:, 1], 0, None)
    for i in order:
        ok = True
        for j in keep:
            if labels[j] != labels[i]:
                continue
            ix = max(0.0, min(boxes[i, 2], boxes[j, 2]) - max(boxes[i, 0], boxes[j, 0]))
            iy = max(0.0, min(boxes[i, 3], boxes[j, 3]) - max(boxes[i, 1], boxes[j, 1]))
            inter = ix * iy
            union = area[i] + area[j] - inter
            if union > 0 and inter / union > iou_threshold:
                ok = False
                break
        if ok:
            keep.append(int(i))
    return np.asarray(keep, dtype=np.int64)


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
