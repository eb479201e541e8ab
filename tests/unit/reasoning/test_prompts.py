"""Prompt templates: every state renders, placeholders are filled once, ids are stable."""

from __future__ import annotations

import hashlib
import json
import re
from importlib import resources

import pytest

from optisight.errors import ConfigError
from optisight.reasoning.base import ReasonerContext
from optisight.reasoning.prompts import (
    DEFAULT_ALLOWED_ACTIONS,
    STATES,
    canonical_state,
    load_template,
    render_prompt,
)
from optisight.reasoning.schema import REPLY_JSON_SCHEMA, NextAction

_KNOWN = {"goal", "state", "last_actions", "allowed_actions", "context", "marks", "reply_schema"}


def _ctx(**overrides: object) -> ReasonerContext:
    fields: dict[str, object] = {
        "goal": "Get out of the room",
        "last_actions": ("turn_right", "turn_right"),
        "counters": {"search_turned_deg": 180.0, "full_turns": 0},
        "hints": {"last_collision": "front left"},
    }
    fields.update(overrides)
    return ReasonerContext(**fields)  # type: ignore[arg-type]


@pytest.mark.parametrize("state", [*STATES, "system"])
def test_templates_use_only_known_placeholders(state: str) -> None:
    text = load_template(state)
    names = set(re.findall(r"\{([a-z_]+)\}", text))
    assert names <= _KNOWN, names - _KNOWN
    if state != "system":
        assert {"goal", "state", "last_actions", "allowed_actions", "context"} <= names


@pytest.mark.parametrize("state", STATES)
def test_every_state_renders(state: str) -> None:
    p = render_prompt(state, _ctx())
    assert p.state == state
    assert re.fullmatch(rf"{state}@[0-9a-f]{{8}}", p.prompt_id)
    for text in (p.system, p.user):
        assert not re.search(r"\{(" + "|".join(_KNOWN) + r")\}", text)
    assert "Goal: Get out of the room" in p.user
    assert "1. turn_right\n2. turn_right" in p.user
    assert "full_turns: 0\nlast_collision: front left\nsearch_turned_deg: 180" in p.user
    allowed = ", ".join(a.value for a in DEFAULT_ALLOWED_ACTIONS[state])
    assert f"Allowed commands: {allowed}" in p.user and allowed in p.system
    assert json.dumps(REPLY_JSON_SCHEMA, separators=(",", ":")) in p.system
    assert p.allowed_actions == DEFAULT_ALLOWED_ACTIONS[state]


def test_prompt_id_is_the_sha1_of_the_templates_and_stable() -> None:
    files = resources.files("optisight.reasoning")
    system = files.joinpath("prompts/system.txt").read_text(encoding="utf-8")
    search = files.joinpath("prompts/search.txt").read_text(encoding="utf-8")
    digest = hashlib.sha1((system + "\0" + search).encode("utf-8")).hexdigest()[:8]
    a = render_prompt("search", _ctx())
    b = render_prompt("SEARCHING", _ctx(goal="Find the kitchen", last_actions=()))
    assert a.prompt_id == b.prompt_id == f"search@{digest}"
    ids = {render_prompt(s).prompt_id.split("@")[1] for s in STATES}
    assert len(ids) == len(STATES)


def test_substituted_text_is_not_rescanned() -> None:
    p = render_prompt("recover", _ctx(goal="Leave {context} now {state}", hints={"x": "{goal}"}))
    assert "Goal: Leave {context} now {state}" in p.user
    assert "x: {goal}" in p.user


def test_empty_context_and_allowed_override() -> None:
    ctx = ReasonerContext(allowed_actions=("scan_around", NextAction.TURN_LEFT))
    p = render_prompt("navigate", ctx)
    assert "Recent commands, oldest first:\nnone" in p.user and "Facts:\nnone" in p.user
    assert p.allowed_actions == (NextAction.SCAN_AROUND, NextAction.TURN_LEFT)
    assert "Allowed commands: scan_around, turn_left" in p.user


def test_state_names() -> None:
    class FakeEnum:
        value = "Recovering"

    assert canonical_state(FakeEnum()) == "recover"
    with pytest.raises(ConfigError, match="use one of: search, find"):
        render_prompt("stopping")
    with pytest.raises(ConfigError, match="allowed_actions"):
        ReasonerContext(allowed_actions=("fly",))  # type: ignore[arg-type]
