"""The linear tag search gives the regex answers; the parser survives adversarial replies.

Timing lives in ``benchmarks/robustness.py``; here the helpers are checked against the
reference regular expressions on fuzzed text built from tag fragments.
"""

from __future__ import annotations

import re

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from optisight.reasoning.parse import parse_reply
from optisight.reasoning.schema import NextAction
from optisight.reasoning.tags import first_tag, strip_tag_blocks

FRAGMENTS = [
    "<box>",
    "</box>",
    "<BOX>",
    "<cmd>",
    "</cmd>",
    "<action>",
    "</action>",
    "<think>",
    "</think>",
    "<Think>",
    "<command>",
    "</command>",
    "turn left",
    "(1,2),(3,4)",
    "yes",
    "{",
    "}",
    '"next_action": "',
    "\n",
    " ",
    "x",
    "<",
    ">",
    "/",
]
text_st = st.lists(st.sampled_from(FRAGMENTS), max_size=40).map("".join)


def _ref_first(text: str, name: str) -> tuple[int, str] | None:
    m = re.search(f"<{name}>(.*?)</{name}>", text, re.DOTALL | re.IGNORECASE)
    return None if m is None else (m.start(), m.group(1))


@settings(max_examples=400, deadline=None)
@given(text_st)
def test_tag_helpers_match_the_reference_regexes(text: str) -> None:
    for name in ("box", "cmd", "action", "command", "think"):
        assert first_tag(text, name) == _ref_first(text, name)
    ref = re.sub(r"<think>.*?</think>", " ", text, flags=re.DOTALL | re.IGNORECASE)
    assert strip_tag_blocks(text, "think") == ref


@settings(max_examples=300, deadline=None)
@given(text_st)
def test_parser_never_raises_and_returns_an_allowed_command(text: str) -> None:
    allowed = {NextAction.TURN_LEFT, NextAction.SCAN_AROUND}
    parsed = parse_reply(text, allowed=allowed, fallback_action=NextAction.SCAN_AROUND)
    assert parsed.next_action in allowed


def test_repeated_unclosed_tags_give_the_regex_answer() -> None:
    rng = np.random.default_rng(0)
    for tag in ("<box>", "<cmd>", "<action>x", "<think>", "<box>(1,2),(3,4)"):
        text = tag * 3000 + "<cmd>turn left</cmd>" * int(rng.integers(0, 2))
        for name in ("box", "cmd", "action"):
            assert first_tag(text, name) == _ref_first(text, name)
        parsed = parse_reply(text, fallback_action=NextAction.SCAN_AROUND)
        assert parsed.next_action in (NextAction.SCAN_AROUND, NextAction.TURN_LEFT)
