"""The reasoning role: reply schema, per-state prompts, tolerant parser and reasoners.

Light modules are imported here; the backends (``heuristic``, ``openai`` — which needs httpx and
pillow — and the async wrapper) load on first use of their names.
"""

from __future__ import annotations

import importlib
from typing import Any

from optisight.reasoning.base import (
    REASONERS,
    DetectionSource,
    Reasoner,
    ReasonerContext,
    make_reasoner,
    reasoner_is_oracle,
    reasoner_names,
)
from optisight.reasoning.parse import ParsedReply, parse_reply
from optisight.reasoning.prompts import RenderedPrompt, load_template, render_prompt
from optisight.reasoning.schema import (
    REASONER_API_VERSION,
    REPLY_JSON_SCHEMA,
    NextAction,
    Reply,
)

_LAZY = {
    "HeuristicReasoner": "optisight.reasoning.heuristic",
    "HeuristicReasonerConfig": "optisight.reasoning.heuristic",
    "OpenAIReasoner": "optisight.reasoning.openai_client",
    "OpenAIReasonerConfig": "optisight.reasoning.openai_client",
    "AsyncReasoner": "optisight.reasoning.async_reasoner",
    "Ticket": "optisight.reasoning.async_reasoner",
    "OracleReasoner": "optisight.reasoning.oracle",
    "OracleReasonerConfig": "optisight.reasoning.oracle",
    "RandomReasoner": "optisight.reasoning.random_reasoner",
    "draw_marks": "optisight.reasoning.marks",
    "FAMILIES": "optisight.reasoning.chat_templates",
}

__all__ = [
    "REASONERS",
    "REASONER_API_VERSION",
    "REPLY_JSON_SCHEMA",
    "DetectionSource",
    "NextAction",
    "ParsedReply",
    "Reasoner",
    "ReasonerContext",
    "RenderedPrompt",
    "Reply",
    "load_template",
    "make_reasoner",
    "parse_reply",
    "reasoner_is_oracle",
    "reasoner_names",
    "render_prompt",
    *_LAZY,
]


def __getattr__(name: str) -> Any:
    if name in _LAZY:
        return getattr(importlib.import_module(_LAZY[name]), name)
    raise AttributeError(f"module 'optisight.reasoning' has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted({*globals(), *_LAZY})
