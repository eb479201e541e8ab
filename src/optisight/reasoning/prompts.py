"""Per-state prompt templates (data files) and their rendering.

Templates live in ``optisight/reasoning/prompts/``: ``system.txt`` (role, rules, allowed
commands, JSON-only output with the schema) and one user template per FSM state (``search.txt``,
``find.txt``, ``scan.txt``, ``navigate.txt``, ``recover.txt``). Placeholders, replaced in a
single pass (text substituted in is never re-scanned, and other braces are left alone):

* ``{goal}`` — the instruction;
* ``{state}`` — the FSM state;
* ``{last_actions}`` — numbered lines of the last commands, oldest first, or ``none``;
* ``{allowed_actions}`` — the allowed commands, comma separated;
* ``{context}`` — ``key: value`` lines from the context's counters and hints (sorted by key);
* ``{marks}`` — one line per set-of-marks candidate (kind, 0-1000 box, facts), or ``none``;
* ``{reply_schema}`` — the reply JSON Schema, compact (system template; with marks offered,
  ``mark`` is restricted to their ids).

:func:`render_prompt` returns a :class:`RenderedPrompt` whose ``prompt_id`` is
``"<state>@<8 hex>"``, the first 8 hex digits of the SHA-1 of the system and state templates, so
a trace records exactly which prompt text was used.
"""

from __future__ import annotations

import functools
import hashlib
import json
import re
from collections.abc import Mapping
from dataclasses import dataclass
from importlib import resources
from typing import Any

from optisight.errors import ConfigError
from optisight.reasoning.base import ReasonerContext
from optisight.reasoning.marks import render_marks
from optisight.reasoning.schema import REPLY_JSON_SCHEMA, NextAction, reply_schema_for

STATES: tuple[str, ...] = ("search", "find", "scan", "navigate", "recover")
"""The FSM states that have a template."""

STATE_ALIASES: dict[str, str] = {
    "searching": "search",
    "finding": "find",
    "scanning": "scan",
    "scanning_path": "scan",
    "navigating": "navigate",
    "recovering": "recover",
}
"""Other spellings accepted for a state name (case-insensitive)."""

_A = NextAction
DEFAULT_ALLOWED_ACTIONS: dict[str, tuple[NextAction, ...]] = {
    "search": (
        _A.APPROACH_TARGET,
        _A.SCAN_AROUND,
        _A.TURN_LEFT,
        _A.TURN_RIGHT,
        _A.TURN_BACK,
        _A.GO_AHEAD,
    ),
    "find": (_A.APPROACH_TARGET, _A.SCAN_AROUND, _A.TURN_LEFT, _A.TURN_RIGHT),
    "scan": (_A.APPROACH_TARGET, _A.GO_AHEAD, _A.TURN_LEFT, _A.TURN_RIGHT, _A.SCAN_AROUND),
    "navigate": (
        _A.APPROACH_TARGET,
        _A.GO_AHEAD,
        _A.TURN_LEFT,
        _A.TURN_RIGHT,
        _A.SCAN_AROUND,
        _A.STOP,
    ),
    "recover": (
        _A.APPROACH_TARGET,
        _A.SCAN_AROUND,
        _A.TURN_LEFT,
        _A.TURN_RIGHT,
        _A.TURN_BACK,
        _A.GO_AHEAD,
    ),
}
"""Commands offered in each state when the context does not say otherwise."""

_PLACEHOLDER = re.compile(
    r"\{(goal|state|last_actions|allowed_actions|context|marks|reply_schema)\}"
)
_CONTEXT_VALUE_MAX_CHARS = 200


@dataclass(frozen=True)
class RenderedPrompt:
    """A prompt ready to send.

    Attributes:
        prompt_id: ``"<state>@<8 hex>"`` identifying the template text.
        system: The system message.
        user: The user message (text part; the image is sent beside it).
        state: The canonical state name.
        allowed_actions: The commands offered, in the order shown.
        mark_ids: The ids of the marks offered (empty: none).
    """

    prompt_id: str
    system: str
    user: str
    state: str
    allowed_actions: tuple[NextAction, ...]
    mark_ids: tuple[int, ...] = ()


def canonical_state(state: Any) -> str:
    """The canonical template name for ``state`` (a string or an enum with a string value).

    >>> canonical_state("SEARCHING")
    'search'

    Raises:
        ConfigError: If the state has no template.
    """
    raw = getattr(state, "value", state)
    name = str(raw).strip().lower()
    name = STATE_ALIASES.get(name, name)
    if name not in STATES:
        raise ConfigError(
            f"no prompt template for state {state!r}; use one of: {', '.join(STATES)}"
        )
    return name


@functools.cache
def _read_template(name: str) -> str:
    path = resources.files("optisight.reasoning").joinpath(f"prompts/{name}.txt")
    return path.read_text(encoding="utf-8")


def load_template(state: Any) -> str:
    """The raw user template of ``state`` (``"system"`` gives the system template)."""
    if str(getattr(state, "value", state)).strip().lower() == "system":
        return _read_template("system")
    return _read_template(canonical_state(state))


def prompt_id_for(state: Any) -> str:
    """``"<state>@<8 hex>"``: SHA-1 of the system and state templates, first 8 hex digits."""
    name = canonical_state(state)
    digest = hashlib.sha1(
        (_read_template("system") + "\0" + _read_template(name)).encode("utf-8")
    ).hexdigest()
    return f"{name}@{digest[:8]}"


def _fill(template: str, values: Mapping[str, str]) -> str:
    return _PLACEHOLDER.sub(lambda m: values[m.group(1)], template)


def _one_line(value: Any) -> str:
    if isinstance(value, float):
        text = f"{value:g}"
    elif isinstance(value, (list, tuple)):
        text = ", ".join(_one_line(v) for v in value)
    else:
        text = str(value)
    text = " ".join(text.split())
    return text[:_CONTEXT_VALUE_MAX_CHARS]


def render_context_lines(counters: Mapping[str, Any], hints: Mapping[str, Any]) -> str:
    """``key: value`` lines for the ``{context}`` placeholder, sorted by key; ``none`` if empty.

    >>> render_context_lines({"full_turns": 1, "search_turned_deg": 90.0}, {"collision": "front"})
    'collision: front\\nfull_turns: 1\\nsearch_turned_deg: 90'
    """
    items = {**{str(k): v for k, v in counters.items()}, **{str(k): v for k, v in hints.items()}}
    if not items:
        return "none"
    return "\n".join(f"{_one_line(k)}: {_one_line(items[k])}" for k in sorted(items))


def _render_last_actions(last_actions: tuple[str, ...]) -> str:
    if not last_actions:
        return "none"
    return "\n".join(f"{i}. {_one_line(a)}" for i, a in enumerate(last_actions, start=1))


def render_prompt(state: Any, context: ReasonerContext | None = None) -> RenderedPrompt:
    """Render the system and user messages for ``state`` from ``context``.

    Args:
        state: The FSM state (name or enum); it selects the template.
        context: What the FSM knows; defaults to an empty context with the default goal.

    Returns:
        The rendered prompt with its ``prompt_id``.

    Raises:
        ConfigError: If the state has no template.
    """
    ctx = context if context is not None else ReasonerContext()
    name = canonical_state(state)
    allowed = ctx.allowed_actions or DEFAULT_ALLOWED_ACTIONS[name]
    values = {
        "goal": _one_line(ctx.goal) or "none",
        "state": name,
        "last_actions": _render_last_actions(ctx.last_actions),
        "allowed_actions": ", ".join(a.value for a in allowed),
        "context": render_context_lines(ctx.counters, ctx.hints),
        "marks": render_marks(ctx.marks, ctx.image_size),
        "reply_schema": json.dumps(
            reply_schema_for([m.id for m in ctx.marks]) if ctx.marks else REPLY_JSON_SCHEMA,
            separators=(",", ":"),
        ),
    }
    return RenderedPrompt(
        prompt_id=prompt_id_for(name),
        system=_fill(_read_template("system"), values).strip(),
        user=_fill(_read_template(name), values).strip(),
        state=name,
        allowed_actions=tuple(allowed),
        mark_ids=tuple(m.id for m in ctx.marks),
    )
