"""``HttpGrounder``: the ``remote`` grounder, a client of the perception server's ``/v1/ground``.

Transport failures are retried a bounded number of times (connect errors, timeouts, HTTP 429,
502, 503 and 504, with exponential back-off that honours ``Retry-After`` up to a cap) and then
mapped onto :mod:`optisight.errors`:

==========================================  =====================
cause                                       error
==========================================  =====================
connection refused / DNS / 429 / 502 / 503  RemoteUnavailable
read/write/pool timeout, 504                RemoteTimeout
401 / 403                                   RemoteAuthError
other 4xx, 500, bad JSON, wrong api_version RemoteProtocolError
==========================================  =====================
"""

from __future__ import annotations

import json
import logging
import os
from collections.abc import Sequence
from dataclasses import dataclass, field, replace
from typing import Any

import httpx
from pydantic import ValidationError

from optisight.errors import (
    ConfigError,
    RemoteAuthError,
    RemoteError,
    RemoteProtocolError,
    RemoteTimeout,
    RemoteUnavailable,
)
from optisight.perception.codec import IMAGE_FORMATS, encode_image
from optisight.perception.wire import WIRE_API_VERSION, GroundRequest, GroundResponse
from optisight.retry import Retryable, RetryPolicy, call_with_retries
from optisight.types import Detection, Observation

logger = logging.getLogger(__name__)

API_KEY_ENV = "OPTISIGHT_API_KEY"
"""Environment variable read for the bearer token when ``api_key`` is not given."""

_RETRY_STATUS = frozenset({429, 502, 503, 504})
_MAX_RETRY_AFTER_S = 5.0


@dataclass(frozen=True)
class HttpGrounderConfig:
    """Settings of :class:`HttpGrounder`.

    Attributes:
        url: Base URL of the perception server (no trailing ``/v1/ground``).
        api_key: Bearer token; ``None`` reads ``OPTISIGHT_API_KEY`` (unset: no auth header).
        timeout_s: Per-attempt timeout in seconds (connect, read and write).
        max_retries: Extra attempts after the first on retryable failures (0 disables).
        backoff_s: First back-off in seconds; doubles on each retry.
        box_threshold: Detection confidence threshold sent to the server, in ``[0, 1]``.
        text_threshold: Prompt-match threshold sent to the server, in ``[0, 1]``.
        image_format: ``"png"`` (lossless, default) or ``"jpeg"`` (smaller).
        jpeg_quality: JPEG quality when ``image_format="jpeg"``.
        return_masks: Ask for masks.
        max_detections: Most detections per call.
    """

    url: str = "http://127.0.0.1:8000"
    api_key: str | None = field(default=None, repr=False)
    timeout_s: float = 30.0
    max_retries: int = 2
    backoff_s: float = 0.25
    box_threshold: float = 0.3
    text_threshold: float = 0.25
    image_format: str = "png"
    jpeg_quality: int = 90
    return_masks: bool = True
    max_detections: int = 32

    def __post_init__(self) -> None:
        if not self.url.startswith(("http://", "https://")):
            raise ConfigError(f"url must start with http:// or https://, got {self.url!r}")
        if self.image_format not in IMAGE_FORMATS:
            raise ConfigError(
                f"image_format must be one of {', '.join(IMAGE_FORMATS)}, got {self.image_format!r}"
            )
        if self.timeout_s <= 0:
            raise ConfigError(f"timeout_s must be > 0, got {self.timeout_s}")
        if self.max_retries < 0:
            raise ConfigError(f"max_retries must be >= 0, got {self.max_retries}")


class HttpGrounder:
    """Grounds prompts by calling a perception server over HTTP.

    Args:
        config: Settings; ``None`` uses the defaults.
        http_client: An ``httpx.Client`` to use (e.g. a ``TestClient`` for an in-process app);
            its own timeout applies and :meth:`close` leaves it open. ``None`` creates and owns
            one with ``timeout_s``.
        **kw: Overrides of ``config`` fields.

    Example:
        ``HttpGrounder(url="http://127.0.0.1:8000").detect(obs, ["doorway"])``
    """

    name = "remote"
    is_oracle = False

    def __init__(
        self,
        config: HttpGrounderConfig | None = None,
        http_client: httpx.Client | None = None,
        **kw: Any,
    ) -> None:
        config = config or HttpGrounderConfig()
        if kw:
            config = replace(config, **kw)
        self.config = config
        self._api_key = config.api_key or os.environ.get(API_KEY_ENV) or None
        self._owns_client = http_client is None
        self._client = http_client or httpx.Client(timeout=httpx.Timeout(config.timeout_s))
        self._base = config.url.rstrip("/")

    def detect(self, observation: Observation, prompts: Sequence[str]) -> list[Detection]:
        """Detections for ``prompts`` in ``observation.rgb``, best first.

        Raises:
            RemoteUnavailable, RemoteTimeout, RemoteAuthError, RemoteProtocolError: See the
                module docstring.
            ConfigError: Prompts the wire schema refuses (empty, more than 32).
        """
        return self.detect_rgb(observation.rgb, prompts)

    def detect_rgb(self, rgb: Any, prompts: Sequence[str]) -> list[Detection]:
        """Like :meth:`detect` for a bare ``(H, W, 3) uint8`` image."""
        cfg = self.config
        try:
            request = GroundRequest(
                image=encode_image(rgb, cfg.image_format, cfg.jpeg_quality),  # type: ignore[arg-type]
                prompts=list(prompts),
                box_threshold=cfg.box_threshold,
                text_threshold=cfg.text_threshold,
                return_masks=cfg.return_masks,
                max_detections=cfg.max_detections,
            )
        except ValidationError as exc:
            raise ConfigError(f"invalid grounding request: {_first_error(exc)}") from None
        body = self._post_json("/v1/ground", request.model_dump())
        response = _parse_ground_response(body)
        h, w = rgb.shape[:2]
        if (response.image_size.height, response.image_size.width) != (h, w):
            raise RemoteProtocolError(
                f"server answered for a {response.image_size.width}x{response.image_size.height}"
                f" image but {w}x{h} was sent"
            )
        try:
            return response.to_detections(source=self.name)
        except ValueError as exc:
            raise RemoteProtocolError(f"malformed detection from the server: {exc}") from None

    def health(self) -> dict[str, Any]:
        """``GET /health`` as a dict (no auth needed)."""
        return self._request("GET", "/health")  # type: ignore[return-value]

    def info(self) -> dict[str, Any]:
        """``GET /info`` as a dict."""
        return self._request("GET", "/info")  # type: ignore[return-value]

    def close(self) -> None:
        """Close the HTTP client if this object created it."""
        if self._owns_client:
            self._client.close()

    def __enter__(self) -> HttpGrounder:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    # -- transport -------------------------------------------------------------------------

    def _post_json(self, path: str, payload: dict[str, Any]) -> Any:
        return self._request("POST", path, payload)

    def _request(self, method: str, path: str, payload: dict[str, Any] | None = None) -> Any:
        url = self._base + path
        headers = {"Accept": "application/json"}
        if self._api_key:
            headers["Authorization"] = f"Bearer {self._api_key}"

        def attempt() -> Any:
            try:
                resp = self._client.request(method, url, json=payload, headers=headers)
            except (httpx.ConnectError, httpx.ConnectTimeout) as exc:
                raise Retryable(
                    RemoteUnavailable(
                        f"cannot reach the perception server at {self._base} ({exc}); start it "
                        "with 'optisight serve' or fix the url"
                    )
                ) from None
            except httpx.TimeoutException as exc:
                raise Retryable(
                    RemoteTimeout(
                        f"{method} {path} got no answer within {self.config.timeout_s} s "
                        f"({exc}); raise timeout_s or use a smaller image"
                    )
                ) from None
            except httpx.TransportError as exc:
                raise Retryable(
                    RemoteUnavailable(f"{method} {path} failed in transport: {exc}")
                ) from None
            if resp.status_code < 400:
                return _json_of(resp)
            error = _status_error(resp, method, path)
            if resp.status_code not in _RETRY_STATUS:
                raise error
            raise Retryable(error, retry_after_s=_retry_after_s(resp))

        policy = RetryPolicy(self.config.max_retries, self.config.backoff_s)
        return call_with_retries(attempt, policy, what=f"{method} {path}")


def _json_of(resp: httpx.Response) -> Any:
    try:
        return resp.json()
    except (json.JSONDecodeError, UnicodeDecodeError) as exc:
        raise RemoteProtocolError(
            f"server answered HTTP {resp.status_code} with a body that is not JSON: {exc}"
        ) from None


def _server_message(resp: httpx.Response) -> str:
    try:
        body = resp.json()
        msg = body.get("error", {}).get("message") if isinstance(body, dict) else None
    except (json.JSONDecodeError, UnicodeDecodeError, AttributeError):
        msg = None
    return str(msg) if msg else resp.text[:300]


def _status_error(resp: httpx.Response, method: str, path: str) -> RemoteError:
    code = resp.status_code
    where = f"{method} {path} -> HTTP {code}: {_server_message(resp)}"
    if code in (401, 403):
        return RemoteAuthError(f"{where}; set api_key (or OPTISIGHT_API_KEY) to the server token")
    if code in (429, 502, 503):
        return RemoteUnavailable(f"{where}; the server is busy or down, retry later")
    if code == 504:
        return RemoteTimeout(f"{where}; the server ran out of time for this request")
    return RemoteProtocolError(where)


def _retry_after_s(resp: httpx.Response) -> float:
    try:
        return min(float(resp.headers.get("Retry-After", "0")), _MAX_RETRY_AFTER_S)
    except ValueError:
        return 0.0


def _first_error(exc: ValidationError) -> str:
    err = exc.errors()[0]
    loc = ".".join(str(p) for p in err.get("loc", ()))
    return f"{loc}: {err.get('msg')}"


def _parse_ground_response(body: Any) -> GroundResponse:
    if not isinstance(body, dict):
        raise RemoteProtocolError(f"expected a JSON object from /v1/ground, got {type(body)}")
    version = body.get("api_version")
    if version != WIRE_API_VERSION:
        raise RemoteProtocolError(
            f"server speaks wire api_version {version!r}, this client speaks "
            f"{WIRE_API_VERSION!r}; install matching optisight versions"
        )
    try:
        return GroundResponse.model_validate(body)
    except ValidationError as exc:
        raise RemoteProtocolError(f"malformed /v1/ground answer: {_first_error(exc)}") from None
