"""Linear-time search for ``<tag>...</tag>`` spans in model replies.

The reply parser looks for ``<think>``, ``<box>`` and ``<cmd>`` blocks. A regular expression
``<box>(.*?)</box>`` rescans the rest of the text from every unclosed opening tag, which is
quadratic on replies that repeat an opening tag (a model stuck in a loop writes thousands).
These helpers give the same answers with each character examined a bounded number of times.
"""

from __future__ import annotations

import re
from functools import lru_cache


@lru_cache(maxsize=32)
def _tag_res(name: str) -> tuple[re.Pattern[str], re.Pattern[str]]:
    if not re.fullmatch(r"[a-z][a-z0-9_-]*", name):
        raise ValueError(f"tag names are lowercase words, got {name!r}")
    return re.compile(f"<{name}>", re.IGNORECASE), re.compile(f"</{name}>", re.IGNORECASE)


def first_tag(text: str, name: str) -> tuple[int, str] | None:
    """``(start, content)`` of the first ``<name>...</name>`` in ``text`` (case-insensitive).

    Same answer as ``re.search(f"<{name}>(.*?)</{name}>", text, re.DOTALL | re.I)``, in one
    linear pass: only the first opening tag can start a match (if no closing tag follows it,
    none follows a later one either), so repeated unclosed tags cost no rescans.

    >>> first_tag("a <box>1,2</box> <box>3</box>", "box")
    (2, '1,2')
    >>> first_tag("<box>" * 3, "box") is None
    True
    """
    opening, closing = _tag_res(name)
    start = opening.search(text)
    if start is None:
        return None
    end = closing.search(text, start.end())
    return None if end is None else (start.start(), text[start.end() : end.start()])


def strip_tag_blocks(text: str, name: str, replacement: str = " ") -> str:
    """``text`` with every ``<name>...</name>`` block replaced (non-greedy, case-insensitive).

    Same answer as ``re.sub(f"<{name}>.*?</{name}>", replacement, text, flags=re.DOTALL | re.I)``
    in linear time: each search starts where the previous block ended, and an opening tag
    without a closing tag after it ends the scan.

    >>> strip_tag_blocks("a<think>x</think>b<THINK>y</think>c<think>z", "think", "")
    'abc<think>z'
    """
    opening, closing = _tag_res(name)
    out: list[str] = []
    pos = 0
    while True:
        start = opening.search(text, pos)
        if start is None:
            break
        end = closing.search(text, start.end())
        if end is None:
            break
        out += [text[pos : start.start()], replacement]
        pos = end.end()
    out.append(text[pos:])
    return "".join(out)
