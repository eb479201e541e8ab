"""The validator behind validated generation, on the reasoner's real reply schema."""

from __future__ import annotations

import pytest

from optisight.server.json_check import (
    MAX_JSON_DEPTH,
    NoJsonError,
    SchemaError,
    check_schema,
    extract_json,
    validate,
)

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
        ({"next_action": "stop", "reasoning": "x"}, "'target_visible' is a required property"),
        ({"target_visible": 1, "next_action": "stop", "reasoning": "x"}, "$.target_visible"),
        ({"target_visible": True, "next_action": "fly", "reasoning": "x"}, "is not one of"),
        ({"target_visible": True, "next_action": "stop", "reasoning": "x" * 21}, "is too long"),
        (
            {"target_visible": True, "next_action": "stop", "reasoning": "x", "extra": 1},
            "('extra' was unexpected)",
        ),
        (
            {
                "target_visible": True,
                "next_action": "stop",
                "reasoning": "x",
                "target_box": [1, 2, 3],
            },
            "is too short",
        ),
        (
            {
                "target_visible": True,
                "next_action": "stop",
                "reasoning": "x",
                "target_box": [1, 2, 3, 2000],
            },
            "$.target_box[3]: 2000 is greater than the maximum of 1000",
        ),
        ([1], "$: [1] is not of type 'object'"),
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
    assert validate({"p": {"x": 1.5}}, schema) == ["$.p.x: 1.5 is not of type 'integer'"]
    assert validate({"q": 3}, schema) == ["$.q: 3 is not valid under any of the given schemas"]
    assert validate({"r": 0}, schema) == ["$.r: 0 is less than or equal to the minimum of 0"]
    assert validate({"p": {"x": True}}, schema) == ["$.p.x: True is not of type 'integer'"]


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


def _deep_schema(levels: int) -> dict:
    node: dict = {"type": "string"}
    for _ in range(levels):
        node = {"type": "object", "properties": {"a": node}}
    return node


@pytest.mark.parametrize(
    ("schema", "needle"),
    [
        ({"$ref": "#"}, "refers to itself"),
        ({"anyOf": [{"$ref": "#"}]}, "refers to itself"),
        (
            {
                "$defs": {"a": {"$ref": "#/$defs/b"}, "b": {"$ref": "#/$defs/a"}},
                "$ref": "#/$defs/a",
            },
            "refers to itself",
        ),
        ({"type": "bogus"}, "not a valid JSON Schema"),
        ({"$ref": "#/nowhere"}, "cannot be used"),
        (_deep_schema(40), "nests deeper"),
        ([1], "must be a JSON object"),
    ],
)
def test_unusable_schemas_are_refused_before_generation(schema: object, needle: str) -> None:
    with pytest.raises(SchemaError, match=needle):
        check_schema(schema)


def test_recursive_schema_that_descends_is_accepted_and_checks_every_level() -> None:
    tree = {"type": "object", "properties": {"kids": {"type": "array", "items": {"$ref": "#"}}}}
    check_schema(tree)
    assert validate({"kids": [{"kids": []}]}, tree) == []
    assert validate({"kids": [{"kids": [1]}]}, tree) == [
        "$.kids[0].kids[0]: 1 is not of type 'object'"
    ]


def test_deeply_nested_reply_is_no_json_instead_of_recursion_error() -> None:
    deep = "[" * 100_000 + "]" * 100_000
    with pytest.raises(NoJsonError, match="levels deep"):
        extract_json("answer: " + deep)
    ok = "[" * MAX_JSON_DEPTH + "]" * MAX_JSON_DEPTH
    assert extract_json(ok) is not None
