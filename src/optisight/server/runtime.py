"""torch runtime choices shared by the server backends: extras check, device, dtype, threads.

torch is imported inside the functions only, so importing this module is free.
"""

from __future__ import annotations

import importlib.util
import logging
from typing import Any

from optisight.errors import ConfigError, MissingExtraError

logger = logging.getLogger(__name__)

DEVICES: tuple[str, ...] = ("auto", "cuda", "mps", "cpu")
"""Valid ``--device`` values."""

DTYPES: tuple[str, ...] = ("auto", "float32", "float16", "bfloat16")
"""Valid ``--dtype`` values."""


def require_torch(feature: str) -> None:
    """Raise :class:`MissingExtraError` unless torch and transformers are importable.

    Args:
        feature: What needs them, in words (goes into the message).
    """
    for module in ("torch", "transformers"):
        if importlib.util.find_spec(module) is None:
            raise MissingExtraError("server", f"{feature} (module {module!r} is missing)")


def require_server_deps(feature: str) -> None:
    """Like :func:`require_torch`, and also fastapi and uvicorn."""
    require_torch(feature)
    for module in ("fastapi", "uvicorn"):
        if importlib.util.find_spec(module) is None:
            raise MissingExtraError("server", f"{feature} (module {module!r} is missing)")


def resolve_device(device: str) -> str:
    """The concrete torch device: ``auto`` picks cuda, then mps, then cpu.

    Raises:
        ConfigError: An unknown name, or a device that is not available here.
    """
    import torch

    if device not in DEVICES:
        raise ConfigError(f"unknown device {device!r}; choose one of: {', '.join(DEVICES)}")
    mps_ok = bool(getattr(torch.backends, "mps", None)) and torch.backends.mps.is_available()
    if device == "auto":
        if torch.cuda.is_available():
            return "cuda"
        return "mps" if mps_ok else "cpu"
    if device == "cuda" and not torch.cuda.is_available():
        raise ConfigError("device 'cuda' was asked for but torch sees no CUDA device; use cpu")
    if device == "mps" and not mps_ok:
        raise ConfigError("device 'mps' was asked for but MPS is not available; use cpu")
    return device


def resolve_dtype(dtype: str, device: str, *, prefer_bf16: bool = True) -> Any:
    """The torch dtype: ``auto`` is fp32 on the CPU, bf16 (or fp16) on a GPU.

    Args:
        dtype: One of :data:`DTYPES`.
        device: A resolved device (``cuda``, ``mps`` or ``cpu``).
        prefer_bf16: On CUDA, pick bf16 when the GPU supports it (VLMs); otherwise fp16.

    Raises:
        ConfigError: An unknown dtype name.
    """
    import torch

    if dtype not in DTYPES:
        raise ConfigError(f"unknown dtype {dtype!r}; choose one of: {', '.join(DTYPES)}")
    if dtype != "auto":
        return getattr(torch, dtype)
    if device == "cpu":
        return torch.float32
    if device == "cuda" and prefer_bf16 and torch.cuda.is_bf16_supported():
        return torch.bfloat16
    return torch.float16


def set_threads(threads: int | None) -> None:
    """Set torch's intra-op thread count (``None`` keeps torch's default)."""
    if threads is None:
        return
    if threads < 1:
        raise ConfigError(f"threads must be >= 1, got {threads}")
    import torch

    torch.set_num_threads(threads)


def check_model_path(model_id: str) -> None:
    """Fail early with a clear message when a local-looking path does not exist.

    transformers reports a missing directory as a malformed repo id, which misleads.
    """
    from pathlib import Path

    looks_local = model_id.startswith((".", "/", "~")) or model_id.count("/") > 1
    if looks_local and not Path(model_id).expanduser().exists():
        raise ConfigError(
            f"model directory {model_id!r} does not exist; pass an existing local checkpoint "
            "directory or a Hugging Face repo id such as 'IDEA-Research/grounding-dino-tiny'"
        )


def load_error(model_id: str, exc: BaseException) -> ConfigError:
    """A :class:`ConfigError` explaining a failed ``from_pretrained``."""
    return ConfigError(
        f"could not load model {model_id!r}: {type(exc).__name__}: {exc}. Pass a local "
        f"checkpoint directory, or download it first (huggingface-cli download {model_id}); "
        "with HF_HUB_OFFLINE=1 only cached models load"
    )


def parameter_bytes(model: Any) -> tuple[int, int]:
    """``(parameter count, parameter bytes)`` of a torch module."""
    n = b = 0
    for p in model.parameters():
        n += p.numel()
        b += p.numel() * p.element_size()
    return n, b
