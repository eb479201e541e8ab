"""A tolerant parser from a model's reply text to the reply fields.

Modes, tried in order (the first that understands the text wins):

1. ``json`` — the whole text is a JSON object;
2. ``fenced_json`` — a fenced code block (```` ```json ... ``` ````) holds a JSON object;
3. ``embedded_json`` — the first balanced ``{...}`` in the prose that loads as an object
   (common slips repaired: single quotes, Python literals, trailing commas, bare keys);
4. ``key_value`` — ``key: value`` fields (``target_visible: yes``, ``next_action: turn left``,
   ``box: [..]``), ``<box>(x1,y1),(x2,y2)</box>`` and ``<cmd>...</cmd>`` tags;
5. ``yes_no`` — a short bare answer (``"Yes."``, ``"No, turn left."``, ``"Done."``);
6. ``fallback`` — nothing understood: ``parse_ok=False`` and the caller's fallback action.

Field names, yes/no words and command synonyms are in :mod:`optisight.reasoning.vocabulary`.
A command outside ``allowed`` is replaced by the fallback (``parse_ok=False``). Set-of-marks:
the ``mark`` field (``2``, ``"#2"``, ``"mark 2"``, ``"none"``/``0``; see
:func:`~optisight.reasoning.marks.read_mark`) is accepted only for an id in ``marks`` (the ids
offered); another id makes the reply a fallback (``parse_ok=False``, with a note). When marks
are offered, a reply that is only a number (``"2"``) is read as that mark. Text is only ever
mapped onto :class:`~optisight.reasoning.schema.NextAction`; it is never executed. The parser
never raises on any input string.
"""

from __future__ import annotations

import logging
import re
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from typing import Any

from optisight.reasoning import vocabulary as vocab
from optisight.reasoning.json_extract import (
    balanced_objects,
    fenced_blocks,
    loads_lenient,
    loads_strict,
)
from optisight.reasoning.marks import check_offered_mark, read_bare_mark, read_mark
from optisight.reasoning.schema import (
    BOX_UNITS,
    NextAction,
    Reply,
    clean_phrase,
    clean_reasoning,
    normalize_box,
)
from optisight.reasoning.tags import first_tag, strip_tag_blocks

log = logging.getLogger(__name__)

MAX_PARSE_CHARS = 20_000
"""Only the first this-many characters of a reply are read."""

BARE_ANSWER_MAX_WORDS = 16
"""A reply longer than this (in words) is prose, not a bare yes/no answer."""

_NUMBER = re.compile(r"-?\d+(?:\.\d+)?(?:[eE][-+]?\d+)?")
_CMD_TAGS = ("cmd", "command", "action")
_KEY_ALTERNATION = "|".join(
    re.escape(k).replace("_", "[ _-]?") for k in sorted(vocab.ALL_KEYS, key=len, reverse=True)
)
_FIELD = re.compile(
    r"(?:^|(?<=[\s,;{(*\"'`]))[*_\"'`]{0,2}("
    + _KEY_ALTERNATION
    + r")[*_\"'`]{0,2}[ \t]*[:=][ \t]*",
    re.IGNORECASE | re.MULTILINE,
)


@dataclass(frozen=True)
class ParsedReply:
    """The reply fields read from one text.

    Attributes:
        target_visible: Whether the target is visible.
        target_box: Normalized 0-1000 xyxy box, or ``None``.
        next_action: The command (the fallback when ``parse_ok`` is False).
        reasoning: One line, at most 200 characters.
        parse_ok: True if the text was understood and its command is allowed.
        parse_mode: The mode that understood it, or ``fallback``.
        notes: What had to be inferred, repaired or ignored.
        mark: The chosen offered mark id, or ``None``.
        target_phrase: A phrase naming an unmarked target, or ``None``.
    """

    target_visible: bool
    target_box: tuple[float, float, float, float] | None
    next_action: NextAction
    reasoning: str
    parse_ok: bool
    parse_mode: str
    notes: tuple[str, ...] = ()
    mark: int | None = None
    target_phrase: str | None = None

    def to_reply(self, **fields: Any) -> Reply:
        """A :class:`Reply` with these fields plus ``fields`` (``raw_text``, ``backend`` ...)."""
        return Reply(
            target_visible=self.target_visible,
            target_box=self.target_box,
            next_action=self.next_action,
            reasoning=self.reasoning,
            parse_ok=self.parse_ok,
            parse_mode=self.parse_mode,
            parse_notes=self.notes,
            mark=self.mark,
            target_phrase=self.target_phrase,
            **fields,
        )


@dataclass
class _Fields:
    visible: bool | None = None
    box: tuple[float, float, float, float] | None = None
    action: NextAction | None = None
    reasoning: str = ""
    box_given: bool = False
    action_given: bool = False
    mark_given: bool = False
    mark_value: Any = None
    phrase: str | None = None

    @property
    def understood(self) -> bool:
        return (
            self.visible is not None
            or self.action is not None
            or self.box is not None
            or self.mark_given
        )


def parse_reply(
    text: Any,
    *,
    allowed: Iterable[NextAction | str] = NextAction,
    fallback_action: NextAction | str = NextAction.SCAN_AROUND,
    image_size: tuple[int, int] | None = None,
    box_units: str = "auto",
    marks: Iterable[int] = (),
) -> ParsedReply:
    """Read the reply fields from a model's text; never raises on any input string.

    Args:
        text: The model's reply (``None`` and non-strings are read as empty / ``str()``).
        allowed: The commands allowed in this state; another command becomes the fallback.
        fallback_action: The defined command used when the text is not understood.
        image_size: ``(width, height)`` of the image the model saw; needed to accept pixel boxes.
        box_units: How box numbers are read: ``auto``, ``norm1000``, ``fraction`` or
            ``pixels`` (see :func:`~optisight.reasoning.schema.normalize_box`).
        marks: The ids of the marks offered (set-of-marks); empty when none were drawn.

    Returns:
        The parsed fields.

    Raises:
        ValueError: Only for a bad ``fallback_action``, ``allowed`` or ``box_units`` (a caller
            bug), never for the text.

    >>> parse_reply('{"target_visible": false, "next_action": "turn_left", "reasoning": "x"}')
    ... # doctest: +NORMALIZE_WHITESPACE
    ParsedReply(target_visible=False, target_box=None, next_action=<NextAction.TURN_LEFT:
    'turn_left'>, reasoning='x', parse_ok=True, parse_mode='json', notes=())
    """
    fallback = NextAction.coerce(fallback_action)
    allowed_set = frozenset(NextAction.coerce(a) for a in allowed)
    if box_units not in BOX_UNITS:
        raise ValueError(f"box_units must be one of {', '.join(BOX_UNITS)}, got {box_units!r}")
    boxes = _BoxReader(image_size, box_units)
    offered = frozenset(int(m) for m in marks)
    try:
        parsed = _parse(text, allowed_set, fallback, boxes, offered)
        return check_offered_mark(parsed, offered, fallback)
    except Exception as exc:  # the last line of defence: parsing must never crash the loop
        log.warning("reply parser failed on its input (%s); using the fallback", exc)
        return _fallback(fallback, f"parser error: {type(exc).__name__}")


def _fallback(fallback: NextAction, note: str) -> ParsedReply:
    return ParsedReply(
        target_visible=False,
        target_box=None,
        next_action=fallback,
        reasoning="",
        parse_ok=False,
        parse_mode="fallback",
        notes=(note,),
    )


def _prepare(text: Any) -> str:
    if text is None:
        return ""
    if isinstance(text, bytes):
        text = text.decode("utf-8", errors="replace")
    t = str(text)[:MAX_PARSE_CHARS]
    t = strip_tag_blocks(t, "think")
    if "</think>" in t.lower():  # an opening tag the server swallowed
        t = t[t.lower().rfind("</think>") + len("</think>") :]
    return t.strip()


@dataclass(frozen=True)
class _BoxReader:
    image_size: tuple[int, int] | None
    units: str

    def __call__(self, values: Any) -> tuple[float, float, float, float] | None:
        return normalize_box(values, image_size=self.image_size, units=self.units)


def _parse(
    text: Any,
    allowed: frozenset[NextAction],
    fallback: NextAction,
    boxes: _BoxReader,
    offered: frozenset[int] = frozenset(),
) -> ParsedReply:
    t = _prepare(text)
    if not t:
        return _fallback(fallback, "empty reply")
    obj = loads_strict(t)
    if isinstance(obj, list) and obj and isinstance(obj[0], dict):
        obj = obj[0]
    if isinstance(obj, dict):
        fields = _from_mapping(obj, boxes)
        if fields is not None:
            return _finish(fields, "json", allowed, fallback)
    for block in fenced_blocks(t):
        obj = loads_lenient(block)
        if isinstance(obj, dict):
            fields = _from_mapping(obj, boxes)
            if fields is not None:
                return _finish(fields, "fenced_json", allowed, fallback)
    for candidate in balanced_objects(t):
        obj = loads_lenient(candidate)
        if isinstance(obj, dict):
            fields = _from_mapping(obj, boxes)
            if fields is not None:
                return _finish(fields, "embedded_json", allowed, fallback)
    fields = _from_key_values(t, boxes)
    if fields is not None:
        return _finish(fields, "key_value", allowed, fallback)
    bare_mark = read_bare_mark(t) if offered else None
    if bare_mark is not None:
        fields = _Fields(mark_given=True, mark_value=bare_mark)
        return _finish(fields, "yes_no", allowed, fallback)
    fields = _from_bare(t)
    if fields is not None:
        return _finish(fields, "yes_no", allowed, fallback)
    return _fallback(fallback, "reply not understood")


def _finish(
    f: _Fields, mode: str, allowed: frozenset[NextAction], fallback: NextAction
) -> ParsedReply:
    notes: list[str] = []
    if f.box_given and f.box is None:
        notes.append("box unusable (not 4 numbers in 0-1000 / 0-1, or pixels without image size)")
    status, mark = read_mark(f.mark_value) if f.mark_given else ("none", None)
    if status == "unreadable":
        notes.append(f"mark unreadable: {str(f.mark_value)[:40]!r}; ignored")
    visible = f.visible
    if visible is None:
        visible = f.box is not None or mark is not None or f.action is NextAction.APPROACH_TARGET
        notes.append(f"target_visible missing; inferred {str(visible).lower()}")
    if not visible and mark is not None:
        mark = None
        notes.append("mark dropped: target reported not visible")
    box = f.box
    if not visible and box is not None:
        box = None
        notes.append("box dropped: target reported not visible")
    action = f.action
    parse_ok = True
    if action is None:
        action = NextAction.APPROACH_TARGET if visible else fallback
        what = "unknown" if f.action_given else "missing"
        notes.append(f"next_action {what}; derived {action.value} from target_visible")
    if action not in allowed:
        notes.append(f"next_action {action.value} not allowed here; using {fallback.value}")
        action = fallback
        parse_ok = False
    return ParsedReply(
        target_visible=visible,
        target_box=box,
        next_action=action,
        reasoning=clean_reasoning(f.reasoning),
        parse_ok=parse_ok,
        parse_mode=mode,
        notes=tuple(notes),
        mark=mark,
        target_phrase=f.phrase if visible else None,
    )


def _first(d: Mapping[str, Any], keys: tuple[str, ...]) -> tuple[bool, Any]:
    for k in keys:
        if k in d:
            return True, d[k]
    return False, None


def _as_box(value: Any, boxes: _BoxReader) -> tuple[float, float, float, float] | None:
    if isinstance(value, Mapping):
        d = {vocab.normalize_key(k): v for k, v in value.items()}
        for names in (
            ("x0", "y0", "x1", "y1"),
            ("x1", "y1", "x2", "y2"),
            ("xmin", "ymin", "xmax", "ymax"),
            ("left", "top", "right", "bottom"),
        ):
            if all(n in d for n in names):
                return boxes([d[n] for n in names])
        return None
    if isinstance(value, str):
        nums = _NUMBER.findall(value)
        return boxes(nums) if len(nums) == 4 else None
    if isinstance(value, (list, tuple)):
        flat: list[Any] = []
        for v in value:  # [[x0, y0], [x1, y1]] is a common variant
            flat.extend(v if isinstance(v, (list, tuple)) else [v])
        if any(isinstance(v, bool) for v in flat):
            return None
        return boxes(flat)
    return None


def _from_mapping(obj: Mapping[Any, Any], boxes: _BoxReader, depth: int = 0) -> _Fields | None:
    d = {vocab.normalize_key(k): v for k, v in obj.items()}
    f = _Fields()
    has_v, v = _first(d, vocab.VISIBLE_KEYS)
    f.visible = vocab.as_bool(v) if has_v else None
    f.box_given, b = _first(d, vocab.BOX_KEYS)
    if f.box_given and b is not None:
        f.box = _as_box(b, boxes)
    else:
        f.box_given = False
    f.action_given, a = _first(d, vocab.ACTION_KEYS)
    f.action = vocab.match_action(a) if f.action_given else None
    _, r = _first(d, vocab.REASON_KEYS)
    f.reasoning = r if isinstance(r, str) else ""
    f.mark_given, f.mark_value = _first(d, vocab.MARK_KEYS)
    _, phrase = _first(d, vocab.PHRASE_KEYS)
    f.phrase = clean_phrase(phrase)
    if f.understood:
        return f
    if depth == 0:  # {"reply": {...}} / {"answer": {...}}
        for value in d.values():
            if isinstance(value, Mapping):
                inner = _from_mapping(value, boxes, depth=1)
                if inner is not None:
                    return inner
    return None


def _from_key_values(text: str, boxes: _BoxReader) -> _Fields | None:
    f = _Fields()
    matches = list(_FIELD.finditer(text))
    for i, m in enumerate(matches):
        end = matches[i + 1].start() if i + 1 < len(matches) else len(text)
        value = text[m.end() : end].split("\n", 1)[0].strip().strip("*`\"',;{} ")
        key = vocab.normalize_key(m.group(1))
        if key in vocab.VISIBLE_KEYS and f.visible is None:
            f.visible = vocab.as_bool(value)
        elif key in vocab.BOX_KEYS and not f.box_given:
            if vocab.as_bool(value) is False:  # "box: none"
                continue
            f.box_given = True
            f.box = _as_box(value, boxes)
        elif key in vocab.ACTION_KEYS and not f.action_given:
            f.action_given = True
            f.action = vocab.match_action(value)
        elif key in vocab.REASON_KEYS and not f.reasoning:
            f.reasoning = value
        elif key in vocab.MARK_KEYS and not f.mark_given:
            f.mark_given, f.mark_value = True, value
        elif key in vocab.PHRASE_KEYS and f.phrase is None:
            f.phrase = clean_phrase(value)
    tag = first_tag(text, "box")
    if tag is not None and f.box is None:
        f.box_given = True
        f.box = _as_box(tag[1], boxes)
    cmds = [c for c in (first_tag(text, name) for name in _CMD_TAGS) if c is not None]
    if cmds and f.action is None:
        f.action_given = True
        f.action = vocab.match_action(min(cmds)[1])
    return f if f.understood else None


def _from_bare(text: str) -> _Fields | None:
    phrase = vocab.normalize_phrase(text)
    words = phrase.split()
    if not words or len(words) > BARE_ANSWER_MAX_WORDS:
        return None
    f = _Fields(reasoning=text if len(words) > 1 else "")
    if words[0] in {"yes", "yeah", "yep", "true"}:
        f.visible = True
        rest = " ".join(words[1:])
    elif words[0] in {"no", "nope", "false"}:
        f.visible = False
        rest = " ".join(words[1:])
    else:
        rest = phrase
    if rest:
        f.action = vocab.match_action(rest, strict=rest != phrase or len(words) > 3)
        if f.action is NextAction.APPROACH_TARGET and (
            f.visible is False or vocab.has_negation(rest)
        ):
            f.action, f.visible = None, False  # "no door visible", "the exit is not found"
        if f.action is NextAction.APPROACH_TARGET and f.visible is None:
            f.visible = True
    if f.visible is None and f.action is None:
        f.visible = vocab.visibility_statement(phrase)
    return f if f.understood else None
