"""The reasoner's reply: the allowed commands, the reply value type and its JSON Schema.

A reasoner (a VLM behind an OpenAI-compatible server, or the weight-free heuristic) answers two
questions at an FSM decision point: *is the target visible (and where)?* and *what next?* The
answer is a :class:`Reply`. Its ``next_action`` is always a member of :class:`NextAction`: text
from a model is mapped onto that enum by :mod:`optisight.reasoning.parse` and never executed.

Boxes in a reply are **normalized 0-1000 xyxy**: ``(x0, y0, x1, y1)`` with ``0 <= x0 < x1 <= 1000``
and ``0 <= y0 < y1 <= 1000``, where 1000 is the image width (for x) or height (for y). Use
:func:`box_to_pixels` to get pixels back for a given image size.

The JSON Schema a model is asked to follow is :data:`REPLY_JSON_SCHEMA`; it is also shipped as the
data file ``prompts/reply.schema.json`` (the file is the source of truth and is loaded here).
"""

from __future__ import annotations

import enum
import json
import math
from collections.abc import Mapping, Sequence
from dataclasses import asdict, dataclass, field, fields
from importlib import resources
from typing import Any

REASONER_API_VERSION = "2"
"""Version of the reply contract (:class:`Reply` fields and :data:`REPLY_JSON_SCHEMA`).

* ``1``: ``target_visible``, ``target_box``, ``next_action``, ``reasoning``.
* ``2``: set-of-marks — ``mark`` (the chosen numbered candidate, or none) and ``target_phrase``
  (a phrase that seeds Find when the reasoner sees a target perception did not propose); also
  ``tokens_in`` / ``tokens_out`` and ``grounder_calls``. :meth:`Reply.from_dict` reads both.
"""

TARGET_PHRASE_MAX_CHARS = 60
"""``Reply.target_phrase`` is collapsed to one line and truncated to this many characters."""

REASONING_MAX_CHARS = 200
"""``Reply.reasoning`` is collapsed to one line and truncated to this many characters."""

BOX_SCALE = 1000.0
"""Boxes are normalized to ``[0, BOX_SCALE]`` on both axes."""

PARSE_MODES: tuple[str, ...] = (
    "json",
    "fenced_json",
    "embedded_json",
    "key_value",
    "yes_no",
    "fallback",
    "direct",
)
"""How a reply was obtained: the first six are parser modes (see
:func:`optisight.reasoning.parse.parse_reply`); ``direct`` means no text was parsed (the
heuristic reasoner builds its reply from detections)."""


class NextAction(str, enum.Enum):
    """The commands a reasoner may recommend; the FSM maps each to concrete actions."""

    GO_AHEAD = "go_ahead"
    TURN_LEFT = "turn_left"
    TURN_RIGHT = "turn_right"
    TURN_BACK = "turn_back"
    SCAN_AROUND = "scan_around"
    APPROACH_TARGET = "approach_target"
    STOP = "stop"

    @classmethod
    def coerce(cls, value: NextAction | str) -> NextAction:
        """The member for ``value`` (a member or its exact string value).

        Raises:
            ValueError: If ``value`` is not one of the allowed command strings.
        """
        if isinstance(value, cls):
            return value
        try:
            return cls(str(value))
        except ValueError:
            valid = ", ".join(m.value for m in cls)
            raise ValueError(f"unknown next_action {value!r}; use one of: {valid}") from None


def _load_schema() -> dict[str, Any]:
    text = resources.files("optisight.reasoning").joinpath("prompts/reply.schema.json")
    schema: dict[str, Any] = json.loads(text.read_text(encoding="utf-8"))
    return schema


REPLY_JSON_SCHEMA: dict[str, Any] = _load_schema()
"""JSON Schema of the model's answer: required ``target_visible`` (bool), ``next_action`` (one of
:class:`NextAction`), ``reasoning`` (short string); optional ``target_box`` (4 numbers in
``[0, 1000]``), ``mark`` (a mark id, 0 or null for none) and ``target_phrase``. Used for
constrained / validated generation. Treat it as read-only (see :func:`reply_schema_for`)."""


def reply_schema_for(mark_ids: Sequence[int]) -> dict[str, Any]:
    """:data:`REPLY_JSON_SCHEMA` with ``mark`` restricted to ``mark_ids`` (plus 0 and null).

    >>> reply_schema_for([1, 2])["properties"]["mark"]["enum"]
    [0, 1, 2, None]
    """
    schema = json.loads(json.dumps(REPLY_JSON_SCHEMA))
    schema["properties"]["mark"] = {
        **schema["properties"]["mark"],
        "enum": [0, *sorted({int(i) for i in mark_ids}), None],
    }
    return schema


def clean_phrase(text: Any) -> str | None:
    """A target phrase collapsed to one line (at most 60 characters), or ``None`` if empty.

    >>> clean_phrase("  open  door\\n on the left ")
    'open door on the left'
    >>> clean_phrase("none") is None
    True
    """
    if not isinstance(text, str):
        return None
    one_line = " ".join(text.split())[:TARGET_PHRASE_MAX_CHARS].strip()
    if one_line.lower() in ("", "none", "null", "n/a", "-"):
        return None
    return one_line


def clean_reasoning(text: str, max_chars: int = REASONING_MAX_CHARS) -> str:
    """Collapse whitespace to single spaces and truncate to ``max_chars`` characters.

    >>> clean_reasoning("  The door\\n is   ahead. ")
    'The door is ahead.'
    >>> len(clean_reasoning("x" * 500))
    200
    """
    one_line = " ".join(str(text).split())
    if len(one_line) <= max_chars:
        return one_line
    return one_line[: max_chars - 1].rstrip() + "…"


BOX_UNITS: tuple[str, ...] = ("auto", "norm1000", "fraction", "pixels")
"""How a model's box numbers are read (see :func:`normalize_box`)."""


def normalize_box(
    values: Sequence[Any],
    *,
    image_size: tuple[int, int] | None = None,
    units: str = "auto",
) -> tuple[float, float, float, float] | None:
    """Bring a box from a model into normalized 0-1000 xyxy, or ``None`` if it is unusable.

    Rules: four finite numbers, read according to ``units``. ``auto``: if every value is within
    ``[0, 1]`` the box is read as fractions and scaled by 1000; if any value exceeds 1000 it is
    read as pixels, accepted only when ``image_size`` is given; otherwise it is read as 0-1000.
    ``norm1000`` / ``fraction`` / ``pixels`` force one reading (``pixels`` needs
    ``image_size``; use it for models that answer in input-image pixels, e.g. Qwen2.5-VL, since
    a pixel box of a small image cannot be told apart from a 0-1000 box). Pixels are scaled by
    ``1000 / width`` and ``1000 / height``. Reversed corners are swapped; values are clipped to
    ``[0, 1000]``; a box with zero width or height after clipping is rejected.

    Args:
        values: ``(x0, y0, x1, y1)``.
        image_size: ``(width, height)`` in pixels of the image the model saw, if known.
        units: One of :data:`BOX_UNITS`.

    Returns:
        The normalized box, or ``None``.

    >>> normalize_box([0.1, 0.2, 0.5, 0.9])
    (100.0, 200.0, 500.0, 900.0)
    >>> normalize_box([640, 0, 1280, 720]) is None
    True
    >>> normalize_box([640, 0, 1280, 720], image_size=(1280, 720))
    (500.0, 0.0, 1000.0, 1000.0)
    >>> normalize_box([224, 0, 448, 336], image_size=(448, 336), units="pixels")
    (500.0, 0.0, 1000.0, 1000.0)
    """
    try:
        if isinstance(values, (str, bytes)) or len(values) != 4:
            return None
        nums = [float(v) for v in values]
    except (TypeError, ValueError, OverflowError):
        return None
    if not all(math.isfinite(v) for v in nums):
        return None
    if units not in BOX_UNITS:
        raise ValueError(f"units must be one of {', '.join(BOX_UNITS)}, got {units!r}")
    fraction = all(0.0 <= v <= 1.0 for v in nums)
    if units == "fraction" or (units == "auto" and fraction):
        nums = [v * BOX_SCALE for v in nums]
    elif units == "pixels" or (units == "auto" and max(nums) > BOX_SCALE + 1e-6):
        if image_size is None:
            return None
        width, height = image_size
        if width <= 0 or height <= 0:
            return None
        nums = [
            nums[0] * BOX_SCALE / width,
            nums[1] * BOX_SCALE / height,
            nums[2] * BOX_SCALE / width,
            nums[3] * BOX_SCALE / height,
        ]
    x0, x1 = sorted((nums[0], nums[2]))
    y0, y1 = sorted((nums[1], nums[3]))
    x0, x1, y0, y1 = (min(max(v, 0.0), BOX_SCALE) for v in (x0, x1, y0, y1))
    if x1 - x0 <= 0.0 or y1 - y0 <= 0.0:
        return None
    return (x0, y0, x1, y1)


def box_from_pixels(
    box_xyxy: Sequence[float], image_size: tuple[int, int]
) -> tuple[float, float, float, float] | None:
    """A pixel box ``(x_min, y_min, x_max, y_max)`` as normalized 0-1000 xyxy (clipped).

    >>> box_from_pixels((64.0, 0.0, 320.0, 240.0), (640, 480))
    (100.0, 0.0, 500.0, 500.0)
    """
    width, height = image_size
    if width <= 0 or height <= 0:
        return None
    x0, y0, x1, y1 = (float(v) for v in box_xyxy)
    scaled = (
        x0 * BOX_SCALE / width,
        y0 * BOX_SCALE / height,
        x1 * BOX_SCALE / width,
        y1 * BOX_SCALE / height,
    )
    return _checked_box(scaled)


def box_to_pixels(
    box_1000: Sequence[float], image_size: tuple[int, int]
) -> tuple[float, float, float, float]:
    """A normalized 0-1000 xyxy box in pixels of an image of ``(width, height)``.

    >>> box_to_pixels((100.0, 0.0, 500.0, 500.0), (640, 480))
    (64.0, 0.0, 320.0, 240.0)
    """
    width, height = image_size
    x0, y0, x1, y1 = (float(v) for v in box_1000)
    return (
        x0 * width / BOX_SCALE,
        y0 * height / BOX_SCALE,
        x1 * width / BOX_SCALE,
        y1 * height / BOX_SCALE,
    )


def _checked_box(values: Sequence[float]) -> tuple[float, float, float, float] | None:
    """Clip to ``[0, 1000]``; ``None`` unless ``x0 < x1`` and ``y0 < y1`` and all finite."""
    if len(values) != 4 or not all(math.isfinite(float(v)) for v in values):
        return None
    x0, y0, x1, y1 = (min(max(float(v), 0.0), BOX_SCALE) for v in values)
    if not (x0 < x1 and y0 < y1):
        return None
    return (x0, y0, x1, y1)


@dataclass(frozen=True)
class Reply:
    """One answer of a reasoner at a decision point.

    Attributes:
        target_visible: Whether the target (e.g. the exit doorway) is visible in the image.
        target_box: The target's box, normalized 0-1000 xyxy, or ``None``. Validated on
            construction: clipped to ``[0, 1000]``; ``x0 < x1`` and ``y0 < y1`` are required.
        next_action: The recommended command, always a :class:`NextAction`.
        reasoning: One short sentence (collapsed to one line, at most 200 characters).
        parse_ok: True if the reply text was understood; False means ``next_action`` is the
            caller's defined fallback.
        parse_mode: How it was understood, one of :data:`PARSE_MODES`.
        raw_text: The model's text exactly as received (empty for the heuristic).
        prompt_id: ``"<state>@<8 hex>"`` of the prompt used (see
            :func:`optisight.reasoning.prompts.render_prompt`).
        latency_s: Wall time of the request in seconds, retries included.
        backend: Who answered: ``"heuristic"`` or ``"openai:<model>"``.
        used_vlm: True only if a vision-language model produced the answer.
        error: Why no answer could be obtained (transport error, exception), else ``None``.
        state: The FSM state the question was asked in.
        attempts: HTTP requests made for this reply (0 for the heuristic).
        parse_notes: What the parser had to repair or ignore (for traces).
        requested_at_s: Monotonic clock when the request was submitted
            (set by :class:`~optisight.reasoning.async_reasoner.AsyncReasoner`).
        responded_at_s: Monotonic clock when the reply became available (idem).
        attached: JSON-ready values the caller attached when submitting (e.g. the sim step).
        mark: The id of the offered mark the reasoner chose as the target, or ``None`` (none of
            them, or no marks were offered). Parsers only ever return an offered id.
        target_phrase: A short phrase naming a target the reasoner sees that no mark covers
            (it seeds Find: a text prompt for an open-vocabulary grounder), or ``None``.
        tokens_in: Prompt tokens the server reported, or ``None``.
        tokens_out: Completion tokens the server reported, or ``None``.
        grounder_calls: Grounder calls the reasoner itself made for this reply (the heuristic
            asks the grounder; counted in the episode's ``grounder_calls``).
    """

    target_visible: bool
    target_box: tuple[float, float, float, float] | None
    next_action: NextAction
    reasoning: str
    parse_ok: bool
    parse_mode: str
    raw_text: str = ""
    prompt_id: str = ""
    latency_s: float = 0.0
    backend: str = ""
    used_vlm: bool = False
    error: str | None = None
    state: str = ""
    attempts: int = 0
    parse_notes: tuple[str, ...] = ()
    requested_at_s: float | None = None
    responded_at_s: float | None = None
    attached: Mapping[str, Any] = field(default_factory=dict)
    mark: int | None = None
    target_phrase: str | None = None
    tokens_in: int | None = None
    tokens_out: int | None = None
    grounder_calls: int = 0

    def __post_init__(self) -> None:
        if self.mark is not None and (isinstance(self.mark, bool) or int(self.mark) < 1):
            raise ValueError(f"mark must be a mark id >= 1 or None, got {self.mark!r}")
        object.__setattr__(self, "target_phrase", clean_phrase(self.target_phrase))
        object.__setattr__(self, "next_action", NextAction.coerce(self.next_action))
        object.__setattr__(self, "target_visible", bool(self.target_visible))
        object.__setattr__(self, "reasoning", clean_reasoning(self.reasoning))
        object.__setattr__(self, "parse_notes", tuple(self.parse_notes))
        if self.parse_mode not in PARSE_MODES:
            raise ValueError(
                f"parse_mode must be one of {', '.join(PARSE_MODES)}, got {self.parse_mode!r}"
            )
        if self.target_box is not None:
            box = _checked_box(tuple(self.target_box))
            if box is None:
                raise ValueError(
                    "target_box must be 4 finite numbers, normalized 0-1000 xyxy with "
                    f"x0 < x1 and y0 < y1; got {self.target_box!r}"
                )
            object.__setattr__(self, "target_box", box)

    @classmethod
    def failure(
        cls,
        *,
        error: str,
        fallback_action: NextAction | str = NextAction.SCAN_AROUND,
        state: str = "",
        backend: str = "",
        used_vlm: bool = False,
        prompt_id: str = "",
        latency_s: float = 0.0,
        raw_text: str = "",
        attempts: int = 0,
    ) -> Reply:
        """A reply for a question that could not be answered: the fallback action, ``error`` set.

        >>> r = Reply.failure(error="RemoteTimeout: no answer in 0.5 s")
        >>> r.next_action.value, r.parse_ok, r.parse_mode
        ('scan_around', False, 'fallback')
        """
        return cls(
            target_visible=False,
            target_box=None,
            next_action=NextAction.coerce(fallback_action),
            reasoning="No answer; using the fallback action.",
            parse_ok=False,
            parse_mode="fallback",
            raw_text=raw_text,
            prompt_id=prompt_id,
            latency_s=latency_s,
            backend=backend,
            used_vlm=used_vlm,
            error=error,
            state=state,
            attempts=attempts,
        )

    def to_dict(self) -> dict[str, Any]:
        """A JSON-ready dict (``next_action`` as its string value, the box as a list)."""
        d = asdict(self)
        d["next_action"] = self.next_action.value
        d["target_box"] = list(self.target_box) if self.target_box is not None else None
        d["parse_notes"] = list(self.parse_notes)
        d["attached"] = dict(self.attached)
        d["api_version"] = REASONER_API_VERSION
        return d

    @classmethod
    def from_dict(cls, d: Mapping[str, Any]) -> Reply:
        """A reply from :meth:`to_dict` output of any API version (``1`` has no marks).

        Keys this version does not know (a trace event's ``type``, ``step`` ...) are ignored.

        >>> old = {"target_visible": True, "target_box": [1, 2, 3, 4], "next_action": "stop",
        ...        "reasoning": "x", "parse_ok": True, "parse_mode": "json", "api_version": "1"}
        >>> r = Reply.from_dict(old)
        >>> r.mark, r.target_phrase, r.next_action.value
        (None, None, 'stop')
        """
        version = str(d.get("api_version", "1"))
        if version not in ("1", REASONER_API_VERSION):
            raise ValueError(
                f"reply api_version {version!r} is not readable by this version "
                f"({REASONER_API_VERSION}); upgrade optisight"
            )
        known = {f.name for f in fields(cls)}
        values = {k: v for k, v in d.items() if k in known}
        box = values.get("target_box")
        values["target_box"] = tuple(box) if box is not None else None
        values["parse_notes"] = tuple(values.get("parse_notes", ()))
        values["attached"] = dict(values.get("attached") or {})
        return cls(**values)
