"""Finding JSON objects in a model's text: strict, fenced, embedded, with slips repaired.

Used by :mod:`optisight.reasoning.parse`. Nothing here raises on any input string.
"""

from __future__ import annotations

import json
import re
from collections.abc import Iterator
from typing import Any

MAX_JSON_CANDIDATES = 8
"""At most this many balanced ``{...}`` candidates are tried in one text."""

_FENCE = re.compile(r"```[ \t]*(?:json|JSON|javascript|js)?[ \t]*\r?\n?(.*?)```", re.DOTALL)


def fenced_blocks(text: str) -> Iterator[str]:
    """The contents of fenced code blocks (```` ```json ... ``` ````), stripped."""
    for m in _FENCE.finditer(text):
        yield m.group(1).strip()


def loads_strict(text: str) -> Any:
    """``json.loads`` of text that starts like JSON; ``None`` if it does not load."""
    if not text.startswith(("{", "[")):
        return None
    try:
        return json.loads(text)
    except (ValueError, RecursionError):
        return None


_SMART_QUOTES = str.maketrans({"“": '"', "”": '"', "‘": "'", "’": "'"})
_TRAILING_COMMA = re.compile(r",\s*([}\]])")
_BARE_KEY = re.compile(r"([{,]\s*)([A-Za-z_][A-Za-z0-9_ ]{0,40}?)\s*:")
_PY_LITERAL = re.compile(r"\b(True|False|None)\b")


def loads_lenient(text: str) -> Any:
    """``json.loads``, then again after repairing the usual slips of a model."""
    obj = loads_strict(text)
    if obj is not None:
        return obj
    fixed = text.translate(_SMART_QUOTES)
    if '"' not in fixed:
        fixed = fixed.replace("'", '"')
    fixed = _PY_LITERAL.sub(lambda m: {"True": "true", "False": "false"}.get(m[1], "null"), fixed)
    fixed = _TRAILING_COMMA.sub(r"\1", fixed)
    fixed = _BARE_KEY.sub(lambda m: f'{m[1]}"{m[2].strip()}":', fixed)
    return loads_strict(fixed)


def balanced_objects(text: str, limit: int = MAX_JSON_CANDIDATES) -> Iterator[str]:
    """The first few balanced ``{...}`` substrings in order of their start, skipping braces
    inside double-quoted strings; at most ``limit`` are yielded and ``2 * limit`` starts tried.

    >>> list(balanced_objects('so { open, then {"a": {"b": 1}} and {}'))
    ['{"a": {"b": 1}}', '{"b": 1}', '{}']
    """
    start = text.find("{")
    found = tried = 0
    while start != -1 and found < limit and tried < 2 * limit:
        tried += 1
        depth, in_string, escaped = 0, False, False
        for i in range(start, len(text)):
            c = text[i]
            if in_string:
                if escaped:
                    escaped = False
                elif c == "\\":
                    escaped = True
                elif c == '"':
                    in_string = False
            elif c == '"':
                in_string = True
            elif c == "{":
                depth += 1
            elif c == "}":
                depth -= 1
                if depth == 0:
                    found += 1
                    yield text[start : i + 1]
                    break
        start = text.find("{", start + 1)
