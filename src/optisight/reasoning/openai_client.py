"""The ``openai`` reasoner: a client for any OpenAI-compatible chat-completions server.

It POSTs ``{base_url}/chat/completions`` (``base_url`` like ``http://127.0.0.1:8000/v1``) with a
system message and a user message holding the rendered prompt text and the camera image as a
``data:`` URL, greedy sampling settings, and — where the server supports it — a
``response_format`` asking for :data:`~optisight.reasoning.schema.REPLY_JSON_SCHEMA`. When the
context offers set-of-marks candidates, the image sent carries them (numbered boxes, see
:func:`~optisight.reasoning.marks.draw_marks`), the prompt lists them and the schema restricts
``mark`` to their ids. The ``usage`` the server reports becomes ``tokens_in`` /
``tokens_out``. A server that answers 400/422 naming ``response_format`` (some Ollama /
llama.cpp builds) is asked again once without it, and the client remembers that for later requests.

Errors, after bounded retries (connect errors, timeouts, 429 and 5xx are retried with exponential
backoff; nothing else is): connection failure -> :class:`~optisight.errors.RemoteUnavailable`,
timeout -> :class:`~optisight.errors.RemoteTimeout`, 401/403 ->
:class:`~optisight.errors.RemoteAuthError`, any other 4xx/5xx or a body that is not an
OpenAI-shaped completion -> :class:`~optisight.errors.RemoteProtocolError`. A completion whose
*content* cannot be understood is not an error: it is a :class:`Reply` with ``parse_ok=False``
and the fallback action.
"""

from __future__ import annotations

import dataclasses
import logging
import os
import time
from dataclasses import dataclass, field, fields
from typing import Any

import httpx

from optisight.errors import (
    ConfigError,
    RemoteTimeout,
    RemoteUnavailable,
)
from optisight.reasoning.base import ReasonerContext
from optisight.reasoning.marks import draw_marks
from optisight.reasoning.openai_wire import (
    completion_text,
    decode_completion,
    encode_image,
    first_model_id,
    refuses_response_format,
    status_error,
)
from optisight.reasoning.parse import parse_reply
from optisight.reasoning.prompts import render_prompt
from optisight.reasoning.schema import (
    BOX_UNITS,
    REPLY_JSON_SCHEMA,
    NextAction,
    Reply,
    reply_schema_for,
)
from optisight.retry import Retryable, RetryPolicy, call_with_retries
from optisight.types import Observation

log = logging.getLogger(__name__)

RESPONSE_FORMATS: tuple[str, ...] = ("json_schema", "json_object", "none")
"""Values of :attr:`OpenAIReasonerConfig.response_format`."""

_RETRY_STATUS = frozenset({429, 500, 502, 503, 504})


@dataclass(frozen=True)
class OpenAIReasonerConfig:
    """Settings of :class:`OpenAIReasoner`.

    Attributes:
        base_url: The API root, ending in ``/v1`` (default ``http://127.0.0.1:8000/v1``).
        model: The model name the server serves; ``"auto"`` (default) asks
            ``GET {base_url}/models`` once and uses the first id listed.
        api_key: Bearer token; ``None`` falls back to the environment variables
            ``OPTISIGHT_API_KEY`` then ``OPENAI_API_KEY`` (no header if none is set).
        timeout_s: Per-request timeout in seconds (default 30).
        max_retries: Extra attempts after a retryable failure (default 2).
        retry_backoff_s: First backoff in seconds, doubled each retry (default 0.5).
        image_max_side: The image is downscaled so its longest side is at most this many
            pixels (default 448); smaller images are sent as they are.
        image_format: ``"jpeg"`` (default) or ``"png"``.
        jpeg_quality: JPEG quality, 1-95 (default 90).
        temperature: Sampling temperature (default 0.0, greedy).
        seed: Sampling seed sent to the server (default 0).
        max_tokens: Completion length limit (default 160).
        response_format: ``"json_schema"`` (default), ``"json_object"`` or ``"none"``.
        fallback_action: The command when the reply cannot be understood (default
            ``scan_around``).
        box_units: How the model's box numbers are read: ``"auto"`` (default; the prompt asks
            for 0-1000), ``"norm1000"``, ``"fraction"`` or ``"pixels"`` (of the image sent,
            for models that answer in input pixels).
        family: A VLM family of :data:`optisight.reasoning.chat_templates.FAMILIES`
            (``qwen3_5``, ``smolvlm`` ...); when set, ``image_max_side`` is that family's
            configured size. Empty (default): ``image_max_side`` as given.
    """

    base_url: str = "http://127.0.0.1:8000/v1"
    model: str = "auto"
    api_key: str | None = field(default=None, repr=False)
    timeout_s: float = 30.0
    max_retries: int = 2
    retry_backoff_s: float = 0.5
    image_max_side: int = 448
    image_format: str = "jpeg"
    jpeg_quality: int = 90
    temperature: float = 0.0
    seed: int = 0
    max_tokens: int = 160
    response_format: str = "json_schema"
    fallback_action: NextAction = NextAction.SCAN_AROUND
    box_units: str = "auto"
    family: str = ""

    def __post_init__(self) -> None:
        if self.family:
            from optisight.reasoning.chat_templates import family

            object.__setattr__(self, "image_max_side", family(self.family).image_max_side)
        if not self.base_url.startswith(("http://", "https://")):
            raise ConfigError(
                f"base_url must start with http:// or https://, got {self.base_url!r}"
            )
        object.__setattr__(self, "base_url", self.base_url.rstrip("/"))
        if not self.model:
            raise ConfigError("model must name the model the server serves")
        if self.timeout_s <= 0:
            raise ConfigError(f"timeout_s must be positive, got {self.timeout_s}")
        if self.max_retries < 0 or self.retry_backoff_s < 0:
            raise ConfigError("max_retries and retry_backoff_s must be non-negative")
        if self.image_max_side < 16:
            raise ConfigError(f"image_max_side must be at least 16, got {self.image_max_side}")
        if self.image_format not in ("jpeg", "png"):
            raise ConfigError(f"image_format must be 'jpeg' or 'png', got {self.image_format!r}")
        if not 1 <= self.jpeg_quality <= 95:
            raise ConfigError(f"jpeg_quality must be in [1, 95], got {self.jpeg_quality}")
        if self.max_tokens < 1:
            raise ConfigError(f"max_tokens must be at least 1, got {self.max_tokens}")
        if self.response_format not in RESPONSE_FORMATS:
            raise ConfigError(
                f"response_format must be one of {', '.join(RESPONSE_FORMATS)}, "
                f"got {self.response_format!r}"
            )
        if self.box_units not in BOX_UNITS:
            raise ConfigError(
                f"box_units must be one of {', '.join(BOX_UNITS)}, got {self.box_units!r}"
            )
        try:
            object.__setattr__(self, "fallback_action", NextAction.coerce(self.fallback_action))
        except ValueError as exc:
            raise ConfigError(f"fallback_action: {exc}") from None

    @classmethod
    def from_env(cls, **overrides: Any) -> OpenAIReasonerConfig:
        """A config from ``OPTISIGHT_VLM_URL`` and ``OPTISIGHT_VLM_MODEL`` (when set), then
        ``overrides`` (keyword arguments of this class; ``None`` values are ignored)."""
        values: dict[str, Any] = {}
        if os.environ.get("OPTISIGHT_VLM_URL"):
            values["base_url"] = os.environ["OPTISIGHT_VLM_URL"]
        if os.environ.get("OPTISIGHT_VLM_MODEL"):
            values["model"] = os.environ["OPTISIGHT_VLM_MODEL"]
        values.update(_known_options(overrides))
        return cls(**values)

    def resolved_api_key(self) -> str | None:
        """The key to send: ``api_key``, else ``$OPTISIGHT_API_KEY``, else ``$OPENAI_API_KEY``."""
        return (
            self.api_key
            or os.environ.get("OPTISIGHT_API_KEY")
            or os.environ.get("OPENAI_API_KEY")
            or None
        )

    def to_dict(self) -> dict[str, Any]:
        """A JSON-ready dict for records; the key is never included."""
        d = {f.name: getattr(self, f.name) for f in fields(self) if f.name != "api_key"}
        d["fallback_action"] = self.fallback_action.value
        d["api_key_set"] = self.resolved_api_key() is not None
        return d


def _known_options(options: dict[str, Any]) -> dict[str, Any]:
    known = {f.name for f in fields(OpenAIReasonerConfig)}
    unknown = sorted(set(options) - known)
    if unknown:
        raise ConfigError(
            f"unknown OpenAIReasonerConfig option(s) {', '.join(unknown)}; "
            f"valid: {', '.join(sorted(known))}"
        )
    return {k: v for k, v in options.items() if v is not None}


class OpenAIReasoner:
    """Asks an OpenAI-compatible VLM server at each decision point.

    Args:
        config: Settings; defaults to :meth:`OpenAIReasonerConfig.from_env`.
        http_client: An ``httpx.Client`` to use (not closed by :meth:`close`); by default the
            reasoner makes and owns one.
        **options: :class:`OpenAIReasonerConfig` fields (``base_url=``, ``model=`` ...) that
            override ``config`` (or the environment when ``config`` is None), so a plain dict
            of options from a run config works: ``make_reasoner("openai", **options)``.
    """

    name = "openai"
    uses_vlm = True
    is_oracle = False

    def __init__(
        self,
        config: OpenAIReasonerConfig | None = None,
        http_client: httpx.Client | None = None,
        **options: Any,
    ) -> None:
        if config is None:
            config = OpenAIReasonerConfig.from_env(**options)
        elif options:
            config = dataclasses.replace(config, **_known_options(options))
        self.config = config
        self._owns_client = http_client is None
        self._client = http_client if http_client is not None else httpx.Client()
        self._api_key = self.config.resolved_api_key()
        self._response_format_supported = self.config.response_format != "none"
        self._model: str | None = None

    @property
    def backend(self) -> str:
        """``"openai:<model>"`` (the resolved name once ``auto`` has been resolved)."""
        return f"openai:{self._model or self.config.model}"

    def resolve_model(self) -> str:
        """The model name to send; for ``auto``, the first id of ``GET {base_url}/models``.

        Raises:
            RemoteUnavailable, RemoteTimeout, RemoteAuthError, RemoteProtocolError: If the list
                cannot be fetched or is empty (then set ``model`` explicitly).
        """
        if self._model is not None:
            return self._model
        if self.config.model != "auto":
            self._model = self.config.model
            return self._model
        url = f"{self.config.base_url}/models"
        try:
            response = self._client.get(url, headers=self._headers(), timeout=self.config.timeout_s)
        except httpx.TimeoutException:
            raise RemoteTimeout(
                f"{url} did not answer within {self.config.timeout_s:g} s; set model explicitly "
                "or raise timeout_s"
            ) from None
        except httpx.TransportError as exc:
            raise RemoteUnavailable(
                f"cannot reach {url} ({type(exc).__name__}: {exc}); start the VLM server or fix "
                "base_url (OPTISIGHT_VLM_URL)"
            ) from None
        if response.status_code != 200:
            raise status_error(response, url)
        self._model = first_model_id(response, url)
        log.info("model 'auto' resolved to %r from %s", self._model, url)
        return self._model

    @property
    def response_format_supported(self) -> bool:
        """False once the server has refused ``response_format`` (or it is configured off)."""
        return self._response_format_supported

    def close(self) -> None:
        """Close the HTTP client if this reasoner made it."""
        if self._owns_client:
            self._client.close()

    def __enter__(self) -> OpenAIReasoner:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def ask(self, state: str, observation: Observation, context: ReasonerContext) -> Reply:
        """One chat completion for ``observation`` in ``state``; see the module doc for errors.

        Raises:
            RemoteUnavailable, RemoteTimeout, RemoteAuthError, RemoteProtocolError: After
                bounded retries, when no completion could be obtained.
        """
        t0 = time.monotonic()
        prompt = render_prompt(state, context)
        cfg = self.config
        rgb = draw_marks(observation.rgb, context.marks) if context.marks else observation.rgb
        data_url, sent_size = encode_image(
            rgb,
            max_side=cfg.image_max_side,
            image_format=cfg.image_format,
            jpeg_quality=cfg.jpeg_quality,
        )
        body = self._body(prompt.system, prompt.user, data_url)
        payload, attempts = self._post_completion(body, prompt.mark_ids)
        text = completion_text(payload)
        parsed = parse_reply(
            text,
            allowed=prompt.allowed_actions,
            fallback_action=cfg.fallback_action,
            image_size=sent_size,
            box_units=cfg.box_units,
            marks=prompt.mark_ids,
        )
        if not parsed.parse_ok:
            log.info(
                "reply from %s not usable (%s); fallback %s",
                self.backend,
                "; ".join(parsed.notes),
                parsed.next_action.value,
            )
        return parsed.to_reply(
            raw_text=text,
            prompt_id=prompt.prompt_id,
            latency_s=time.monotonic() - t0,
            backend=self.backend,
            used_vlm=True,
            error=None,
            state=prompt.state,
            attempts=attempts,
            tokens_in=_usage(payload, "prompt_tokens"),
            tokens_out=_usage(payload, "completion_tokens"),
        )

    def _body(self, system: str, user: str, data_url: str) -> dict[str, Any]:
        """The chat-completions request body (without ``response_format``)."""
        cfg = self.config
        return {
            "model": self.resolve_model(),
            "messages": [
                {"role": "system", "content": system},
                {
                    "role": "user",
                    "content": [
                        {"type": "text", "text": user},
                        {"type": "image_url", "image_url": {"url": data_url}},
                    ],
                },
            ],
            "temperature": cfg.temperature,
            "seed": cfg.seed,
            "max_tokens": cfg.max_tokens,
            "stream": False,
        }

    def _response_format(self, mark_ids: tuple[int, ...] = ()) -> dict[str, Any] | None:
        if not self._response_format_supported:
            return None
        if self.config.response_format == "json_object":
            return {"type": "json_object"}
        schema = reply_schema_for(mark_ids) if mark_ids else REPLY_JSON_SCHEMA
        return {
            "type": "json_schema",
            "json_schema": {"name": "optisight_reply", "schema": schema, "strict": True},
        }

    def _headers(self) -> dict[str, str]:
        headers = {"Content-Type": "application/json", "Accept": "application/json"}
        if self._api_key:
            headers["Authorization"] = f"Bearer {self._api_key}"
        return headers

    def _post_completion(
        self, body: dict[str, Any], mark_ids: tuple[int, ...] = ()
    ) -> tuple[dict[str, Any], int]:
        """POST with retries; returns the decoded completion and the number of requests made."""
        url = f"{self.config.base_url}/chat/completions"
        attempts = 0

        def attempt() -> dict[str, Any]:
            nonlocal attempts
            request_body = dict(body)
            response_format = self._response_format(mark_ids)
            if response_format is not None:
                request_body["response_format"] = response_format
            attempts += 1
            try:
                response = self._client.post(
                    url, json=request_body, headers=self._headers(), timeout=self.config.timeout_s
                )
            except httpx.TimeoutException as exc:
                raise Retryable(
                    RemoteTimeout(
                        f"{url} did not answer within {self.config.timeout_s:g} s "
                        f"({type(exc).__name__}); raise timeout_s or check the server load"
                    )
                ) from None
            except httpx.TransportError as exc:
                raise Retryable(
                    RemoteUnavailable(
                        f"cannot reach {url} ({type(exc).__name__}: {exc}); start the VLM server "
                        "or fix base_url (OPTISIGHT_VLM_URL)"
                    )
                ) from None
            if response.status_code == 200:
                return decode_completion(response, url)
            if response_format is not None and refuses_response_format(response):
                log.warning(
                    "%s refused response_format (HTTP %d); retrying without it from now on",
                    url,
                    response.status_code,
                )
                self._response_format_supported = False
                return attempt()  # at once and uncounted: the next request has no format
            error = status_error(response, url)
            if response.status_code not in _RETRY_STATUS:
                raise error
            raise Retryable(error)

        policy = RetryPolicy(self.config.max_retries, self.config.retry_backoff_s)
        return call_with_retries(attempt, policy, what=f"request to {url}"), attempts


def _usage(payload: dict[str, Any], key: str) -> int | None:
    """``payload["usage"][key]`` as an int, or ``None`` if the server reported none."""
    usage = payload.get("usage")
    value = usage.get(key) if isinstance(usage, dict) else None
    return int(value) if isinstance(value, (int, float)) and not isinstance(value, bool) else None
