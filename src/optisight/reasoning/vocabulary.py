"""The words the parser understands: field-name aliases, yes/no words, command synonyms.

Everything here maps free text onto a closed set (a field name, a bool, a
:class:`~optisight.reasoning.schema.NextAction`) or onto ``None``; nothing is ever passed on as
free text.
"""

from __future__ import annotations

import re
from typing import Any

from optisight.reasoning.schema import NextAction

VISIBLE_KEYS: tuple[str, ...] = (
    "target_visible",
    "door_visible",
    "doorway_visible",
    "exit_visible",
    "goal_visible",
    "visible",
    "target_found",
    "door_found",
    "found",
    "goal_check",
    "is_visible",
)
"""Field names read as ``target_visible`` (after lower-casing, non-alphanumerics -> ``_``)."""

BOX_KEYS: tuple[str, ...] = (
    "target_box",
    "box",
    "bbox",
    "bounding_box",
    "door_box",
    "doorway_box",
    "exit_box",
    "box_2d",
    "bbox_2d",
)
"""Field names read as ``target_box``."""

ACTION_KEYS: tuple[str, ...] = (
    "next_action",
    "action",
    "next_command",
    "command",
    "cmd",
    "next_move",
    "move",
    "next",
    "decision",
)
"""Field names read as ``next_action``."""

REASON_KEYS: tuple[str, ...] = (
    "reasoning",
    "reason",
    "rationale",
    "explanation",
    "thought",
    "observation",
)
"""Field names read as ``reasoning``."""

MARK_KEYS: tuple[str, ...] = (
    "mark",
    "mark_id",
    "chosen_mark",
    "target_mark",
    "exit_mark",
    "marker",
    "candidate",
    "choice",
)
"""Field names read as ``mark`` (the chosen set-of-marks id)."""

PHRASE_KEYS: tuple[str, ...] = ("target_phrase", "phrase", "target_name", "target_description")
"""Field names read as ``target_phrase``."""

ALL_KEYS: tuple[str, ...] = (
    VISIBLE_KEYS + BOX_KEYS + ACTION_KEYS + REASON_KEYS + MARK_KEYS + PHRASE_KEYS
)

_TRUE_WORDS = frozenset(
    {"yes", "y", "true", "1", "visible", "found", "present", "detected", "seen", "spotted"}
)
_FALSE_WORDS = frozenset(
    {
        "no",
        "n",
        "false",
        "0",
        "not visible",
        "not found",
        "none",
        "absent",
        "invisible",
        "null",
        "not detected",
        "not present",
        "unknown",
    }
)

ACTION_PHRASES: dict[str, NextAction] = {
    # go_ahead
    "go ahead": NextAction.GO_AHEAD,
    "go forward": NextAction.GO_AHEAD,
    "move forward": NextAction.GO_AHEAD,
    "move ahead": NextAction.GO_AHEAD,
    "go straight": NextAction.GO_AHEAD,
    "move straight": NextAction.GO_AHEAD,
    "keep going": NextAction.GO_AHEAD,
    "forward": NextAction.GO_AHEAD,
    "ahead": NextAction.GO_AHEAD,
    "straight": NextAction.GO_AHEAD,
    "advance": NextAction.GO_AHEAD,
    "proceed": NextAction.GO_AHEAD,
    # turns
    "turn left": NextAction.TURN_LEFT,
    "rotate left": NextAction.TURN_LEFT,
    "go left": NextAction.TURN_LEFT,
    "left": NextAction.TURN_LEFT,
    "turn right": NextAction.TURN_RIGHT,
    "rotate right": NextAction.TURN_RIGHT,
    "go right": NextAction.TURN_RIGHT,
    "right": NextAction.TURN_RIGHT,
    "turn back": NextAction.TURN_BACK,
    "turn around": NextAction.TURN_BACK,
    "go back": NextAction.TURN_BACK,
    "u turn": NextAction.TURN_BACK,
    "about face": NextAction.TURN_BACK,
    "turn 180": NextAction.TURN_BACK,
    "turn 180 degrees": NextAction.TURN_BACK,
    "move backward": NextAction.TURN_BACK,
    "backward": NextAction.TURN_BACK,
    "back": NextAction.TURN_BACK,
    "reverse": NextAction.TURN_BACK,
    # scan_around
    "scan around": NextAction.SCAN_AROUND,
    "scan": NextAction.SCAN_AROUND,
    "look around": NextAction.SCAN_AROUND,
    "looking around": NextAction.SCAN_AROUND,
    "search": NextAction.SCAN_AROUND,
    "keep searching": NextAction.SCAN_AROUND,
    "continue searching": NextAction.SCAN_AROUND,
    "explore": NextAction.SCAN_AROUND,
    "rotate": NextAction.SCAN_AROUND,
    "spin": NextAction.SCAN_AROUND,
    # approach_target
    "approach target": NextAction.APPROACH_TARGET,
    "approach the target": NextAction.APPROACH_TARGET,
    "approach the door": NextAction.APPROACH_TARGET,
    "approach the doorway": NextAction.APPROACH_TARGET,
    "approach the exit": NextAction.APPROACH_TARGET,
    "approach": NextAction.APPROACH_TARGET,
    "target found": NextAction.APPROACH_TARGET,
    "target visible": NextAction.APPROACH_TARGET,
    "door visible": NextAction.APPROACH_TARGET,
    "door found": NextAction.APPROACH_TARGET,
    "doorway visible": NextAction.APPROACH_TARGET,
    "doorway found": NextAction.APPROACH_TARGET,
    "exit visible": NextAction.APPROACH_TARGET,
    "exit found": NextAction.APPROACH_TARGET,
    "goal spotted": NextAction.APPROACH_TARGET,
    "go to the door": NextAction.APPROACH_TARGET,
    "go to door": NextAction.APPROACH_TARGET,
    "go to the exit": NextAction.APPROACH_TARGET,
    "go through the door": NextAction.APPROACH_TARGET,
    "navigate to target": NextAction.APPROACH_TARGET,
    "navigate to the door": NextAction.APPROACH_TARGET,
    # stop
    "stop": NextAction.STOP,
    "halt": NextAction.STOP,
    "task completed": NextAction.STOP,
    "task complete": NextAction.STOP,
    "mission complete": NextAction.STOP,
    "mission completed": NextAction.STOP,
    "goal reached": NextAction.STOP,
    "finished": NextAction.STOP,
    "done": NextAction.STOP,
}
"""Normalized phrases (lower case, ``_``/``-`` as spaces) and the command each means. The
enum values themselves (``go_ahead`` ...) are matched too."""

_PHRASES_LONGEST_FIRST = sorted(
    {**ACTION_PHRASES, **{a.value.replace("_", " "): a for a in NextAction}}.items(),
    key=lambda kv: -len(kv[0]),
)
_PHRASE_RE = re.compile(r"\b(" + "|".join(re.escape(p) for p, _ in _PHRASES_LONGEST_FIRST) + r")\b")
_PHRASE_TO_ACTION = dict(_PHRASES_LONGEST_FIRST)
_TURN_DEGREES_RE = re.compile(
    r"\b(?:turn|rotate)\s+(?:by\s+)?(\d{1,3})\s*(?:deg|degs|degree|degrees)?\s*"
    r"(?:to\s+the\s+)?(left|right)?\b"
)
_NEGATION_RE = re.compile(
    r"\b(no|not|cannot|can t|cant|don t|dont|doesn t|isn t|nothing|without|never)\b"
)


_TARGET_NOUN_RE = re.compile(r"\b(door|doors|doorway|doorways|exit|exits|target|opening|way out)\b")
_SEEN_RE = re.compile(r"\b(visible|found|see|seen|sees|spotted|detected|present|there)\b")


def visibility_statement(phrase: str) -> bool | None:
    """Whether a short normalized sentence says the target is visible; ``None`` if it does not
    speak of the target's visibility.

    >>> visibility_statement("i can see the door"), visibility_statement("the exit is not visible")
    (True, False)
    >>> visibility_statement("turn left") is None
    True
    """
    if _TARGET_NOUN_RE.search(phrase) is None or _SEEN_RE.search(phrase) is None:
        return None
    return not has_negation(phrase)


def normalize_key(key: Any) -> str:
    """A field name lower-cased, with runs of non-alphanumerics as ``_``.

    >>> normalize_key("Next Action")
    'next_action'
    """
    return re.sub(r"[^0-9a-z]+", "_", str(key).lower()).strip("_")


def normalize_phrase(text: Any) -> str:
    """Lower case, ``_``/``-`` and punctuation to spaces, whitespace collapsed.

    >>> normalize_phrase("Turn_Left!")
    'turn left'
    """
    lowered = str(text).lower().replace("’", "'").replace("'", " ")
    return " ".join(re.sub(r"[^0-9a-z]+", " ", lowered).split())


def has_negation(phrase: str) -> bool:
    """True if a normalized phrase contains a negation word (``not``, ``no``, ``cannot`` ...)."""
    return _NEGATION_RE.search(phrase) is not None


def as_bool(value: Any) -> bool | None:
    """Read a yes/no value; ``None`` if it is neither.

    >>> as_bool("Yes."), as_bool("not visible"), as_bool("maybe")
    (True, False, None)
    """
    if isinstance(value, bool):
        return value
    if isinstance(value, (int, float)) and value in (0, 1):
        return bool(value)
    if not isinstance(value, str):
        return None
    phrase = normalize_phrase(value)
    if phrase in _TRUE_WORDS:
        return True
    if phrase in _FALSE_WORDS:
        return False
    words = phrase.split()
    if not words:
        return None
    if words[0] in {"no", "not", "false", "none"}:
        return False
    if words[0] in {"yes", "true"}:
        return True
    return None


def match_action(value: Any, *, strict: bool = False) -> NextAction | None:
    """The command a short phrase names, or ``None`` if none or several different ones.

    Args:
        value: The phrase (a field value such as ``"turn left"``).
        strict: Ignore one-word synonyms (``left``, ``ahead``, ``done`` ...) unless they are the
            whole phrase; use it for prose, where such words carry other meanings.

    >>> match_action("Move forward."), match_action("turn 90 degrees right")
    (<NextAction.GO_AHEAD: 'go_ahead'>, <NextAction.TURN_RIGHT: 'turn_right'>)
    >>> match_action("turn left, then go ahead") is None
    True
    """
    if isinstance(value, NextAction):
        return value
    if not isinstance(value, str):
        return None
    phrase = normalize_phrase(value)
    if not phrase:
        return None
    if phrase in _PHRASE_TO_ACTION:
        return _PHRASE_TO_ACTION[phrase]
    found: set[NextAction] = set()
    rest = phrase
    for m in _TURN_DEGREES_RE.finditer(phrase):
        degrees, side = int(m.group(1)), m.group(2)
        if side is None and degrees >= 150:
            found.add(NextAction.TURN_BACK)
        elif side == "left":
            found.add(NextAction.TURN_LEFT)
        elif side == "right":
            found.add(NextAction.TURN_RIGHT)
        else:
            continue
        rest = rest.replace(m.group(0), " ")
    found.update(
        _PHRASE_TO_ACTION[m.group(1)]
        for m in _PHRASE_RE.finditer(rest)
        if not strict or " " in m.group(1)
    )
    if len(found) == 1:
        return next(iter(found))
    return None
