"""Settings of the perception server process (``optisight serve``)."""

from __future__ import annotations

import ipaddress
from dataclasses import dataclass, field

from optisight.errors import ConfigError

DEFAULT_VLM = "Qwen/Qwen3.5-2B"
DEFAULT_DETECTOR = "IDEA-Research/grounding-dino-tiny"
DEFAULT_SEGMENTER = "facebook/sam2.1-hiera-tiny"


def is_loopback(host: str) -> bool:
    """True for ``localhost`` and loopback IP addresses.

    >>> is_loopback("127.0.0.1"), is_loopback("::1"), is_loopback("0.0.0.0")
    (True, True, False)
    """
    if host == "localhost":
        return True
    try:
        return ipaddress.ip_address(host).is_loopback
    except ValueError:
        return False


@dataclass(frozen=True)
class ServerSettings:
    """Everything the server needs to start.

    Attributes:
        vlm: VLM checkpoint for ``/v1/chat/completions``; ``None`` disables chat.
        detector: Grounding DINO checkpoint for ``/v1/ground``; ``None`` disables it unless
            ``sam3`` is set.
        segmenter: SAM / SAM 2 checkpoint; ``None`` gives boxes without masks.
        sam3: SAM 3 checkpoint; replaces detector + segmenter.
        device: ``auto`` (cuda > mps > cpu), ``cuda``, ``mps`` or ``cpu``.
        dtype: ``auto`` (bf16/fp16 on GPU, fp32 on CPU), ``float32``, ``float16``, ``bfloat16``.
        max_image_side: VLM input images are shrunk to this longest side in pixels.
        host: Bind address; loopback by default. A non-loopback address needs ``token``.
        port: TCP port.
        token: Bearer token required on every endpoint except ``/health``; ``None``: no auth.
        max_request_mb: Largest accepted request body in MiB (bigger: HTTP 413).
        request_timeout_s: Per-request limit in seconds for model work (over: HTTP 504).
        max_concurrency: Model requests in progress at once; more are refused with HTTP 503
            (no queue beyond this).
        trust_remote_code: Allow checkpoints with remote model code (Moondream2).
        threads: torch intra-op threads; ``None`` keeps torch's default.
        max_new_tokens: Generation limit when a chat request gives no ``max_tokens``.
        max_new_tokens_limit: Upper bound on any request's ``max_tokens``.
        served_model_name: The model id ``/v1/models`` lists and chat requests must name;
            ``None`` uses ``vlm``.
        max_total_tokens: Per-request token budget (prompt plus generation, every attempt);
            over it: HTTP 413 naming the limit.
        body_timeout_s: Longest wait in seconds for the next chunk of a request body (a
            stalled upload gets HTTP 408).
        debug_delay_s: Test hook: when set, requests carrying the header
            ``X-OptiSight-Debug-Delay: 1`` sleep this long inside their concurrency slot.
    """

    vlm: str | None = DEFAULT_VLM
    detector: str | None = DEFAULT_DETECTOR
    segmenter: str | None = DEFAULT_SEGMENTER
    sam3: str | None = None
    device: str = "auto"
    dtype: str = "auto"
    max_image_side: int = 640
    host: str = "127.0.0.1"
    port: int = 8000
    token: str | None = field(default=None, repr=False)
    max_request_mb: float = 16.0
    request_timeout_s: float = 120.0
    max_concurrency: int = 2
    trust_remote_code: bool = False
    threads: int | None = None
    max_new_tokens: int = 256
    max_new_tokens_limit: int = 2048
    served_model_name: str | None = None
    max_total_tokens: int = 8192
    body_timeout_s: float = 30.0
    debug_delay_s: float | None = None

    def __post_init__(self) -> None:
        if self.sam3 and (self.detector or self.segmenter):
            raise ConfigError("use either --sam3 or --detector/--segmenter, not both")
        if self.segmenter and not self.detector:
            raise ConfigError("--segmenter needs a --detector to prompt it with boxes")
        if self.token is not None and not self.token.strip():
            raise ConfigError(
                'the server token is empty (an unset variable in --token "$VAR"?); pass a '
                "non-empty token with --token-file PATH or $OPTISIGHT_SERVER_TOKEN, or no token"
            )
        if not is_loopback(self.host) and not self.token:
            raise ConfigError(
                f"refusing to bind {self.host!r} without --token: a non-loopback address exposes "
                "the models to the network; pass --token or bind 127.0.0.1"
            )
        checks = {
            "max_image_side": self.max_image_side >= 16,
            "port": 0 <= self.port <= 65535,
            "max_request_mb": self.max_request_mb > 0,
            "request_timeout_s": self.request_timeout_s > 0,
            "max_concurrency": self.max_concurrency >= 1,
            "max_new_tokens": 1 <= self.max_new_tokens <= self.max_new_tokens_limit,
            "max_total_tokens": self.max_total_tokens >= self.max_new_tokens,
            "body_timeout_s": self.body_timeout_s > 0,
        }
        for name, ok in checks.items():
            if not ok:
                raise ConfigError(f"invalid {name}={getattr(self, name)!r}")
        if self.debug_delay_s is not None and self.debug_delay_s < 0:
            raise ConfigError(f"debug_delay_s must be >= 0, got {self.debug_delay_s}")

    @property
    def max_request_bytes(self) -> int:
        """:attr:`max_request_mb` in bytes."""
        return int(self.max_request_mb * 1024 * 1024)

    @property
    def chat_model_id(self) -> str | None:
        """The model name clients use in chat requests."""
        return self.served_model_name or self.vlm

    @property
    def grounding_enabled(self) -> bool:
        """True when ``/v1/ground`` has a model."""
        return bool(self.detector or self.sam3)


def exposure_warning(settings: ServerSettings) -> str | None:
    """The loud warning to log when the server listens beyond loopback, else ``None``.

    >>> exposure_warning(ServerSettings(host="127.0.0.1")) is None
    True
    """
    if is_loopback(settings.host):
        return None
    return (
        f"SERVING ON {settings.host}:{settings.port}, BEYOND LOOPBACK, OVER PLAIN HTTP: the bearer "
        "token and every image and prompt cross the network in cleartext. Put the server behind "
        "a TLS proxy or an SSH tunnel, or bind 127.0.0.1."
    )
