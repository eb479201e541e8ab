"""What ``GET /info`` reports: model ids, memory, device, versions and the limits in force."""

from __future__ import annotations

import platform
from typing import Any

from optisight import __version__
from optisight.perception.wire import WIRE_API_VERSION
from optisight.server.settings import ServerSettings


def model_ids(models: Any) -> dict[str, str | None]:
    """Role -> model id of the loaded backends (``None`` for a disabled role)."""
    ids: dict[str, str | None] = {"vlm": None, "detector": None, "segmenter": None, "sam3": None}
    if models.vlm is not None:
        ids["vlm"] = models.vlm.model_id
    if models.grounding is not None:
        ids.update(models.grounding.model_ids)
    return ids


def server_info(settings: ServerSettings, models: Any) -> dict[str, Any]:
    """The body of ``GET /info`` (torch and transformers are imported here)."""
    import torch
    import transformers

    memory: list[dict[str, Any]] = []
    device = dtype = None
    if models.grounding is not None:
        memory += models.grounding.memory()
        device, dtype = models.grounding.device, str(models.grounding.dtype)
    if models.vlm is not None:
        memory.append(models.vlm.memory())
        device, dtype = models.vlm.device, str(models.vlm.dtype)
    cuda = None
    if torch.cuda.is_available() and device == "cuda":
        cuda = {
            "allocated_bytes": int(torch.cuda.memory_allocated()),
            "reserved_bytes": int(torch.cuda.memory_reserved()),
            "device_name": torch.cuda.get_device_name(),
        }
    return {
        "api_version": WIRE_API_VERSION,
        "models": model_ids(models),
        "memory": memory,
        "device": device,
        "dtype": dtype,
        "cuda": cuda,
        "versions": {
            "optisight": __version__,
            "torch": torch.__version__,
            "transformers": transformers.__version__,
            "python": platform.python_version(),
        },
        "limits": {
            "max_request_bytes": settings.max_request_bytes,
            "max_concurrency": settings.max_concurrency,
            "request_timeout_s": settings.request_timeout_s,
            "max_image_side": settings.max_image_side,
            "max_new_tokens": settings.max_new_tokens,
            "max_total_tokens": settings.max_total_tokens,
            "body_timeout_s": settings.body_timeout_s,
            "auth": settings.token is not None,
        },
    }
