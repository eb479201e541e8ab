"""The validator behind validated generation, on the reasoner's real reply schema."""

from __future__ import annotations

import pytest

from optisight.server.json_check import NoJsonError, extract_json, validate

REPLY = {
    "type": "object",
    "properties": {
        "target_visible": {"type": "boolean"},
        "target_box": {
            "type": "array",
            "items": {"type": "number", "minimum": 0, "maximum": 1000},
            "minItems": 4,
            "maxItems": 4,
        },
        "next_action": {"type": "string", "enum": ["go_ahead", "turn_left", "stop"]},
        "reasoning": {"type": "string", "maxLength": 20},
    },
    "required": ["target_visible", "next_action", "reasoning"],
    "additionalProperties": False,
}


def test_valid_reply_has_no_errors() -> None:
    ok = {
        "target_visible": True,
        "target_box": [1, 2, 3, 4.5],
        "next_action": "stop",
        "reasoning": "door ahead",
    }
    assert validate(ok, REPLY) == []


@pytest.mark.parametrize(
    ("value", "needle"),
    [
        ({"next_action": "stop", "reasoning": "x"}, "missing required property 'target_visible'"),
        ({"target_visible": 1, "next_action": "stop", "reasoning": "x"}, "$.target_visible"),
        ({"target_visible": True, "next_action": "fly", "reasoning": "x"}, "not one of"),
        ({"target_visible": True, "next_action": "stop", "reasoning": "x" * 21}, "longer"),
        (
            {"target_visible": True, "next_action": "stop", "reasoning": "x", "extra": 1},
            "unexpected property 'extra'",
        ),
        (
            {
                "target_visible": True,
                "next_action": "stop",
                "reasoning": "x",
                "target_box": [1, 2, 3],
            },
            "fewer than 4",
        ),
        (
            {
                "target_visible": True,
                "next_action": "stop",
                "reasoning": "x",
                "target_box": [1, 2, 3, 2000],
            },
            "$.target_box[3]: 2000 > maximum",
        ),
        ([1], "expected object, got array"),
    ],
)
def test_invalid_replies_name_the_path(value: object, needle: str) -> None:
    errors = validate(value, REPLY)
    assert errors and any(needle in e for e in errors), errors


def test_refs_unions_and_nullable() -> None:
    schema = {
        "$defs": {
            "Pt": {"type": "object", "properties": {"x": {"type": "integer"}}, "required": ["x"]}
        },
        "type": "object",
        "properties": {
            "p": {"$ref": "#/$defs/Pt"},
            "q": {"anyOf": [{"type": "string"}, {"type": "null"}]},
            "r": {"type": "number", "nullable": True, "exclusiveMinimum": 0},
        },
    }
    assert validate({"p": {"x": 3}, "q": None, "r": None}, schema) == []
    assert validate({"p": {"x": 3.0}}, schema) == []  # 3.0 is an integer value
    assert validate({"p": {"x": 1.5}}, schema) == ["$.p.x: expected integer, got number"]
    assert validate({"q": 3}, schema) == ["$.q: matches 0 of the anyOf alternatives"]
    assert validate({"r": 0}, schema) == ["$.r: 0 <= exclusiveMinimum 0"]
    assert validate({"p": {"x": True}}, schema) == ["$.p.x: expected integer, got boolean"]


@pytest.mark.parametrize(
    ("text", "value"),
    [
        ('{"a": 1}', {"a": 1}),
        ('```json\n{"a": [1, 2]}\n```', {"a": [1, 2]}),
        ('Here you go: {"a": "}"} hope it helps {', {"a": "}"}),
        ("[1, 2]", [1, 2]),
    ],
)
def test_extract_json(text: str, value: object) -> None:
    assert extract_json(text) == value


def test_extract_json_without_json() -> None:
    with pytest.raises(NoJsonError):
        extract_json("Turn left. {not json")
