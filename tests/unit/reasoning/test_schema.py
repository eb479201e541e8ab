"""The reply contract: the command enum, the Reply value type and the JSON Schema file."""

from __future__ import annotations

import json
from importlib import resources

import pytest

from optisight.reasoning.schema import (
    REASONER_API_VERSION,
    REPLY_JSON_SCHEMA,
    NextAction,
    Reply,
    box_from_pixels,
    box_to_pixels,
    normalize_box,
)


def _reply(**overrides: object) -> Reply:
    fields: dict[str, object] = {
        "target_visible": True,
        "target_box": (10.0, 20.0, 30.0, 40.0),
        "next_action": "approach_target",
        "reasoning": "A door.",
        "parse_ok": True,
        "parse_mode": "json",
    }
    fields.update(overrides)
    return Reply(**fields)  # type: ignore[arg-type]


def test_next_action_values_are_the_brief_commands() -> None:
    assert [a.value for a in NextAction] == [
        "go_ahead",
        "turn_left",
        "turn_right",
        "turn_back",
        "scan_around",
        "approach_target",
        "stop",
    ]
    assert NextAction.coerce("stop") is NextAction.STOP
    with pytest.raises(ValueError, match="use one of: go_ahead"):
        NextAction.coerce("fly")


def test_schema_data_file_is_the_constant_and_matches_the_enum() -> None:
    text = resources.files("optisight.reasoning").joinpath("prompts/reply.schema.json")
    assert json.loads(text.read_text(encoding="utf-8")) == REPLY_JSON_SCHEMA
    props = REPLY_JSON_SCHEMA["properties"]
    assert props["next_action"]["enum"] == [a.value for a in NextAction]
    assert set(REPLY_JSON_SCHEMA["required"]) == {"target_visible", "next_action", "reasoning"}
    box = props["target_box"]
    assert (box["minItems"], box["maxItems"], box["items"]["minimum"], box["items"]["maximum"]) == (
        4,
        4,
        0,
        1000,
    )
    assert REPLY_JSON_SCHEMA["additionalProperties"] is False


def test_reply_coerces_and_cleans_fields() -> None:
    r = _reply(target_box=[-5, 20, 1200, 40], reasoning="  two\nlines " + "x" * 300)
    assert r.next_action is NextAction.APPROACH_TARGET
    assert r.target_box == (0.0, 20.0, 1000.0, 40.0)
    assert "\n" not in r.reasoning and len(r.reasoning) == 200


@pytest.mark.parametrize(
    "overrides",
    [
        {"target_box": (30.0, 20.0, 10.0, 40.0)},
        {"target_box": (10.0, 20.0, 30.0)},
        {"target_box": (10.0, float("nan"), 30.0, 40.0)},
        {"next_action": "jump"},
        {"parse_mode": "regex"},
    ],
)
def test_reply_rejects_invalid_fields(overrides: dict[str, object]) -> None:
    with pytest.raises(ValueError):
        _reply(**overrides)


def test_to_dict_is_json_ready_and_versioned() -> None:
    d = _reply(attached={"step": 3}).to_dict()
    assert d["api_version"] == REASONER_API_VERSION
    assert d["next_action"] == "approach_target" and d["target_box"] == [10.0, 20.0, 30.0, 40.0]
    assert d["attached"] == {"step": 3}
    assert json.loads(json.dumps(d)) == d


def test_failure_reply() -> None:
    r = Reply.failure(error="boom", fallback_action="turn_left", backend="openai:m", used_vlm=True)
    assert (r.next_action, r.parse_ok, r.parse_mode, r.error, r.used_vlm) == (
        NextAction.TURN_LEFT,
        False,
        "fallback",
        "boom",
        True,
    )


def test_box_conversions_round_trip() -> None:
    px = (32.0, 12.0, 48.0, 36.0)
    norm = box_from_pixels(px, (64, 48))
    assert norm == (500.0, 250.0, 750.0, 750.0)
    assert box_to_pixels(norm, (64, 48)) == px
    assert box_from_pixels((10.0, 10.0, 10.0, 20.0), (64, 48)) is None
    assert normalize_box([float("inf"), 0, 1, 1]) is None
    assert normalize_box([0, 0, 2000, 2000], image_size=(0, 0)) is None
