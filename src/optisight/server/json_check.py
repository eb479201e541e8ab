"""JSON extraction and JSON Schema validation (``jsonschema``) for validated generation.

* :func:`check_schema` runs when a request arrives, before any generation: the schema must be
  valid JSON Schema (Draft 2020-12 meta-schema), at most :data:`MAX_SCHEMA_DEPTH` levels deep,
  and must not refer to itself without descending into the value (``{"$ref": "#"}`` would
  recurse forever). A bad schema is a :class:`SchemaError` (the server answers 422).
* :func:`validate` checks a reply against the schema with the full Draft 2020-12 vocabulary
  (plus the OpenAPI ``nullable`` flag that some clients send); errors are ``"$.path: message"``.
* :func:`extract_json` finds the first JSON object/array in a reply, refusing text nested deeper
  than :data:`MAX_JSON_DEPTH` before the recursive parser sees it.

>>> validate({"a": 1}, {"type": "object", "properties": {"a": {"type": "string"}}})
["$.a: 1 is not of type 'string'"]
>>> extract_json('Sure! ```json\\n{"ok": true}\\n``` done')
{'ok': True}
>>> json_depth('{"a": [1, {"b": "[[["}]}')
3
"""

from __future__ import annotations

import json
import re
from typing import Any

import numpy as np
from jsonschema import Draft202012Validator, validators
from jsonschema.exceptions import SchemaError as _JsonSchemaError

MAX_JSON_DEPTH = 64
"""Deepest object/array nesting accepted in a reply (and in a request body)."""

MAX_SCHEMA_DEPTH = 32
"""Deepest nesting accepted in a ``response_format`` schema."""

_PROBES: tuple[Any, ...] = (None, {}, [], "", 0)


class NoJsonError(ValueError):
    """The text holds no parseable JSON value (or one nested too deep)."""


class SchemaError(ValueError):
    """A ``response_format`` schema that cannot be used; the message says why."""


def _nullable_type(validator: Any, types: Any, instance: Any, schema: dict[str, Any]) -> Any:
    if instance is None and schema.get("nullable") is True:
        return
    yield from Draft202012Validator.VALIDATORS["type"](validator, types, instance, schema)


_Validator = validators.extend(Draft202012Validator, {"type": _nullable_type})


_STRING_LITERAL = re.compile(rb'"[^"\\]*(?:\\.[^"\\]*)*"', re.DOTALL)
_NOT_BRACKETS = bytes(b for b in range(256) if b not in b"{}[]")


def json_depth(text: str | bytes) -> int:
    """Deepest ``{``/``[`` nesting in ``text``, skipping string literals.

    Linear and at C speed (a regular expression drops the string literals, ``bytes.translate``
    keeps only the brackets, numpy sums them). A stray closing bracket does not hide the
    nesting that follows it.

    >>> json_depth("]]]][[[[1]]]]"), json_depth("{}"), json_depth('"[[["')
    (4, 1, 0)
    """
    data = text.encode("utf-8", "surrogatepass") if isinstance(text, str) else text
    if data.count(b"{") + data.count(b"[") <= 1:
        return data.count(b"{") + data.count(b"[")
    brackets = _STRING_LITERAL.sub(b"", data).translate(None, _NOT_BRACKETS)
    if not brackets:
        return 0
    codes = np.frombuffer(brackets, dtype=np.uint8)
    level = np.cumsum(np.where((codes == ord("{")) | (codes == ord("[")), 1, -1))
    floor = np.minimum(np.minimum.accumulate(level), 0)  # a stray closer does not go below 0
    return int((level - floor).max())


def extract_json(text: str, max_depth: int = MAX_JSON_DEPTH) -> Any:
    """The first JSON object or array in ``text`` (code fences and chatter around it allowed).

    Args:
        text: The model's reply.
        max_depth: Deepest nesting accepted.

    Raises:
        NoJsonError: Nothing parseable was found, or the text nests deeper than ``max_depth``.
    """
    stripped = text.strip()
    depth = json_depth(stripped)
    if depth > max_depth:
        raise NoJsonError(f"the reply nests {depth} levels deep, more than the limit {max_depth}")
    try:
        return json.loads(stripped)
    except json.JSONDecodeError:
        pass
    decoder = json.JSONDecoder()
    for i, ch in enumerate(stripped):
        if ch in "{[":
            try:
                value, _ = decoder.raw_decode(stripped, i)
                return value
            except json.JSONDecodeError:
                continue
    raise NoJsonError("the reply contains no JSON object")


def _depth(value: Any, limit: int) -> int:
    """Nesting depth of a decoded JSON value, stopping early past ``limit``."""
    stack = [(value, 1)]
    best = 0
    while stack:
        node, d = stack.pop()
        best = max(best, d)
        if best > limit:
            return best
        children = (
            node.values() if isinstance(node, dict) else (node if isinstance(node, list) else [])
        )
        stack.extend((c, d + 1) for c in children)
    return best


def check_schema(schema: Any) -> None:
    """Refuse a schema that is invalid, too deep, or recurses without consuming the value.

    Raises:
        SchemaError: The reason, naming the limit or the meta-schema error.
    """
    if not isinstance(schema, dict):
        raise SchemaError("the schema must be a JSON object")
    depth = _depth(schema, MAX_SCHEMA_DEPTH)
    if depth > MAX_SCHEMA_DEPTH:
        raise SchemaError(f"the schema nests deeper than the limit of {MAX_SCHEMA_DEPTH} levels")
    try:
        _Validator.check_schema(schema)
        validator = _Validator(schema)
        for probe in _PROBES:
            for _ in validator.iter_errors(probe):
                pass
    except _JsonSchemaError as exc:
        raise SchemaError(f"not a valid JSON Schema: {exc.message}") from None
    except RecursionError:
        raise SchemaError(
            "the schema refers to itself without descending into the value (a '$ref' cycle); "
            "every recursive '$ref' must sit under 'properties', 'items' or similar"
        ) from None
    except Exception as exc:  # jsonschema raises various errors for unresolvable $refs
        raise SchemaError(f"the schema cannot be used: {type(exc).__name__}: {exc}") from None


def _path(parts: Any) -> str:
    out = "$"
    for p in parts:
        out += f"[{p}]" if isinstance(p, int) else f".{p}"
    return out


def validate(value: Any, schema: dict[str, Any]) -> list[str]:
    """Errors of ``value`` against ``schema`` as ``"$.path: message"`` strings (empty = valid).

    A schema that recurses without end on this value gives one error instead of a
    ``RecursionError``; call :func:`check_schema` first to refuse most such schemas up front.
    """
    try:
        errors = sorted(_Validator(schema).iter_errors(value), key=lambda e: list(e.path))
        return [f"{_path(e.absolute_path)}: {e.message}" for e in errors]
    except RecursionError:
        return ["$: the schema recursion on this reply is too deep"]
    except Exception as exc:
        return [f"$: the schema cannot be applied ({type(exc).__name__}: {exc})"]
