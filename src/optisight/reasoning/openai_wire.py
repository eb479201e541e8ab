"""The wire side of the ``openai`` reasoner: image encoding and reading the server's answers.

Used by :mod:`optisight.reasoning.openai_client`.
"""

from __future__ import annotations

import base64
from typing import Any

import httpx
import numpy as np
from PIL import Image

from optisight.errors import RemoteAuthError, RemoteError, RemoteProtocolError
from optisight.perception.codec import ImageFormat, encode_image_bytes


def encode_image(
    rgb: np.ndarray, *, max_side: int, image_format: str = "jpeg", jpeg_quality: int = 90
) -> tuple[str, tuple[int, int]]:
    """An ``(H, W, 3) uint8`` RGB image as a ``data:`` URL, downscaled to ``max_side``.

    The bytes come from the wire codec (:func:`optisight.perception.codec.encode_image_bytes`).

    Returns:
        ``(data_url, (width, height))`` of the encoded image.
    """
    if rgb.ndim != 3 or rgb.shape[2] != 3 or rgb.dtype != np.uint8:
        raise ValueError(f"rgb must be (H, W, 3) uint8, got {rgb.shape} {rgb.dtype}")
    image = Image.fromarray(np.ascontiguousarray(rgb))
    w, h = image.size
    scale = max_side / max(w, h)
    if scale < 1.0:
        image = image.resize(
            (max(1, round(w * scale)), max(1, round(h * scale))), Image.Resampling.BILINEAR
        )
    fmt: ImageFormat = "png" if image_format == "png" else "jpeg"
    data = encode_image_bytes(np.asarray(image), fmt, jpeg_quality)
    url = f"data:image/{fmt};base64,{base64.b64encode(data).decode('ascii')}"
    return url, image.size


def refuses_response_format(response: httpx.Response) -> bool:
    """True for a 400/422 whose body names ``response_format`` / ``json_schema``."""
    if response.status_code not in (400, 422):
        return False
    text = response.text.lower()
    return any(k in text for k in ("response_format", "json_schema", "response format"))


def status_error(response: httpx.Response, url: str) -> RemoteError:
    """The error for a non-200 answer: 401/403 -> auth, anything else -> protocol."""
    code = response.status_code
    detail = " ".join(response.text.split())[:300]
    if code in (401, 403):
        return RemoteAuthError(
            f"{url} refused the credentials (HTTP {code}: {detail}); set api_key or "
            "OPTISIGHT_API_KEY to the server's token"
        )
    return RemoteProtocolError(f"{url} answered HTTP {code}: {detail}")


def decode_completion(response: httpx.Response, url: str) -> dict[str, Any]:
    """The JSON body of a 200 answer, checked to be an OpenAI chat completion.

    Raises:
        RemoteProtocolError: If it is not JSON or has no ``choices[0].message``.
    """
    try:
        payload = response.json()
    except ValueError:
        raise RemoteProtocolError(
            f"{url} answered 200 with a body that is not JSON: {response.text[:200]!r}; "
            "is base_url an OpenAI-compatible /v1 endpoint?"
        ) from None
    choices = payload.get("choices") if isinstance(payload, dict) else None
    if not isinstance(choices, list) or not choices or not isinstance(choices[0], dict):
        raise RemoteProtocolError(
            f"{url} answered without 'choices' (not an OpenAI chat completion): "
            f"{str(payload)[:200]!r}"
        )
    message = choices[0].get("message")
    if not isinstance(message, dict):
        raise RemoteProtocolError(f"{url} answered a choice without a 'message' object")
    return payload  # type: ignore[no-any-return]


def completion_text(payload: dict[str, Any]) -> str:
    """The assistant text of a completion (list-of-parts content joined); ``""`` if none."""
    content = payload["choices"][0]["message"].get("content")
    if isinstance(content, str):
        return content
    if isinstance(content, list):
        parts = [p.get("text", "") for p in content if isinstance(p, dict)]
        return "".join(p for p in parts if isinstance(p, str))
    return ""


def first_model_id(response: httpx.Response, url: str) -> str:
    """The first ``data[].id`` of a ``GET /v1/models`` answer.

    Raises:
        RemoteProtocolError: If the body lists no model.
    """
    try:
        payload = response.json()
    except ValueError:
        payload = None
    data = payload.get("data") if isinstance(payload, dict) else None
    if isinstance(data, list):
        for entry in data:
            if isinstance(entry, dict) and isinstance(entry.get("id"), str) and entry["id"]:
                return str(entry["id"])
    raise RemoteProtocolError(
        f"{url} lists no model ({response.text[:200]!r}); set model (OPTISIGHT_VLM_MODEL) to "
        "the name the server serves"
    )
