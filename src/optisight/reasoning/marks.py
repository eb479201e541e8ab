"""Set-of-marks: the numbered candidates drawn on the reasoner's image, rendered into its
prompt, and read back from its reply.

Perception proposes candidates (:class:`~optisight.types.Mark`, built by
``optisight.perception.candidates``); the FSM passes them in
:attr:`~optisight.reasoning.base.ReasonerContext.marks`; :func:`draw_marks` draws each box with
its number on the image the ``openai`` reasoner sends; :func:`render_marks` lists them (kind and
facts) in the prompt; :func:`read_mark` reads the reply's ``mark`` field (``2``, ``"#2"``,
``"mark 2"``, ``"none"``, ``0``). Only offered ids are accepted.
"""

from __future__ import annotations

import dataclasses
import re
from collections.abc import Sequence
from typing import Any, TypeVar

import numpy as np

from optisight.reasoning.schema import NextAction
from optisight.types import Mark

_P = TypeVar("_P")

MARK_COLOURS: tuple[tuple[int, int, int], ...] = (
    (255, 32, 32),
    (32, 200, 255),
    (255, 220, 0),
    (40, 230, 70),
    (255, 64, 255),
    (255, 140, 0),
)
"""RGB colours of marks 1, 2, ... (cycled)."""

_NONE_WORDS = frozenset({"none", "null", "no", "nothing", "no mark", "n/a", "neither", "-", ""})
_MARK_VALUE = re.compile(
    r"^\s*(?:the\s+)?(?:mark(?:er)?|candidate|number|no\.|box)?\s*(?:id\s*)?[#:]?\s*(\d{1,4})\b",
    re.IGNORECASE,
)
_BARE_MARK = re.compile(
    r"^\s*(?:mark(?:er)?|candidate)?\s*#?\s*(\d{1,4})\s*[.!]?\s*$", re.IGNORECASE
)
_MAX_VALUE_CHARS = 40


def read_mark(value: Any) -> tuple[str, int | None]:
    """Read a reply's mark field.

    Returns:
        ``("id", n)`` for a mark number ``n >= 1``, ``("none", None)`` for none / 0 / null,
        ``("unreadable", None)`` otherwise.

    >>> [read_mark(v) for v in (2, "#2", "mark 2", "Mark #3.", "none", 0, None, "left")]
    ... # doctest: +NORMALIZE_WHITESPACE
    [('id', 2), ('id', 2), ('id', 2), ('id', 3), ('none', None), ('none', None),
     ('none', None), ('unreadable', None)]
    """
    if value is None or value is False:
        return "none", None
    if isinstance(value, bool):
        return "unreadable", None
    if isinstance(value, (int, float)) and not isinstance(value, bool):
        if value != value or value < 0 or int(value) != value:  # NaN, negative, fractional
            return "unreadable", None
        return ("none", None) if int(value) == 0 else ("id", int(value))
    if isinstance(value, (list, tuple)) and len(value) == 1:
        return read_mark(value[0])
    if not isinstance(value, str):
        return "unreadable", None
    text = value.strip().strip("\"'`*").strip()[:_MAX_VALUE_CHARS]
    if text.lower().rstrip(".") in _NONE_WORDS:
        return "none", None
    m = _MARK_VALUE.match(text)
    if m is None:
        return "unreadable", None
    n = int(m.group(1))
    return ("none", None) if n == 0 else ("id", n)


def read_bare_mark(text: str) -> int | None:
    """A whole reply that is only a mark number (``"2"``, ``"#2"``, ``"Mark 2."``), else None.

    >>> read_bare_mark("Mark 2."), read_bare_mark("2 doors")
    (2, None)
    """
    m = _BARE_MARK.match(text[:_MAX_VALUE_CHARS]) if len(text) <= _MAX_VALUE_CHARS else None
    return int(m.group(1)) if m is not None and int(m.group(1)) > 0 else None


def _fact_text(key: str, value: Any) -> str:
    if isinstance(value, bool):
        return f"{key}: {'yes' if value else 'no'}"
    if isinstance(value, float):
        return f"{key}: {value:.2f}"
    return f"{key}: {' '.join(str(value).split())[:40]}"


def render_marks(marks: Sequence[Mark], image_size: tuple[int, int] | None = None) -> str:
    """The ``{marks}`` prompt block: one line per mark with its kind, box and facts.

    Boxes are given normalized 0-1000 when ``image_size`` (width, height) is known.

    >>> m = Mark(2, "doorway", (10, 20, 50, 120), {"width_m": 0.9, "dead_end_seen": False})
    >>> render_marks([m], (100, 200))
    'mark 2: doorway, box [100, 100, 500, 600], dead_end_seen: no, width_m: 0.90'
    >>> render_marks([])
    'none (no candidates were marked)'
    """
    if not marks:
        return "none (no candidates were marked)"
    lines = []
    for m in marks:
        parts = [f"mark {m.id}: {m.kind.replace('_', ' ')}"]
        if image_size is not None and image_size[0] > 0 and image_size[1] > 0:
            w, h = image_size
            x0, y0, x1, y1 = m.box_xyxy
            box = [round(1000 * x0 / w), round(1000 * y0 / h), round(1000 * x1 / w)]
            box.append(round(1000 * y1 / h))
            parts.append(f"box [{', '.join(str(min(max(v, 0), 1000)) for v in box)}]")
        parts += [_fact_text(k, v) for k, v in sorted(m.facts.items())]
        lines.append(", ".join(parts))
    return "\n".join(lines)


def draw_marks(rgb: np.ndarray, marks: Sequence[Mark], line_px: int = 0) -> np.ndarray:
    """A copy of ``rgb`` with each mark's box outlined and its number drawn in a filled tag.

    Args:
        rgb: ``(H, W, 3) uint8`` image (not modified).
        marks: The marks; boxes in pixels of ``rgb``.
        line_px: Outline width in pixels; 0 picks ``max(2, W // 160)``.

    Returns:
        The marked ``(H, W, 3) uint8`` image.
    """
    from PIL import Image, ImageDraw, ImageFont

    if rgb.ndim != 3 or rgb.shape[2] != 3 or rgb.dtype != np.uint8:
        raise ValueError(f"rgb must be (H, W, 3) uint8, got {rgb.shape} {rgb.dtype}")
    image = Image.fromarray(np.ascontiguousarray(rgb))
    if not marks:
        return np.asarray(image).copy()
    h, w = rgb.shape[:2]
    width = line_px or max(2, w // 160)
    size = max(10, h // 14)
    try:
        font: Any = ImageFont.load_default(size=size)
    except TypeError:  # Pillow < 10.1 has no sized default font
        font = ImageFont.load_default()
    draw = ImageDraw.Draw(image)
    for m in marks:
        colour = MARK_COLOURS[(m.id - 1) % len(MARK_COLOURS)]
        x0, y0, x1, y1 = (float(v) for v in m.box_xyxy)
        x0, x1 = max(0.0, x0), min(w - 1.0, x1)
        y0, y1 = max(0.0, y0), min(h - 1.0, y1)
        draw.rectangle((x0, y0, x1, y1), outline=colour, width=width)
        label = str(m.id)
        tx0, ty0, tx1, ty1 = draw.textbbox((0, 0), label, font=font)
        tag_w, tag_h = tx1 - tx0 + 6, ty1 - ty0 + 6
        left = min(max(0.0, x0), w - tag_w)
        top = min(max(0.0, y0), h - tag_h)
        draw.rectangle((left, top, left + tag_w, top + tag_h), fill=colour)
        draw.text((left + 3 - tx0, top + 3 - ty0), label, fill=(0, 0, 0), font=font)
    return np.asarray(image).copy()


def check_offered_mark(parsed: _P, offered: frozenset[int], fallback: NextAction) -> _P:
    """Reject a parsed reply's mark id that was not offered: the reply becomes the fallback
    (``parse_ok=False``) with a note; with no marks offered the mark is only dropped.

    ``parsed`` is a dataclass with ``mark``, ``notes``, ``next_action`` and ``parse_ok``
    (:class:`~optisight.reasoning.parse.ParsedReply`).
    """
    mark = getattr(parsed, "mark", None)
    notes = tuple(getattr(parsed, "notes", ()))
    if mark is None or mark in offered:
        return parsed
    if not offered:
        note = f"mark {mark} ignored: no marks were offered"
        return dataclasses.replace(parsed, mark=None, notes=(*notes, note))  # type: ignore[type-var]
    ids = ", ".join(str(i) for i in sorted(offered))
    note = f"mark {mark} was not offered (offered: {ids}); using {fallback.value}"
    return dataclasses.replace(  # type: ignore[type-var]
        parsed, mark=None, next_action=fallback, parse_ok=False, notes=(*notes, note)
    )
