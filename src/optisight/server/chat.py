"""OpenAI-compatible ``/v1/chat/completions``: request schema and validated generation.

Accepted: ``messages`` with string content or parts ``{"type": "text"}`` and
``{"type": "image_url", "image_url": {"url": "data:image/png;base64,..."}}`` (PNG or JPEG data
URLs only; http(s) URLs and file paths are refused with 422), ``temperature`` (default 0 =
greedy), ``top_p``, ``max_tokens`` / ``max_completion_tokens``, ``seed``, ``stop`` and
``response_format``. Unknown OpenAI fields are ignored; ``stream=true`` and ``n > 1`` are
refused with 422.

**Validated generation.** With ``response_format`` ``json_object`` or ``json_schema`` the reply
is parsed as JSON (code fences and chatter around one object are tolerated) and checked against
the schema (:mod:`optisight.server.json_check`). If that fails, the model is asked once more
with its reply and a corrective message naming the errors and the schema. A valid reply is
returned as compact JSON text. If the second reply is still invalid it is returned as it is;
then the header ``X-OptiSight-Validation: failed`` and the body field
``optisight.validation = "failed"`` (with ``optisight.validation_errors``) say so, while
``finish_reason`` keeps the model's own value. ``usage`` counts the tokens of every attempt.

The extra body field ``optisight`` (ignored by OpenAI clients) also carries ``attempts`` and
``timings_ms`` (``decode``, ``generate``, ``total``; server-side milliseconds).
"""

from __future__ import annotations

import json
import time
import uuid
from typing import Annotated, Any, Literal

from pydantic import BaseModel, ConfigDict, Field, field_validator, model_validator

from optisight.server.cancel import CancelToken
from optisight.server.images import decode_checked
from optisight.server.json_check import (
    NoJsonError,
    SchemaError,
    check_schema,
    extract_json,
    validate,
)

VALIDATION_HEADER = "X-OptiSight-Validation"
_DATA_PREFIXES = ("data:image/png;base64,", "data:image/jpeg;base64,", "data:image/jpg;base64,")
MAX_IMAGES = 8
"""Most images one chat request may carry."""

MAX_SEED = 2**63 - 1
"""Largest accepted ``seed`` (torch seeds are 64-bit)."""


def no_lone_surrogates(text: str) -> str:
    """``text`` unchanged, or ``ValueError`` when it holds an unpaired UTF-16 surrogate.

    JSON may carry ``"\\ud800"`` escapes that decode to code points no tokenizer can encode.

    >>> no_lone_surrogates("door")
    'door'
    """
    try:
        text.encode("utf-8")
    except UnicodeEncodeError as exc:
        raise ValueError(
            f"text holds an unpaired surrogate code point at index {exc.start}; send valid UTF-8"
        ) from None
    return text


class ImageUrl(BaseModel):
    """``image_url`` of a content part: a base64 PNG/JPEG data URL."""

    url: str
    detail: str | None = None

    @field_validator("url")
    @classmethod
    def _data_url_only(cls, v: str) -> str:
        if not v.startswith(_DATA_PREFIXES):
            raise ValueError(
                "only base64 PNG/JPEG data URLs ('data:image/png;base64,...') are accepted; "
                "http(s) URLs and file paths are refused, embed the image bytes instead"
            )
        return v


class TextPart(BaseModel):
    """A text content part."""

    type: Literal["text"]
    text: str

    @field_validator("text")
    @classmethod
    def _valid_text(cls, v: str) -> str:
        return no_lone_surrogates(v)


class ImagePart(BaseModel):
    """An image content part (``image_url`` may also be given as a bare string)."""

    type: Literal["image_url"]
    image_url: ImageUrl

    @field_validator("image_url", mode="before")
    @classmethod
    def _bare_string(cls, v: Any) -> Any:
        return {"url": v} if isinstance(v, str) else v


ContentPart = Annotated[TextPart | ImagePart, Field(discriminator="type")]


class ChatMessage(BaseModel):
    """One chat turn."""

    model_config = ConfigDict(extra="ignore")

    role: Literal["system", "developer", "user", "assistant"]
    content: str | list[ContentPart] | None = None

    @field_validator("content")
    @classmethod
    def _valid_text(cls, v: Any) -> Any:
        return no_lone_surrogates(v) if isinstance(v, str) else v


class JsonSchemaSpec(BaseModel):
    """``response_format.json_schema``."""

    model_config = ConfigDict(extra="ignore", populate_by_name=True)

    name: str = "reply"
    schema_: dict[str, Any] = Field(default_factory=dict, alias="schema")
    strict: bool | None = None

    @field_validator("schema_")
    @classmethod
    def _usable(cls, v: dict[str, Any]) -> dict[str, Any]:
        try:
            check_schema(v)
        except SchemaError as exc:
            raise ValueError(str(exc)) from None
        return v


class ResponseFormat(BaseModel):
    """``response_format``."""

    type: Literal["text", "json_object", "json_schema"]
    json_schema: JsonSchemaSpec | None = None

    @model_validator(mode="after")
    def _schema_present(self) -> ResponseFormat:
        if self.type == "json_schema" and self.json_schema is None:
            raise ValueError("type 'json_schema' needs a 'json_schema' object with a 'schema'")
        return self


class ChatRequest(BaseModel):
    """Body of ``POST /v1/chat/completions`` (the OpenAI subset the server honours)."""

    model_config = ConfigDict(extra="ignore")

    model: str
    messages: list[ChatMessage] = Field(min_length=1)
    temperature: float = Field(default=0.0, ge=0.0, le=2.0)
    top_p: float = Field(default=1.0, gt=0.0, le=1.0)
    max_tokens: int | None = Field(default=None, ge=1)
    max_completion_tokens: int | None = Field(default=None, ge=1)
    seed: int | None = Field(default=None, ge=0, le=MAX_SEED)
    stop: str | list[str] | None = None
    n: int = 1
    stream: bool = False
    response_format: ResponseFormat | None = None

    @field_validator("n")
    @classmethod
    def _one_choice(cls, v: int) -> int:
        if v != 1:
            raise ValueError("only n=1 is supported")
        return v

    @field_validator("stream")
    @classmethod
    def _no_stream(cls, v: bool) -> bool:
        if v:
            raise ValueError("streaming is not supported; send stream=false")
        return v

    @property
    def stop_list(self) -> list[str]:
        """``stop`` as a list of non-empty strings."""
        if self.stop is None:
            return []
        return [s for s in ([self.stop] if isinstance(self.stop, str) else self.stop) if s]


def to_backend_messages(messages: list[ChatMessage], max_pixels: int) -> list[dict[str, Any]]:
    """Decode data URLs into arrays; ``developer`` turns become ``system`` turns.

    Raises:
        ValueError: A corrupt image or too many images (the message names the part).
    """
    out: list[dict[str, Any]] = []
    n_images = 0
    for i, msg in enumerate(messages):
        content = msg.content
        parts: list[dict[str, Any]] = []
        if isinstance(content, str):
            parts.append({"type": "text", "text": content})
        elif content:
            for j, part in enumerate(content):
                if isinstance(part, TextPart):
                    parts.append({"type": "text", "text": part.text})
                    continue
                n_images += 1
                if n_images > MAX_IMAGES:
                    raise ValueError(f"more than {MAX_IMAGES} images in one request")
                payload = part.image_url.url.split(",", 1)[1]
                try:
                    rgb = decode_checked(payload, max_pixels=max_pixels)
                except ValueError as exc:
                    raise ValueError(f"messages[{i}].content[{j}].image_url.url: {exc}") from None
                parts.append({"type": "image", "image": rgb})
        role = "system" if msg.role == "developer" else msg.role
        out.append({"role": role, "content": parts})
    return out


def _truncate_at_stop(text: str, stops: list[str]) -> tuple[str, bool]:
    cut = min((text.find(s) for s in stops if s in text), default=-1)
    return (text[:cut], True) if cut >= 0 else (text, False)


def _check_reply(text: str, fmt: ResponseFormat) -> tuple[Any, list[str]]:
    try:
        value = extract_json(text)
    except NoJsonError as exc:
        return None, [str(exc)]
    if fmt.type == "json_object":
        return value, [] if isinstance(value, dict) else ["the reply is JSON but not an object"]
    assert fmt.json_schema is not None
    return value, validate(value, fmt.json_schema.schema_)


def _corrective(errors: list[str], fmt: ResponseFormat) -> str:
    schema = ""
    if fmt.type == "json_schema" and fmt.json_schema is not None:
        schema = " that matches this JSON schema: " + json.dumps(fmt.json_schema.schema_)
    return (
        "Your previous reply was not valid: " + "; ".join(errors[:5]) + ". Reply again with "
        f"only one JSON object{schema}. Write no other text."
    )


def complete(
    backend: Any,
    req: ChatRequest,
    messages: list[dict[str, Any]],
    max_new_tokens: int,
    *,
    token_budget: int | None = None,
    cancel: CancelToken | None = None,
) -> tuple[dict[str, Any], dict[str, str]]:
    """Run (validated) generation; returns the OpenAI-shaped body and extra headers.

    Args:
        backend: The VLM (:class:`optisight.server.models.vlm.VlmBackend`).
        req: The request.
        messages: Decoded turns (:func:`to_backend_messages`).
        max_new_tokens: Generation limit per attempt in tokens.
        token_budget: Most prompt + generated tokens per attempt; ``None``: no limit.
        cancel: Stops generation (and the retry) once cancelled.

    Raises:
        TokenBudgetError: The prompt does not fit the budget.
        RequestCancelledError: The request was cancelled.
    """
    t0 = time.perf_counter()
    kw = {
        "max_new_tokens": max_new_tokens,
        "temperature": req.temperature,
        "top_p": req.top_p,
        "seed": req.seed,
        "token_budget": token_budget,
        "cancel": cancel,
    }
    gen = backend.generate(messages, **kw)
    prompt_tokens, completion_tokens = gen.prompt_tokens, gen.completion_tokens
    text, stopped = _truncate_at_stop(gen.text, req.stop_list)
    finish = "stop" if stopped else gen.finish_reason
    attempts, validation = 1, "not_requested"
    errors: list[str] = []
    fmt = req.response_format
    if fmt is not None and fmt.type != "text":
        value, errors = _check_reply(text, fmt)
        if errors:
            if cancel is not None:
                cancel.raise_if_cancelled()
            retry = [
                *messages,
                {"role": "assistant", "content": [{"type": "text", "text": text}]},
                {"role": "user", "content": [{"type": "text", "text": _corrective(errors, fmt)}]},
            ]
            gen = backend.generate(retry, **kw)
            attempts += 1
            prompt_tokens += gen.prompt_tokens
            completion_tokens += gen.completion_tokens
            text, stopped = _truncate_at_stop(gen.text, req.stop_list)
            finish = "stop" if stopped else gen.finish_reason
            value, errors = _check_reply(text, fmt)
        validation = "failed" if errors else "passed"
        if not errors:
            text = json.dumps(value, ensure_ascii=False, separators=(",", ":"))
    body = {
        "id": f"chatcmpl-{uuid.uuid4().hex}",
        "object": "chat.completion",
        "created": int(time.time()),
        "model": req.model,
        "choices": [
            {
                "index": 0,
                "message": {"role": "assistant", "content": text},
                "finish_reason": finish,
                "logprobs": None,
            }
        ],
        "usage": {
            "prompt_tokens": prompt_tokens,
            "completion_tokens": completion_tokens,
            "total_tokens": prompt_tokens + completion_tokens,
        },
        "system_fingerprint": None,
        "optisight": {
            "validation": validation,
            "validation_errors": errors,
            "attempts": attempts,
            "timings_ms": {"generate": (time.perf_counter() - t0) * 1000.0},
        },
    }
    return body, {VALIDATION_HEADER: validation}
